"""Scripted lane-keeping driver: pure pursuit on the assigned lane + a curvature speed plan.

It is the baseline the RL agents are compared with, the expert the imitation warm-up
copies, and the base of the human-driver models. It reads privileged state (the track, its
own pose, the obstacles) the way a human reads the road, and drives the same car through
the same (steer, throttle) interface as the AVs.

- **Path**: the assigned lane's drivable line (`cosim.scene.lane_plan`: the lane centre, its sharp
  vertices rounded within the lane, as on OSM-like polylines); a box in that lane within the
  preview distance shifts the target onto the other lane's line from `swerve_before_m`
  before the box to `swerve_after_m` after it, with a smooth (cosine) transition.
- **Steering**: pure pursuit towards the path point `lookahead_s * speed +
  lookahead_min_m` ahead (arc length), delta = atan(2 L sin(alpha) / l_d), scaled by
  1 + K v^2 / L for the tyres' understeer (K from `cosim.vehicle.tyre`).
- **Speed**: v(s) = sqrt(a_lat / |kappa(s)|) on the line's curvature (either direction,
  either lane) capped at the top speed, with `lateral_accel_fraction` of the friction
  limit; a backward pass limits it to what braking at `brake_accel_fraction` of the friction
  limit can reach. A lane change is driven no faster than either lane's plan, nor than the
  friction holds on the change's own bend added to the lines' (so lane changes in curves
  slow down); with another vehicle within `company_m`, also no faster than
  `swerve_speed_mps` until the car is back on its line.
- **Yielding**: while the other lane is occupied beside it (its centre or its drivable
  line), the car holds back from a lane change it has not yet begun (begun = the car
  itself a third of the way over) and stops `hold_short_m` before the box, far enough to
  change lanes from standstill once the other car has passed.
- **Throttle**: proportional on the speed error, negative = brake, limited to what
  `grip_fraction` of the friction ellipse leaves beside the cornering in use.

`ideal_lap_s` is the plan's friction-limited ideal lap (standing start, accelerating at the
drive limit): the yardstick its lap times are judged against.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from cosim.drivers import DriverContext, DriverView
from cosim.scene.lane_plan import G_MPS2, ideal_lap_time_s, lane_plan, speed_profile
from cosim.vehicle import dynamics
from cosim.vehicle.tyre import understeer_gradient_rad_s2_per_m

__all__ = [
    "G_MPS2",
    "LaneKeepingDriver",
    "LaneKeepingParams",
    "ideal_lap_s",
    "ideal_lap_time_s",
    "make_lane_keeping",
    "planned_speed",
    "speed_profile",
]


@dataclass(frozen=True)
class LaneKeepingParams:
    """Tuning of the lane-keeping driver (scenario ``driver_options``); SI units."""

    # share of mu_peak*g used in curves [-]; 0.6, not 0.75: the tyres slide at mu_slide
    # (0.83 mu_peak here) and the throttle shares their grip, so 0.75 left no room for
    # the pure-pursuit overshoot at a curve entry (outer-lane slides on zoo courses)
    lateral_accel_fraction: float = 0.6
    brake_accel_fraction: float = 0.6  # share of mu*g used to plan braking [-]
    lookahead_s: float = 0.45  # pure-pursuit distance per m/s of speed [s]
    lookahead_min_m: float = 3.5  # pure-pursuit distance at standstill [m]
    speed_gain: float = 0.6  # throttle per m/s of speed error [s/m]
    preview_m: float = 45.0  # how far ahead boxes are looked for [m]
    swerve_before_m: float = 22.0  # start of the lane change before a box [m]
    swerve_after_m: float = 20.0  # return to the lane after a box [m]
    swerve_speed_mps: float = 7.0  # speed cap while changing lanes near others [m/s]
    company_m: float = 50.0  # another vehicle this close along the road: lane changes capped [m]
    speed_factor: float = 1.0  # scales the whole speed plan (human presets) [-]
    follow_gap_m: float = 8.0  # centre-to-centre gap kept to a vehicle ahead in the lane [m]
    follow_gain: float = 0.5  # speed added per m of gap beyond follow_gap_m [1/s]
    yield_behind_m: float = 12.0  # other-lane vehicle this far behind blocks a swerve [m]
    yield_ahead_m: float = 10.0  # ... or this far ahead [m]
    # a car held back from a swerve stops this far before the box's centre [m]: room to
    # change lanes from standstill once the other lane clears (5 m hit the box)
    hold_short_m: float = 12.0
    # share of the peak friction ellipse that braking or driving plus the cornering in use
    # may take [-]; 0 = no cap. The speed error's full brake (4 m/s^2 > mu g = 2.9 m/s^2 on
    # the paper's tyres) locks the wheels in a bend and slides the car into the border
    grip_fraction: float = 0.9

    @classmethod
    def from_options(cls, options: Mapping[str, Any]) -> LaneKeepingParams:
        """Parameters from scenario options; unknown keys or bad values raise ValueError."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ValueError(f"unknown lane_keeping option(s) {unknown}; known: {sorted(known)}")
        values = {}
        for k, v in options.items():
            if (
                isinstance(v, bool)
                or not isinstance(v, (int, float))
                or not math.isfinite(v)
                or v < 0
            ):
                raise ValueError(
                    f"lane_keeping option {k!r} must be a non-negative number, got {v!r}"
                )
            values[k] = float(v)
        return cls(**values)


