"""Where a box goes in SUMO: the edge, lane and stop position for a box centre, and the
centre pose SUMO will report for it once stopped there (no libsumo import: the bridge's
live module is passed in)."""

from __future__ import annotations

import math
from typing import Any

from cosim.errors import SimulationError
from cosim.sumo.coords import front_bumper_to_centre


def obstacle_stop(
    api: Any, obs_id: str, x: float, y: float, yaw: float, length_m: float
) -> tuple[str, int, float]:
    """(edge, lane index, front-bumper stop position [m]) of the lane nearest to the box
    centre (x, y) [m]. A stop must be on an edge: a centre inside a (tiny) junction moves
    along the box axis (`yaw` [rad]) onto the next or previous edge."""
    sim = api.simulation
    step = 0.5 * length_m + 0.5
    for shift in (0.0, step, -step):
        px = float(x) + shift * math.cos(float(yaw))
        py = float(y) + shift * math.sin(float(yaw))
        edge, pos, lane = sim.convertRoad(px, py, False, "passenger")
        if not edge.startswith(":"):
            break
    else:
        raise SimulationError(
            f"obstacle {obs_id!r} at ({x}, {y}) is inside junction {edge!r}; put it on an edge"
        )
    lane_len = float(api.lane.getLength(f"{edge}_{lane}"))
    front = min(max(float(pos) + 0.5 * length_m, length_m), lane_len)
    return str(edge), int(lane), front


def stopped_pose(
    api: Any, edge: str, front_m: float, lane: int, length_m: float
) -> tuple[float, float, float]:
    """Centre pose (x, y [m], yaw [rad], along the lane) of a box of `length_m` whose front
    bumper stops at `front_m` on `edge`/`lane`."""
    sim = api.simulation
    fx, fy = sim.convert2D(edge, front_m, int(lane))
    bx, by = sim.convert2D(edge, max(front_m - length_m, 0.0), int(lane))
    yaw_lane = math.atan2(fy - by, fx - bx)
    cx, cy = front_bumper_to_centre(fx, fy, yaw_lane, length_m)
    return float(cx), float(cy), yaw_lane
