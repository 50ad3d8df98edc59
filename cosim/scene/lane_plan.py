"""What a car can drive in each lane: the lane centre line rounded within the lane where it
turns tighter than a car would, its curvature, the friction-limited speed plan on it and
the ideal lap time of that plan. The scripted driver follows it; `coopdrive check` reports it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from cosim.scene import lane_lines as lines
from cosim.scene import polyline as geo
from cosim.scene import projection as proj
from cosim.scene.track import Track

G_MPS2 = 9.81
LINE_MARGIN_M = 0.3  # the drivable line keeps the car this far inside its lane [m]
FILLET_TOL_M = 0.02  # the lane centre is simplified to this before its vertices are rounded [m]


@dataclass(frozen=True, eq=False)
class LanePlan:
    """The drivable line of one lane on the track's grid (read-only arrays)."""

    lane: int
    corridor_m: float  # how far the line may leave the lane centre [m]
    d_m: np.ndarray  # (P,) signed d of the line [m]
    points: np.ndarray  # (P, 2) the line in the world [m]
    curvature: np.ndarray  # (P,) signed curvature of the line [1/m], + left
    ds_m: np.ndarray  # (P-1,) length of the line between grid points [m]

    def tightest(self, s: np.ndarray, lo_m: float, hi_m: float) -> tuple[float, float]:
        """(radius [m], s [m]) of the tightest point of the line between lo_m and hi_m."""
        idx = np.flatnonzero((s >= lo_m) & (s <= hi_m))
        if idx.size == 0:
            return math.inf, lo_m
        k = idx[int(np.argmax(np.abs(self.curvature[idx])))]
        kappa = abs(float(self.curvature[k]))
        return (1.0 / kappa if kappa > 1e-9 else math.inf), float(s[k])


@lru_cache(maxsize=64)
def lane_plan(track: Track, lane: int, car_width_m: float) -> LanePlan:
    """The drivable line of `lane` for a car `car_width_m` wide (cached per track object)."""
    corridor = max(
        0.0, float(np.min(track.lane_widths_m[lane])) / 2.0 - car_width_m / 2.0 - LINE_MARGIN_M
    )
    source = track.lane_vertices[lane] if track.lane_vertices else track.lane_centres[lane]
    line = geo.resample(lines.fillet_within(source, corridor - FILLET_TOL_M), 0.25)
    ps, pd, _ = proj.project_sequence(
        track.reference, track.s, line, normals=track.reference_normals
    )
    order = np.argsort(ps, kind="stable")
    d = np.interp(track.s, ps[order], pd[order])
    reach = corridor + min(lines.JOG_TOL_M, corridor / 2.0)  # the fillets, and a jog cut
    d = np.clip(d, track.lane_offsets_m[lane] - reach, track.lane_offsets_m[lane] + reach)
    pts = proj.point_at(track.reference, track.s, track.s, d, normals=track.reference_normals)
    curv = lines.line_curvature(pts, track.ds_m)
    ds = np.hypot(*np.diff(pts, axis=0).T)
    out = []
    for a in (d, pts, curv, ds):
        a = np.ascontiguousarray(a, dtype=np.float64)
        a.flags.writeable = False
        out.append(a)
    return LanePlan(lane, corridor, *out)


def speed_profile(
    curvature: np.ndarray, ds_m: float | np.ndarray, v_max_mps: float, a_lat_mps2: float,
    a_brake_mps2: float,
) -> np.ndarray:  # fmt: skip
    """Highest speed [m/s] at each point: the curve limit, then reachable by braking ahead.

    ds_m is the spacing of the points [m], one number or one per interval (P-1,).
    """
    with np.errstate(divide="ignore"):
        v = np.minimum(v_max_mps, np.sqrt(a_lat_mps2 / np.maximum(np.abs(curvature), 1e-9)))
    ds = np.broadcast_to(np.asarray(ds_m, dtype=np.float64), (max(len(v) - 1, 0),))
    for i in range(len(v) - 2, -1, -1):
        v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2.0 * a_brake_mps2 * ds[i]))
    return v


def ideal_lap_time_s(
    plan_mps: np.ndarray, ds_m: np.ndarray, s: np.ndarray, start_s_m: float, finish_s_m: float,
    a_accel_mps2: float,
) -> float:  # fmt: skip
    """Time [s] from a standing start at start_s_m to finish_s_m driving the speed plan,
    accelerating at most at a_accel_mps2 (the friction-limited ideal of that plan)."""
    i0 = int(np.searchsorted(s, start_s_m))
    i1 = int(np.searchsorted(s, finish_s_m))
    v = np.array(plan_mps[i0 : i1 + 1], dtype=np.float64)
    v[0] = 0.0
    seg = ds_m[i0:i1]
    for i in range(1, len(v)):
        v[i] = min(v[i], math.sqrt(v[i - 1] ** 2 + 2.0 * a_accel_mps2 * seg[i - 1]))
    mean_v = np.maximum(0.5 * (v[:-1] + v[1:]), 1e-3)
    return float(np.sum(seg / mean_v))
