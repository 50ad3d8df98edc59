"""Polyline helpers in the world frame [m]: arc length, resampling, offsetting, curvature,
and projection of points to track-relative (s, d) coordinates and back.

A polyline is a float64 array of shape (P, 2). Lateral offsets ``d`` are positive to the left
of the driving direction. Projection uses a continuous frame: on each segment the normal turns
linearly from one vertex normal (bisector of the two segments) to the next, so (s, d) are
continuous across vertices, exactly radial on a sampled arc, and ``point_at`` is its exact
inverse (on straight parts this is the ordinary orthogonal projection).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = [
    "arc_length",
    "curvature",
    "dedupe",
    "headings",
    "normals",
    "offset_polyline",
    "point_at",
    "polyline_to_segments",
    "project_points",
    "project_sequence",
    "resample",
]


def _check_poly(poly: np.ndarray, name: str = "poly", min_points: int = 2) -> np.ndarray:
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
    arr = _check_poly(poly, min_points=1)
    keep = [0]
    for i in range(1, arr.shape[0]):
        if math.dist(arr[i], arr[keep[-1]]) > tol_m:
            keep.append(i)
    if len(keep) > 1 and keep[-1] != arr.shape[0] - 1:
        keep[-1] = arr.shape[0] - 1  # keep the true end point
    return arr[keep]


def arc_length(poly: np.ndarray) -> np.ndarray:
    """Cumulative arc length [m] at each vertex, shape (P,), starting at 0."""
    arr = _check_poly(poly, min_points=1)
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
    t = _unit_tangents(_check_poly(poly))
    yaw = np.arctan2(t[:, 1], t[:, 0])
    return np.where(yaw <= -np.pi, yaw + 2 * np.pi, yaw)


def normals(poly: np.ndarray) -> np.ndarray:
    """Unit left normal at each vertex, (P, 2): the tangent turned +90 degrees."""
    t = _unit_tangents(_check_poly(poly))
    return np.column_stack([-t[:, 1], t[:, 0]])


def offset_polyline(poly: np.ndarray, d_left_m: float | np.ndarray) -> np.ndarray:
    """Shift each vertex by d_left_m [m] (scalar or (P,)) along its left normal."""
    arr = _check_poly(poly)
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
    arr = _check_poly(poly)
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
    arr = _check_poly(poly)
    return np.ascontiguousarray(np.hstack([arr[:-1], arr[1:]]))


# ---------------------------------------------------------------- projection (numba)


@numba.njit(cache=True, inline="always")
def _cross(ax: float, ay: float, bx: float, by: float) -> float:
    """z of the 2-D cross product a x b."""
    return ax * by - ay * bx


@numba.njit(cache=True)
def _max_seg(ref_s: np.ndarray) -> float:
    """Longest segment [m] of a polyline, from its cumulative arc length."""
    out = 0.0
    for k in range(ref_s.shape[0] - 1):
        out = max(out, ref_s[k + 1] - ref_s[k])
    return out


@numba.njit(cache=True)
def _project_one(
    ref: np.ndarray,
    nrm: np.ndarray,
    ref_s: np.ndarray,
    px: float,
    py: float,
    lo: int,
    hi: int,
    first: int,
    lmax: float,
) -> tuple[float, float, int]:
    """(s, d, segment) of point (px, py); nearest segment searched in [lo, hi], ``first`` first.

    lmax is the longest segment length [m] of ref (used to prune far segments).
    """
    n_seg = ref.shape[0] - 1
    best = np.inf
    j = lo
    thr = np.inf  # |p - a_k| - lmax bounds the distance to segment k from below: prune
    for kk in range(lo - 1, hi + 1):
        k = first if kk < lo else kk
        ax, ay = ref[k, 0], ref[k, 1]
        vx, vy = px - ax, py - ay
        if vx * vx + vy * vy > thr:
            continue
        dx, dy = ref[k + 1, 0] - ax, ref[k + 1, 1] - ay
        l2 = dx * dx + dy * dy
        t = 0.0
        if l2 > 0.0:
            t = (vx * dx + vy * dy) / l2
            t = min(max(t, 0.0), 1.0)
        ex, ey = t * dx - vx, t * dy - vy
        dist2 = ex * ex + ey * ey
        if dist2 < best:
            best = dist2
            j = k
            r = math.sqrt(best) + lmax
            thr = r * r
    # refine on the continuous frame, moving to a neighbour when the point is in its fan
    step_prev = 0
    t = 0.0
    for _ in range(8):
        ax, ay = ref[j, 0], ref[j, 1]
        dx, dy = ref[j + 1, 0] - ax, ref[j + 1, 1] - ay
        qx, qy = px - ax, py - ay
        n0x, n0y = nrm[j, 0], nrm[j, 1]
        mx, my = nrm[j + 1, 0] - n0x, nrm[j + 1, 1] - n0y
        a = -_cross(dx, dy, mx, my)
        b = _cross(qx, qy, mx, my) - _cross(dx, dy, n0x, n0y)
        c = _cross(qx, qy, n0x, n0y)
        if abs(a) <= 1e-12 * abs(b) or a == 0.0:
            t = -c / b if b != 0.0 else 0.0
        else:
            disc = max(b * b - 4.0 * a * c, 0.0)
            qq = -0.5 * (b + math.copysign(math.sqrt(disc), b))
            r1 = qq / a
            r2 = c / qq if qq != 0.0 else r1
            t = r1 if abs(r1 - 0.5) < abs(r2 - 0.5) else r2
        if t < 0.0 and j > 0 and step_prev != 1:
            j -= 1
            step_prev = -1
        elif t > 1.0 and j < n_seg - 1 and step_prev != -1:
            j += 1
            step_prev = 1
        else:
            break
    if t < 0.0 and j > 0:
        t = 0.0
    if t > 1.0 and j < n_seg - 1:
        t = 1.0
    ax, ay = ref[j, 0], ref[j, 1]
    dx, dy = ref[j + 1, 0] - ax, ref[j + 1, 1] - ay
    tc = min(max(t, 0.0), 1.0)  # beyond the ends the end normal stays fixed
    nx = nrm[j, 0] + tc * (nrm[j + 1, 0] - nrm[j, 0])
    ny = nrm[j, 1] + tc * (nrm[j + 1, 1] - nrm[j, 1])
    nn = math.sqrt(nx * nx + ny * ny)
    if nn > 0.0:
        nx, ny = nx / nn, ny / nn
    if (t < 0.0 or t > 1.0) and dx * dx + dy * dy > 0.0:  # extrapolate orthogonally
        t = ((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy)
    d = (px - ax - t * dx) * nx + (py - ay - t * dy) * ny
    s = ref_s[j] + t * (ref_s[j + 1] - ref_s[j])
    return s, d, j


@numba.njit(cache=True)
def _project_kernel(
    ref: np.ndarray,
    nrm: np.ndarray,
    ref_s: np.ndarray,
    pts: np.ndarray,
    hint: np.ndarray,
    window: int,
    out_s: np.ndarray,
    out_d: np.ndarray,
    out_i: np.ndarray,
) -> None:
    """Project each point; local search around hint[k] when hint is non-empty."""
    n_seg = ref.shape[0] - 1
    use_hint = hint.shape[0] > 0
    lmax = _max_seg(ref_s)
    for k in range(pts.shape[0]):
        lo, hi, h = 0, n_seg - 1, 0
        if use_hint:
            h = min(max(hint[k], 0), n_seg - 1)
            lo = max(h - window, 0)
            hi = min(h + window, n_seg - 1)
        s, d, j = _project_one(ref, nrm, ref_s, pts[k, 0], pts[k, 1], lo, hi, h, lmax)
        out_s[k] = s
        out_d[k] = d
        out_i[k] = j


@numba.njit(cache=True)
def _project_seq_kernel(
    ref: np.ndarray,
    nrm: np.ndarray,
    ref_s: np.ndarray,
    pts: np.ndarray,
    window: int,
    out_s: np.ndarray,
    out_d: np.ndarray,
    out_i: np.ndarray,
) -> None:
    """Project a point chain in order, each searched around the previous result."""
    n_seg = ref.shape[0] - 1
    lo, hi, j = 0, n_seg - 1, 0
    lmax = _max_seg(ref_s)
    for k in range(pts.shape[0]):
        s, d, j = _project_one(ref, nrm, ref_s, pts[k, 0], pts[k, 1], lo, hi, j, lmax)
        out_s[k] = s
        out_d[k] = d
        out_i[k] = j
        lo = max(j - window, 0)
        hi = min(j + window, n_seg - 1)


def _is_f64(a: object, shape: tuple[int, ...]) -> bool:
    return (
        isinstance(a, np.ndarray)
        and a.dtype == np.float64
        and a.flags.c_contiguous
        and a.shape == shape
    )


def _check_ref(
    ref: np.ndarray, ref_s: np.ndarray, nrm: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reference arrays ready for the kernels; cheap when given as float64 C arrays + normals."""
    if (
        nrm is not None
        and isinstance(ref, np.ndarray)
        and ref.ndim == 2
        and ref.shape[0] >= 2
        and ref.shape[1] == 2
        and _is_f64(ref, ref.shape)
        and _is_f64(ref_s, (ref.shape[0],))
        and _is_f64(nrm, ref.shape)
    ):
        return ref, ref_s, nrm
    ref = _check_poly(ref, "ref")
    ref_s = np.ascontiguousarray(ref_s, dtype=np.float64)
    if ref_s.shape != (ref.shape[0],):
        raise ValueError(f"ref_s must have shape ({ref.shape[0]},), got {ref_s.shape}")
    if nrm is None:
        nrm = normals(ref)
    else:
        nrm = np.ascontiguousarray(nrm, dtype=np.float64)
        if nrm.shape != ref.shape:
            raise ValueError(f"normals must have shape {ref.shape}, got {nrm.shape}")
    return ref, ref_s, nrm


