"""What a track asks of a car: length, lanes, the tightest drivable radius per lane, the
narrowest road, the friction-limited speed at each, and whether the car can drive it at all.
`coopdrive check` prints the report; `world_checks` refuses a track the car cannot drive.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from cosim.scene.lane_plan import lane_plan
from cosim.scene.track import Track
from cosim.vehicle.dynamics import VehicleParams
from cosim.vehicle.tyre import max_corner_speed_mps

WIDTH_MARGIN_M = 0.2  # the road must be at least the car's width plus this [m]


@dataclass(frozen=True)
class Spot:
    """A place on the course: arc length [m] and the route edge it lies on."""

    s_m: float
    edge: str

    def __str__(self) -> str:
        return f"s = {self.s_m:.1f} m (edge {self.edge!r})"


@dataclass(frozen=True)
class LaneReport:
    """The tightest point of one lane's drivable line and the speed the tyres hold there."""

    lane: int
    width_m: float  # narrowest width of the lane [m]
    tightest_radius_m: float  # [m] (inf on a straight course)
    at: Spot
    speed_mps: float  # friction-limited speed on that radius (capped at the top speed)


@dataclass(frozen=True)
class TrackReport:
    """The track against one car."""

    length_m: float
    course_m: float  # start line to finish line [m]
    n_lanes: int
    lanes: tuple[LaneReport, ...]
    narrowest_width_m: float  # road width between the borders [m]
    narrowest_at: Spot
    narrowest_speed_mps: float  # the friction limit of the tightest lane line there
    min_turn_radius_m: float  # the car's turning circle at full lock (rear axle) [m]

    def lines(self) -> list[str]:
        """Human-readable lines for `coopdrive check`."""
        out = [
            f"course: {self.length_m:.1f} m route, {self.course_m:.1f} m start to finish, "
            f"{self.n_lanes} lanes",
            f"narrowest road: {self.narrowest_width_m:.2f} m at {self.narrowest_at}, "
            f"friction limit there {3.6 * self.narrowest_speed_mps:.1f} km/h",
        ]
        for ln in self.lanes:
            name = {0: "right", 1: "left"}.get(ln.lane, str(ln.lane))
            radius = "straight" if math.isinf(ln.tightest_radius_m) else (
                f"{ln.tightest_radius_m:.1f} m at {ln.at}"
            )  # fmt: skip
            out.append(
                f"lane {ln.lane} ({name}): {ln.width_m:.2f} m wide, tightest radius {radius}, "
                f"friction limit {3.6 * ln.speed_mps:.1f} km/h"
            )
        return out


def spot(track: Track, s_m: float) -> Spot:
    """Where arc length s_m lies: the route edge whose lane 0 starts last before it."""
    starts = track.edge_start_s_m
    k = int(np.searchsorted(starts, s_m, side="right")) - 1 if len(starts) else 0
    return Spot(float(s_m), track.route[min(max(k, 0), len(track.route) - 1)])


def min_turn_radius_m(params: VehicleParams) -> float:
    """Radius [m] of the rear axle's circle at full steering lock (kinematic)."""
    return params.wheelbase_m / math.tan(params.max_steer_rad)


def track_report(track: Track, params: VehicleParams) -> TrackReport:
    """Measure the course between the start and the finish line for this car."""
    s, lo, hi = track.s, track.start_s_m, track.finish_s_m
    lanes = []
    for k in range(track.n_lanes):
        plan = lane_plan(track, k, params.width_m)
        radius, at = plan.tightest(s, lo, hi)
        lanes.append(
            LaneReport(
                k,
                float(np.min(track.lane_widths_m[k])),
                radius,
                spot(track, at),
                max_corner_speed_mps(params, radius),
            )
        )
    width = track.left_border_d_m - track.right_border_d_m
    on = (s >= lo) & (s <= hi)
    i = int(np.flatnonzero(on)[np.argmin(width[on])])
    kappa = max(
        abs(float(lane_plan(track, k, params.width_m).curvature[i])) for k in range(track.n_lanes)
    )
    return TrackReport(
        length_m=track.length_m,
        course_m=hi - lo,
        n_lanes=track.n_lanes,
        lanes=tuple(lanes),
        narrowest_width_m=float(width[i]),
        narrowest_at=spot(track, float(s[i])),
        narrowest_speed_mps=max_corner_speed_mps(params, 1.0 / kappa if kappa > 1e-9 else math.inf),
        min_turn_radius_m=min_turn_radius_m(params),
    )


def drivability_problem(track: Track, params: VehicleParams) -> str | None:
    """Why the car cannot drive the course (one line naming where), or None."""
    lo, hi = track.start_s_m, track.finish_s_m
    on = (track.s >= lo) & (track.s <= hi)
    rows = [track.right_border_d_m, *track.lane_offsets_m, track.left_border_d_m]
    folded = np.zeros(len(track.s), dtype=bool)
    for a, b in itertools.pairwise(rows):
        folded |= b <= a
    if np.any(folded & on):
        i = int(np.flatnonzero(folded & on)[0])
        return f"the road folds over itself at {spot(track, float(track.s[i]))}"
    rep = track_report(track, params)
    need = params.width_m + WIDTH_MARGIN_M
    if rep.narrowest_width_m < need:
        return (
            f"the road is {rep.narrowest_width_m:.2f} m wide at {rep.narrowest_at}; the car "
            f"needs {need:.2f} m ({params.width_m:.2f} m wide + {WIDTH_MARGIN_M:g} m)"
        )
    for ln in rep.lanes:
        if ln.tightest_radius_m < rep.min_turn_radius_m:
            return (
                f"lane {ln.lane} turns on a {ln.tightest_radius_m:.1f} m radius at {ln.at}; "
                f"the car turns no tighter than {rep.min_turn_radius_m:.1f} m at full lock"
            )
    return None
