"""Shared helpers of the integration tests: scenario paths, small scenario files, a
lane-keeping pilot for agent-controlled vehicles, and a guard against hangs.

libsumo runs one simulation per process: every test that builds a `WorldBatch` or an env
closes it (the `closer` fixture closes whatever a test registered, even on failure).
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from cosim.drivers import DriverContext
from cosim.world.views import build_views

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "scenarios"
DATA = Path(__file__).resolve().parent / "data"
# the shipped stage scenarios with scripted drivers (independent of the trained models)
SCRIPTED = DATA / "scripted"
STAGE1 = SCRIPTED / "stage1_blue_solo.toml"
STAGE2_RED = SCRIPTED / "stage2_red_solo.toml"
STAGE4 = SCRIPTED / "stage4_bidirectional.toml"
# the start moved at random and the obstacles drawn, as in the shipped files; tests that
# need a quiet start use NO_JITTER
NO_JITTER = "[start]\ns_jitter_m = 0.0\nlateral_jitter_m = 0.0\nyaw_jitter_deg = 0.0\n"


def write_scenario(folder: Path, base: Path, body: str = "", name: str = "scenario.toml") -> Path:
    """Write a scenario file in `folder` that extends `base` (absolute path) with `body`."""
    path = folder / name
    path.write_text(f'extends = "{base.resolve()}"\n{body}', encoding="utf-8")
    return path


@pytest.fixture
def closer() -> Iterator[Callable[[Any], Any]]:
    """Register worlds / envs to be closed at the end of the test: ``env = closer(Env())``."""
    opened: list[Any] = []

    def register(obj: Any) -> Any:
        opened.append(obj)
        return obj

    yield register
    for obj in reversed(opened):
        obj.close()


class LaneKeepingPilot:
    """Drives agent-controlled vehicles with `LaneKeepingDriver` actions (for tests that
    need realistic driving, a finish, or a deliberately wrong lane)."""

    def __init__(self, world: Any, slot: int, lane: int | None = None, **options: float):
        self.world = world
        self.slot = slot
        self.lane = lane
        self.options = options
        self.drivers: dict[int, Any] = {}

    def reset(self) -> None:
        """Prepare one driver per world (call after every world reset)."""
        from agents.drivers.lane_keeping import make_lane_keeping

        w = self.world
        self.drivers = {}
        for b in range(w.B):
            g = b * w.V + self.slot
            drv = make_lane_keeping(self.options)
            drv.reset(
                DriverContext(
                    vehicle_name=w.names[self.slot],
                    lane=int(w.vehicles.lane[g] if self.lane is None else self.lane),
                    kind=w.kind[self.slot],
                    track=w.track,
                    params=w.params,
                    dt_s=w.dt_s,
                    options=self.options,
                    seed=0,
                    world=b,
                )
            )
            self.drivers[g] = drv

    def actions(self) -> np.ndarray:
        """(B, 2) steer, throttle of the vehicle in every world, from the current snapshot."""
        idx = sorted(self.drivers)
        views = build_views(self.world.snapshot(), idx)
        return np.array([self.drivers[g].act(v) for g, v in zip(idx, views, strict=True)])


@contextlib.contextmanager
def time_limit(seconds: float) -> Iterator[None]:
    """Raise TimeoutError in the main thread after `seconds` (guards against hangs)."""

    def _fire(signum: int, frame: Any) -> None:
        raise TimeoutError(f"gave up after {seconds} s (hang?)")

    old = signal.signal(signal.SIGALRM, _fire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
