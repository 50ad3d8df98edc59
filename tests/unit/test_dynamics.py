"""SkyCar dynamics against analytic results: acceleration, braking, cornering limits, the
linear and kinematic bicycle, standstill, stability, batching and input checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.vehicle import dynamics as dyn
from cosim.vehicle import kernels
from cosim.vehicle.dynamics import TyreParams, VehicleParams
from cosim.vehicle.state import STATE_DIM, STEER, VX, VY, YAW, YAW_RATE, X, Y

G = dyn.G_MPS2
P = VehicleParams()
V_TOP = 40.0 / 3.6


def drive(
    state: np.ndarray, steer: float, throttle: float, n_steps: int,
    params: VehicleParams = P, dt_s: float = 0.1, substeps: int = 5,
) -> np.ndarray:
    """Constant commands for n_steps; returns the (n_steps, N, 7) states after each step."""
    n = state.shape[0]
    sc, tc = np.full(n, steer), np.full(n, throttle)
    out = np.empty((n_steps, *state.shape))
    for k in range(n_steps):
        dyn.step(state, sc, tc, params, dt_s, substeps)
        out[k] = state
    return out


def hold_speed(
    state: np.ndarray, steer: float, v_target: float, n_steps: int,
    params: VehicleParams = P, gain: float = 1.0,
) -> np.ndarray:
    """Constant steer with a P speed controller on the throttle; states after each step."""
    out = np.empty((n_steps, *state.shape))
    for k in range(n_steps):
        thr = np.clip(gain * (v_target - dyn.speed_mps(state)), -1.0, 1.0)
        dyn.step(state, np.full(state.shape[0], steer), thr, params, 0.1, 5)
        out[k] = state
    return out


# ---------------------------------------------------------------- slip curve, tyre forces


def test_slip_curve_shape_matches_unity_description() -> None:
    xe, ye, xa, ya = 0.2, 0.3, 0.5, 0.25
    assert dyn.slip_curve(0.0, xe, ye, xa, ya) == 0.0
    assert dyn.slip_curve(xe, xe, ye, xa, ya) == pytest.approx(ye, abs=1e-15)
    assert dyn.slip_curve(xa, xe, ye, xa, ya) == pytest.approx(ya, abs=1e-15)
    assert dyn.slip_curve(7.0, xe, ye, xa, ya) == ya
    s = np.linspace(0.0, 1.0, 2001)
    f = dyn.slip_curve(s, xe, ye, xa, ya)
    assert isinstance(f, np.ndarray) and f.shape == s.shape
    np.testing.assert_array_equal(dyn.slip_curve(-s, xe, ye, xa, ya), -f)  # odd
    rise, fall = f[s <= xe], f[(s >= xe) & (s <= xa)]
    assert np.all(np.diff(rise) > 0) and np.all(np.diff(fall) < 0)
    eps = 1e-7  # zero tangent at the extremum (both sides) and at the asymptote
    for x0 in (xe, xa):
        for side in (-1.0, 1.0):
            slope = (dyn.slip_curve(x0 + side * eps, xe, ye, xa, ya)
                     - dyn.slip_curve(x0, xe, ye, xa, ya)) / (side * eps)
            assert abs(slope) < 1e-5
    slope0 = dyn.slip_curve(1e-8, xe, ye, xa, ya) / 1e-8
    assert slope0 == pytest.approx(2.0 * ye / xe, rel=1e-6)
    # Mid-points of the Hermite pieces: ye*(2t - t^2) at t=1/2, smoothstep at u=1/2.
    assert dyn.slip_curve(0.1, xe, ye, xa, ya) == pytest.approx(0.75 * ye)
    assert dyn.slip_curve(0.35, xe, ye, xa, ya) == pytest.approx(0.5 * (ye + ya))
    grid = dyn.slip_curve(np.array([[0.1, -0.35], [1.0, 0.0]]), xe, ye, xa, ya)
    assert grid.shape == (2, 2)


@pytest.mark.parametrize(
    ("args", "name"),
    [((0.0, 1.0, 0.5, 0.5), "extremum_slip"), ((0.4, 1.0, 0.3, 0.5), "asymptote_slip"),
     ((0.2, -1.0, 0.5, 0.5), "extremum_value"), ((0.2, 1.0, 0.5, math.nan), "asymptote_value")],
)
def test_slip_curve_rejects_bad_shape(args: tuple[float, ...], name: str) -> None:
    with pytest.raises(ValueError, match=name):
        dyn.slip_curve(0.1, *args)


def test_axle_forces_friction_ellipse_and_sliding() -> None:
    t, fz = TyreParams(), 5000.0
    peak, slide = t.mu_peak * fz, t.mu_slide * fz
    assert dyn.axle_forces(0.7 * peak, 0.7 * peak, fz, t) == (0.7 * peak, 0.7 * peak)
    fy = 0.8 * peak  # lateral uses 0.8 of the grip: 0.6 of it is left for drive or brake
    assert dyn.axle_forces(0.599 * peak, fy, fz, t) == (0.599 * peak, fy)
    fx_over, fy_over = dyn.axle_forces(-2.0 * peak, fy, fz, t)  # locks: sliding ellipse
    assert (fx_over / slide) ** 2 + (fy_over / slide) ** 2 == pytest.approx(1.0)
    assert fx_over < 0.0 and 0.0 < fy_over < 0.45 * slide
    assert dyn.axle_forces(5.0 * peak, 0.0, fz, t) == pytest.approx((slide, 0.0))
    just_over = dyn.axle_forces(peak * (1 + 1e-9), 0.0, fz, t)[0]  # continuous at the edge
    assert just_over == pytest.approx(peak, rel=1e-6)
    k = 1.1  # sideways stiffness scales the lateral radii only
    assert dyn.axle_forces(0.0, -5.0 * peak, fz, t, sideways_stiffness=k)[1] == pytest.approx(
        -k * slide)


def test_locked_wheel_friction_is_mu_slide() -> None:
    assert P.locked_wheel_mu == pytest.approx(0.25) == TyreParams().locked_wheel_mu
    t = TyreParams(forward_asymptote_slip=2.0)  # slip 1 on the falling piece: above mu_slide
    assert 0.25 < VehicleParams(tyre=t).locked_wheel_mu < 0.3


# ---------------------------------------------------------------- longitudinal


def test_full_throttle_from_rest_matches_constant_force_then_holds_top_speed() -> None:
    m_eff = P.effective_mass_kg
    assert m_eff == pytest.approx(1000.0 + 4 * 0.5 * 20.0)  # m + 4 (m_w r^2 / 2) / r^2
    a = (P.max_drive_force_n - P.rolling_resistance_n) / m_eff
    s = dyn.make_state(0.0, 0.0, 0.0, 0.0)
    hist = drive(s, 0.0, 1.0, 1000, dt_s=0.02, substeps=1)
    v = hist[:, 0, VX]
    np.testing.assert_allclose(v[:100], a * 0.02 * np.arange(1, 101), rtol=1e-12)
    k_top = int(np.argmax(v >= V_TOP - 1e-9))
    t_top = (k_top + 1) * 0.02
    assert t_top == pytest.approx(V_TOP / a, rel=0.03)
    assert np.all(np.abs(v[k_top:] - V_TOP) < 1e-9)  # holds 40 km/h exactly
    assert np.all(v <= V_TOP + 1e-12)
    np.testing.assert_array_equal(hist[:, 0, [Y, VY, YAW_RATE, YAW]], 0.0)


def test_no_motion_from_rest_at_zero_or_tiny_throttle_or_brake() -> None:
    for throttle in (0.0, 0.05, -1.0):  # 0.05 * 2500 N < 147 N of rolling resistance
        s = dyn.make_state(3.0, -2.0, 0.7, 0.0)
        rng = np.random.default_rng(1)
        for _ in range(100):
            dyn.step(s, rng.uniform(-1, 1, 1), np.array([throttle]), P, 0.1, 5)
        np.testing.assert_array_equal(s[0, [X, Y, YAW, VX, VY, YAW_RATE]],
                                      [3.0, -2.0, 0.7, 0.0, 0.0, 0.0])


def test_coasting_slows_by_rolling_resistance() -> None:
    s = dyn.make_state(0.0, 0.0, 0.0, 10.0)
    hist = drive(s, 0.0, 0.0, 50)
    decel = P.rolling_resistance_n / P.effective_mass_kg
    assert decel == pytest.approx(0.015 * 1000 * G / 1040)
    np.testing.assert_allclose(hist[:, 0, VX], 10.0 - decel * 0.1 * np.arange(1, 51), rtol=1e-12)


def stop_distance(throttle: float, v0: float = V_TOP) -> float:
    s = dyn.make_state(0.0, 0.0, 0.0, v0)
    for _ in range(400):
        dyn.step(s, np.zeros(1), np.array([throttle]), P, 0.1, 5)
        assert s[0, VX] >= 0.0
        if s[0, VX] == 0.0:
            return float(s[0, X])
    raise AssertionError("did not stop")


def test_braking_distance_best_brake_and_locked_wheels() -> None:
    m, m_eff, f_roll = P.mass_kg, P.effective_mass_kg, P.rolling_resistance_n
    grip = 0.3 * m * G  # both axles at the peak, brake split by static load
    best_cmd = -(1.0 - 1e-3) * grip / P.max_brake_force_n  # just below locking
    a_best = ((1.0 - 1e-3) * grip + f_roll) / m_eff
    d_best = stop_distance(best_cmd)
    assert d_best == pytest.approx(V_TOP**2 / (2.0 * a_best), rel=0.02)
    a_locked = (0.25 * m * G + f_roll) / m_eff  # full brake: wheels lock, mu_slide
    d_locked = stop_distance(-1.0)
    assert d_locked == pytest.approx(V_TOP**2 / (2.0 * a_locked), rel=0.02)
    assert d_locked > 1.15 * d_best
    assert d_best < stop_distance(0.8 * best_cmd)  # weaker brake: longer
    assert d_best < stop_distance(1.1 * best_cmd)  # beyond the grip: wheels start to lock


def test_braking_never_reverses_and_stays_stopped() -> None:
    s = dyn.make_state(0.0, 0.0, 0.3, 6.0)
    hist = drive(s, 0.4, -1.0, 100)
    assert np.all(hist[:, 0, VX] >= 0.0)
    assert np.all(hist[-50:, 0, [VX, VY, YAW_RATE]] == 0.0)
    np.testing.assert_array_equal(hist[-1, 0, [X, Y, YAW]], hist[-50, 0, [X, Y, YAW]])


# ---------------------------------------------------------------- lateral


def test_steering_rate_limit_and_clipping() -> None:
    s = dyn.make_state(0.0, 0.0, 0.0, 0.0)
    d_step = math.radians(90.0) * 0.02
    dyn.step(s, np.array([5.0]), np.zeros(1), P, 0.1, 5)  # steer clipped to full lock
    assert s[0, STEER] == pytest.approx(5 * d_step)
    dyn.step(s, np.array([1.0]), np.zeros(1), P, 0.2, 10)
    assert s[0, STEER] == math.radians(25.0)
    dyn.step(s, np.array([-1.0]), np.zeros(1), P, 0.1, 5)
    assert s[0, STEER] == pytest.approx(math.radians(25.0) - 5 * d_step)


def test_kinematic_bicycle_below_blend_speed() -> None:
    s = dyn.make_state(0.0, 0.0, 0.0, 1.2)
    hist = hold_speed(s, 0.6, 1.2, 40)
    delta = 0.6 * math.radians(25.0)
    vx, r = hist[-1, 0, VX], hist[-1, 0, YAW_RATE]
    assert r == pytest.approx(vx * math.tan(delta) / P.wheelbase_m, rel=1e-12)
    assert hist[-1, 0, VY] == pytest.approx(P.cg_to_rear_axle_m * r, rel=1e-12)


def test_blend_region_close_to_kinematic_and_continuous() -> None:
    s = dyn.make_state(0.0, 0.0, 0.0, 2.3)
    hist = hold_speed(s, 0.2, 2.3, 60, gain=2.0)
    delta = 0.2 * math.radians(25.0)
    vx, r = hist[-1, 0, VX], hist[-1, 0, YAW_RATE]
    assert r == pytest.approx(vx * math.tan(delta) / P.wheelbase_m, rel=0.03)
    s = dyn.make_state(0.0, 0.0, 0.0, 1.0)  # slow ramp through 1.5 .. 3 m/s: no jumps
    rates = []
    for k in range(300):
        thr = np.clip(2.0 * (1.0 + 0.01 * k - dyn.speed_mps(s)), -1, 1)
        dyn.step(s, np.array([0.3]), thr, P, 0.1, 5)
        rates.append(s[0, YAW_RATE])
    assert np.max(np.abs(np.diff(rates))) < 0.01


@pytest.mark.parametrize("rear_stiffness", [1.1, 1.5])
def test_small_steer_yaw_rate_matches_linear_bicycle(rear_stiffness: float) -> None:
    params = VehicleParams(tyre=TyreParams(rear_sideways_stiffness=rear_stiffness))
    k_us = dyn.understeer_gradient_rad_s2_per_m(params)
    cf, cr = dyn.cornering_stiffness_n_per_rad(params)
    assert cf == pytest.approx(2 * 0.3 / 0.2 * 4905.0)
    assert cr == pytest.approx(rear_stiffness * cf)
    v, delta = 8.0, 0.004
    s = dyn.make_state(0.0, 0.0, 0.0, v)
    hist = hold_speed(s, delta / math.radians(25.0), v, 150, params=params, gain=3.0)
    vx, r = hist[-1, 0, VX], hist[-1, 0, YAW_RATE]
    assert abs(hist[-1, 0, YAW_RATE] - hist[-10, 0, YAW_RATE]) < 1e-6 * r  # steady
    linear = vx * delta / (P.wheelbase_m + k_us * vx**2)
    assert r == pytest.approx(linear, rel=0.01)
    kinematic = vx * delta / P.wheelbase_m
    assert r < kinematic * (0.95 if rear_stiffness == 1.1 else 0.8)  # K > 0: understeer


@pytest.mark.parametrize("steer", [0.25, 0.5, 1.0])
def test_steady_cornering_never_exceeds_mu_g(steer: float) -> None:
    a_max = dyn.max_lateral_accel_mps2(P)
    assert a_max == pytest.approx(0.3 * G)
    delta = steer * math.radians(25.0)
    last = None
    for v_target in (4.0, 5.5, 7.0, 9.0, 11.0):
        s = dyn.make_state(0.0, 0.0, 0.0, v_target)
        hist = hold_speed(s, steer, v_target, 300)[-50:, 0]
        vx, vy, r = hist[:, VX], hist[:, VY], hist[:, YAW_RATE]
        assert np.ptp(r) < 1e-3 * abs(r[-1])  # steady circle
        ay_body = vx * r  # = body lateral force / m in steady state
        ay = np.hypot(vx, vy) * r
        assert np.all(ay_body <= a_max * (1 + 1e-6))
        assert np.all(ay <= a_max * 1.01)  # plus the sideslip's share, cos(beta) ~ 0.995
        last = (ay[-1], np.hypot(vx[-1], vy[-1]), r[-1])
    ay, v, r = last
    # Pushed to 11 m/s the car saturates near mu g, not above, and it understeers: the
    # path radius is larger than the geometric L / tan(delta).
    assert 0.8 * a_max < ay <= 1.01 * a_max
    assert v / r > 1.5 * P.wheelbase_m / math.tan(delta)


def test_speed_ramp_true_acceleration_bounded_by_grip() -> None:
    for steer in (0.2, 0.5, 1.0):
        s = dyn.make_state(0.0, 0.0, 0.0, 2.0)
        prev = None
        worst = 0.0
        for k in range(1100):
            thr = np.clip(2.0 * (2.0 + 0.01 * k - dyn.speed_mps(s)), -1, 1)
            dyn.step(s, np.array([steer]), thr, P, 0.1, 5)
            c, si = math.cos(s[0, YAW]), math.sin(s[0, YAW])
            vw = np.array([s[0, VX] * c - s[0, VY] * si, s[0, VX] * si + s[0, VY] * c])
            if prev is not None:
                worst = max(worst, float(np.hypot(*(vw - prev))) / 0.1)
            prev = vw
        # Tyres give at most mu_peak m g laterally; the rear's 10 % spare grip (forward
        # share of the centripetal force) and rolling resistance add under 2 %.
        assert 0.9 * 0.3 * G < worst < 1.02 * 0.3 * G


def test_max_corner_speed() -> None:
    assert dyn.max_corner_speed_mps(P, 20.0) == pytest.approx(math.sqrt(0.3 * G * 20.0))
    assert dyn.max_corner_speed_mps(P, 1e4) == V_TOP
    assert dyn.max_corner_speed_mps(P, math.inf) == V_TOP
    for bad in (0.0, -3.0, math.nan):
        with pytest.raises(ValueError, match="radius_m"):
            dyn.max_corner_speed_mps(P, bad)


# ---------------------------------------------------------------- robustness and batching


@pytest.mark.parametrize("rear_stiffness", [1.1, 0.7])  # default; oversteering (spins)
def test_random_inputs_ten_minutes_stay_finite_and_bounded(rear_stiffness: float) -> None:
    params = VehicleParams(tyre=TyreParams(rear_sideways_stiffness=rear_stiffness))
    rng = np.random.default_rng(7)
    n = 16
    s = dyn.make_state(np.zeros(n), np.zeros(n), rng.uniform(-3, 3, n), rng.uniform(0, 11, n))
    steer, thr = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
    speeds, vx_min = [], 0.0
    for _ in range(6000):  # 10 min at 0.1 s
        change = rng.random(n) < 0.1
        steer = np.where(change, rng.uniform(-1.5, 1.5, n), steer)
        thr = np.where(change, rng.uniform(-1.2, 1.5, n), thr)
        dyn.step(s, steer, thr, params, 0.1, 5)
        speeds.append(dyn.speed_mps(s))
        vx_min = min(vx_min, s[:, VX].min())
    sp = np.array(speeds)
    assert np.all(np.isfinite(s))
    assert np.all(sp <= V_TOP + 1e-9) and sp.mean() > 1.5  # it drives, it is not parked
    assert vx_min >= 0.0 and np.all(s[:, VX] <= V_TOP + 1e-9)
    assert np.all(np.abs(s[:, STEER]) <= math.radians(25.0) + 1e-12)
    assert np.all((s[:, YAW] > -math.pi) & (s[:, YAW] <= math.pi))


def random_batch(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    s = dyn.make_state(rng.uniform(-50, 50, n), rng.uniform(-50, 50, n),
                       rng.uniform(-3, 3, n), rng.uniform(0, 11, n))
    return s, rng.uniform(-1, 1, (200, n)), rng.uniform(-1, 1, (200, n))


def test_batched_result_equals_per_vehicle_result() -> None:
    s, steer, thr = random_batch(6, 3)
    singles = [s[i:i + 1].copy() for i in range(6)]
    for k in range(200):
        dyn.step(s, steer[k], thr[k], P, 0.1, 5)
        for i in range(6):
            dyn.step(singles[i], steer[k, i:i + 1], thr[k, i:i + 1], P, 0.1, 5)
    np.testing.assert_array_equal(s, np.concatenate(singles))


def test_inactive_rows_are_untouched() -> None:
    s, steer, thr = random_batch(5, 4)
    active = np.array([True, False, True, False, True])
    frozen = s[~active].copy()
    alone = s[active].copy()
    for k in range(100):
        dyn.step(s, steer[k], thr[k], P, 0.1, 5, active=active)
        dyn.step(alone, steer[k, active], thr[k, active], P, 0.1, 5)
    np.testing.assert_array_equal(s[~active], frozen)
    np.testing.assert_array_equal(s[active], alone)
    steer[0, 1] = np.nan  # an inactive row's command is never read
    dyn.step(s, steer[0], thr[0], P, 0.1, 5, active=active)


def test_make_state_and_speed() -> None:
    s = dyn.make_state([1.0, 2.0], 3.0, [math.pi, 3 * math.pi + 0.5], [0.0, 4.0])
    assert s.shape == (2, STATE_DIM) and s.dtype == np.float64
    assert s[0, YAW] == math.pi and s[1, YAW] == pytest.approx(-math.pi + 0.5)
    np.testing.assert_array_equal(s[:, [VX, VY, YAW_RATE, STEER]], [[0, 0, 0, 0], [4, 0, 0, 0]])
    s[1, VY] = 3.0
    np.testing.assert_allclose(dyn.speed_mps(s), [0.0, 5.0])
    with pytest.raises(ValueError, match="speed_mps"):
        dyn.make_state(0, 0, 0, -1.0)
    with pytest.raises(ValueError, match="yaw"):
        dyn.make_state(0, 0, math.nan, 1.0)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"mass_kg": 0.0}, "mass_kg"), ({"wheel_radius_m": -0.3}, "wheel_radius_m"),
     ({"top_speed_mps": math.inf}, "top_speed_mps"), ({"max_steer_rad": 2.0}, "max_steer_rad"),
     ({"wheelbase_m": 4.0}, "wheelbase_m"), ({"cg_to_front_axle_m": 2.4}, "cg_to_front_axle_m"),
     ({"max_brake_force_n": -1.0}, "max_brake_force_n"), ({"yaw_inertia_kg_m2": 0.0},
                                                          "yaw_inertia_kg_m2"),
     ({"dynamic_above_mps": 1.0}, "dynamic_above_mps"), ({"mass_kg": "1000"}, "mass_kg"),
     ({"tyre": {"mu_peak": 0.3}}, "tyre")],
)
def test_bad_vehicle_params_raise(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=f"VehicleParams.{field}"):
        VehicleParams(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"mu_peak": 0.0}, "mu_peak"), ({"mu_slide": 0.35}, "mu_slide"),
     ({"sideways_asymptote_slip": 0.1}, "sideways_asymptote_slip"),
     ({"forward_extremum_slip": -0.4}, "forward_extremum_slip"),
     ({"rear_sideways_stiffness": 0.0}, "rear_sideways_stiffness"),
     ({"rolling_resistance_coeff": -0.01}, "rolling_resistance_coeff"),
     ({"slide_onset_excess": True}, "slide_onset_excess")],
)
def test_bad_tyre_params_raise(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=f"TyreParams.{field}"):
        TyreParams(**kwargs)


def test_step_rejects_bad_inputs() -> None:
    s = dyn.make_state([0.0, 0.0], 0.0, 0.0, 5.0)
    z = np.zeros(2)
    bad_calls = [
        (s.astype(np.float32), z, z, P, 0.1, 5, None, "state"),
        (s[:, :6].copy(), z, z, P, 0.1, 5, None, "state"),
        (s, np.zeros(3), z, P, 0.1, 5, None, "steer_cmd"),
        (s, z, z, {"mass_kg": 1.0}, 0.1, 5, None, "params"),
        (s, z, z, P, 0.0, 5, None, "dt_s"),
        (s, z, z, P, math.nan, 5, None, "dt_s"),
        (s, z, z, P, 0.1, 0, None, "substeps"),
        (s, z, z, P, 0.1, 2.5, None, "substeps"),
        (s, z, z, P, 0.1, 5, np.ones(2), "active"),
        (s, np.array([0.0, math.nan]), z, P, 0.1, 5, None, "finite"),
        (s, z, np.array([math.inf, 0.0]), P, 0.1, 5, None, "finite"),
    ]
    for state, sc, tc, params, dt, sub, active, msg in bad_calls:
        with pytest.raises(ValueError, match=msg):
            dyn.step(state, sc, tc, params, dt, sub, active)


def test_params_pack_is_cached_read_only_and_hashable() -> None:
    arr = P.as_array()
    assert arr is P.as_array() and arr.dtype == np.float64 and not arr.flags.writeable
    assert VehicleParams() == P and hash(VehicleParams()) == hash(P)
    assert VehicleParams(mass_kg=900.0) != P
    assert P.yaw_inertia == pytest.approx(1000.0 * (3.6**2 + 1.6**2) / 12.0)
    assert P.axle_loads_n == pytest.approx((4905.0, 4905.0))


def test_step_runs_compiled_kernel() -> None:
    """The physics loop runs in numba-compiled code (speed lives in benchmarks/, not here)."""
    s, steer, thr = random_batch(2, 1)
    dyn.step(s, steer[0], thr[0], P, 0.1, 5)
    assert kernels.step_kernel.signatures, "the dynamics kernel was not compiled by numba"
