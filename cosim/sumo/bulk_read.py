"""SUMO's vehicles in bulk: every car's pose, speed and size in a few calls a step.

Direct getters mapped over the ids at C level (no Python per car): cheaper than
subscriptions in libsumo (docs/sumo_bridge.md); poses are converted in numpy. No
libsumo import: the bridge's live module is passed in.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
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


@dataclass
class ReadCache:
    """What the last read derived from SUMO's id list alone (which ids are kept, their
    types and sizes): reused while SUMO returns the same ids with the same `exclude`,
    i.e. on most steps. The owner calls `forget` when a type or a vehicle's type changes."""

    ids: Sequence[str] | None = None
    exclude: frozenset[str] | None = None
    kept: tuple[str, ...] = ()
    types: tuple[str, ...] = ()
    lw: np.ndarray = field(default_factory=lambda: _NONE)

    def forget(self) -> None:
        """Drop the cached read (the next read derives everything again)."""
        self.ids = None

    def matches(self, ids: Sequence[str], exclude: frozenset[str]) -> bool:
        """True when `ids` and `exclude` are the last read's."""
        return self.ids is not None and exclude is self.exclude and ids == self.ids


def read_all(
    api: Any,
    exclude: frozenset[str],
    type_cache: dict[str, str],
    type_of: Callable[[str], str],
    type_dims: dict[str, tuple[float, float]],
    dims_of: Callable[[str], tuple[float, float]],
    ids: Sequence[str] | None = None,
    cache: ReadCache | None = None,
) -> SumoVehicles:
    """Every vehicle in the network not in `exclude`, centre poses in our convention
    (vehicles not yet inserted are left out). `type_cache` / `type_of`: each id's type
    (cached, or asked of SUMO); `type_dims` / `dims_of`: each type's length and width;
    `ids`: SUMO's id list if the caller has just read it; `cache`: see `ReadCache`."""
    if ids is None:
        ids = api.vehicle.getIDList()
    hit = cache is not None and cache.matches(ids, exclude)
    if hit:
        assert cache is not None
        kept: tuple[str, ...] = cache.kept
    else:
        kept = tuple(filterfalse(exclude.__contains__, ids)) if exclude else tuple(ids)
    n = len(kept)
    if not n:
        return EMPTY
    gp, ga, gs = _getters(api)
    xy = np.fromiter(chain.from_iterable(map(gp, kept)), np.float64, 2 * n).reshape(n, 2)
    angle = np.fromiter(map(ga, kept), np.float64, n)
    speed = np.fromiter(map(gs, kept), np.float64, n)
    on_net = xy[:, 0] > INVALID_POSITION  # added and moved, but not inserted until the next step
    if on_net.all():
        if hit:
            assert cache is not None
            types, lw = cache.types, cache.lw
        else:
            types, lw = _types_and_sizes(kept, type_cache, type_of, type_dims, dims_of)
            if cache is not None:
                cache.ids, cache.exclude, cache.kept = ids, exclude, kept
                cache.types, cache.lw = types, lw
    else:
        keep = np.flatnonzero(on_net)
        kept = tuple(kept[i] for i in keep.tolist())
        if not kept:
            return EMPTY
        xy, angle, speed = xy[keep], angle[keep], speed[keep]
        types, lw = _types_and_sizes(kept, type_cache, type_of, type_dims, dims_of)
    cx, cy, yaw, length_m, width_m = sumo_poses_to_centres(xy, angle, lw)
    return SumoVehicles(
        ids=kept, x=cx, y=cy, yaw=yaw, speed_mps=speed, length_m=length_m,
        width_m=width_m, type_ids=types,
    )  # fmt: skip


def _types_and_sizes(
    ids: Sequence[str],
    type_cache: dict[str, str],
    type_of: Callable[[str], str],
    type_dims: dict[str, tuple[float, float]],
    dims_of: Callable[[str], tuple[float, float]],
) -> tuple[tuple[str, ...], np.ndarray]:
    """Each vehicle's type and its (length, width) [m] as a (K, 2) array."""
    n = len(ids)
    types: list[Any] = list(map(type_cache.get, ids))  # str, or None if not cached
    if None in types:
        types = [t or type_of(v) for v, t in zip(ids, types, strict=True)]
    dims = map(type_dims.__getitem__, types)
    try:
        lw = np.fromiter(chain.from_iterable(dims), np.float64, 2 * n)
    except KeyError:
        lw = np.array([dims_of(t) for t in types], dtype=np.float64)
    return tuple(types), lw.reshape(n, 2)


def _getters(api: Any) -> tuple[Any, Any, Any]:
    """SUMO's position, angle and speed getters of one vehicle id, the cheapest there
    are: libsumo's compiled functions themselves (no Python wrapper per call)."""
    raw = getattr(api, "_libsumo", None)
    if raw is not None and hasattr(raw, "vehicle_getAngle"):
        return raw.vehicle_getPosition, raw.vehicle_getAngle, raw.vehicle_getSpeed
    veh = api.vehicle
    return veh.getPosition, veh.getAngle, veh.getSpeed
