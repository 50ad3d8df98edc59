"""A ready-to-run scenario file for a built network: two lane_keeping cars, one per lane.

`coopdrive net generate` and `coopdrive net import-osm` write it next to the network so
that ``coopdrive check DIR/scenario.toml`` and ``coopdrive run`` work at once.
"""

from __future__ import annotations

from collections.abc import Sequence

# the [[vehicles]] tables of these scenarios (and of examples/custom_scenario.py)
TWO_LANE_KEEPING_CARS = """\
[[vehicles]]
name = "blue"
lane = "right"
driver = "lane_keeping"

[[vehicles]]
name = "red"
lane = "left"
driver = "lane_keeping"
"""


def _toml_list(items: Sequence[str], indent: str = "    ", per_line: int = 8) -> str:
    rows = [
        indent + ", ".join(f'"{e}"' for e in items[i : i + per_line])
        for i in range(0, len(items), per_line)
    ]
    return "[\n" + ",\n".join(rows) + ",\n]"


def scenario_text(
    name: str,
    net_file: str,
    route: Sequence[str],
    *,
    description: str,
    boxes: int = 2,
) -> str:
    """TOML text of the scenario (`net_file` relative to the scenario's folder)."""
    obstacles = (
        'mode = "none"'
        if boxes == 0
        else f'mode = "random"\nplacement = "course"  # anywhere from the start area to the '
        f'finish, never in a junction\ncount = {boxes}\nmin_gap_m = 30.0\nlanes = "any"'
    )
    return f"""# {description}
# Written by coopdrive; every key is documented in docs/scenario_format.md.
name = "{name}"
description = "{description}"
seed = 0
laps = 5

[track]
net = "{net_file}"
route = {_toml_list(route)}
start_s_m = 5.0
finish_from_end_m = 10.0

[episode]
time_limit_s = 300.0

[obstacles]
{obstacles}

{TWO_LANE_KEEPING_CARS}"""
