"""SkyCar vehicle dynamics: dynamic bicycle model with Unity-style tyres, vectorised (numba).

State rows are ``X, Y, YAW, VX, VY, YAW_RATE, STEER`` (docs/design.md). Commands are
steering and throttle in [-1, 1]: positive steer turns left (counter-clockwise, the sign
of the yaw rate); negative throttle brakes. Model, equations, sources: docs/dynamics.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np
import numpy.typing as npt

from cosim.vehicle.tyre import (
    G_MPS2,
    TyreParams,
    axle_forces,
    cornering_stiffness_n_per_rad,
    max_corner_speed_mps,
    max_lateral_accel_mps2,
    require_range,
    slip_curve,
    understeer_gradient_rad_s2_per_m,
)

__all__ = [  # noqa: RUF022 (grouped: state layout, parameters, functions)
    "STATE_DIM",
    "X",
    "Y",
    "YAW",
    "VX",
    "VY",
    "YAW_RATE",
    "STEER",
    "G_MPS2",
    "TyreParams",
    "VehicleParams",
    "axle_forces",
    "cornering_stiffness_n_per_rad",
    "make_state",
    "max_corner_speed_mps",
    "max_lateral_accel_mps2",
    "slip_curve",
    "speed_mps",
    "step",
    "understeer_gradient_rad_s2_per_m",
]

X, Y, YAW, VX, VY, YAW_RATE, STEER = range(7)
"""Column indices of the (N, 7) float64 vehicle state."""
STATE_DIM = 7
V_EPS_MPS = 0.1
"""Floor of the wheel rolling speed in slip-angle denominators [m/s]."""

_FASTMATH = {"contract", "arcp", "nsz"}  # FMA and reciprocals; NaN/inf checks stay valid

# Packed parameter array (VehicleParams.as_array()); derived values precomputed.
(
    _M,
    _INV_M,
    _MEFF,
    _INV_MEFF,
    _INV_IZ,
    _LF,
    _LR,
    _INV_L,
    _MAXSTEER,
    _STEERRATE,
    _VTOP,
    _FDRIVE,
    _FBRAKE,
    _FROLL,
    _SHAREF,
    _XE,
    _INV_XE,
    _XA,
    _INV_SPAN,
    _MU_PK,
    _MU_SL,
    _KFZF,
    _KRZR,
    _IXF,
    _IYF,
    _IXR,
    _IYR,
    _SXF,
    _SYF,
    _SXR,
    _SYR,
    _INV_EXCESS,
    _VDYN,
    _INV_BLEND,
) = range(34)
PARAM_DIM = 34


@numba.njit(cache=True, error_model="numpy", fastmath=_FASTMATH)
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


@numba.njit(cache=True, error_model="numpy", fastmath=_FASTMATH)
def _slip_curve_array(slip: np.ndarray, xe: float, ye: float, xa: float, ya: float) -> np.ndarray:
    """`_slip_curve` over a flat float64 array."""
    out = np.empty_like(slip)
    inv_xe, inv_span = 1.0 / xe, 1.0 / (xa - xe)
    for i in range(slip.size):
        out[i] = _slip_curve(slip[i], xe, inv_xe, ye, xa, inv_span, ya)
    return out


@numba.njit(cache=True, error_model="numpy", fastmath=_FASTMATH)
def _axle_forces(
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


@dataclass(frozen=True)
class VehicleParams:
    """SkyCar parameters (SI units): the paper's numbers plus documented estimates."""

    mass_kg: float = 1000.0
    """Vehicle mass including wheels [kg] (paper)."""
    wheel_mass_kg: float = 20.0
    """Mass of one wheel [kg] (paper); wheel inertia m_w r^2 / 2."""
    wheel_radius_m: float = 0.335
    """Wheel radius [m] (paper)."""
    top_speed_mps: float = 40.0 / 3.6
    """Governed top speed [m/s] (paper: 40 km/h)."""
    max_steer_rad: float = math.radians(25.0)
    """Road-wheel steering lock [rad] (paper: 25 deg)."""
    steer_rate_rad_s: float = math.radians(90.0)
    """Road-wheel steering rate limit [rad/s] (ours: centre to lock in 0.28 s)."""
    length_m: float = 3.6
    """Body length [m] (ours: SPEC estimate)."""
    width_m: float = 1.6
    """Body width [m] (ours: SPEC estimate)."""
    wheelbase_m: float = 2.4
    """Axle distance [m] (ours: 2/3 of the body length, small-car proportion)."""
    cg_to_front_axle_m: float = 1.2
    """Centre of mass to front axle [m] (ours: mid-wheelbase, 50/50 static load)."""
    yaw_inertia_kg_m2: float | None = None
    """Yaw moment of inertia [kg m^2]; None = uniform box of the body, m (l^2 + w^2) / 12."""
    max_drive_force_n: float = 2500.0
    """Total drive force at full throttle [N] (ours: below the 0.3 g grip, no wheelspin)."""
    max_brake_force_n: float = 4000.0
    """Total brake force at full brake [N] (ours: above the grip, so full brake locks)."""
    kinematic_below_mps: float = 1.5
    """Below this speed the model is the kinematic bicycle [m/s] (ours)."""
    dynamic_above_mps: float = 3.0
    """Above this speed the dynamic bicycle; linear blend in between [m/s] (ours)."""
    tyre: TyreParams = field(default_factory=TyreParams)
    """Road friction and slip curves."""
    _packed: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        o = "VehicleParams"
        require_range(o, "mass_kg", self.mass_kg, gt=0.0, le=1e5)
        require_range(o, "wheel_mass_kg", self.wheel_mass_kg, ge=0.0, lt=self.mass_kg / 4.0)
        require_range(o, "wheel_radius_m", self.wheel_radius_m, gt=0.0, le=2.0)
        require_range(o, "top_speed_mps", self.top_speed_mps, gt=0.0, le=100.0)
        require_range(o, "max_steer_rad", self.max_steer_rad, gt=0.0, le=math.radians(60.0))
        require_range(o, "steer_rate_rad_s", self.steer_rate_rad_s, gt=0.0, le=100.0)
        require_range(o, "length_m", self.length_m, gt=0.0, le=30.0)
        require_range(o, "width_m", self.width_m, gt=0.0, le=5.0)
        require_range(o, "wheelbase_m", self.wheelbase_m, gt=0.0, le=self.length_m)
        require_range(o, "cg_to_front_axle_m", self.cg_to_front_axle_m, gt=0.0, lt=self.wheelbase_m)
        if self.yaw_inertia_kg_m2 is not None:
            require_range(o, "yaw_inertia_kg_m2", self.yaw_inertia_kg_m2, gt=0.0, le=1e7)
        require_range(o, "max_drive_force_n", self.max_drive_force_n, ge=0.0, le=1e6)
        require_range(o, "max_brake_force_n", self.max_brake_force_n, ge=0.0, le=1e6)
        require_range(o, "kinematic_below_mps", self.kinematic_below_mps, gt=V_EPS_MPS)
        require_range(
            o, "dynamic_above_mps", self.dynamic_above_mps, gt=self.kinematic_below_mps, le=50.0
        )
        if not isinstance(self.tyre, TyreParams):
            raise ValueError(f"{o}.tyre: must be a TyreParams, got {type(self.tyre).__name__}")
        object.__setattr__(self, "_packed", self._pack())

    @property
    def cg_to_rear_axle_m(self) -> float:
        """Centre of mass to rear axle [m]."""
        return self.wheelbase_m - self.cg_to_front_axle_m

    @property
    def effective_mass_kg(self) -> float:
        """Mass plus rolling-wheel inertia, m + 4 I / r^2 [kg], for longitudinal motion."""
        wheel_inertia = 0.5 * self.wheel_mass_kg * self.wheel_radius_m**2
        return self.mass_kg + 4.0 * wheel_inertia / self.wheel_radius_m**2

    @property
    def yaw_inertia(self) -> float:
        """Yaw inertia in use [kg m^2]: the given value or the uniform-box estimate."""
        if self.yaw_inertia_kg_m2 is not None:
            return float(self.yaw_inertia_kg_m2)
        return self.mass_kg * (self.length_m**2 + self.width_m**2) / 12.0

    @property
    def axle_loads_n(self) -> tuple[float, float]:
        """Static (front, rear) axle normal loads [N]; no load transfer."""
        weight = self.mass_kg * G_MPS2
        return (
            weight * self.cg_to_rear_axle_m / self.wheelbase_m,
            weight * self.cg_to_front_axle_m / self.wheelbase_m,
        )

    @property
    def rolling_resistance_n(self) -> float:
        """Total rolling resistance force [N]: coefficient times weight."""
        return self.tyre.rolling_resistance_coeff * self.mass_kg * G_MPS2

    @property
    def locked_wheel_mu(self) -> float:
        """Longitudinal friction of a locked or spinning wheel (``TyreParams.locked_wheel_mu``)."""
        return self.tyre.locked_wheel_mu

    def _pack(self) -> np.ndarray:
        t = self.tyre
        fzf, fzr = self.axle_loads_n
        kf, kr, mu_pk, mu_lk = (
            t.front_sideways_stiffness,
            t.rear_sideways_stiffness,
            t.mu_peak,
            self.locked_wheel_mu,
        )
        values = {
            _M: self.mass_kg,
            _INV_M: 1.0 / self.mass_kg,
            _MEFF: self.effective_mass_kg,
            _INV_MEFF: 1.0 / self.effective_mass_kg,
            _INV_IZ: 1.0 / self.yaw_inertia,
            _LF: self.cg_to_front_axle_m,
            _LR: self.cg_to_rear_axle_m,
            _INV_L: 1.0 / self.wheelbase_m,
            _MAXSTEER: self.max_steer_rad,
            _STEERRATE: self.steer_rate_rad_s,
            _VTOP: self.top_speed_mps,
            _FDRIVE: self.max_drive_force_n,
            _FBRAKE: self.max_brake_force_n,
            _FROLL: self.rolling_resistance_n,
            _SHAREF: fzf / (fzf + fzr),
            _XE: t.sideways_extremum_slip,
            _INV_XE: 1.0 / t.sideways_extremum_slip,
            _XA: t.sideways_asymptote_slip,
            _INV_SPAN: 1.0 / (t.sideways_asymptote_slip - t.sideways_extremum_slip),
            _MU_PK: mu_pk,
            _MU_SL: t.mu_slide,
            _KFZF: kf * fzf,
            _KRZR: kr * fzr,
            _IXF: 1.0 / (mu_pk * fzf),
            _IYF: 1.0 / (kf * mu_pk * fzf),
            _IXR: 1.0 / (mu_pk * fzr),
            _IYR: 1.0 / (kr * mu_pk * fzr),
            _SXF: mu_lk * fzf,
            _SYF: kf * t.mu_slide * fzf,
            _SXR: mu_lk * fzr,
            _SYR: kr * t.mu_slide * fzr,
            _INV_EXCESS: 1.0 / t.slide_onset_excess,
            _VDYN: self.dynamic_above_mps,
            _INV_BLEND: 1.0 / (self.dynamic_above_mps - self.kinematic_below_mps),
        }
        p = np.array([values[i] for i in range(PARAM_DIM)], dtype=np.float64)
        p.setflags(write=False)
        return p

    def as_array(self) -> np.ndarray:
        """The packed, read-only float64 parameter array that the numba kernel takes."""
        return self._packed


