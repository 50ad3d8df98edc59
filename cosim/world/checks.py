"""Checks of a scenario against its track and its drivers, before any world runs.

They raise `cosim.errors.ConfigError` naming the scenario file and the field, so that a
bad scenario fails at once with one line, not in the middle of a run.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cosim.drivers import make_driver
from cosim.errors import ConfigError
from cosim.observation import ObservationLayout
from cosim.scenario.schema import ScenarioConfig
from cosim.scene.rays import DEFAULT_RAY_ANGLES_DEG
from cosim.scene.track import Track
from cosim.scene.track_report import drivability_problem
from cosim.vehicle.dynamics import VehicleParams
from cosim.world.layout import Slots, draw_layout


def _clear_of_starts_m(c: ScenarioConfig, t: Track, params: VehicleParams) -> float:
    """Least arc length [m] of a box centre that keeps it clear of every start position."""
    # the furthest any start can be: start line + jitter + the largest offset + a car
    front = t.start_s_m + c.start.s_jitter_m + max(v.start_offset_m for v in c.vehicles)
    front += c.start.stagger_m[1]
    return front + params.length_m + c.obstacles.length_m / 2 + 10.0


def obstacle_slots(c: ScenarioConfig, t: Track, params: VehicleParams) -> Slots | None:
    """Open box positions for ``placement = "course"`` (None for the other placements)."""
    if c.obstacles.mode != "random" or c.obstacles.placement != "course":
        return None
    from cosim.world.obstacle_slots import course_slots

    lo = _clear_of_starts_m(c, t, params)
    hi = t.finish_s_m - c.obstacles.length_m / 2 - 5.0
    return course_slots(t, lo, hi, c.obstacles.length_m)


def check_track_fit(
    c: ScenarioConfig, t: Track, params: VehicleParams, file: str, slots: Slots | None = None
) -> None:
    """Refuse scenarios that do not fit the track (before anything runs)."""
    lo, hi = c.obstacles.s_range_m
    clear = _clear_of_starts_m(c, t, params)
    if c.obstacles.mode == "random" and c.obstacles.placement == "range":
        if hi > t.finish_s_m:
            raise ConfigError(
                file,
                "[obstacles].s_range_m",
                f"reaches {hi:g} m, beyond the finish line at {t.finish_s_m:.1f} m",
            )
        if lo < clear:
            raise ConfigError(
                file,
                "[obstacles].s_range_m",
                f"starts at {lo:g} m; boxes must stay beyond {clear:.1f} m, clear of the "
                "start positions",
            )
    for i, p in enumerate(c.obstacles.placements if c.obstacles.mode == "fixed" else ()):
        if not clear <= p.s_m < t.finish_s_m:
            raise ConfigError(
                file,
                f"[obstacles].placements[{i}].s_m",
                f"{p.s_m:g} m is not between {clear:.1f} m (clear of the starts) and the "
                f"finish line at {t.finish_s_m:.1f} m",
            )
    draw_layout(c.obstacles, np.random.default_rng(0), file, slots)  # can boxes be placed?
    if t.finish_s_m <= t.start_s_m + 10.0:
        raise ConfigError(
            file, "[track].finish_from_end_m", "leaves no course between start and finish"
        )
    for i, v in enumerate(c.vehicles):
        s0 = t.start_s_m + v.start_offset_m
        if not (s0 - params.length_m / 2 >= 0.0 and s0 + c.start.stagger_m[1] < t.finish_s_m):
            raise ConfigError(
                file,
                f"[vehicles[{i}]].start_offset_m",
                f"puts the start at {s0:g} m, off the course",
            )
    if t.n_lanes < 2:
        raise ConfigError(file, "[track].route", "the AV task needs a road of at least two lanes")
    problem = drivability_problem(t, params)
    if problem is not None:
        raise ConfigError(file, "[track]", f"{t.net_file.name} cannot be driven: {problem}")
    check_traffic_fit(c, t, file)


def check_traffic_fit(c: ScenarioConfig, t: Track, file: str) -> None:
    """Every [[traffic.cars]] enters (and stops) on the course: SUMO would refuse it
    mid-run ("Cannot convert position to road")."""
    end = t.length_m - 1.0  # the last metre: the lane ends, no room to insert a car
    for i, car in enumerate(c.traffic.cars):
        if not 0.0 <= car.s_m <= end:
            raise ConfigError(
                file,
                f"[traffic.cars[{i}]].s_m",
                f"{car.s_m:g} m is off the course (0 to {end:.1f} m along the route)",
            )
        if car.stop_s_m is not None and not car.s_m <= car.stop_s_m <= end:
            raise ConfigError(
                file,
                f"[traffic.cars[{i}]].stop_s_m",
                f"{car.stop_s_m:g} m is not on the course between the car's entry "
                f"({car.s_m:g} m) and {end:.1f} m",
            )


def observation_layout(cfg: ScenarioConfig) -> ObservationLayout:
    """The observation blocks of every vehicle in worlds of `cfg`."""
    n_rays = len(cfg.sensors.ray_angles_deg or DEFAULT_RAY_ANGLES_DEG)
    return ObservationLayout(n_rays, cfg.v2v.partner_slots)


def observation_size(cfg: ScenarioConfig) -> int:
    """Length of every vehicle's observation vector in worlds of `cfg`."""
    return observation_layout(cfg).dim


