"""A scenario of your own: start from a bundled one, change what you need, race it.

    python examples/custom_scenario.py [LAPS]   # default 1

Writes my_scenario.toml here (it `extends` the bundled stage-2 race by its installed
path), validates it, and runs the races with the scripted lane-keeping drivers; SUMO
writes its trip info of each race into sumo_out/. Its two [[vehicles]] tables (blue in
the right lane, red in the left, both ``driver = "lane_keeping"``) are the ones
`coopdrive net generate` writes, `sumo_net.scenario_text.TWO_LANE_KEEPING_CARS`.
"""

import sys
from pathlib import Path

from agents.runs.races import run_races
from agents.runs.results_io import lap_table
from cosim.catalog import resolve_file
from cosim.scenario.loader import load_scenario
from sumo_net.scenario_text import TWO_LANE_KEEPING_CARS

laps = int(sys.argv[1]) if len(sys.argv) > 1 else 1
base = resolve_file("stage2_two_avs_no_v2v").resolve()
Path("my_scenario.toml").write_text(f'''
extends = "{base.as_posix()}"
name = "my_scenario"
description = "two scripted AVs, two-way V2V over a lossy radio, SUMO tripinfo output"

[v2v]
topology = "bidirectional"
loss_prob = 0.3

{TWO_LANE_KEEPING_CARS}
[sumo]
outputs = ["tripinfo"]
''')
cfg = load_scenario("my_scenario.toml")
print(f"{cfg.name}: {cfg.description}")
results = run_races(cfg, laps, seed=0, outputs_dir=Path("sumo_out"))
print(lap_table(results))
print("SUMO's trip info:", ", ".join(sorted(str(p) for p in Path("sumo_out").glob("*.xml"))))
