"""The track's (s, d) grid from SUMO's lane lines: lane chains, lanes and borders on it.

`cosim.scene.track.Track.from_net` builds the reference frame and samples every lane and
both road borders onto its arc-length grid with these helpers.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cosim.scene import lane_lines as lines
from cosim.scene import polyline as geo
from cosim.scene import projection as proj
from cosim.scene.net_reader import chain_pieces, lane_pieces

PROJECT_WINDOW = 50  # local projection search: segments either side of the hint


def lane_chains(net: Any, edges: list, n_lanes: int) -> tuple[list, tuple]:
    """Each of the route's first `n_lanes` lanes as one chained line with widths, and the
    top (leftmost) lane of every edge chained likewise (the left border follows it)."""
    chains = [chain_pieces(lane_pieces(net, edges, lambda e, k=k: k)) for k in range(n_lanes)]
    top_pieces = lane_pieces(net, edges, lambda e: e.getLaneNumber() - 1)
    uniform = all(e.getLaneNumber() == n_lanes for e in edges)
    top = chains[-1] if uniform else chain_pieces(top_pieces)
    return chains, top


def lanes_on_grid(
    chains: list, ref: np.ndarray, s: np.ndarray, nrm: np.ndarray, step: float, dense_step: float
) -> tuple[list, list, list, list, list]:
    """Per lane on the frame's grid: offsets d, widths, centres, curvature, unwrapped yaw."""
    offsets, widths, centres, curv, lane_yaw = [], [], [], [], []
    for line, wid in chains:
        pts = dense(line, dense_step)
        seg_w = np.interp(
            geo.arc_length(pts), geo.arc_length(line)[:-1], wid
        )  # width at each dense point (from its segment)
        d_k, w_k = on_grid(ref, s, nrm, pts, seg_w)
        c_k = proj.point_at(ref, s, s, d_k, normals=nrm)
        offsets.append(d_k)
        widths.append(w_k)
        centres.append(c_k)
        curv.append(lines.line_curvature(c_k, step))
        lane_yaw.append(np.unwrap(geo.headings(c_k)))
    return offsets, widths, centres, curv, lane_yaw


def borders_on_grid(
    line0: np.ndarray,
    w0: np.ndarray,
    top: tuple,
    ref: np.ndarray,
    s: np.ndarray,
    nrm: np.ndarray,
    dense_step: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The road borders on the grid: d of the right and left one, their points, all segments."""
    right = lines.offset_mitered(line0, -w0 / 2.0)
    left = lines.offset_mitered(top[0], top[1] / 2.0)
    (d_right,) = on_grid(ref, s, nrm, dense(right, dense_step))
    (d_left,) = on_grid(ref, s, nrm, dense(left, dense_step))
    right_b = proj.point_at(ref, s, s, d_right, normals=nrm)
    left_b = proj.point_at(ref, s, s, d_left, normals=nrm)
    caps = np.array([[*right_b[0], *left_b[0]], [*right_b[-1], *left_b[-1]]])
    segs = np.concatenate(
        [geo.polyline_to_segments(right_b), geo.polyline_to_segments(left_b), caps]
    )
    return d_right, d_left, right_b, left_b, segs


def dense(poly: np.ndarray, step_m: float) -> np.ndarray:
    """poly with points inserted so that none are more than step_m apart (vertices kept)."""
    seg = np.hypot(*np.diff(poly, axis=0).T)
    reps = np.maximum(1, np.ceil(seg / step_m - 1e-9)).astype(np.int64)
    frac = np.concatenate([np.arange(r) / r for r in reps] + [np.zeros(1)])
    base = np.concatenate([np.full(r, i) for i, r in enumerate(reps)] + [[len(seg)]])
    nxt = np.minimum(base + 1, len(poly) - 1)
    return poly[base] + frac[:, None] * (poly[nxt] - poly[base])


def on_grid(
    ref: np.ndarray, s: np.ndarray, nrm: np.ndarray, pts: np.ndarray, *vals: np.ndarray
) -> list[np.ndarray]:
    """Project a dense chain onto the reference; its d (and vals) as functions of the grid s."""
    ps, pd, _ = proj.project_sequence(ref, s, pts, PROJECT_WINDOW, normals=nrm)
    order = np.argsort(ps, kind="stable")
    return [np.interp(s, ps[order], v[order]) for v in (pd, *vals)]