class LaneKeepingDriver:
    """Pure pursuit + speed plan on the assigned lane, swerving around boxes."""

    def __init__(self, params: LaneKeepingParams | None = None):
        self.p = params or LaneKeepingParams()
        self.ctx: DriverContext | None = None

    def reset(self, ctx: DriverContext) -> None:
        """Precompute the drivable lines and speed plans of the assigned and the other lane."""
        self.ctx = ctx
        self._boxes: list[float] = []
        self._held: set[float] = set()
        t = ctx.track
        self._ds = float(t.s[1] - t.s[0])
        self._other = 1 - ctx.lane if t.n_lanes >= 2 else ctx.lane
        self._plan = planned_speed(t, ctx.lane, ctx.params, self.p)
        self._other_plan = planned_speed(t, self._other, ctx.params, self.p)
        self._own_d = lane_plan(t, ctx.lane, ctx.params.width_m).d_m
        self._other_d = lane_plan(t, self._other, ctx.params.width_m).d_m
        self._own_kappa = lane_plan(t, ctx.lane, ctx.params.width_m).curvature
        self._other_kappa = lane_plan(t, self._other, ctx.params.width_m).curvature
        self._wheelbase = ctx.params.wheelbase_m
        self._understeer = max(0.0, understeer_gradient_rad_s2_per_m(ctx.params))
        self._max_steer = ctx.params.max_steer_rad

    def _index(self, s_m: float) -> int:
        i = round(s_m / self._ds)
        return 0 if i < 0 else min(i, len(self._plan) - 1)

    def _own_boxes(self, view: DriverView) -> list[float]:
        """Arc lengths of the boxes that block the assigned lane."""
        t = self.ctx.track
        out = []
        for s_box, d_box in view.obstacles_sd:
            i = self._index(s_box)
            own = float(t.lane_offsets_m[self.ctx.lane, i])
            if abs(d_box - own) <= float(t.lane_widths_m[self.ctx.lane, i]) / 2.0:
                out.append(float(s_box))
        return out

    def target_offset(self, s_m: float, view: DriverView) -> float:
        """Lateral target d [m] at arc length `s_m`: own lane, or the other around boxes."""
        i = self._index(s_m)
        own = float(self._own_d[i])
        other = float(self._other_d[i])
        return own + self._shift(s_m) * (other - own)

    def _shift(self, s_m: float) -> float:
        """Share [0, 1] of the way into the other lane at `s_m` (the boxes' lane changes)."""
        shift = 0.0
        for s_box in self._boxes:
            if s_box in self._held:
                continue
            shift = max(shift, _blend(s_box - s_m, self.p.swerve_before_m, self.p.swerve_after_m))
        return shift

    def _changing_lanes(self, view: DriverView, s_t: float, d_t: float) -> bool:
        """True while a lane change around a box is under way or ahead within the lookahead,
        or the car is not yet back on its line after one."""
        i = self._index(view.s_m)
        back = self._shift(view.s_m) <= 0.01
        settling = bool(self._boxes) and back and abs(view.d_m - float(self._own_d[i])) > 0.3
        return self._shift(s_t) > 0.01 or not back or settling

    def _other_lane_busy(self, view: DriverView) -> bool:
        """True if another vehicle is beside us in the other lane (a swerve would hit it)."""
        t = self.ctx.track
        for s_o, d_o in view.others_sd:
            i = self._index(s_o)
            centre = float(t.lane_offsets_m[self._other, i])
            half = float(t.lane_widths_m[self._other, i]) / 2.0
            # on the other lane: near its centre or its drivable line (which cuts sharp
            # corners up to the lane's edge)
            line = float(self._other_d[i])
            beside = min(abs(d_o - centre), abs(d_o - line)) < half + 0.5
            if beside and -self.p.yield_behind_m < s_o - view.s_m < self.p.yield_ahead_m:
                return True
        return False

    def _lead_speed_cap(self, view: DriverView, v: float) -> float:
        """Speed that keeps `follow_gap_m` to the nearest vehicle ahead in our current lane."""
        cap = math.inf
        half = float(self.ctx.track.lane_widths_m[self.ctx.lane, self._index(view.s_m)]) / 2.0
        for k, (s_o, d_o) in enumerate(view.others_sd):
            gap = s_o - view.s_m
            if 0.0 < gap < 30.0 and abs(d_o - view.d_m) < half + 0.6:
                v_lead = float(view.others[k, 5])
                cap = min(cap, max(0.0, v_lead + self.p.follow_gain * (gap - self.p.follow_gap_m)))
        return cap

    def act(self, view: DriverView) -> tuple[float, float]:
        """Steer towards the pursuit point; throttle towards the planned speed."""
        st = view.state
        v = math.hypot(st[dynamics.VX], st[dynamics.VY])
        p, t = self.p, self.ctx.track
        self._boxes = [
            b for b in self._own_boxes(view) if -p.swerve_after_m - 7.0 < b - view.s_m < p.preview_m
        ]
        # hold back from a lane change while the other lane is occupied beside us
        self._held = set()
        if self._boxes and self._other_lane_busy(view):
            # a lane change is under way once the car itself is a third of the way over
            # (not where the plan's ramp is: a held car reaches the ramp standing still)
            i = self._index(view.s_m)
            gap = float(self._other_d[i] - self._own_d[i])
            moved = (view.d_m - float(self._own_d[i])) / gap if abs(gap) > 1e-6 else 0.0
            if moved < 0.3:
                self._held.update(self._boxes)
        ld = p.lookahead_min_m + p.lookahead_s * v
        s_t = view.s_m + ld
        d_t = self.target_offset(s_t, view)
        tx, ty = t.point_at(s_t, d_t)
        dx, dy = float(tx) - st[dynamics.X], float(ty) - st[dynamics.Y]
        c, s = math.cos(st[dynamics.YAW]), math.sin(st[dynamics.YAW])
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        alpha = math.atan2(ly, lx)
        delta = math.atan2(2.0 * self._wheelbase * math.sin(alpha), max(math.hypot(lx, ly), 1e-3))
        # the tyres slip: a steady turn needs delta = kappa (L + K v^2), pure pursuit gives L kappa
        delta *= 1.0 + self._understeer * v * v / self._wheelbase
        steer = clip(delta / self._max_steer, -1.0, 1.0)
        i0, i1 = self._index(view.s_m), self._index(view.s_m + max(v * 0.5, 2.0))
        v_target = float(self._plan[i0 : i1 + 1].min())
        if self._changing_lanes(view, s_t, d_t) and self._company(view):
            v_target = min(v_target, p.swerve_speed_mps)
        if self._boxes:
            v_target = min(v_target, self._swerve_cap(view.s_m))
        for b in self._held:  # stop short of a box we may not pass yet
            room = max(0.0, b - view.s_m - p.hold_short_m)
            a_b = p.brake_accel_fraction * self.ctx.params.tyre.mu_peak * G_MPS2
            v_target = min(v_target, math.sqrt(2.0 * a_b * room))
        v_target = min(v_target, self._lead_speed_cap(view, v))
        throttle = clip(p.speed_gain * (v_target - v), -1.0, 1.0)
        if p.grip_fraction > 0.0:
            throttle = self._grip_capped(throttle, v, float(st[dynamics.YAW_RATE]))
        return steer, throttle

    def _grip_capped(self, throttle: float, v: float, yaw_rate: float) -> float:
        """`throttle` limited to the longitudinal force that `grip_fraction` of the peak
        friction ellipse leaves beside the cornering in use (v * yaw rate)."""
        cp = self.ctx.params
        mu_g = self.p.grip_fraction * cp.tyre.mu_peak * G_MPS2
        a_lat = abs(v * yaw_rate)
        a_long = math.sqrt(max(0.0, mu_g * mu_g - a_lat * a_lat))
        force = cp.max_brake_force_n if throttle < 0.0 else cp.max_drive_force_n
        cap = a_long * cp.mass_kg / max(force, 1e-9)
        return clip(throttle, -cap, cap)

    def _company(self, view: DriverView) -> bool:
        """True if another vehicle is within `company_m` along the road (then lane changes
        keep to `swerve_speed_mps`; alone, only the friction limit paces them)."""
        return any(abs(float(s_o) - view.s_m) < self.p.company_m for s_o, _ in view.others_sd)

    def _bend(self, s_m: float) -> float:
        """Curvature [1/m] the box lane changes add at `s_m` (cosine ramps: |other - own|
        times the second derivative of the share), 0 off the ramps."""
        i = self._index(s_m)
        width = abs(float(self._other_d[i] - self._own_d[i]))
        out = 0.0
        for s_box in self._boxes:
            if s_box not in self._held:
                out = max(out, width * _blend_bend(s_box - s_m, self.p.swerve_before_m,
                                                   self.p.swerve_after_m))  # fmt: skip
        return out

    def _swerve_cap(self, s_m: float) -> float:
        """Speed [m/s] that the tyres hold through the box lane changes ahead: on each point
        within the braking reach, the tighter lane line's curvature plus the change's own
        bend at lateral_accel_fraction of the friction limit, reachable by braking."""
        p = self.p
        mu_g = self.ctx.params.tyre.mu_peak * G_MPS2
        a_lat, a_b = p.lateral_accel_fraction * mu_g, p.brake_accel_fraction * mu_g
        reach = self.ctx.params.top_speed_mps**2 / (2.0 * a_b)
        cap = math.inf
        for ahead in np.arange(0.0, reach + 1.0, 1.0):
            s_q = s_m + float(ahead)
            if self._shift(s_q) <= 0.01:
                continue
            i = self._index(s_q)
            kappa = max(abs(float(self._own_kappa[i])), abs(float(self._other_kappa[i])))
            v_q = min(math.sqrt(a_lat / max(kappa + self._bend(s_q), 1e-9)),
                      float(self._other_plan[i]))  # fmt: skip
            cap = min(cap, math.sqrt(v_q * v_q + 2.0 * a_b * float(ahead)))
        return cap

    def _swerving(self, view: DriverView) -> bool:
        own = float(self._own_d[self._index(view.s_m)])
        return abs(self.target_offset(view.s_m, view) - own) > 0.05


