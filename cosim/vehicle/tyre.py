"""SkyCar tyre parameters, the slip curve, axle forces and the grip limits derived from them.

The jitted slip-curve and axle-force kernels live in ``cosim.vehicle.kernels`` with the
step kernel that inlines them (numba's on-disk cache only notices edits to the file of the
function it caches, so a kernel and its jitted callees share one file).
See ``docs/dynamics.md`` for the model and the sources of every number.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from cosim.vehicle.kernels import axle_forces_kernel, slip_curve_array

__all__ = [
    "G_MPS2",
    "TyreParams",
    "axle_forces",
    "cornering_stiffness_n_per_rad",
    "max_corner_speed_mps",
    "max_lateral_accel_mps2",
    "require_range",
    "slip_curve",
    "understeer_gradient_rad_s2_per_m",
]

G_MPS2 = 9.81
"""Gravitational acceleration [m/s^2]."""


def require_range(
    owner: str,
    name: str,
    value: object,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
) -> None:
    """Raise ValueError naming ``owner.name`` unless `value` is a finite real in range."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{owner}.{name}: must be a real number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{owner}.{name}: must be finite, got {v!r}")
    if gt is not None and not v > gt:
        raise ValueError(f"{owner}.{name}: must be > {gt}, got {v!r}")
    if ge is not None and not v >= ge:
        raise ValueError(f"{owner}.{name}: must be >= {ge}, got {v!r}")
    if lt is not None and not v < lt:
        raise ValueError(f"{owner}.{name}: must be < {lt}, got {v!r}")
    if le is not None and not v <= le:
        raise ValueError(f"{owner}.{name}: must be <= {le}, got {v!r}")


@dataclass(frozen=True)
class TyreParams:
    """Road friction and slip-curve shape of the SkyCar's four wheels (slips are unitless)."""

    #: Friction coefficient at the extremum slip (paper: 0.3; our reading, docs/dynamics.md).
    mu_peak: float = 0.3
    #: Friction coefficient at and beyond the asymptote slip, i.e. sliding (paper: 0.25).
    mu_slide: float = 0.25
    #: Longitudinal slip ratio of peak friction (paper: 0.4).
    forward_extremum_slip: float = 0.4
    #: Longitudinal slip ratio where friction reaches mu_slide (Unity default 0.8).
    forward_asymptote_slip: float = 0.8
    #: Lateral slip (tangent of the slip angle) of peak friction (paper: 0.2).
    sideways_extremum_slip: float = 0.2
    #: Lateral slip where friction reaches mu_slide (Unity default 0.5).
    sideways_asymptote_slip: float = 0.5
    #: Unity ``stiffness`` multiplier of the front sideways curve (Unity default 1).
    front_sideways_stiffness: float = 1.0
    #: Unity ``stiffness`` multiplier of the rear sideways curve (ours: 1.1 so the front axle
    #: saturates first and the car understeers at the limit instead of spinning).
    rear_sideways_stiffness: float = 1.1
    #: Combined force demand above the peak friction ellipse, as a fraction, over which the
    #: delivered force falls from the peak to the sliding ellipse (ours: smooth spin/lock onset).
    slide_onset_excess: float = 0.2
    #: Rolling resistance force / weight (ours: car tyre on asphalt, 0.010-0.015).
    rolling_resistance_coeff: float = 0.015

    def __post_init__(self) -> None:
        o = "TyreParams"
        require_range(o, "mu_peak", self.mu_peak, gt=0.0, le=2.0)
        require_range(o, "mu_slide", self.mu_slide, gt=0.0, le=self.mu_peak)
        for axis in ("forward", "sideways"):  # friction falls off past the peak's slip
            extremum = getattr(self, f"{axis}_extremum_slip")
            require_range(o, f"{axis}_extremum_slip", extremum, gt=0.0, le=5.0)
            name = f"{axis}_asymptote_slip"
            require_range(o, name, getattr(self, name), gt=extremum, le=10.0)
        require_range(o, "front_sideways_stiffness", self.front_sideways_stiffness, gt=0.0, le=10.0)
        require_range(o, "rear_sideways_stiffness", self.rear_sideways_stiffness, gt=0.0, le=10.0)
        require_range(o, "slide_onset_excess", self.slide_onset_excess, gt=0.0, le=10.0)
        require_range(o, "rolling_resistance_coeff", self.rolling_resistance_coeff, ge=0.0, le=0.2)

    @property
    def locked_wheel_mu(self) -> float:
        """Longitudinal friction of a locked (slip 1) or spinning wheel: forward curve at 1."""
        return float(
            slip_curve(
                1.0,
                self.forward_extremum_slip,
                self.mu_peak,
                self.forward_asymptote_slip,
                self.mu_slide,
            )
        )


