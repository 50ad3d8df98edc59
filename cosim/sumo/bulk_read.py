"""SUMO's vehicles in bulk: every car's pose, speed and size in a few calls a step.

Direct getters mapped over the ids at C level (no Python per car): cheaper than
subscriptions in libsumo (docs/sumo_bridge.md); poses are converted in numpy. No
libsumo import: the bridge's live module is passed in.
"""

from __future__ import annotations

from collections.abc import Callable
from itertools import chain, filterfalse
from typing import Any

import numpy as np

from cosim.sumo.coords import sumo_poses_to_centres
from cosim.sumo.types import SumoVehicles

INVALID_POSITION = -1e9  # SUMO reports -1073741824 for the position of a vehicle not on a lane
_NONE = np.zeros(0, dtype=np.float64)
EMPTY = SumoVehicles(
    ids=(), x=_NONE, y=_NONE, yaw=_NONE, speed_mps=_NONE, length_m=_NONE, width_m=_NONE,
    type_ids=(),
)  # fmt: skip


def read_all(
    api: Any,
    exclude: frozenset[str],
    type_cache: dict[str, str],
    type_of: Callable[[str], str],
    type_dims: dict[str, tuple[float, float]],
    dims_of: Callable[[str], tuple[float, float]],
) -> SumoVehicles:
    """Every vehicle in the network not in `exclude`, centre poses in our convention
    (vehicles not yet inserted are left out). `type_cache` / `type_of`: each id's type
    (cached, or asked of SUMO); `type_dims` / `dims_of`: each type's length and width."""
    ids = api.vehicle.getIDList()
    if exclude:
        ids = list(filterfalse(exclude.__contains__, ids))
    n = len(ids)
    if not n:
        return EMPTY
    gp, ga, gs = _getters(api)
    xy = np.fromiter(chain.from_iterable(map(gp, ids)), np.float64, 2 * n).reshape(n, 2)
    angle = np.fromiter(map(ga, ids), np.float64, n)
    speed = np.fromiter(map(gs, ids), np.float64, n)
    on_net = xy[:, 0] > INVALID_POSITION  # added and moved, but not inserted until the next step
    if not on_net.all():
        keep = np.flatnonzero(on_net)
        ids = [ids[i] for i in keep.tolist()]
        if not ids:
            return EMPTY
        xy, angle, speed = xy[keep], angle[keep], speed[keep]
        n = len(ids)
    types: list[Any] = list(map(type_cache.get, ids))  # str, or None if not cached
    if None in types:
        types = [t or type_of(v) for v, t in zip(ids, types, strict=True)]
    dims = map(type_dims.__getitem__, types)
    try:
        lw = np.fromiter(chain.from_iterable(dims), np.float64, 2 * n)
    except KeyError:
        lw = np.array([dims_of(t) for t in types], dtype=np.float64)
    cx, cy, yaw, length_m, width_m = sumo_poses_to_centres(xy, angle, lw.reshape(n, 2))
    return SumoVehicles(
        ids=tuple(ids), x=cx, y=cy, yaw=yaw, speed_mps=speed, length_m=length_m,
        width_m=width_m, type_ids=tuple(types),
    )  # fmt: skip


def _getters(api: Any) -> tuple[Any, Any, Any]:
    """SUMO's position, angle and speed getters of one vehicle id, the cheapest there
    are: libsumo's compiled functions themselves (no Python wrapper per call)."""
    raw = getattr(api, "_libsumo", None)
    if raw is not None and hasattr(raw, "vehicle_getAngle"):
        return raw.vehicle_getPosition, raw.vehicle_getAngle, raw.vehicle_getSpeed
    veh = api.vehicle
    return veh.getPosition, veh.getAngle, veh.getSpeed
