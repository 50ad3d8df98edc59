"""The other vehicles of a scene, those SUMO drives: poses and sizes of all worlds in
local coordinates. The sync layer (`cosim.sumo.sync`) reads them from SUMO; the scene
(`cosim.scene.shapes`) draws them into its rectangles, so the scene needs no SUMO code.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SumoCars:
    """SUMO-driven vehicles of all worlds in local coordinates (centre poses)."""

    world: np.ndarray  # (K,) int
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    speed_mps: np.ndarray
    length_m: np.ndarray
    width_m: np.ndarray
    ids: tuple[str, ...]

    @classmethod
    def empty(cls) -> SumoCars:
        """No SUMO cars (one shared, read-only instance: asked for every step)."""
        return _NO_CARS


def _no_cars() -> SumoCars:
    z = np.zeros(0)
    z.flags.writeable = False
    w = np.zeros(0, dtype=np.int64)
    w.flags.writeable = False
    return SumoCars(w, z, z, z, z, z, z, ())


_NO_CARS = _no_cars()
