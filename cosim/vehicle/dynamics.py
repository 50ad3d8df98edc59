"""SkyCar vehicle dynamics: dynamic bicycle model with Unity-style tyres, vectorised (numba).

State rows are ``X, Y, YAW, VX, VY, YAW_RATE, STEER`` (docs/design.md). Commands are
steering and throttle in [-1, 1]: positive steer turns left (counter-clockwise, the sign
of the yaw rate); negative throttle brakes. Model, equations, sources: docs/dynamics.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from cosim.vehicle import kernels as k
from cosim.vehicle.state import (
    STATE_DIM,
    STEER,
    VX,
    VY,
    YAW,
    YAW_RATE,
    X,
    Y,
    make_state,
    speed_mps,
)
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
        require_range(o, "kinematic_below_mps", self.kinematic_below_mps, gt=k.V_EPS_MPS)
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
            k.P_M: self.mass_kg,
            k.P_INV_M: 1.0 / self.mass_kg,
            k.P_MEFF: self.effective_mass_kg,
            k.P_INV_MEFF: 1.0 / self.effective_mass_kg,
            k.P_INV_IZ: 1.0 / self.yaw_inertia,
            k.P_LF: self.cg_to_front_axle_m,
            k.P_LR: self.cg_to_rear_axle_m,
            k.P_INV_L: 1.0 / self.wheelbase_m,
            k.P_MAXSTEER: self.max_steer_rad,
            k.P_STEERRATE: self.steer_rate_rad_s,
            k.P_VTOP: self.top_speed_mps,
            k.P_FDRIVE: self.max_drive_force_n,
            k.P_FBRAKE: self.max_brake_force_n,
            k.P_FROLL: self.rolling_resistance_n,
            k.P_SHAREF: fzf / (fzf + fzr),
            k.P_XE: t.sideways_extremum_slip,
            k.P_INV_XE: 1.0 / t.sideways_extremum_slip,
            k.P_XA: t.sideways_asymptote_slip,
            k.P_INV_SPAN: 1.0 / (t.sideways_asymptote_slip - t.sideways_extremum_slip),
            k.P_MU_PK: mu_pk,
            k.P_MU_SL: t.mu_slide,
            k.P_KFZF: kf * fzf,
            k.P_KRZR: kr * fzr,
            k.P_IXF: 1.0 / (mu_pk * fzf),
            k.P_IYF: 1.0 / (kf * mu_pk * fzf),
            k.P_IXR: 1.0 / (mu_pk * fzr),
            k.P_IYR: 1.0 / (kr * mu_pk * fzr),
            k.P_SXF: mu_lk * fzf,
            k.P_SYF: kf * t.mu_slide * fzf,
            k.P_SXR: mu_lk * fzr,
            k.P_SYR: kr * t.mu_slide * fzr,
            k.P_INV_EXCESS: 1.0 / t.slide_onset_excess,
            k.P_VDYN: self.dynamic_above_mps,
            k.P_INV_BLEND: 1.0 / (self.dynamic_above_mps - self.kinematic_below_mps),
        }
        p = np.array([values[i] for i in range(k.PARAM_DIM)], dtype=np.float64)
        p.setflags(write=False)
        return p

    def as_array(self) -> np.ndarray:
        """The packed, read-only float64 parameter array that the numba kernel takes."""
        return self._packed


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
    k.step_kernel(
        state,
        steer,
        thr,
        params._packed,
        float(dt_s) / int(substeps),
        int(substeps),
        mask,
        use_mask,
    )
