"""Polyline helpers in the world frame [m]: arc length, resampling, offsetting, curvature.

A polyline is a float64 array of shape (P, 2). Lateral offsets ``d`` are positive to the left
of the driving direction. Projection to track-relative (s, d) and back is in
`cosim.scene.projection`.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "arc_length",
    "check_poly",
    "curvature",
    "dedupe",
    "headings",
    "normals",
    "offset_polyline",
    "polyline_to_segments",
    "resample",
]


def check_poly(poly: np.ndarray, name: str = "poly", min_points: int = 2) -> np.ndarray:
    """Return poly as a C-contiguous float64 (P, 2) array; raise ValueError if malformed."""
    arr = np.ascontiguousarray(poly, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name} must have shape (P, 2), got {arr.shape}")
    if arr.shape[0] < min_points:
        raise ValueError(f"{name} needs at least {min_points} points, got {arr.shape[0]}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} contains NaN or inf")
    return arr


def dedupe(poly: np.ndarray, tol_m: float = 1e-6) -> np.ndarray:
    """Drop points closer than tol_m [m] to the previous kept point (the last point is kept)."""
    arr = check_poly(poly, min_points=1)
    keep = [0]
    for i in range(1, arr.shape[0]):
        if math.dist(arr[i], arr[keep[-1]]) > tol_m:
            keep.append(i)
    if len(keep) > 1 and keep[-1] != arr.shape[0] - 1:
        keep[-1] = arr.shape[0] - 1  # keep the true end point
    return arr[keep]


def arc_length(poly: np.ndarray) -> np.ndarray:
    """Cumulative arc length [m] at each vertex, shape (P,), starting at 0."""
    arr = check_poly(poly, min_points=1)
    seg = np.hypot(*np.diff(arr, axis=0).T)
    return np.concatenate([[0.0], np.cumsum(seg)])


def resample(poly: np.ndarray, step_m: float) -> np.ndarray:
    """Points evenly spaced by arc length, spacing <= step_m [m], both end points kept."""
    if not step_m > 0:
        raise ValueError(f"step_m must be > 0, got {step_m}")
    arr = dedupe(poly)
    if arr.shape[0] < 2:
        raise ValueError("poly has zero length")
    s = arc_length(arr)
    n = max(1, math.ceil(s[-1] / step_m - 1e-9))
    grid = np.linspace(0.0, s[-1], n + 1)
    return np.column_stack([np.interp(grid, s, arr[:, 0]), np.interp(grid, s, arr[:, 1])])


def _unit_tangents(arr: np.ndarray) -> np.ndarray:
    """Unit tangent at each vertex: bisector of the adjacent unit segment directions."""
    seg = np.diff(arr, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    u = np.divide(seg, length[:, None], out=np.zeros_like(seg), where=length[:, None] > 0)
    t = np.empty_like(arr)
    t[0] = u[0]
    t[-1] = u[-1]
    t[1:-1] = u[:-1] + u[1:]
    norm = np.hypot(t[:, 0], t[:, 1])
    bad = norm < 1e-9
    if bad.any():  # a reversal or a zero-length segment: fall back to a neighbouring segment
        idx = np.flatnonzero(bad)
        t[idx] = u[np.minimum(idx, u.shape[0] - 1)]
        norm = np.hypot(t[:, 0], t[:, 1])
    return t / np.where(norm > 0, norm, 1.0)[:, None]


def headings(poly: np.ndarray) -> np.ndarray:
    """Yaw [rad] of the tangent at each vertex, (P,), counter-clockwise from +x, in (-pi, pi]."""
    t = _unit_tangents(check_poly(poly))
    yaw = np.arctan2(t[:, 1], t[:, 0])
    return np.where(yaw <= -np.pi, yaw + 2 * np.pi, yaw)


def normals(poly: np.ndarray) -> np.ndarray:
    """Unit left normal at each vertex, (P, 2): the tangent turned +90 degrees."""
    t = _unit_tangents(check_poly(poly))
    return np.column_stack([-t[:, 1], t[:, 0]])


def offset_polyline(poly: np.ndarray, d_left_m: float | np.ndarray) -> np.ndarray:
    """Shift each vertex by d_left_m [m] (scalar or (P,)) along its left normal."""
    arr = check_poly(poly)
    d = np.asarray(d_left_m, dtype=np.float64)
    if d.ndim not in (0, 1) or (d.ndim == 1 and d.shape[0] != arr.shape[0]):
        raise ValueError(f"d_left_m must be a scalar or shape ({arr.shape[0]},), got {d.shape}")
    d = np.broadcast_to(d, (arr.shape[0],))
    return arr + d[:, None] * normals(arr)


def curvature(poly: np.ndarray, span: int = 1) -> np.ndarray:
    """Signed curvature [1/m] at each vertex, (P,), positive for a left turn.

    Menger curvature of the points ``span`` vertices before and after (the turning rate over
    the stencil: larger span = smoother); exact for any points on a circle. End vertices copy
    the nearest interior value; a polyline of fewer than 3 points has zero curvature.
    """
    arr = check_poly(poly)
    if span < 1:
        raise ValueError(f"span must be >= 1, got {span}")
    n = arr.shape[0]
    out = np.zeros(n)
    span = min(span, (n - 1) // 2)
    if span < 1:
        return out
    a, b, c = arr[: n - 2 * span], arr[span : n - span], arr[2 * span :]
    ab, bc, ac = b - a, c - b, c - a
    cross = ab[:, 0] * bc[:, 1] - ab[:, 1] * bc[:, 0]
    denom = np.hypot(*ab.T) * np.hypot(*bc.T) * np.hypot(*ac.T)
    out[span : n - span] = np.divide(2.0 * cross, denom, out=np.zeros_like(cross), where=denom > 0)
    out[:span] = out[span]
    out[n - span :] = out[n - span - 1]
    return out


def polyline_to_segments(poly: np.ndarray) -> np.ndarray:
    """Segments (S, 4) = x0, y0, x1, y1 [m] between consecutive vertices, S = P - 1."""
    arr = check_poly(poly)
    return np.ascontiguousarray(np.hstack([arr[:-1], arr[1:]]))


# ---------------------------------------------------------------- projection (numba)