def check_draws(cfg: ScenarioConfig, agents: Sequence[str], file: str) -> None:
    """[draws] against the scenario: at most its vehicles, partners that can be built and
    take the scenario's observation."""
    d = cfg.draws
    if d is None:
        return
    if d.vehicles is not None and d.vehicles[1] > len(cfg.vehicles):
        raise ConfigError(file, "[draws].vehicles", f"high {d.vehicles[1]} exceeds the "
                          f"scenario's {len(cfg.vehicles)} vehicles")  # fmt: skip
    for i, p in enumerate(d.partners):
        if p.driver in ("seat", "absent"):
            continue
        _check_driver(
            cfg, p.driver, p.driver_options, file, f"[draws.partners[{i}]].driver_options"
        )


def _check_driver(cfg: ScenarioConfig, name: str, options, file: str, where: str) -> None:
    """Build driver `name` once: bad options, or a policy of another observation size,
    fail here."""
    dim = observation_size(cfg)
    try:
        driver = make_driver(name, options)
    except (ValueError, KeyError, TypeError) as err:
        msg = err.args[0] if err.args else str(err)
        raise ConfigError(file, where, str(msg)) from None
    need = getattr(driver, "observation_size", None)
    if need is not None and need != dim:
        raise ConfigError(file, where, f"the {name} driver takes {need} observations, the "
                          f"scenario gives {dim}")  # fmt: skip


def check_driver_options(cfg: ScenarioConfig, agents: Sequence[str], file: str) -> None:
    """Build each driver once so that bad driver_options fail before anything runs; a
    driver with an `observation_size` (a trained policy) must take the scenario's."""
    dim = observation_size(cfg)
    for i, v in enumerate(cfg.vehicles):
        if v.name in agents:
            continue
        try:
            driver = make_driver(v.driver, v.driver_options)
        except (ValueError, KeyError, TypeError) as err:
            msg = err.args[0] if err.args else str(err)
            raise ConfigError(file, f"[vehicles[{i}]].driver_options", str(msg)) from None
        need = getattr(driver, "observation_size", None)
        if need is not None and need != dim:
            n_rays = len(cfg.sensors.ray_angles_deg or DEFAULT_RAY_ANGLES_DEG)
            raise ConfigError(
                file,
                f"[vehicles[{i}]].driver_options",
                f"the {v.driver} driver takes {need} observations, the scenario gives {dim} "
                f"({n_rays} rays, partner_slots = {cfg.v2v.partner_slots}); use a model "
                "trained with these sensors and V2V slots",
            )