def planned_speed(track: Any, lane: int, params: Any, p: LaneKeepingParams) -> np.ndarray:
    """The speed plan [m/s] on `lane`'s drivable line: the friction limit of its curvature
    at `lateral_accel_fraction`, braking ahead at `brake_accel_fraction`, capped at the top
    speed, times `speed_factor`."""
    plan = lane_plan(track, lane, params.width_m)
    mu_g = params.tyre.mu_peak * G_MPS2
    return p.speed_factor * speed_profile(
        plan.curvature,
        plan.ds_m,
        params.top_speed_mps,
        p.lateral_accel_fraction * mu_g,
        p.brake_accel_fraction * mu_g,
    )


def ideal_lap_s(track: Any, lane: int, params: Any, p: LaneKeepingParams | None = None) -> float:
    """The planner's friction-limited ideal lap [s] on `lane`: its speed plan from a standing
    start (accelerating at most at the drive force / mass, and the friction limit)."""
    p = p or LaneKeepingParams()
    a_acc = min(params.max_drive_force_n / params.mass_kg, params.tyre.mu_peak * G_MPS2)
    return ideal_lap_time_s(
        planned_speed(track, lane, params, p),
        lane_plan(track, lane, params.width_m).ds_m,
        track.s,
        track.start_s_m,
        track.finish_s_m,
        a_acc,
    )