class CarTyres(Protocol):
    """What the grip limits read of a car (`cosim.vehicle.dynamics.VehicleParams` has it)."""

    @property
    def tyre(self) -> TyreParams: ...
    @property
    def axle_loads_n(self) -> tuple[float, float]: ...
    @property
    def mass_kg(self) -> float: ...
    @property
    def wheelbase_m(self) -> float: ...
    @property
    def cg_to_front_axle_m(self) -> float: ...
    @property
    def cg_to_rear_axle_m(self) -> float: ...
    @property
    def top_speed_mps(self) -> float: ...


def cornering_stiffness_n_per_rad(params: CarTyres) -> tuple[float, float]:
    """(front, rear) axle cornering stiffness [N/rad]: sideways-curve slope at 0 times load.

    The first curve piece is ye * (2t - t^2), t = slip / xe, so its slope at 0 is 2 ye / xe.
    """
    t = params.tyre
    slope = 2.0 * t.mu_peak / t.sideways_extremum_slip
    fzf, fzr = params.axle_loads_n
    return slope * fzf * t.front_sideways_stiffness, slope * fzr * t.rear_sideways_stiffness


def understeer_gradient_rad_s2_per_m(params: CarTyres) -> float:
    """Linear-bicycle understeer gradient K = m/L (l_r/C_f - l_f/C_r) [rad s^2/m].

    Steady yaw rate at small steer: r = v delta / (L + K v^2).
    """
    cf, cr = cornering_stiffness_n_per_rad(params)
    return (
        params.mass_kg
        / params.wheelbase_m
        * (params.cg_to_rear_axle_m / cf - params.cg_to_front_axle_m / cr)
    )


def max_lateral_accel_mps2(params: CarTyres) -> float:
    """Steady-state lateral acceleration limit [m/s^2]: mu_peak g times the weaker stiffness.

    With the default stiffnesses (front 1.0, rear 1.1) this is mu_peak * g.
    """
    t = params.tyre
    return t.mu_peak * G_MPS2 * min(t.front_sideways_stiffness, t.rear_sideways_stiffness)


def max_corner_speed_mps(params: CarTyres, radius_m: float) -> float:
    """Highest steady speed [m/s] on a circle of `radius_m` [m]: sqrt(a_max R), capped at top.

    `radius_m` may be ``math.inf`` (a straight): the result is the top speed.
    """
    if radius_m != math.inf:
        require_range("max_corner_speed_mps", "radius_m", radius_m, gt=0.0)
    return min(math.sqrt(max_lateral_accel_mps2(params) * radius_m), params.top_speed_mps)


def slip_curve(
    slip: float | npt.ArrayLike,
    extremum_slip: float,
    extremum_value: float,
    asymptote_slip: float,
    asymptote_value: float,
) -> float | np.ndarray:
    """Friction (in the values' unit) at `slip`, shaped like Unity's WheelFrictionCurve.

    Rises from 0 to `extremum_value` at `extremum_slip` (zero slope there), falls smoothly to
    `asymptote_value` at `asymptote_slip` (zero slope), flat beyond; odd in `slip`.
    A scalar gives a float; an array gives an array of its shape.
    """
    o = "slip_curve"
    require_range(o, "extremum_slip", extremum_slip, gt=0.0)
    require_range(o, "asymptote_slip", asymptote_slip, gt=extremum_slip)
    require_range(o, "extremum_value", extremum_value, ge=0.0)
    require_range(o, "asymptote_value", asymptote_value, ge=0.0)
    arr = np.asarray(slip, dtype=np.float64)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{o}.slip: must be finite")
    out = slip_curve_array(
        np.ascontiguousarray(arr).reshape(-1),
        float(extremum_slip),
        float(extremum_value),
        float(asymptote_slip),
        float(asymptote_value),
    )
    return float(out[0]) if arr.ndim == 0 else out.reshape(arr.shape)


def axle_forces(
    fx_demand_n: float,
    fy_pure_n: float,
    fz_n: float,
    tyre: TyreParams,
    sideways_stiffness: float = 1.0,
    locked_mu: float | None = None,
) -> tuple[float, float]:
    """Delivered wheel-frame (Fx, Fy) [N] of one axle with normal load `fz_n` [N].

    `fx_demand_n`: drive (+) or brake (-) demand; `fy_pure_n`: the sideways curve's force at
    the current slip. `locked_mu` defaults to ``tyre.locked_wheel_mu``.
    """
    require_range("axle_forces", "fz_n", fz_n, gt=0.0)
    mu_lk = tyre.locked_wheel_mu if locked_mu is None else locked_mu
    k, mu = sideways_stiffness, tyre.mu_peak
    fx, fy = axle_forces_kernel(
        float(fx_demand_n),
        float(fy_pure_n),
        1.0 / (mu * fz_n),
        1.0 / (k * mu * fz_n),
        mu_lk * fz_n,
        k * tyre.mu_slide * fz_n,
        1.0 / tyre.slide_onset_excess,
    )
    return float(fx), float(fy)