def make_state(
    x: npt.ArrayLike, y: npt.ArrayLike, yaw: npt.ArrayLike, speed_mps: npt.ArrayLike
) -> np.ndarray:
    """(N, 7) state of vehicles at x, y [m], heading yaw [rad], driving straight at speed [m/s].

    Inputs broadcast to one length N (all scalars give N = 1); yaw is wrapped to (-pi, pi].
    """
    arrs = np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(a, dtype=np.float64)) for a in (x, y, yaw, speed_mps))
    )
    if arrs[0].ndim != 1:
        raise ValueError(f"make_state: inputs must be scalars or 1-D, got shape {arrs[0].shape}")
    for name, a in zip(("x", "y", "yaw", "speed_mps"), arrs, strict=True):
        if not np.all(np.isfinite(a)):
            raise ValueError(f"make_state: {name} must be finite")
    if np.any(arrs[3] < 0.0):
        raise ValueError("make_state: speed_mps must be >= 0 (the SkyCar has no reverse)")
    state = np.zeros((arrs[0].shape[0], STATE_DIM), dtype=np.float64)
    state[:, X], state[:, Y], state[:, VX] = arrs[0], arrs[1], arrs[3]
    yaw = arrs[2]
    wrapped = np.mod(yaw + np.pi, 2.0 * np.pi) - np.pi
    wrapped = np.where(wrapped == -np.pi, np.pi, wrapped)
    state[:, YAW] = np.where((yaw > -np.pi) & (yaw <= np.pi), yaw, wrapped)
    return state


