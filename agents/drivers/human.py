"""Scripted human-driver model: the lane-keeping driver with human limits and manners.

`HumanDriver` subclasses `LaneKeepingDriver` and keeps its speed plan, pure pursuit and
box swerving; what a human adds (parameters in `agents.drivers.human_params`,
docs/human_drivers.md):

- **Hazard perception-reaction delay** (`reaction_s`): a queue of VIEW snapshots. The
  driver's picture of the other vehicles and the boxes is the one it saw `reaction_s`
  ago; the other vehicles of that snapshot are moved on along the track at the speed
  they had then (a human anticipates steady motion but notices braking, a lane change or
  a push only `reaction_s` late). A box is known once it was within `hazard_preview_m`
  of where the driver was `reaction_s` ago.
- **Control delay** (`control_delay_s`): a queue of the driver's own COMMANDS; the car
  gets the command computed `control_delay_s` ago. The driver computes it for its own
  pose predicted `delay_compensation * control_delay_s` ahead (an internal model);
  without it, a delay of 0.1-0.3 s makes pure pursuit on our car overshoot into the
  border (box swerves, the fast S-bend).
- **Noise**: Ornstein-Uhlenbeck (AR(1)) noise on steering and throttle, and a slow OU
  wander of the aim point's lateral offset, all from `DriverContext.seed`.
- **Lane discipline**: constant `lane_bias_m` + wander; `drift_compensation` aims to the
  inside of a bend against pure pursuit's outward drift; `apex_shift_m` (lane_ignoring)
  aims at a racing line across both lanes, to the inside of each curve ahead.
- **A vehicle beside**: keep away (`keep_away_m`, `beside_speed_factor`) or push toward
  it (`push_m`); aggressive drivers also cut in ahead of a vehicle they have passed
  (`cut_in_ahead_m`) and change lanes to pass one ahead (`overtake_gap_m`), but not
  near a box.

The lateral additions form one offset per step, added to the lane-keeping target (so the
pursuit point and the driver's current target move together); the target is clipped to
stay `BORDER_MARGIN_M` + half a car inside the road. After a crash (the car is back at
the start, s jumps back) the queues are emptied.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from agents.drivers.human_params import HumanParams, human_params_from_options, lane_keeping_params
from agents.drivers.lane_keeping import LaneKeepingDriver, clip
from cosim.drivers import DriverContext, DriverView
from cosim.vehicle import dynamics

BORDER_MARGIN_M = 0.3  # least planned gap between the car's side and a border [m]
RESTART_JUMP_M = 10.0  # a backward jump of s this large means a restart after a crash [m]
APEX_WINDOW_M = (-5.0, 15.0)  # curvature window around the pursuit point (racing line) [m]
APEX_FULL_CURVATURE = 1.0 / 25.0  # reference curvature of the full apex shift [1/m]
DRIFT_SLIP_S2 = 0.73  # outward drift per m/s^2 of lateral demand v^2 kappa [s^2] (fit)
DRIFT_CUT = 0.55  # inward corner cutting per kappa * lookahead^2 [-] (fit)
OFFSET_TAU_S = 0.6  # smoothing of the reaction to a neighbour and of the racing line [s]
BOX_CLEAR_M = (15.0, 45.0)  # no lane manoeuvres from 45 m before to 15 m after a box [m]
CUT_IN_GAP_M = 3.0  # least bumper gap left when cutting in ahead of a vehicle [m] (ours)


@dataclass(frozen=True)
class _Snapshot:
    """What the driver saw at one step (copied: world arrays change in place)."""

    time_s: float
    s_m: float
    others: np.ndarray
    others_sd: np.ndarray
    obstacles_sd: np.ndarray


class OUNoise:
    """Stationary Ornstein-Uhlenbeck / AR(1) process sampled every `dt_s`."""

    def __init__(self, std: float, tau_s: float, dt_s: float, rng: np.random.Generator):
        if not (std >= 0 and tau_s >= 0 and dt_s > 0):
            raise ValueError(f"OU noise needs std, tau_s >= 0 and dt_s > 0: {std}, {tau_s}, {dt_s}")
        self.a = math.exp(-dt_s / tau_s) if tau_s > 0 else 0.0
        self.b = std * math.sqrt(1.0 - self.a**2)
        self.rng = rng
        self.x = std * float(rng.standard_normal())  # start in the stationary law

    def step(self) -> float:
        """Advance one step and return the new value."""
        self.x = self.a * self.x + self.b * float(self.rng.standard_normal())
        return self.x


class HumanDriver(LaneKeepingDriver):
    """A lane-keeping driver with delays, noise, lane wander and a temper (see module doc)."""

    def __init__(self, params: HumanParams | None = None, behaviours: tuple[str, ...] = ()):
        self.hp = params or HumanParams()
        self.behaviours = tuple(behaviours)
        super().__init__(lane_keeping_params(self.hp))
        self._offset_m = 0.0
        self._share = 0.0

    # -- episode set-up -------------------------------------------------------------
    def reset(self, ctx: DriverContext) -> None:
        """Speed plan (lane-keeping), delay queues and noise generators for an episode."""
        super().reset(ctx)
        self._understeer = 0.0  # plain pure pursuit: the presets were calibrated on it
        hp, dt = self.hp, ctx.dt_s
        rng = np.random.default_rng(ctx.seed)
        self._steer_ou = OUNoise(hp.steer_noise, hp.steer_noise_tau_s, dt, rng)
        self._throttle_ou = OUNoise(hp.throttle_noise, hp.throttle_noise_tau_s, dt, rng)
        self._wander_ou = OUNoise(hp.wander_m, hp.wander_tau_s, dt, rng)
        self._n_react = max(0, round(hp.reaction_s / dt))
        self._n_ctrl = max(0, round(hp.control_delay_s / dt))
        self._half_car = ctx.params.width_m / 2.0
        self._car_len = ctx.params.length_m
        self._restart()

    def _restart(self) -> None:
        """Empty the delay queues (episode start, or back at the start after a crash)."""
        self._seen: deque[_Snapshot] = deque()
        self._commands: deque[tuple[float, float]] = deque([(0.0, 0.0)] * self._n_ctrl)
        self._known: dict[int, tuple[float, float]] = {}  # noticed boxes by rounded s
        self._last_s: float | None = None
        self._reaction_m = 0.0  # smoothed lateral reaction to a neighbour [m]
        self._apex_m = 0.0  # smoothed racing-line offset [m]
        self._share = 0.0  # 0 = assigned lane, 1 = the other lane
        self._progress = 0.0  # linear progress of a lane change toward the other lane
        self._offset_m = 0.0

    # -- the lateral target -----------------------------------------------------------
    def target_offset(self, s_m: float, view: DriverView) -> float:
        """Lane-keeping target, moved by this step's lane share and offset, kept on the road."""
        t, i = self.ctx.track, self._index(s_m)
        own = float(t.lane_offsets_m[self.ctx.lane, i])
        other = float(t.lane_offsets_m[self._other, i])
        base = super().target_offset(s_m, view)
        span = other - own
        box_share = (base - own) / span if abs(span) > 1e-9 else 0.0
        d = own + max(box_share, self._share) * span + self._offset_m
        lo = float(t.right_border_d_m[i]) + self._half_car + BORDER_MARGIN_M
        hi = float(t.left_border_d_m[i]) - self._half_car - BORDER_MARGIN_M
        return float(min(max(d, lo), hi)) if lo < hi else 0.5 * (lo + hi)

    def _swerve_cap(self, s_m: float) -> float:
        """No friction pacing of box lane changes: the presets keep their calibrated
        swerve_speed_mps (and their own mistakes)."""
        return math.inf

    def _company(self, view: DriverView) -> bool:
        """A human keeps to swerve_speed_mps in every lane change, alone or not."""
        return True

    def _changing_lanes(self, view: DriverView, s_t: float, d_t: float) -> bool:
        """A change of the lateral target within the lookahead (the human's own offsets too),
        or a swerve around a box."""
        return abs(d_t - self.target_offset(view.s_m, view)) > 0.05 or self._swerving(view)

    def _swerving(self, view: DriverView) -> bool:
        """True only while swerving around a box (not for the human's own offsets)."""
        own = float(self.ctx.track.lane_offsets_m[self.ctx.lane, self._index(view.s_m)])
        return abs(LaneKeepingDriver.target_offset(self, view.s_m, view) - own) > 0.05

    # -- perception -----------------------------------------------------------------
    def _perceive(self, view: DriverView) -> DriverView:
        """The view as the driver knows it: own state now, others and boxes as seen late."""
        self._seen.append(
            _Snapshot(
                view.time_s,
                view.s_m,
                np.array(view.others, dtype=np.float64),
                np.array(view.others_sd, dtype=np.float64),
                np.array(view.obstacles_sd, dtype=np.float64),
            )
        )
        while len(self._seen) > self._n_react + 1:
            self._seen.popleft()
        old = self._seen[0]
        for s_b, d_b in old.obstacles_sd:
            if s_b - old.s_m <= self.hp.hazard_preview_m:  # noticed: remembered (latest pose)
                self._known[round(float(s_b))] = (float(s_b), float(d_b))
        age = max(0.0, view.time_s - old.time_s)
        others, sd = old.others.copy(), old.others_sd.copy()
        if len(others):
            step = others[:, 5] * age
            sd[:, 0] += step
            others[:, 0] += step * np.cos(others[:, 2])
            others[:, 1] += step * np.sin(others[:, 2])
        boxes = np.array(list(self._known.values()), dtype=np.float64).reshape(-1, 2)
        return replace(view, others=others, others_sd=sd, obstacles_sd=boxes)

    def _predict(self, seen: DriverView, v_mps: float) -> DriverView:
        """Own pose moved on by the anticipated share of the control delay (internal model)."""
        horizon = self.hp.delay_compensation * self._n_ctrl * self.ctx.dt_s
        if horizon <= 0.0:
            return seen
        st = np.array(seen.state, dtype=np.float64)
        yaw_mid = st[dynamics.YAW] + 0.5 * st[dynamics.YAW_RATE] * horizon
        vx, vy = st[dynamics.VX], st[dynamics.VY]
        c, s = math.cos(yaw_mid), math.sin(yaw_mid)
        st[dynamics.X] += (c * vx - s * vy) * horizon
        st[dynamics.Y] += (s * vx + c * vy) * horizon
        st[dynamics.YAW] += st[dynamics.YAW_RATE] * horizon
        return replace(seen, state=st, s_m=seen.s_m + v_mps * horizon)

    # -- manners in traffic -----------------------------------------------------------
    def _neighbour(self, seen: DriverView) -> tuple[int, float] | None:
        """(index, side +1 left / -1 right) of the nearest vehicle beside us, if any."""
        best, out = math.inf, None
        for k, (s_o, d_o) in enumerate(seen.others_sd):
            ds, dd = s_o - seen.s_m, d_o - seen.d_m
            if abs(ds) < self.hp.beside_range_m and 1.0 < abs(dd) < 5.0 and abs(ds) < best:
                best, out = abs(ds), (k, 1.0 if dd > 0 else -1.0)
        return out

    def _share_target(self, seen: DriverView, v_mps: float) -> float:
        """Where the driver wants to be: 0 = its lane, 1 = the other lane (cut-in, pass)."""
        hp, t = self.hp, self.ctx.track
        i = self._index(seen.s_m)
        own = float(t.lane_offsets_m[self.ctx.lane, i])
        other = float(t.lane_offsets_m[self._other, i])
        half = float(t.lane_widths_m[self.ctx.lane, i]) / 2.0
        in_other = self._share > 0.5
        here = other if in_other else own
        target = 1.0 if in_other else 0.0
        reach = hp.cut_in_ahead_m + (8.0 if in_other else 0.0)  # hysteresis [m]
        for k, (s_o, d_o) in enumerate(seen.others_sd):
            ahead = s_o - seen.s_m
            if hp.cut_in_ahead_m > 0 and abs(d_o - other) < half + 0.5:
                # in front of a vehicle of the other lane that we have just passed: cut in
                target = 1.0 if self._car_len + CUT_IN_GAP_M < -ahead < reach else 0.0
            slower = float(seen.others[k, 5]) < v_mps + 0.5
            if abs(d_o - here) < half and 0.0 < ahead < hp.overtake_gap_m and slower:
                target = 0.0 if in_other else 1.0  # pass a slower vehicle ahead
        # no cutting in or passing near the boxes: the lane-keeping swerve handles them
        near = seen.obstacles_sd[:, 0] - seen.s_m if len(seen.obstacles_sd) else np.zeros(0)
        if np.any((near > -BOX_CLEAR_M[0]) & (near < BOX_CLEAR_M[1])):
            return 0.0
        return target

    def _side_taken(self, seen: DriverView, toward_m: float) -> bool:
        """True if a vehicle is alongside (within a car length more than 'beside') on the
        side the driver wants to move to."""
        reach = self.hp.beside_range_m + self._car_len
        for s_o, d_o in seen.others_sd:
            dd = d_o - seen.d_m
            if abs(s_o - seen.s_m) < reach and abs(dd) < 5.0 and dd * toward_m > 0:
                return True
        return False

    def _apex_offset(self, s_m: float) -> float:
        """Racing-line lateral offset [m] from the lane centre toward the inside of a curve."""
        if self.hp.apex_shift_m <= 0:
            return 0.0
        t = self.ctx.track
        i0, i1 = self._index(s_m + APEX_WINDOW_M[0]), self._index(s_m + APEX_WINDOW_M[1])
        kappa = float(np.mean(t.lane_curvature[self.ctx.lane, i0 : i1 + 1]))
        w = min(abs(kappa) / APEX_FULL_CURVATURE, 1.0)
        i = self._index(s_m)
        own = float(t.lane_offsets_m[self.ctx.lane, i])
        middle = 0.5 * float(t.right_border_d_m[i] + t.left_border_d_m[i])
        line = middle + math.copysign(self.hp.apex_shift_m, kappa)
        return w * (line - own)

    def _curve_aim(self, s_m: float, s_aim_m: float, v_mps: float) -> float:
        """Offset [m] toward the inside of the bend ahead that cancels the expected drift."""
        if self.hp.drift_compensation <= 0:
            return 0.0
        i0, i1 = self._index(s_m), self._index(s_aim_m + 5.0)
        kappa = float(np.mean(self.ctx.track.lane_curvature[self.ctx.lane, i0 : i1 + 1]))
        return self.hp.drift_compensation * expected_drift_m(kappa, v_mps, s_aim_m - s_m)

    # -- one step -------------------------------------------------------------------
    def _lateral_offset(
        self, view: DriverView, seen: DriverView, v_mps: float, nb: tuple[int, float] | None
    ) -> float:
        """This step's offset [m]: bias + wander + racing line + drift aim + neighbour."""
        hp, dt = self.hp, self.ctx.dt_s
        smooth = min(1.0, dt / OFFSET_TAU_S)
        want = 0.0 if nb is None else nb[1] * (hp.push_m - hp.keep_away_m)
        self._reaction_m += (want - self._reaction_m) * smooth
        s_aim = view.s_m + self.p.lookahead_min_m + self.p.lookahead_s * v_mps
        apex = self._apex_offset(s_aim)
        if apex and hp.push_m <= 0 and self._side_taken(seen, apex):
            apex = 0.0  # the racing line only on a free road (an aggressive driver takes it)
        self._apex_m += (apex - self._apex_m) * smooth
        return (
            hp.lane_bias_m
            + self._wander_ou.step()
            + self._reaction_m
            + self._apex_m
            + self._curve_aim(view.s_m, s_aim, v_mps)
        )

    def act(self, view: DriverView) -> tuple[float, float]:
        """Lane-keeping on the delayed picture, with the human's offsets, noise and delay."""
        if self._last_s is not None and view.s_m < self._last_s - RESTART_JUMP_M:
            self._restart()
        self._last_s = view.s_m
        hp, dt = self.hp, self.ctx.dt_s
        st = view.state
        v = math.hypot(st[dynamics.VX], st[dynamics.VY])
        seen = self._perceive(view)
        nb = self._neighbour(seen)
        self._offset_m = self._lateral_offset(view, seen, v, nb)
        goal = self._share_target(seen, v)
        rate = dt / hp.lane_change_s if hp.lane_change_s > 0 else 1.0
        self._progress += clip(goal - self._progress, -rate, rate)
        self._share = 0.5 - 0.5 * math.cos(math.pi * self._progress)  # smooth lane change
        steer, throttle = super().act(self._predict(seen, v))
        v_cap = math.inf
        if nb is not None and hp.beside_speed_factor < 1.0:  # let the neighbour go first
            v_cap = hp.beside_speed_factor * float(seen.others[nb[0], 5])
        if 0.0 < self._progress < 1.0:  # changing lanes
            v_cap = min(v_cap, hp.lane_change_speed_mps)
        if v_cap < math.inf:
            throttle = min(throttle, clip(self.p.speed_gain * (v_cap - v), -1.0, 1.0))
        steer = clip(steer + self._steer_ou.step(), -1.0, 1.0)
        throttle = clip(throttle + self._throttle_ou.step(), -1.0, 1.0)
        if self._n_ctrl == 0:
            return steer, throttle
        self._commands.append((steer, throttle))
        return self._commands.popleft()


def expected_drift_m(kappa_1pm: float, v_mps: float, lookahead_m: float) -> float:
    """Signed inward offset [m] (+ = toward the inside, in d) that cancels the outward drift.

    Pure pursuit on our car drifts outward by tyre slip (~ DRIFT_SLIP_S2 * v^2 kappa) and
    cuts inward by its preview (~ DRIFT_CUT * kappa * l_d^2); the constants are a fit to
    lane_keeping's measured offsets in the S-bend and the 90-degree turns of the urban track.
    """
    out = DRIFT_SLIP_S2 * v_mps**2 * abs(kappa_1pm) - DRIFT_CUT * abs(kappa_1pm) * lookahead_m**2
    return math.copysign(max(out, 0.0), kappa_1pm)


def make_human(options: Mapping[str, Any]) -> HumanDriver:
    """Factory registered as ``human`` (options: docs/human_drivers.md)."""
    params, behaviours = human_params_from_options(options)
    return HumanDriver(params, behaviours)
