"""The same scenario and seed give the same draws and the same races: staggered starts,
boxes anywhere, scattered SUMO cars, drawn seats, partners and V2V channels together."""

from __future__ import annotations

import numpy as np
from conftest import STAGE4, write_scenario

from agents.runs.races import run_races
from cosim.scenario.loader import load_scenario

BODY = """
[episode]
time_limit_s = 8.0
[start]
stagger_m = [0.0, 20.0]
[v2v]
topology = "all"
[draws]
vehicles = [2, 3]
v2v_loss_prob = [0.0, 0.5]
v2v_latency_steps = [0, 2]
[[draws.partners]]
driver = "seat"
[[draws.partners]]
driver = "human"
driver_options = { preset = "beginner" }
[[traffic.vtypes]]
id = "car"
[traffic.scatter]
vtype = "car"
count = [5, 15]
[[vehicles]]
name = "blue"
lane = "right"
[[vehicles]]
name = "red"
lane = "left"
[[vehicles]]
name = "red2"
lane = "left"
start_offset_m = 25.0
"""


def _run(cfg, seed: int) -> list:
    out = []
    for r in run_races(cfg, 3, seed):
        recs = [(x.vehicle, x.crashes, x.finished, round(x.reward, 6)) for x in r.records]
        traj = {k: np.round(v, 9).tobytes() for k, v in r.trajectories.items()}
        out.append((recs, traj, r.sumo_cars.tobytes(), r.obstacles.tobytes()))
    return out


def test_same_seed_same_races(tmp_path) -> None:
    cfg = load_scenario(write_scenario(tmp_path, STAGE4, BODY))
    first = _run(cfg, 3)
    assert _run(cfg, 3) == first
    assert _run(cfg, 4) != first
