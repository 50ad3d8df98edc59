"""Road lines that hold on real networks: mitered offsets of SUMO lane shapes (borders), a
smooth frame for track coordinates, and a drivable line per lane.

SUMO's lanes meet at polyline vertices of 20-40 deg (OSM imports) and at junction lanes.
Offsetting such a line along vertex normals, or using it directly as the (s, d) frame, pinches
the road at the inside of every corner. Here:

- `offset_mitered` shifts a polyline sideways the way SUMO builds its lanes (each segment
  moved parallel, consecutive ones joined at their intersection), dropping the loops an
  inside offset makes where the line turns tighter than the offset;
- `smooth_frame` rounds a line until its normals turn no faster than 1 / r_min_m, so that
  every point within r_min_m of it has one (s, d) and (s, d) -> (x, y) is one-to-one there;
- `fillet_within` rounds each vertex of a lane centre line with the widest arc that stays
  in a corridor around it: the line the scripted driver follows and plans speed on.
"""

from __future__ import annotations

import itertools
import math

import numba
import numpy as np

from cosim.scene import polyline as geo

SHARP_TURN_DEG = 10.0  # a vertex turning more than this is a corner, however long its segments
JOG_TOL_M = 0.15  # gentle vertices this close to their neighbours' chord are driven straight
MITER_LIMIT = 4.0  # a join longer than this times the offset becomes a bevel (two points)