def speed_mps(state: np.ndarray) -> np.ndarray:
    """Speed over ground [m/s] of each row of an (N, 7) state: hypot(VX, VY)."""
    return np.hypot(state[:, VX], state[:, VY])


@numba.njit(cache=True, error_model="numpy", fastmath=_FASTMATH)
def _rotate(c: float, s: float, th: float) -> tuple[float, float]:
    """(cos, sin) of angle + th from those of angle; Taylor series for |th| < 0.05 [rad]."""
    if abs(th) < 0.05:  # truncation below 1e-17
        t2 = th * th
        c_t = 1.0 - t2 * (0.5 - t2 * (1.0 / 24.0 - t2 * (1.0 / 720.0 - t2 * (1.0 / 40320.0))))
        s_t = th * (1.0 - t2 * (1.0 / 6.0 - t2 * (1.0 / 120.0 - t2 * (1.0 / 5040.0))))
    else:
        c_t, s_t = math.cos(th), math.sin(th)
    return c * c_t - s * s_t, s * c_t + c * s_t


@numba.njit(cache=True, error_model="numpy", fastmath=_FASTMATH)
def _wrap_angle(a: float) -> float:
    """Angle wrapped to (-pi, pi] [rad]."""
    if -math.pi < a <= math.pi:
        return a
    w = (a + math.pi) % (2.0 * math.pi)  # in [0, 2 pi)
    if w == 0.0:
        w = 2.0 * math.pi
    return w - math.pi