def project_points(
    ref: np.ndarray,
    ref_s: np.ndarray,
    points: np.ndarray,
    hint: np.ndarray | None = None,
    window: int = 50,
    *,
    normals: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Project points (N, 2) onto polyline ref: arc length s [m], offset d [m, + left], segment.

    ref_s is ref's cumulative arc length. With hint (N,) segment indices only segments within
    ``window`` of each hint are searched (fast local search), else all. Beyond the ends s
    extrapolates (< 0 or > ref_s[-1]). Pass precomputed ``normals`` (``normals(ref)``) for speed.
    """
    ref, ref_s, nrm = _check_ref(ref, ref_s, normals)
    pts = np.ascontiguousarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"points must have shape (N, 2), got {pts.shape}")
    n = pts.shape[0]
    if hint is None:
        h = np.empty(0, dtype=np.int64)
    else:
        h = np.ascontiguousarray(hint, dtype=np.int64)
        if h.shape != (n,):
            raise ValueError(f"hint must have shape ({n},), got {h.shape}")
    if window < 0:
        raise ValueError(f"window must be >= 0, got {window}")
    out_s = np.empty(n)
    out_d = np.empty(n)
    out_i = np.empty(n, dtype=np.int64)
    _project_kernel(ref, nrm, ref_s, pts, h, int(window), out_s, out_d, out_i)
    return out_s, out_d, out_i


def project_into(
    ref: np.ndarray,
    normals: np.ndarray,
    ref_s: np.ndarray,
    points: np.ndarray,
    hint: np.ndarray,
    window: int,
    out_s: np.ndarray,
    out_d: np.ndarray,
    out_i: np.ndarray,
) -> None:
    """`project_points` for the per-step hot loop: no checks (the caller owns C-contiguous
    float64 / int64 buffers of matching shapes); `hint` is updated through `out_i`."""
    _project_kernel(ref, normals, ref_s, points, hint, window, out_s, out_d, out_i)


def project_sequence(
    ref: np.ndarray,
    ref_s: np.ndarray,
    points: np.ndarray,
    window: int = 50,
    *,
    normals: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Project an ordered, densely sampled point chain: each point searched near the last.

    Same outputs as project_points; the first point is searched globally. Consecutive points
    must be less than ``window`` segments of ref apart.
    """
    ref, ref_s, nrm = _check_ref(ref, ref_s, normals)
    pts = _check_poly(points, "points", min_points=1)
    n = pts.shape[0]
    out_s, out_d = np.empty(n), np.empty(n)
    out_i = np.empty(n, dtype=np.int64)
    _project_seq_kernel(ref, nrm, ref_s, pts, int(window), out_s, out_d, out_i)
    return out_s, out_d, out_i


def point_at(
    ref: np.ndarray,
    ref_s: np.ndarray,
    s_m: float | np.ndarray,
    d_m: float | np.ndarray,
    *,
    normals: np.ndarray | None = None,
) -> np.ndarray:
    """World points (N, 2) [m] at arc length s_m and left offset d_m: project_points' inverse."""
    ref, ref_s, nrm = _check_ref(ref, ref_s, normals)
    s, d = np.broadcast_arrays(
        np.atleast_1d(np.asarray(s_m, dtype=np.float64)),
        np.atleast_1d(np.asarray(d_m, dtype=np.float64)),
    )
    n_seg = ref.shape[0] - 1
    j = np.clip(np.searchsorted(ref_s, s, side="right") - 1, 0, n_seg - 1)
    seg_len = ref_s[j + 1] - ref_s[j]
    t = np.divide(s - ref_s[j], seg_len, out=np.zeros_like(s), where=seg_len > 0)
    tc = np.clip(t, 0.0, 1.0)[:, None]
    base = ref[j] + t[:, None] * (ref[j + 1] - ref[j])
    nv = nrm[j] + tc * (nrm[j + 1] - nrm[j])
    nv /= np.hypot(nv[:, 0], nv[:, 1])[:, None]
    return base + d[:, None] * nv
