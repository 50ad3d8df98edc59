"""Heading and reference-point conversions between coopdrive and SUMO, the one place.

Ours: yaw [rad] counter-clockwise from +x (east), wrapped to (-pi, pi]; a vehicle's
position is the centre of its body rectangle. SUMO's: angle [deg] clockwise from north
in [0, 360); a vehicle's position is its front-bumper centre. Every function accepts
Python/numpy scalars (and returns Python floats, through `math`, ~1 us) or numpy arrays
(and returns float64 arrays).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from cosim.vehicle.state import wrap_angle_rad

FloatArray = NDArray[np.float64]
_SCALAR = (int, float, np.integer, np.floating)
_TWO_PI = 2.0 * math.pi


def _bad_length(length_m: object) -> ValueError:
    return ValueError(f"length_m must be finite and >= 0 [m], got {length_m!r}")


def _half_lengths(length_m: ArrayLike) -> FloatArray:
    half = 0.5 * np.asarray(length_m, dtype=np.float64)
    if not (half >= 0.0).all() or not np.isfinite(half).all():
        raise _bad_length(length_m)
    return half


def _nav_deg(yaw_rad: float) -> float:
    nav = (90.0 - math.degrees(yaw_rad)) % 360.0
    return 0.0 if nav >= 360.0 else nav  # % can round up to exactly 360


def yaw_to_sumo_angle_deg(yaw_rad: ArrayLike) -> float | FloatArray:
    """Our yaw [rad, CCW from east] -> SUMO angle [deg, CW from north] in [0, 360)."""
    if isinstance(yaw_rad, _SCALAR):
        return _nav_deg(float(yaw_rad))
    arr = np.asarray(yaw_rad, dtype=np.float64)
    nav = np.mod(90.0 - np.degrees(arr), 360.0)
    nav = np.where(nav >= 360.0, 0.0, nav)
    return float(nav) if nav.ndim == 0 else nav


def sumo_angle_deg_to_yaw(angle_deg: ArrayLike) -> float | FloatArray:
    """SUMO angle [deg, CW from north] -> our yaw [rad, CCW from east] in (-pi, pi]."""
    if isinstance(angle_deg, _SCALAR):
        return wrap_angle_rad(math.radians(90.0 - float(angle_deg)))
    return wrap_angle_rad(np.radians(90.0 - np.asarray(angle_deg, dtype=np.float64)))


def _along_yaw(
    x: ArrayLike, y: ArrayLike, yaw: ArrayLike, length_m: ArrayLike, sign: float
) -> tuple[float, float] | tuple[FloatArray, FloatArray]:
    """(x, y) moved half a vehicle length along yaw (sign +1) or against it (sign -1)."""
    if (
        isinstance(x, _SCALAR) and isinstance(y, _SCALAR)
        and isinstance(yaw, _SCALAR) and isinstance(length_m, _SCALAR)
    ):  # fmt: skip
        half = 0.5 * float(length_m)
        if not 0.0 <= half < math.inf:
            raise _bad_length(length_m)
        a = float(yaw)
        return float(x) + sign * (half * math.cos(a)), float(y) + sign * (half * math.sin(a))
    half = _half_lengths(length_m)
    yaw_a = np.asarray(yaw, dtype=np.float64)
    xs = np.asarray(x, dtype=np.float64) + sign * (half * np.cos(yaw_a))
    ys = np.asarray(y, dtype=np.float64) + sign * (half * np.sin(yaw_a))
    return xs, ys


def centre_to_front_bumper(
    x: ArrayLike, y: ArrayLike, yaw: ArrayLike, length_m: ArrayLike
) -> tuple[float, float] | tuple[FloatArray, FloatArray]:
    """Body-centre position [m] and yaw [rad] -> front-bumper centre [m] (SUMO's point)."""
    return _along_yaw(x, y, yaw, length_m, 1.0)


def front_bumper_to_centre(
    xf: ArrayLike, yf: ArrayLike, yaw: ArrayLike, length_m: ArrayLike
) -> tuple[float, float] | tuple[FloatArray, FloatArray]:
    """Front-bumper centre [m] (SUMO's point) and yaw [rad] -> body-centre position [m]."""
    return _along_yaw(xf, yf, yaw, length_m, -1.0)


def pose_to_sumo(
    x_m: float, y_m: float, yaw_rad: float, length_m: float
) -> tuple[float, float, float]:
    """One centre pose (Python floats, length >= 0 [m]) -> SUMO's front-bumper x, y [m] and
    angle [deg]: centre_to_front_bumper + yaw_to_sumo_angle_deg without their input checks,
    for the bridge's per-step loop."""
    half = 0.5 * length_m
    return x_m + half * math.cos(yaw_rad), y_m + half * math.sin(yaw_rad), _nav_deg(yaw_rad)


@numba.njit(cache=True)
def front_poses_into(
    state: np.ndarray,
    moved: np.ndarray,
    half_length_m: np.ndarray,
    offsets_m: np.ndarray,
    world_of: np.ndarray,
    out: np.ndarray,
) -> int:
    """`pose_to_sumo` of every `moved` row of a dynamics state (N, 7) into `out` (N, 3):
    front-bumper x, y [m] in SUMO's frame (local + `offsets_m[world_of[i]]`; `offsets_m`
    empty: no offset) and SUMO angle [deg]. The same float operations as `pose_to_sumo`
    (bit for bit), for the world step's fused front kernel; other rows are left as they are.
    Returns the first moved row whose pose is not finite, -1 if none.
    """
    bad = -1
    shift = offsets_m.shape[0] > 0
    for i in range(state.shape[0]):
        if not moved[i]:
            continue
        x, y, yaw = state[i, 0], state[i, 1], state[i, 2]
        if shift:
            x = x + offsets_m[world_of[i], 0]
            y = y + offsets_m[world_of[i], 1]
        half = half_length_m[i]
        nav = (90.0 - math.degrees(yaw)) % 360.0
        out[i, 0] = x + half * math.cos(yaw)
        out[i, 1] = y + half * math.sin(yaw)
        out[i, 2] = 0.0 if nav >= 360.0 else nav
        if bad < 0 and not (math.isfinite(x + y + yaw) and math.isfinite(out[i, 0] + out[i, 1])):
            bad = i
    return bad


@numba.njit(cache=True)
def _sumo_angles_to_yaw_into(angle_deg: np.ndarray, out: np.ndarray) -> None:
    """`sumo_angle_deg_to_yaw` of an array, the same float operations as its numpy path."""
    for i in range(angle_deg.shape[0]):
        a = np.pi - (np.pi - (90.0 - angle_deg[i]) * (np.pi / 180.0)) % _TWO_PI
        out[i] = a + _TWO_PI if a <= -np.pi else a


@numba.njit(cache=True)
def _centres_into(
    xy: np.ndarray, cos_yaw: np.ndarray, sin_yaw: np.ndarray, lw: np.ndarray,
    out_x: np.ndarray, out_y: np.ndarray, out_len: np.ndarray, out_wid: np.ndarray,
) -> bool:  # fmt: skip
    """`front_bumper_to_centre` of arrays given cos / sin of the yaws; False for a length
    that is negative or not finite (nothing useful written then)."""
    for i in range(xy.shape[0]):
        half = 0.5 * lw[i, 0]
        if not (half >= 0.0 and half < math.inf):
            return False
        out_x[i] = xy[i, 0] - half * cos_yaw[i]
        out_y[i] = xy[i, 1] - half * sin_yaw[i]
        out_len[i] = lw[i, 0]
        out_wid[i] = lw[i, 1]
    return True


def sumo_poses_to_centres(
    xy_front: FloatArray, angle_deg: FloatArray, length_width_m: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """SUMO's front-bumper positions (K, 2) [m], angles (K,) [deg] and sizes (K, 2) [m]
    -> centre x, y [m], yaw [rad], length, width [m] (K,) each: what
    `sumo_angle_deg_to_yaw` and `front_bumper_to_centre` give, bit for bit, in two numba
    passes around numpy's cos and sin (the bridge's per-step read of SUMO's cars)."""
    k = angle_deg.shape[0]
    yaw = np.empty(k)
    _sumo_angles_to_yaw_into(angle_deg, yaw)
    x, y, length, width = np.empty(k), np.empty(k), np.empty(k), np.empty(k)
    if not _centres_into(xy_front, np.cos(yaw), np.sin(yaw), length_width_m, x, y, length, width):
        raise _bad_length(length_width_m[:, 0])
    return x, y, yaw, length, width
