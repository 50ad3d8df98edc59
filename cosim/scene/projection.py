"""Track-relative coordinates on a reference polyline: points [m] to (s, d) [m] and back
(numba kernels; `s` = arc length, `d` = signed offset, positive to the left).

Projection uses a continuous frame: on each segment the normal turns linearly from one
vertex normal (bisector of the two segments) to the next, so (s, d) are continuous across
vertices, exactly radial on a sampled arc, and ``point_at`` is its exact inverse (on
straight parts this is the ordinary orthogonal projection).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from cosim.scene.polyline import check_poly, normals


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
def _nearest_segment(
    ref: np.ndarray, px: float, py: float, lo: int, hi: int, first: int, lmax: float
) -> int:
    """The segment of ref nearest to (px, py) among [lo, hi], ``first`` tried first."""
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
    return j


@numba.njit(cache=True)
def _frame_parameter(
    ref: np.ndarray, nrm: np.ndarray, px: float, py: float, j: int
) -> tuple[float, int]:
    """(t, segment): where on the continuous frame (px, py) lies, starting at segment j and
    moving to a neighbour when the point is in its fan; t clamped to [0, 1] but at the
    ends of ref."""
    n_seg = ref.shape[0] - 1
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
    return t, j


@numba.njit(cache=True)
def _frame_coordinates(
    ref: np.ndarray, nrm: np.ndarray, ref_s: np.ndarray, px: float, py: float, j: int, t: float
) -> tuple[float, float]:
    """(s, d) of (px, py) at parameter t of segment j (orthogonal beyond the ends)."""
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
    return ref_s[j] + t * (ref_s[j + 1] - ref_s[j]), d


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
    j = _nearest_segment(ref, px, py, lo, hi, first, lmax)
    t, j = _frame_parameter(ref, nrm, px, py, j)
    s, d = _frame_coordinates(ref, nrm, ref_s, px, py, j, t)
    return s, d, j


@numba.njit(cache=True)
def _project_kernel(
    ref: np.ndarray,
    nrm: np.ndarray,
    ref_s: np.ndarray,
    pts: np.ndarray,
    hint: np.ndarray,
    window: int,
    chain: bool,
    out_s: np.ndarray,
    out_d: np.ndarray,
    out_i: np.ndarray,
) -> None:
    """Project each point, searching the segments within ``window`` of its hint: hint[k]
    (all segments when hint is empty) or, with ``chain``, the previous point's result
    (all segments for the first point; hint is not read)."""
    n_seg = ref.shape[0] - 1
    local = hint.shape[0] > 0
    lmax = _max_seg(ref_s)
    j = 0
    for k in range(pts.shape[0]):
        lo, hi, h = 0, n_seg - 1, 0
        if chain:
            local = k > 0
        if local:
            h = min(max(j if chain else hint[k], 0), n_seg - 1)
            lo = max(h - window, 0)
            hi = min(h + window, n_seg - 1)
        s, d, j = _project_one(ref, nrm, ref_s, pts[k, 0], pts[k, 1], lo, hi, h, lmax)
        out_s[k] = s
        out_d[k] = d
        out_i[k] = j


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
    ref = check_poly(ref, "ref")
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


def _projected(
    refs: tuple[np.ndarray, np.ndarray, np.ndarray],
    pts: np.ndarray,
    hint: np.ndarray,
    window: int,
    chain: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`_project_kernel` on the arrays `_check_ref` returns, into new (s, d, segment) arrays."""
    ref, ref_s, nrm = refs
    n = pts.shape[0]
    out_s, out_d, out_i = np.empty(n), np.empty(n), np.empty(n, dtype=np.int64)
    _project_kernel(ref, nrm, ref_s, pts, hint, int(window), chain, out_s, out_d, out_i)
    return out_s, out_d, out_i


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
    refs = _check_ref(ref, ref_s, normals)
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
    return _projected(refs, pts, h, window, False)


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
    _project_kernel(ref, normals, ref_s, points, hint, window, False, out_s, out_d, out_i)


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
    refs = _check_ref(ref, ref_s, normals)
    pts = check_poly(points, "points", min_points=1)
    return _projected(refs, pts, np.empty(0, dtype=np.int64), window, True)


def point_at_scalar(
    ref: np.ndarray, ref_s: np.ndarray, nrm: np.ndarray, s_m: float, d_m: float
) -> tuple[float, float]:
    """`point_at` of one (s_m, d_m) on checked float64 arrays (ref, ref_s, normals): the same
    operations in the same order on floats, so the same bits, without the arrays' overhead
    (drivers ask for one point per step)."""
    n_seg = ref.shape[0] - 1
    j = int(np.searchsorted(ref_s, s_m, side="right")) - 1
    j = 0 if j < 0 else (n_seg - 1 if j > n_seg - 1 else j)
    s0, s1 = float(ref_s[j]), float(ref_s[j + 1])
    seg_len = s1 - s0
    t = (s_m - s0) / seg_len if seg_len > 0 else 0.0
    tc = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
    x0, y0 = float(ref[j, 0]), float(ref[j, 1])
    bx = x0 + t * (float(ref[j + 1, 0]) - x0)
    by = y0 + t * (float(ref[j + 1, 1]) - y0)
    n0x, n0y = float(nrm[j, 0]), float(nrm[j, 1])
    nx = n0x + tc * (float(nrm[j + 1, 0]) - n0x)
    ny = n0y + tc * (float(nrm[j + 1, 1]) - n0y)
    norm = float(np.hypot(nx, ny))  # numpy's hypot, as the array path (math.hypot may differ)
    nx, ny = nx / norm, ny / norm
    return bx + d_m * nx, by + d_m * ny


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
