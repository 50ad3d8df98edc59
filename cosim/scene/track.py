"""The track the AVs drive: lane centre lines, borders, reference line, gates and start/finish,
read from a SUMO ``.net.xml`` and a route of edges (never from hand-coded coordinates).

Everything lives on one arc-length grid ``s`` along the reference line (the divider between
lane 0 and lane 1; on a one-lane road its centre). Track-relative coordinates are (s, d):
s [m] along the reference from the first route edge's start, d [m] to its left.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import numba
import numpy as np

from cosim.errors import NetworkError
from cosim.scene import lane_lines as lines
from cosim.scene import polyline as geo
from cosim.scene import projection as proj
from cosim.scene import track_grid
from cosim.scene.net_reader import edge_starts, read_net, route_edges
from cosim.scene.track_grid import PROJECT_WINDOW
from cosim.vehicle.state import wrap_angle_rad

FRAME_MARGIN_M = 2.0  # the frame turns no tighter than the half road width + this [m]


def _checked_route(route: Sequence[str]) -> tuple[str, ...]:
    """The route as a tuple of edge ids (ValueError for one string)."""
    if isinstance(route, str):
        raise ValueError("route must be a sequence of edge ids, not one string")
    return tuple(str(r) for r in route)


def _check_spacings(
    resolution_m: float, gate_spacing_m: float, start_s_m: float, finish_from_end_m: float
) -> None:
    """ValueError unless the spacings are finite and > 0 and the distances finite and >= 0."""
    for name, val in (("resolution_m", resolution_m), ("gate_spacing_m", gate_spacing_m)):
        if not (math.isfinite(val) and val > 0):
            raise ValueError(f"{name} must be finite and > 0, got {val}")
    for name, val in (("start_s_m", start_s_m), ("finish_from_end_m", finish_from_end_m)):
        if not (math.isfinite(val) and val >= 0):
            raise ValueError(f"{name} must be finite and >= 0, got {val}")


def _frozen(a: np.ndarray) -> np.ndarray:
    """A read-only float64 C-contiguous copy (Tracks are shared through the cache)."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class Track:
    """Lane geometry of a route through a SUMO network on a common arc-length grid [m].

    Arrays are read-only. ``reference_normals`` (P, 2) are the unit left normals of the
    reference line, the frame of (s, d). Lanes and borders are sampled at the grid's s as
    reference + d * normal; this is exact on smooth roads (tangent-continuous junctions). Where
    a junction kinks sharply (turn radius of the reference below |d|) the outer lines are only
    approximate there.
    """

    net_file: Path
    route: tuple[str, ...]  # edge ids in driving order
    n_lanes: int  # lanes of the narrowest route edge
    ds_m: float  # grid spacing [m] (<= resolution_m)
    s: np.ndarray  # (P,) arc length of the reference polyline [m], s[0] = 0
    reference: np.ndarray  # (P, 2) lane 0 / lane 1 divider (one lane: its centre) [m]
    reference_yaw: np.ndarray  # (P,) tangent yaw [rad] in (-pi, pi]
    lane_centres: np.ndarray  # (n_lanes, P, 2) [m]
    lane_offsets_m: np.ndarray  # (n_lanes, P) signed d of each lane centre
    lane_widths_m: np.ndarray  # (n_lanes, P)
    lane_curvature: np.ndarray  # (n_lanes, P) signed [1/m], + left, of each lane centre line
    right_border: np.ndarray  # (P, 2) right edge of lane 0 [m]
    left_border: np.ndarray  # (P, 2) left edge of each edge's top lane [m]
    border_segments: np.ndarray  # (S, 4) both borders + a cap across the road at each end
    start_s_m: float  # start line [m]
    finish_s_m: float  # finish line [m]
    gate_s_m: np.ndarray  # (G,) gates: start + k * gate_spacing_m, k = 1.., <= finish
    length_m: float  # = s[-1]
    reference_normals: np.ndarray  # (P, 2) unit left normals of the reference
    right_border_d_m: np.ndarray  # (P,) signed d of the right border
    left_border_d_m: np.ndarray  # (P,) signed d of the left border
    lane_yaw_unwrapped: np.ndarray  # (n_lanes, P) tangent yaw of each lane centre, unwrapped
    lane_vertices: tuple[np.ndarray, ...] = ()  # per lane: SUMO's own lane-shape vertices [m]
    #: (E,) s [m] where each route edge's lane 0 starts
    edge_start_s_m: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @classmethod
    def from_net(
        cls,
        net_file: str | os.PathLike[str],
        route: Sequence[str],
        *,
        start_s_m: float = 5.0,
        finish_from_end_m: float = 10.0,
        gate_spacing_m: float = 5.0,
        resolution_m: float = 0.5,
    ) -> Track:
        """Read the route's lanes from net_file and build the track.

        Start line at start_s_m, finish line finish_from_end_m before the end, a gate every
        gate_spacing_m after the start (the last at or before the finish), grid spacing
        <= resolution_m [m]. Raises NetworkError for a bad file or route, ValueError for
        bad numbers.
        """
        route = _checked_route(route)
        _check_spacings(resolution_m, gate_spacing_m, start_s_m, finish_from_end_m)
        path = Path(net_file)
        net = read_net(path)
        edges = route_edges(net, path, route)
        n_lanes = min(e.getLaneNumber() for e in edges)

        chains, top = track_grid.lane_chains(net, edges, n_lanes)
        line0, w0 = chains[0]
        raw_ref = lines.offset_mitered(line0, w0 / 2.0) if n_lanes >= 2 else line0
        # the (s, d) frame: the divider, rounded where it turns tighter than the road is wide
        # (there a frame normal would swing through the inner border)
        half_road = max(float(np.max(w0)), float(np.max(top[1])) * max(1, n_lanes - 1))
        ref = lines.smooth_frame(raw_ref, resolution_m, half_road + FRAME_MARGIN_M)
        s = geo.arc_length(ref)
        length = float(s[-1])
        finish = length - finish_from_end_m
        if not start_s_m < finish:
            raise ValueError(
                f"start_s_m ({start_s_m}) must be before the finish ({finish:.2f} m = length "
                f"{length:.2f} - finish_from_end_m {finish_from_end_m})"
            )
        nrm = geo.normals(ref)
        yaw = geo.headings(ref)
        step = length / (len(s) - 1)
        dense_step = min(resolution_m, 0.25)

        offsets, widths, centres, curv, lane_yaw = track_grid.lanes_on_grid(
            chains, ref, s, nrm, step, dense_step
        )
        d_right, d_left, right_b, left_b, segs = track_grid.borders_on_grid(
            line0, w0, top, ref, s, nrm, dense_step
        )
        n_gates = math.floor((finish - start_s_m) / gate_spacing_m + 1e-9)
        gates = start_s_m + gate_spacing_m * np.arange(1, n_gates + 1)
        return cls(
            net_file=path,
            route=route,
            n_lanes=n_lanes,
            ds_m=length / (len(s) - 1),
            s=_frozen(s),
            reference=_frozen(ref),
            reference_yaw=_frozen(yaw),
            lane_centres=_frozen(np.stack(centres)),
            lane_offsets_m=_frozen(np.stack(offsets)),
            lane_widths_m=_frozen(np.stack(widths)),
            lane_curvature=_frozen(np.stack(curv)),
            right_border=_frozen(right_b),
            left_border=_frozen(left_b),
            border_segments=_frozen(segs),
            start_s_m=float(start_s_m),
            finish_s_m=float(finish),
            gate_s_m=_frozen(gates),
            length_m=length,
            reference_normals=_frozen(nrm),
            right_border_d_m=_frozen(d_right),
            left_border_d_m=_frozen(d_left),
            lane_yaw_unwrapped=_frozen(np.stack(lane_yaw)),
            lane_vertices=tuple(_frozen(line) for line, _ in chains),
            edge_start_s_m=_frozen(edge_starts(ref, s, nrm, edges)),
        )

    # ------------------------------------------------------------------ queries

    def _check_lane(self, lane: int) -> int:
        """lane as an int, ValueError unless 0 <= lane < n_lanes."""
        if not 0 <= int(lane) < self.n_lanes:
            raise ValueError(f"lane must be in [0, {self.n_lanes - 1}], got {lane}")
        return int(lane)

    def point_at(self, s_m: float | np.ndarray, d_m: float | np.ndarray) -> tuple[Any, Any]:
        """World x, y [m] of track-relative (s_m, d_m); floats for scalars, else arrays."""
        if isinstance(s_m, float | int) and isinstance(d_m, float | int):  # a driver's point
            return proj.point_at_scalar(
                self.reference, self.s, self.reference_normals, float(s_m), float(d_m)
            )
        scalar = np.ndim(s_m) == 0 and np.ndim(d_m) == 0
        shape = np.broadcast_shapes(np.shape(s_m), np.shape(d_m))
        p = proj.point_at(
            self.reference, self.s, np.ravel(s_m), np.ravel(d_m), normals=self.reference_normals
        )
        if scalar:
            return float(p[0, 0]), float(p[0, 1])
        return p[:, 0].reshape(shape), p[:, 1].reshape(shape)

    def pose_on_lane(
        self, lane: int, s_m: float | np.ndarray, d_extra_m: float | np.ndarray = 0.0
    ) -> tuple[Any, Any, Any]:
        """x, y [m], yaw [rad] on lane's centre line at s_m, shifted d_extra_m to the left."""
        k = self._check_lane(lane)
        d = np.interp(s_m, self.s, self.lane_offsets_m[k]) + d_extra_m
        x, y = self.point_at(s_m, d)
        yaw = wrap_angle_rad(np.interp(s_m, self.s, self.lane_yaw_unwrapped[k]))
        return x, y, (float(yaw) if np.ndim(yaw) == 0 else yaw)

    def project(
        self, points: np.ndarray, hint: np.ndarray | None = None, window: int = PROJECT_WINDOW
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(s [m], d [m], segment index) of world points (N, 2); hint = last indices (local)."""
        return proj.project_points(
            self.reference, self.s, points, hint, window, normals=self.reference_normals
        )

    def project_into(
        self, points: np.ndarray, hint: np.ndarray, out_s: np.ndarray, out_d: np.ndarray
    ) -> None:
        """`project` for the per-step hot loop, in place: `hint` (N,) int64 is read and
        updated; `points` (N, 2) must be C-contiguous float64. No checks."""
        proj.project_into(
            self.reference,
            self.reference_normals,
            self.s,
            points,
            hint.copy(),
            PROJECT_WINDOW,
            out_s,
            out_d,
            hint,
        )

    def lane_bounds(self, s_m: float) -> np.ndarray:
        """(n_lanes, 2) d-interval [right, left] [m] of each lane at s_m."""
        off = np.array([np.interp(s_m, self.s, o) for o in self.lane_offsets_m])
        half = np.array([np.interp(s_m, self.s, w) for w in self.lane_widths_m]) / 2.0
        return np.column_stack([off - half, off + half])

    @functools.cached_property
    def _lane_table(self) -> np.ndarray:
        """(n_lanes + 1, P) lateral boundaries [m]: right border, right edges of lanes
        1..n-1, left border."""
        rows = [self.right_border_d_m]
        rows += [
            self.lane_offsets_m[k] - self.lane_widths_m[k] / 2.0 for k in range(1, self.n_lanes)
        ]
        rows.append(self.left_border_d_m)
        return np.ascontiguousarray(np.stack(rows))

    def lane_of_into(self, s_m: np.ndarray, d_m: np.ndarray, out: np.ndarray) -> None:
        """`lane_of` for the per-step hot loop: C-contiguous float64 (N,) in, int64 out."""
        _lane_of_kernel(s_m, d_m, self.s, self.ds_m, self._lane_table, out)

    def lane_of(self, s_m: float | np.ndarray, d_m: float | np.ndarray) -> np.ndarray:
        """Lane index of each point (s_m, d_m), -1 off the road (outside the borders).

        On a road wider than n_lanes (lane counts vary along the route) points between the
        top lane and the left border count as the top lane. Boundaries are interpolated
        linearly along s (like np.interp), in a numba kernel: this runs every step.
        """
        s, d = np.broadcast_arrays(np.asarray(s_m, float), np.asarray(d_m, float))
        out = np.empty(s.size, dtype=np.int64)
        _lane_of_kernel(
            np.ascontiguousarray(s.ravel()),
            np.ascontiguousarray(d.ravel()),
            self.s,
            self.ds_m,
            self._lane_table,
            out,
        )
        return out.reshape(s.shape)

    def line_across(self, s_m: float) -> np.ndarray:
        """(4,) segment x0, y0, x1, y1 [m] across the whole road at s_m, right to left border."""
        dr = np.interp(s_m, self.s, self.right_border_d_m)
        dl = np.interp(s_m, self.s, self.left_border_d_m)
        x, y = self.point_at(np.array([s_m, s_m]), np.array([dr, dl]))
        return np.array([x[0], y[0], x[1], y[1]])

    def gate_segments(self, lane: int) -> np.ndarray:
        """(G, 4) gates across lane at each gate_s_m, from its right to its left edge [m]."""
        k = self._check_lane(lane)
        g = self.gate_s_m
        off = np.interp(g, self.s, self.lane_offsets_m[k])
        half = np.interp(g, self.s, self.lane_widths_m[k]) / 2.0
        x0, y0 = self.point_at(g, off - half)
        x1, y1 = self.point_at(g, off + half)
        return np.column_stack([x0, y0, x1, y1]).reshape(-1, 4)


@lru_cache(maxsize=16)
def _load_cached(
    path: str, mtime_ns: int, route: tuple[str, ...], kw: tuple[tuple[str, Any], ...]
) -> Track:
    """Track.from_net behind an LRU cache; mtime_ns makes an edited file a new key."""
    return Track.from_net(path, route, **dict(kw))


def load_track(net_file: str | os.PathLike[str], route: Sequence[str], **kw: Any) -> Track:
    """Track.from_net, cached by (resolved path, mtime, route, keyword arguments)."""
    path = Path(net_file).resolve()
    if not path.is_file():
        raise NetworkError(f"network file not found: {path}")
    if isinstance(route, str):
        raise ValueError("route must be a sequence of edge ids, not one string")
    return _load_cached(str(path), path.stat().st_mtime_ns, tuple(route), tuple(sorted(kw.items())))


@numba.njit(cache=True)
def _lane_of_kernel(
    s: np.ndarray, d: np.ndarray, grid: np.ndarray, ds: float, table: np.ndarray, out: np.ndarray
) -> None:
    """Lane index per point from the boundary table, linear in s between grid points."""
    p = grid.shape[0]
    n_bounds = table.shape[0]
    for j in range(s.shape[0]):
        sj = s[j]
        i = min(max(int(sj / ds), 0), p - 2)
        while i > 0 and sj < grid[i]:
            i -= 1
        while i < p - 2 and sj > grid[i + 1]:
            i += 1
        span = grid[i + 1] - grid[i]
        f = min(max((sj - grid[i]) / span, 0.0), 1.0) if span > 0.0 else 0.0
        dj = d[j]
        right = table[0, i] + f * (table[0, i + 1] - table[0, i])
        left = table[n_bounds - 1, i] + f * (table[n_bounds - 1, i + 1] - table[n_bounds - 1, i])
        if dj < right or dj > left:
            out[j] = -1
            continue
        lane = 0
        for k in range(1, n_bounds - 1):
            lo = table[k, i] + f * (table[k, i + 1] - table[k, i])
            if dj >= lo:
                lane += 1
        out[j] = lane