@numba.njit(cache=True, error_model="numpy", fastmath=_FASTMATH)
def _step_kernel(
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
    lf, lr, v_top, f_roll, share_f = p[_LF], p[_LR], p[_VTOP], p[_FROLL], p[_SHAREF]
    xe, inv_xe, xa, inv_span = p[_XE], p[_INV_XE], p[_XA], p[_INV_SPAN]
    mu_pk, mu_sl, inv_exc = p[_MU_PK], p[_MU_SL], p[_INV_EXCESS]
    ixf, iyf, ixr, iyr = p[_IXF], p[_IYF], p[_IXR], p[_IYR]
    sxf, syf, sxr, syr = p[_SXF], p[_SYF], p[_SXR], p[_SYR]
    meff_over_h = p[_MEFF] / h
    d_step = p[_STEERRATE] * h
    # Per row: steer target [rad], drive, brake [N], cos/sin of steer, cos/sin of yaw.
    aux = np.empty((n, 7))
    for i in range(n):
        if use_mask and not active[i]:
            continue
        sc, tc = steer_cmd[i], throttle_cmd[i]
        if not (math.isfinite(sc) and math.isfinite(tc)):
            raise ValueError("step: steer_cmd and throttle_cmd must be finite")
        sc = min(max(sc, -1.0), 1.0)
        tc = min(max(tc, -1.0), 1.0)
        aux[i, 0] = sc * p[_MAXSTEER]
        aux[i, 1] = tc * p[_FDRIVE] if tc > 0.0 else 0.0
        aux[i, 2] = -tc * p[_FBRAKE] if tc < 0.0 else 0.0
        # cos/sin of steer and yaw are carried by rotation through the sub-steps (trig is
        # the dearest operation here).
        aux[i, 3], aux[i, 4] = math.cos(state[i, STEER]), math.sin(state[i, STEER])
        aux[i, 5], aux[i, 6] = math.cos(state[i, YAW]), math.sin(state[i, YAW])
    # Scratch per row: axle demands [N], kinematic weight, slips of front and rear axle.
    tmp = np.empty((n, 5))
    for _ in range(substeps):
        # Stage 1: steering, drive and brake demands, slips.
        for i in range(n):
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
            tmp[i, 2] = min(max((p[_VDYN] - speed) * p[_INV_BLEND], 0.0), 1.0)
            tmp[i, 3] = (vx * sd - vyl * cd) / max(abs(vxf), V_EPS_MPS)
            tmp[i, 4] = (lr * r - vy) / max(vx, V_EPS_MPS)
        # Stage 2: tyre forces, velocities (dynamic and kinematic bicycle, blended).
        for i in range(n):
            if use_mask and not active[i]:
                continue
            vx, vy, r = state[i, VX], state[i, VY], state[i, YAW_RATE]
            cd, sd = aux[i, 3], aux[i, 4]
            fxf_d, fxr_d, w_kin = tmp[i, 0], tmp[i, 1], tmp[i, 2]
            vx_n, vy_n, r_n = 0.0, 0.0, 0.0
            if w_kin < 1.0:  # dynamic bicycle
                fy0f = p[_KFZF] * _slip_curve(tmp[i, 3], xe, inv_xe, mu_pk, xa, inv_span, mu_sl)
                fy0r = p[_KRZR] * _slip_curve(tmp[i, 4], xe, inv_xe, mu_pk, xa, inv_span, mu_sl)
                fxf, fyf = _axle_forces(fxf_d, fy0f, ixf, iyf, sxf, syf, inv_exc)
                fxr, fyr = _axle_forces(fxr_d, fy0r, ixr, iyr, sxr, syr, inv_exc)
                fy_front = fxf * sd + fyf * cd
                w_dyn = 1.0 - w_kin
                fx_body = fxf * cd - fyf * sd + fxr - f_roll
                vx_n += w_dyn * (vx + h * (fx_body + p[_M] * vy * r) * p[_INV_MEFF])
                vy_n += w_dyn * (vy + h * ((fy_front + fyr) * p[_INV_M] - vx * r))
                r_n += w_dyn * (r + h * (lf * fy_front - lr * fyr) * p[_INV_IZ])
            if w_kin > 0.0:  # kinematic bicycle: no lateral slip, vy = lr r, r = v tan / L
                fxf, _ = _axle_forces(fxf_d, 0.0, ixf, iyf, sxf, syf, inv_exc)
                fxr, _ = _axle_forces(fxr_d, 0.0, ixr, iyr, sxr, syr, inv_exc)
                vx_k = max(vx + h * (fxf * cd + fxr - f_roll) * p[_INV_MEFF], 0.0)
                r_k = vx_k * (sd / cd) * p[_INV_L]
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
        # Stage 3: pose (semi-implicit: the new velocities move the car).
        for i in range(n):
            if use_mask and not active[i]:
                continue
            vx, vy, cy, sy = state[i, VX], state[i, VY], aux[i, 5], aux[i, 6]
            state[i, X] += h * (vx * cy - vy * sy)
            state[i, Y] += h * (vx * sy + vy * cy)
            th = h * state[i, YAW_RATE]
            aux[i, 5], aux[i, 6] = _rotate(cy, sy, th)
            state[i, YAW] = _wrap_angle(state[i, YAW] + th)


_NO_MASK = np.zeros(0, dtype=np.bool_)


def step(
    state: np.ndarray,
    steer_cmd: npt.ArrayLike,
    throttle_cmd: npt.ArrayLike,
    params: VehicleParams,
    dt_s: float,
    substeps: int,
    active: np.ndarray | None = None,
) -> None:
    """Advance `state` (N, 7) in place by `dt_s` [s] in `substeps` equal physics steps.

    `steer_cmd`, `throttle_cmd`: (N,) commands, clipped to [-1, 1] inside (non-finite
    raises ValueError). `active`: optional (N,) bool mask; False rows are left untouched.
    """
    if (
        not isinstance(state, np.ndarray)
        or state.dtype != np.float64
        or state.ndim != 2
        or state.shape[1] != STATE_DIM
        or not state.flags.c_contiguous
        or not state.flags.writeable
    ):
        raise ValueError("step: state must be a writeable C-contiguous float64 (N, 7) array")
    n = state.shape[0]
    steer = np.asarray(steer_cmd, dtype=np.float64)
    thr = np.asarray(throttle_cmd, dtype=np.float64)
    if steer.shape != (n,) or thr.shape != (n,):
        raise ValueError(
            f"step: steer_cmd and throttle_cmd must have shape ({n},), got "
            f"{steer.shape} and {thr.shape}"
        )
    if not isinstance(params, VehicleParams):
        raise ValueError(f"step: params must be a VehicleParams, got {type(params).__name__}")
    if not 0.0 < dt_s <= 1.0:
        raise ValueError(f"step: dt_s must be in (0, 1] s, got {dt_s!r}")
    if (
        isinstance(substeps, bool)
        or not isinstance(substeps, (int, np.integer))
        or not 1 <= substeps <= 1000
    ):
        raise ValueError(f"step: substeps must be an int in [1, 1000], got {substeps!r}")
    if active is None:
        mask, use_mask = _NO_MASK, False
    elif isinstance(active, np.ndarray) and active.dtype == np.bool_ and active.shape == (n,):
        mask, use_mask = active, True
    else:
        raise ValueError(f"step: active must be None or a bool array of shape ({n},)")
    _step_kernel(
        state,
        steer,
        thr,
        params._packed,
        float(dt_s) / int(substeps),
        int(substeps),
        mask,
        use_mask,
    )
