"""Vehicle state in SI: the (N, 7) float64 columns, start states, speed, the one angle wrap.

Columns ``X, Y, YAW, VX, VY, YAW_RATE, STEER`` (docs/design.md): x, y [m], yaw [rad],
body-frame longitudinal / lateral velocity [m/s], yaw rate [rad/s], road-wheel steering
angle [rad]. Headings are wrapped to (-pi, pi] here only: `wrap_angle` (numba; vehicle states) and
`wrap_angle_rad` (scalars and arrays; headings converted from SUMO and the track). Numba caches
`cosim.vehicle.kernels` by that file only: after editing the columns or `wrap_angle` here,
touch kernels.py (or clear its __pycache__) so the step kernel is compiled again.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

X, Y, YAW, VX, VY, YAW_RATE, STEER = range(7)
"""Column indices of the (N, 7) float64 vehicle state."""
STATE_DIM = 7
_TWO_PI = 2.0 * math.pi
_SCALAR = (int, float, np.integer, np.floating)


@numba.njit(cache=True, error_model="numpy")
def wrap_angle(a: float) -> float:
    """Angle [rad] wrapped to (-pi, pi]; an angle already inside is returned as it is (the
    dynamics kernel and `make_state`: a heading that does not cross pi keeps every bit)."""
    if -math.pi < a <= math.pi:
        return a
    w = (a + math.pi) % _TWO_PI  # in [0, 2 pi)
    if w == 0.0:
        w = _TWO_PI
    return w - math.pi


@numba.njit(cache=True, error_model="numpy")
def _wrap_array(a: np.ndarray) -> np.ndarray:
    out = np.empty_like(a)
    for i in range(a.size):
        out[i] = wrap_angle(a[i])
    return out


def wrap_angle_rad(angle_rad: npt.ArrayLike) -> float | FloatArray:
    """Wrap an angle [rad] to (-pi, pi] as pi - ((pi - a) mod 2 pi), for every input (the
    SUMO heading conversion and the track's lane headings; pi maps to pi, -pi to pi).

    A float for a Python/numpy scalar, a float64 array otherwise. Unlike `wrap_angle` it
    re-rounds angles already inside the range (kept so that converted headings stay
    bit-identical to what they were)."""
    if isinstance(angle_rad, _SCALAR):
        w = math.pi - (math.pi - float(angle_rad)) % _TWO_PI
        return w + _TWO_PI if w <= -math.pi else w  # % can round up to exactly 2 pi
    arr = np.asarray(angle_rad, dtype=np.float64)
    wa = np.pi - np.mod(np.pi - arr, _TWO_PI)
    wa = np.where(wa <= -np.pi, wa + _TWO_PI, wa)
    return float(wa) if wa.ndim == 0 else wa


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
    state[:, YAW] = _wrap_array(np.ascontiguousarray(yaw))
    return state


def speed_mps(state: np.ndarray) -> np.ndarray:
    """Speed over ground [m/s] of each row of an (N, 7) state: hypot(VX, VY)."""
    return np.hypot(state[:, VX], state[:, VY])