def _miter_points(p: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Offset points of polyline p (P, 2) by per-segment offsets d (P-1,) [m, + left], and the
    offset each point came from (for the loop test)."""
    seg = np.diff(p, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    u = seg / length[:, None]
    n = np.column_stack([-u[:, 1], u[:, 0]])
    pts = [p[0] + d[0] * n[0]]
    offs = [d[0]]
    for i in range(1, len(p) - 1):
        a0, a1 = p[i] + d[i - 1] * n[i - 1], p[i] + d[i] * n[i]
        cross = u[i - 1, 0] * u[i, 1] - u[i - 1, 1] * u[i, 0]
        if abs(cross) < 1e-9:  # straight on (or a reversal): no intersection to take
            pts.append(a1 if u[i - 1] @ u[i] > 0 else a0)
            offs.append(d[i])
            continue
        # a0 + t u0 = a1 + r u1
        diff = a1 - a0
        t = (diff[0] * u[i, 1] - diff[1] * u[i, 0]) / cross
        q = a0 + t * u[i - 1]
        lim = MITER_LIMIT * max(abs(d[i - 1]), abs(d[i]))
        if math.dist(q, p[i]) > lim:  # too sharp: bevel
            pts += [a0, a1]
            offs += [d[i - 1], d[i]]
        else:
            pts.append(q)
            offs.append(min(d[i - 1], d[i], key=abs))
    pts.append(p[-1] + d[-1] * n[-1])
    offs.append(d[-1])
    return np.asarray(pts), np.asarray(offs)


@numba.njit(cache=True)
def _too_close(
    pts: np.ndarray, offs: np.ndarray, src: np.ndarray, window: int, tol_m: float
) -> np.ndarray:
    """Points closer to the source polyline than their own offset (minus tol_m): the loops of
    an inside offset. Only source segments within `window` of the point's index are tested."""
    n_src = src.shape[0] - 1
    out = np.zeros(pts.shape[0], dtype=np.bool_)
    scale = n_src / max(pts.shape[0] - 1, 1)
    for k in range(pts.shape[0]):
        c = int(k * scale)
        lim = abs(offs[k]) - tol_m
        if lim <= 0.0:
            continue
        lim2 = lim * lim
        for j in range(max(c - window, 0), min(c + window, n_src - 1) + 1):
            ax, ay = src[j, 0], src[j, 1]
            dx, dy = src[j + 1, 0] - ax, src[j + 1, 1] - ay
            vx, vy = pts[k, 0] - ax, pts[k, 1] - ay
            l2 = dx * dx + dy * dy
            t = 0.0
            if l2 > 0.0:
                t = min(max((vx * dx + vy * dy) / l2, 0.0), 1.0)
            ex, ey = vx - t * dx, vy - t * dy
            if ex * ex + ey * ey < lim2:
                out[k] = True
                break
    return out


def offset_mitered(poly: np.ndarray, d_left_m: float | np.ndarray) -> np.ndarray:
    """poly (P, 2) moved d_left_m [m] to its left (scalar or per segment (P-1,)), segments
    kept parallel and joined at their intersections (bevelled past MITER_LIMIT), with the
    points that an inside offset folds back over removed."""
    p = geo.dedupe(poly, 1e-4)
    if p.shape[0] < 2:
        raise ValueError("poly has zero length")
    d = np.broadcast_to(np.asarray(d_left_m, dtype=np.float64), (p.shape[0] - 1,)).copy()
    if not np.any(d):
        return p
    pts, offs = _miter_points(p, d)
    # a fold needs the line to turn tighter than |d|: look that far along the source
    seg_min = max(float(np.min(np.hypot(*np.diff(p, axis=0).T))), 1e-3)
    window = int(min(p.shape[0], 4.0 * float(np.max(np.abs(d))) / seg_min + 8))
    bad = _too_close(pts, offs, p, window, 0.02 * float(np.max(np.abs(d))) + 1e-3)
    bad[0] = bad[-1] = False
    return geo.dedupe(pts[~bad], 1e-4)


def turn_rate(p: np.ndarray) -> np.ndarray:
    """|turning angle| per metre [1/m] at each interior vertex of p (P, 2), (P-2,)."""
    seg = np.diff(p, axis=0)
    ang = np.arctan2(seg[:, 1], seg[:, 0])
    turn = np.abs(np.angle(np.exp(1j * np.diff(ang))))
    length = np.hypot(seg[:, 0], seg[:, 1])
    return turn / np.maximum(0.5 * (length[:-1] + length[1:]), 1e-9)


def smooth_frame(
    poly: np.ndarray, step_m: float, r_min_m: float, max_iter: int = 4000
) -> np.ndarray:
    """poly resampled at <= step_m, rounded where it turns tighter than r_min_m [m].

    Only the vertices that turn too fast (and two either side) move, each towards the mean
    of its neighbours; the rest of the line is left exactly as it was. End points stay.
    """
    p = geo.resample(poly, step_m)
    limit = 1.0 / r_min_m
    for it in range(max_iter):
        bad = np.flatnonzero(turn_rate(p) > limit * 1.001) + 1
        if bad.size == 0:
            break
        idx = np.unique(np.clip((bad[:, None] + np.arange(-2, 3)[None, :]).ravel(), 1, len(p) - 2))
        mid = 0.5 * (p[idx - 1] + p[idx + 1])
        p[idx] += 0.5 * (mid - p[idx])
        if it % 16 == 15:
            p = geo.resample(p, step_m)
    return geo.resample(p, step_m)


def simplify(poly: np.ndarray, tol_m: float) -> np.ndarray:
    """Douglas-Peucker: the fewest vertices of poly (P, 2) within tol_m [m] of it."""
    p = np.asarray(poly, dtype=np.float64)
    keep = np.zeros(len(p), dtype=bool)
    keep[[0, -1]] = True
    stack = [(0, len(p) - 1)]
    while stack:
        i, j = stack.pop()
        if j <= i + 1:
            continue
        a, b = p[i], p[j]
        ab = b - a
        l2 = float(ab @ ab)
        q = p[i + 1 : j] - a
        if l2 > 0:
            t = np.clip(q @ ab / l2, 0.0, 1.0)
            dist = np.hypot(*(q - t[:, None] * ab).T)
        else:
            dist = np.hypot(*q.T)
        k = int(np.argmax(dist))
        if dist[k] > tol_m:
            keep[i + 1 + k] = True
            stack += [(i, i + 1 + k), (i + 1 + k, j)]
    return p[keep]


def _turns(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit segment directions, segment lengths and signed turn [rad] at interior vertices."""
    seg = np.diff(q, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    u = seg / length[:, None]
    cross = u[:-1, 0] * u[1:, 1] - u[:-1, 1] * u[1:, 0]
    return u, length, np.arctan2(cross, np.einsum("ij,ij->i", u[:-1], u[1:]))


def _corner_radius(turn: np.ndarray, corridor_m: float) -> np.ndarray:
    """Radius [m] of the arc that rounds a corner of `turn` [rad] reaching corridor_m inside."""
    half = np.minimum(np.abs(turn) / 2.0, math.pi / 2 - 1e-6)
    sec_m1 = 1.0 / np.cos(half) - 1.0
    return np.where(sec_m1 > 1e-12, corridor_m / np.maximum(sec_m1, 1e-12), np.inf)


def _merge_corners(q: np.ndarray, corridor_m: float, sharp_radius_m: float) -> np.ndarray:
    """Join a sharp vertex and a neighbour that turns the same way, too close to round apart,
    into one vertex where their outer segments meet (one corner that sampling or a junction
    lane cut into several), unless that vertex lies more than corridor_m / 2 off the line.
    The distance is taken to the original line the two vertices stand for, so that merges
    one after another cannot walk the corner off the lane."""
    orig = q
    span = [(i, i) for i in range(len(q))]  # original vertices each vertex stands for
    while len(q) >= 4:
        u, length, turn = _turns(q)
        rate = np.abs(turn) / np.maximum(np.minimum(length[:-1], length[1:]), 1e-9)
        tang = _corner_radius(turn, corridor_m) * np.tan(np.abs(turn) / 2.0)
        merged = False
        sharp = (rate > 1.0 / sharp_radius_m) | (np.abs(turn) > math.radians(SHARP_TURN_DEG))
        for j in range(len(turn) - 1):  # vertices j+1 and j+2 share segment j+1
            if not (sharp[j] or sharp[j + 1]):
                continue
            if turn[j] * turn[j + 1] <= 0 or abs(turn[j] + turn[j + 1]) >= math.radians(150):
                continue
            if tang[j] + tang[j + 1] <= length[j + 1]:
                continue
            u0, u1 = u[j], u[j + 2]
            cross = u0[0] * u1[1] - u0[1] * u1[0]
            diff = q[j + 2] - q[j + 1]
            t = (diff[0] * u1[1] - diff[1] * u1[0]) / cross
            corner = q[j + 1] + t * u0
            lo, hi = span[j + 1][0], span[j + 2][1]
            if t <= 0 or _chain_distance(corner, orig[lo : hi + 1]) > corridor_m / 2.0:
                continue
            q = np.concatenate([q[: j + 1], [corner], q[j + 3 :]])
            span = [*span[: j + 1], (lo, hi), *span[j + 3 :]]
            merged = True
            break
        if not merged:
            break
    return q


def _chain_distance(point: np.ndarray, chain: np.ndarray) -> float:
    """Distance [m] of a point from the polyline chain (K >= 2, 2)."""
    return min(_seg_distance(point[None, :], a, b) for a, b in itertools.pairwise(chain))


def _seg_distance(pts: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance [m] of pts (K, 2) from the segment a-b."""
    ab = b - a
    l2 = max(float(ab @ ab), 1e-12)
    t = np.clip((pts - a) @ ab / l2, 0.0, 1.0)
    return float(np.max(np.hypot(*(pts - a - t[:, None] * ab).T)))


def _drop_jogs(q: np.ndarray, tol_m: float) -> np.ndarray:
    """Remove gentle vertices (turning less than SHARP_TURN_DEG) next to a corner where the
    line without them stays within tol_m of the original one: the small sideways jogs where
    lanes of different widths meet at a corner, which would leave it no room to round."""
    gentle = math.radians(SHARP_TURN_DEG)
    orig = q
    idx = list(range(len(q)))  # index into orig of each kept vertex

    def fits(lo: int, hi: int) -> bool:  # orig points between kept vertices lo..hi on a chord
        return _seg_distance(orig[idx[lo] + 1 : idx[hi]], orig[idx[lo]], orig[idx[hi]]) <= tol_m

    i = 1
    while i + 1 < len(idx):
        _, _, turn = _turns(orig[idx[max(i - 2, 0) : i + 3]])
        k = min(i, 2) - 1  # position of vertex i in `turn`
        here = abs(turn[k])
        near = [abs(turn[j]) for j in (k - 1, k + 1) if 0 <= j < len(turn)]
        if here < gentle and any(n >= gentle for n in near) and fits(i - 1, i + 1):
            del idx[i]
            i = max(1, i - 1)
        else:
            i += 1
    return orig[idx]


def fillet_within(
    poly: np.ndarray,
    corridor_m: float,
    sharp_radius_m: float = 10.0,
    step_m: float = 0.25,
    tol_m: float = 0.005,
) -> np.ndarray:
    """poly (P, 2) with its sharp vertices rounded within corridor_m [m] of the line.

    The line is simplified (within tol_m); a sharp vertex (turning more than SHARP_TURN_DEG,
    or tighter than sharp_radius_m over its shorter segment) absorbs neighbours of the same
    corner first, and gentle jogs next to a corner go (within JOG_TOL_M). Each vertex then
    becomes the widest circular arc that stays within corridor_m of it and within half of
    each adjacent segment (on a line sampled from arcs these are the arcs again).
    """
    q = simplify(poly, tol_m)
    if len(q) < 3 or corridor_m <= 0:
        return q
    q = _merge_corners(q, corridor_m, sharp_radius_m)
    q = _drop_jogs(q, min(JOG_TOL_M, corridor_m / 2.0))
    u, length, turn = _turns(q)
    radius_c = _corner_radius(turn, corridor_m)
    out = [q[:1]]
    for i in range(1, len(q) - 1):
        tv = float(turn[i - 1])
        half = abs(tv) / 2.0
        if half < 1e-6:
            out.append(q[i : i + 1])
            continue
        u0 = u[i - 1]
        room = min(
            length[i - 1] * (1.0 if i == 1 else 0.5), length[i] * (1.0 if i == len(q) - 2 else 0.5)
        )
        radius = min(float(radius_c[i - 1]), room / math.tan(half))
        a = q[i] - radius * math.tan(half) * u0
        centre = a + radius * math.copysign(1.0, tv) * np.array([-u0[1], u0[0]])
        phi0 = math.atan2(a[1] - centre[1], a[0] - centre[0])
        n_arc = max(2, math.ceil(radius * abs(tv) / step_m))
        phi = phi0 + tv * np.linspace(0.0, 1.0, n_arc + 1)
        out.append(centre + radius * np.column_stack([np.cos(phi), np.sin(phi)]))
    out.append(q[-1:])
    return geo.dedupe(np.concatenate(out), 1e-4)


def line_curvature(line: np.ndarray, step_m: float) -> np.ndarray:
    """Signed curvature [1/m] (+ left) along a line sampled every ~step_m [m]: a +-1 m Menger
    stencil, then a +-0.5 m moving average that evens out the net's arc chords (<= 1 m,
    4 deg)."""
    window = 2 * max(1, round(0.5 / step_m)) + 1
    return _moving_average(geo.curvature(line, max(1, round(1.0 / step_m))), window)


def _moving_average(values: np.ndarray, window: int) -> np.ndarray:
    """Centred moving average over an odd `window` of points (ends use the edge value)."""
    if window <= 1 or len(values) < window:
        return values
    half = window // 2
    padded = np.concatenate([np.full(half, values[0]), values, np.full(half, values[-1])])
    kernel = np.full(window, 1.0 / window)
    return np.convolve(padded, kernel, mode="valid")
