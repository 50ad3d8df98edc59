"""Who drives a vehicle: the `Driver` protocol and a registry of drivers by name.

Scenario files name drivers (``driver = "lane_keeping"``), never import paths.
`cosim` defines the registry; implementations live in `agents/` and are registered
through the ``coopdrive.drivers`` entry point, loaded here on first lookup, so that
`cosim` never imports `agents`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from cosim.plugins import load_plugins

if TYPE_CHECKING:
    from cosim.scene.track import Track
    from cosim.vehicle.dynamics import VehicleParams

AGENT = "agent"  # the reserved name: actions come from the learner / caller, not a driver


@dataclass(frozen=True)
class DriverContext:
    """What a driver is told when its vehicle is (re)created for an episode."""

    vehicle_name: str
    lane: int  # assigned lane index (0 = right)
    kind: str  # "av" or "human"
    track: Track
    params: VehicleParams
    dt_s: float  # control step [s]
    options: Mapping[str, Any]
    seed: int  # per-vehicle seed for any randomness of the driver
    world: int = 0  # world index in a batch


@dataclass(frozen=True)
class DriverView:
    """What a driver sees at a control step (read-only arrays, SI units).

    `observation` is the same normalised vector a learning agent gets. The scripted
    drivers also read privileged state (their own pose, the track, obstacles, other
    vehicles) as a stand-in for a human's eyes.
    """

    observation: np.ndarray  # (obs_dim,) float32
    state: np.ndarray  # (7,) own state, columns of cosim.vehicle.dynamics
    s_m: float  # own arc length along the track [m]
    d_m: float  # own lateral offset from the lane divider, + left [m]
    obstacles: np.ndarray  # (M, 5) x, y, yaw, length, width of static obstacles [m, rad]
    others: np.ndarray  # (K, 6) x, y, yaw, length, width, speed of other vehicles
    others_sd: np.ndarray  # (K, 2) s, d of the other vehicles [m]
    obstacles_sd: np.ndarray  # (M, 2) s, d of the obstacles [m]
    time_s: float  # time since the race start [s]


@runtime_checkable
class Driver(Protocol):
    """A non-learning controller: steering and throttle in [-1, 1] from a view.

    A driver class may say ``observation_only = True`` when it reads nothing of a view but
    `observation` (a trained policy): its views then come without obstacles and other
    vehicles (empty arrays), which are most of what a view costs to build."""

    def reset(self, ctx: DriverContext) -> None:
        """Prepare for a new episode of the vehicle in `ctx`."""

    def act(self, view: DriverView) -> tuple[float, float]:
        """Return (steer, throttle); + steer = left, - throttle = brake."""


DriverFactory = Callable[[Mapping[str, Any]], Driver]
"""Builds a driver from the scenario's ``driver_options``; raises ValueError on bad options."""


@dataclass(frozen=True)
class _Entry:
    factory: DriverFactory
    description: str


_REGISTRY: dict[str, _Entry] = {}


def register_driver(name: str, factory: DriverFactory, *, description: str) -> None:
    """Make `factory` available to scenario files as ``driver = "name"``."""
    if name == AGENT:
        raise ValueError(f"{AGENT!r} is reserved for the learning agent")
    existing = _REGISTRY.get(name)
    if existing is not None and existing.factory is not factory:
        raise ValueError(f"a driver named {name!r} is already registered")
    _REGISTRY[name] = _Entry(factory, description)


def available_drivers() -> dict[str, str]:
    """Registered driver names with their one-line descriptions."""
    load_plugins("coopdrive.drivers")
    return {name: e.description for name, e in sorted(_REGISTRY.items())}


def has_driver(name: str) -> bool:
    """True if `name` is the agent or a registered driver."""
    return name == AGENT or name in available_drivers()


def make_driver(name: str, options: Mapping[str, Any]) -> Driver:
    """Build the driver registered as `name` with `options` (KeyError if unknown)."""
    load_plugins("coopdrive.drivers")
    if name not in _REGISTRY:
        known = ", ".join(sorted(_REGISTRY)) or "none"
        raise KeyError(f"unknown driver {name!r}; registered drivers: {known}")
    return _REGISTRY[name].factory(options)


def act_all(drivers: Sequence[Driver], views: Sequence[DriverView]) -> np.ndarray:
    """Actions (n, 2) of several drivers; a driver class may batch with `act_batch`."""
    out = np.zeros((len(drivers), 2), dtype=np.float64)
    groups: dict[type, list[int]] = {}
    for i, drv in enumerate(drivers):
        groups.setdefault(type(drv), []).append(i)
    for cls, idx in groups.items():
        batch = getattr(cls, "act_batch", None)
        if batch is not None:
            out[idx] = batch([drivers[i] for i in idx], [views[i] for i in idx])
        else:
            for i in idx:
                out[i] = drivers[i].act(views[i])
    return out
