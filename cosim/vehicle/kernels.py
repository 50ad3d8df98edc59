"""The numba kernels of the vehicle model: slip curve, axle forces, the sub-stepped step.

The packed parameter layout (`P_*` indices, `PARAM_DIM`) is filled by
`cosim.vehicle.dynamics.VehicleParams.as_array`; `cosim.vehicle.tyre` calls the slip-curve
and axle-force kernels for its checked scalar/array functions. Equations: docs/dynamics.md.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from cosim.vehicle.state import STEER, VX, VY, YAW, YAW_RATE, X, Y, wrap_angle

V_EPS_MPS = 0.1
"""Floor of the wheel rolling speed in slip-angle denominators [m/s]."""

FASTMATH = {"contract", "arcp", "nsz"}  # FMA and reciprocals; NaN/inf checks stay valid

# Packed parameter array (VehicleParams.as_array()); derived values precomputed.
(
    P_M,
    P_INV_M,
    P_MEFF,
    P_INV_MEFF,
    P_INV_IZ,
    P_LF,
    P_LR,
    P_INV_L,
    P_MAXSTEER,
    P_STEERRATE,
    P_VTOP,
    P_FDRIVE,
    P_FBRAKE,
    P_FROLL,
    P_SHAREF,
    P_XE,
    P_INV_XE,
    P_XA,
    P_INV_SPAN,
    P_MU_PK,
    P_MU_SL,
    P_KFZF,
    P_KRZR,
    P_IXF,
    P_IYF,
    P_IXR,
    P_IYR,
    P_SXF,
    P_SYF,
    P_SXR,
    P_SYR,
    P_INV_EXCESS,
    P_VDYN,
    P_INV_BLEND,
) = range(34)
PARAM_DIM = 34
"""Length of the packed parameter array; `P_*` are its indices (`VehicleParams.as_array`)."""


@numba.njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _slip_curve(
    slip: float, xe: float, inv_xe: float, ye: float, xa: float, inv_span: float, ya: float
) -> float:
    """Unity-style two-piece Hermite curve, odd in `slip`; inv_span = 1/(xa - xe)."""
    s = abs(slip)
    if s < xe:  # Hermite (0, 0, slope 2 ye/xe) -> (xe, ye, slope 0) = ye (2t - t^2)
        t = s * inv_xe
        y = ye * t * (2.0 - t)
    elif s < xa:  # Hermite (xe, ye, slope 0) -> (xa, ya, slope 0) = smoothstep
        u = (s - xe) * inv_span
        y = ye + (ya - ye) * u * u * (3.0 - 2.0 * u)
    else:
        y = ya
    return -y if slip < 0.0 else y


@numba.njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def slip_curve_array(slip: np.ndarray, xe: float, ye: float, xa: float, ya: float) -> np.ndarray:
    """`_slip_curve` over a flat float64 array."""
    out = np.empty_like(slip)
    inv_xe, inv_span = 1.0 / xe, 1.0 / (xa - xe)
    for i in range(slip.size):
        out[i] = _slip_curve(slip[i], xe, inv_xe, ye, xa, inv_span, ya)
    return out


@numba.njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def axle_forces_kernel(
    fx_demand: float,
    fy_pure: float,
    inv_fx_max: float,
    inv_fy_max: float,
    fx_slide: float,
    fy_slide: float,
    inv_excess: float,
) -> tuple[float, float]:
    """Delivered wheel-frame (Fx, Fy) [N] of one axle from the demand and pure lateral force.

    Inside the peak friction ellipse both are delivered; beyond it (wheel spins or locks)
    the force keeps the demand's normalised direction and its ellipse shrinks from the peak
    to the sliding radii (fx_slide, fy_slide) as the excess n - 1 grows to 1/inv_excess.
    """
    u = fx_demand * inv_fx_max
    w = fy_pure * inv_fy_max
    n2 = u * u + w * w
    if n2 <= 1.0:
        return fx_demand, fy_pure
    n = math.sqrt(n2)
    q = min((n - 1.0) * inv_excess, 1.0)
    b = q * q * (3.0 - 2.0 * q)
    return ((1.0 - b) / inv_fx_max + b * fx_slide) * u / n, (
        (1.0 - b) / inv_fy_max + b * fy_slide
    ) * w / n


@numba.njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _rotate(c: float, s: float, th: float) -> tuple[float, float]:
    """(cos, sin) of angle + th from those of angle; Taylor series for |th| < 0.05 [rad]."""
    if abs(th) < 0.05:  # truncation below 1e-17
        t2 = th * th
        c_t = 1.0 - t2 * (0.5 - t2 * (1.0 / 24.0 - t2 * (1.0 / 720.0 - t2 * (1.0 / 40320.0))))
        s_t = th * (1.0 - t2 * (1.0 / 6.0 - t2 * (1.0 / 120.0 - t2 * (1.0 / 5040.0))))
    else:
        c_t, s_t = math.cos(th), math.sin(th)
    return c * c_t - s * s_t, s * c_t + c * s_t


@numba.njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def step_kernel(
    state: np.ndarray,
    steer_cmd: np.ndarray,
    throttle_cmd: np.ndarray,
    p: np.ndarray,
    h: float,
    substeps: int,
    active: np.ndarray,
    use_mask: bool,
) -> None:
    """Integrate every (active) row `substeps` times by `h` [s], semi-implicit Euler, in place.

    Each sub-step runs three short loops over the rows (demands and slips; tyre forces and
    velocities; pose) so the CPU overlaps rows: one row's arithmetic is a long dependency
    chain. Rows never read each other, so batching does not change any result.
    """
    n = state.shape[0]
    # Per row: steer target [rad], drive, brake [N], cos/sin of steer, cos/sin of yaw.
    aux = np.empty((n, 7))
    _commands(state, steer_cmd, throttle_cmd, p, active, use_mask, aux)
    # Scratch per row: axle demands [N], kinematic weight, slips of front and rear axle.
    tmp = np.empty((n, 5))
    for _ in range(substeps):
        _demands_and_slips(state, p, h, active, use_mask, aux, tmp)
        _forces_and_velocities(state, p, h, active, use_mask, aux, tmp)
        _pose(state, h, active, use_mask, aux)


@numba.njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _commands(
    state: np.ndarray,
    steer_cmd: np.ndarray,
    throttle_cmd: np.ndarray,
    p: np.ndarray,
    active: np.ndarray,
    use_mask: bool,
    aux: np.ndarray,
) -> None:
    """`aux` (N, 7) per row: steer target [rad], drive, brake [N], cos/sin of the steering
    angle, cos/sin of the yaw; non-finite commands raise."""
    for i in range(state.shape[0]):
        if use_mask and not active[i]:
            continue
        sc, tc = steer_cmd[i], throttle_cmd[i]
        if not (math.isfinite(sc) and math.isfinite(tc)):
            raise ValueError("step: steer_cmd and throttle_cmd must be finite")
        sc = min(max(sc, -1.0), 1.0)
        tc = min(max(tc, -1.0), 1.0)
        aux[i, 0] = sc * p[P_MAXSTEER]
        aux[i, 1] = tc * p[P_FDRIVE] if tc > 0.0 else 0.0
        aux[i, 2] = -tc * p[P_FBRAKE] if tc < 0.0 else 0.0
        # cos/sin of steer and yaw are carried by rotation through the sub-steps (trig is
        # the dearest operation here).
        aux[i, 3], aux[i, 4] = math.cos(state[i, STEER]), math.sin(state[i, STEER])
        aux[i, 5], aux[i, 6] = math.cos(state[i, YAW]), math.sin(state[i, YAW])


@numba.njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _demands_and_slips(
    state: np.ndarray, p: np.ndarray, h: float, active: np.ndarray, use_mask: bool,
    aux: np.ndarray, tmp: np.ndarray,
) -> None:  # fmt: skip
    """Sub-step stage 1: rate-limited steering, drive and brake demands per axle, the
    kinematic weight and both axles' slips into `tmp` (N, 5)."""
    lf, lr, v_top, f_roll, share_f = p[P_LF], p[P_LR], p[P_VTOP], p[P_FROLL], p[P_SHAREF]
    meff_over_h = p[P_MEFF] / h
    d_step = p[P_STEERRATE] * h
    for i in range(state.shape[0]):
        if use_mask and not active[i]:
            continue
        vx, vy, r, delta = state[i, VX], state[i, VY], state[i, YAW_RATE], state[i, STEER]
        cd, sd = aux[i, 3], aux[i, 4]
        ds = min(max(aux[i, 0] - delta, -d_step), d_step)  # rate-limited steering
        delta += ds
        cd, sd = _rotate(cd, sd, ds)
        aux[i, 3], aux[i, 4] = cd, sd
        state[i, STEER] = delta
        speed = math.sqrt(vx * vx + vy * vy)
        # Drive [N], governed to reach but never pass the top speed.
        fd = min(aux[i, 1], max((v_top - speed) * meff_over_h + f_roll, 0.0))
        # Demands per axle (split by static load); brakes oppose the wheel's rolling.
        vyl = vy + lf * r
        vxf = vx * cd + vyl * sd
        tmp[i, 0] = fd * share_f - math.copysign(aux[i, 2] * share_f, vxf)
        tmp[i, 1] = (fd - aux[i, 2]) * (1.0 - share_f)
        tmp[i, 2] = min(max((p[P_VDYN] - speed) * p[P_INV_BLEND], 0.0), 1.0)
        tmp[i, 3] = (vx * sd - vyl * cd) / max(abs(vxf), V_EPS_MPS)
        tmp[i, 4] = (lr * r - vy) / max(vx, V_EPS_MPS)


