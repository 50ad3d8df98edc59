"""Pieces the environments share: spaces, scenario loading, per-vehicle info dicts."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from gymnasium import spaces

from cosim.rewards import CRASH_NAMES, TERMS
from cosim.scenario.loader import load_scenario
from cosim.scenario.schema import ScenarioConfig

if TYPE_CHECKING:
    from cosim.renderers import EnvRenderer
    from cosim.world.batch import WorldBatch
    from cosim.world.snapshot import WorldSnapshot


def as_config(scenario: str | Path | ScenarioConfig) -> ScenarioConfig:
    """A validated scenario from a path or an already loaded config."""
    if isinstance(scenario, ScenarioConfig):
        return scenario
    return load_scenario(scenario)


def observation_space(dim: int) -> spaces.Box:
    """Symmetric float32 box; every observation value lies in [-1, 1]."""
    return spaces.Box(-1.0, 1.0, shape=(dim,), dtype=np.float32)


def action_space() -> spaces.Box:
    """Steering and throttle in [-1, 1] (+ steer = left, - throttle = brake)."""
    return spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)


def action_array(action: object, shape: tuple[int, ...], what: str) -> np.ndarray:
    """`action` as float64 of exactly `shape` (steering, throttle last); ValueError saying
    the expected shape otherwise (numpy would reshape a wrong one silently, or fail
    with its own words)."""
    try:
        arr = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ValueError(
            f"{what}: expected numbers of shape {shape} (steer, throttle), got "
            f"{type(action).__name__} ({str(err)[:80]})"
        ) from None
    if arr.shape != shape:
        raise ValueError(
            f"{what}: expected an array of shape {shape} (steer, throttle), got shape {arr.shape}"
        )
    return arr


class EnvFrames:
    """The top-down frames of an env's world 0: the renderer is opened on the first frame
    and closed with the env (both envs' ``render`` and ``close``)."""

    def __init__(self, size: tuple[int, int]):
        self.size = (int(size[0]), int(size[1]))
        self._renderer: EnvRenderer | None = None

    def draw(
        self, mode: str | None, world: WorldBatch, follow: int, fps: float
    ) -> np.ndarray | None:
        """An (H, W, 3) uint8 frame following slot `follow` for ``rgb_array``; ``human``
        draws it into a window at `fps`; no render mode: nothing."""
        if mode is None:
            return None
        if self._renderer is None:
            from cosim.renderers import make_renderer

            self._renderer = make_renderer(self.size)
        if mode == "rgb_array":
            return self._renderer.rgb(world, 0, follow)
        self._renderer.show(world, 0, follow, fps)
        return None

    def close(self) -> None:
        """Close the window, if any; safe to call twice."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def vehicle_info(world: WorldSnapshot, w: int, v: int, result=None) -> dict:
    """The info dict of vehicle v of world w: reward terms, status, progress, lap time."""
    from cosim.world.status import FINISHED, STATUS_NAMES

    g = w * world.n_vehicles + v
    info = {
        "vehicle": world.names[v],
        "status": STATUS_NAMES[int(world.status[g])],
        "s_m": float(world.s_m[g]),
        "d_m": float(world.d_m[g]),
        "time_s": world.time_s(w),
        "crashes": int(world.crashes[g].sum()),
        "episode_reward_terms": dict(zip(TERMS, world.term_sums[g].tolist(), strict=True)),
    }
    if result is not None:
        info["reward_terms"] = dict(zip(TERMS, result.terms[w, v].tolist(), strict=True))
        info["crash"] = CRASH_NAMES[int(result.crash[w, v])]
    if world.status[g] == FINISHED:
        info["lap_time_s"] = float(world.finish_step[g]) * world.dt_s
    return info