def clip(x: float, low: float, high: float) -> float:
    """`x` limited to [low, high] as `np.clip` does (NaN stays NaN), for one float: a
    driver clips a few numbers per step, and numpy's call costs more than the arithmetic."""
    x = float(x)
    return low if x < low else (high if x > high else x)


def _blend_bend(before_m: float, ramp_in_m: float, ramp_out_m: float) -> float:
    """Peak |d^2 share / ds^2| [1/m^2] of the `_blend` ramp that `before_m` (distance ahead
    of a box) lies on: pi^2 / (2 ramp^2) on a ramp, 0 beside the box and beyond (the peak,
    not the local value: pure pursuit lags the path, the whole ramp is driven at its pace)."""
    if ramp_in_m + 6.0 >= before_m > 6.0:
        return 0.5 * math.pi**2 / ramp_in_m**2
    if -6.0 > before_m >= -ramp_out_m - 6.0:
        return 0.5 * math.pi**2 / ramp_out_m**2
    return 0.0


def _blend(before_m: float, ramp_in_m: float, ramp_out_m: float) -> float:
    """Share of the lane change [0, 1] at distance `before_m` ahead of a box (+ = before it)."""
    if before_m > ramp_in_m + 6.0 or before_m < -ramp_out_m - 6.0:
        return 0.0
    if before_m > 6.0:
        x = (ramp_in_m + 6.0 - before_m) / ramp_in_m
        return 0.5 - 0.5 * math.cos(math.pi * min(max(x, 0.0), 1.0))
    if before_m < -6.0:
        x = (before_m + ramp_out_m + 6.0) / ramp_out_m
        return 0.5 - 0.5 * math.cos(math.pi * min(max(x, 0.0), 1.0))
    return 1.0


def make_lane_keeping(options: Mapping[str, Any]) -> LaneKeepingDriver:
    """Factory registered as ``lane_keeping``."""
    return LaneKeepingDriver(LaneKeepingParams.from_options(options))