@numba.njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _forces_and_velocities(
    state: np.ndarray, p: np.ndarray, h: float, active: np.ndarray, use_mask: bool,
    aux: np.ndarray, tmp: np.ndarray,
) -> None:  # fmt: skip
    """Sub-step stage 2: tyre forces and the new velocities (dynamic and kinematic bicycle,
    blended by the kinematic weight), capped at the top speed."""
    lf, lr, v_top, f_roll = p[P_LF], p[P_LR], p[P_VTOP], p[P_FROLL]
    xe, inv_xe, xa, inv_span = p[P_XE], p[P_INV_XE], p[P_XA], p[P_INV_SPAN]
    mu_pk, mu_sl, inv_exc = p[P_MU_PK], p[P_MU_SL], p[P_INV_EXCESS]
    ixf, iyf, ixr, iyr = p[P_IXF], p[P_IYF], p[P_IXR], p[P_IYR]
    sxf, syf, sxr, syr = p[P_SXF], p[P_SYF], p[P_SXR], p[P_SYR]
    for i in range(state.shape[0]):
        if use_mask and not active[i]:
            continue
        vx, vy, r = state[i, VX], state[i, VY], state[i, YAW_RATE]
        cd, sd = aux[i, 3], aux[i, 4]
        fxf_d, fxr_d, w_kin = tmp[i, 0], tmp[i, 1], tmp[i, 2]
        vx_n, vy_n, r_n = 0.0, 0.0, 0.0
        if w_kin < 1.0:  # dynamic bicycle
            fy0f = p[P_KFZF] * _slip_curve(tmp[i, 3], xe, inv_xe, mu_pk, xa, inv_span, mu_sl)
            fy0r = p[P_KRZR] * _slip_curve(tmp[i, 4], xe, inv_xe, mu_pk, xa, inv_span, mu_sl)
            fxf, fyf = axle_forces_kernel(fxf_d, fy0f, ixf, iyf, sxf, syf, inv_exc)
            fxr, fyr = axle_forces_kernel(fxr_d, fy0r, ixr, iyr, sxr, syr, inv_exc)
            fy_front = fxf * sd + fyf * cd
            w_dyn = 1.0 - w_kin
            fx_body = fxf * cd - fyf * sd + fxr - f_roll
            vx_n += w_dyn * (vx + h * (fx_body + p[P_M] * vy * r) * p[P_INV_MEFF])
            vy_n += w_dyn * (vy + h * ((fy_front + fyr) * p[P_INV_M] - vx * r))
            r_n += w_dyn * (r + h * (lf * fy_front - lr * fyr) * p[P_INV_IZ])
        if w_kin > 0.0:  # kinematic bicycle: no lateral slip, vy = lr r, r = v tan / L
            fxf, _ = axle_forces_kernel(fxf_d, 0.0, ixf, iyf, sxf, syf, inv_exc)
            fxr, _ = axle_forces_kernel(fxr_d, 0.0, ixr, iyr, sxr, syr, inv_exc)
            vx_k = max(vx + h * (fxf * cd + fxr - f_roll) * p[P_INV_MEFF], 0.0)
            r_k = vx_k * (sd / cd) * p[P_INV_L]
            vx_n += w_kin * vx_k
            vy_n += w_kin * lr * r_k
            r_n += w_kin * r_k
        # No reverse gear: brakes and rolling resistance stop the car, never back it up.
        vx, vy, r = max(vx_n, 0.0), vy_n, r_n
        speed2 = vx * vx + vy * vy
        if speed2 > v_top * v_top:  # Unity CapSpeed: scale the velocity to the top speed
            scale = v_top / math.sqrt(speed2)
            vx *= scale
            vy *= scale
        state[i, VX], state[i, VY], state[i, YAW_RATE] = vx, vy, r


@numba.njit(cache=True, error_model="numpy", fastmath=FASTMATH)
def _pose(state: np.ndarray, h: float, active: np.ndarray, use_mask: bool, aux: np.ndarray) -> None:
    """Sub-step stage 3: the pose (semi-implicit: the new velocities move the car)."""
    for i in range(state.shape[0]):
        if use_mask and not active[i]:
            continue
        vx, vy, cy, sy = state[i, VX], state[i, VY], aux[i, 5], aux[i, 6]
        state[i, X] += h * (vx * cy - vy * sy)
        state[i, Y] += h * (vx * sy + vy * cy)
        th = h * state[i, YAW_RATE]
        aux[i, 5], aux[i, 6] = _rotate(cy, sy, th)
        state[i, YAW] = wrap_angle(state[i, YAW] + th)
