"""Safety and driving-quality metrics from race trajectories (`RaceResult.trajectories`).

A trajectory is a (T, 6) array: time [s], x, y [m], yaw [rad], speed [m/s], status code
(0 = racing, see `cosim.world.status.STATUS_NAMES`); all vehicles of a race share the time grid.

- **Time to collision** (`time_to_collision`): a 2D constant-velocity TTC between the two
  body rectangles. Each car keeps its heading and moves along it at its speed (the slip
  angle is ignored); the TTC is the first time >= 0 at which the rectangles overlap,
  found exactly with the separating-axis test on the four rectangle axes (on each axis
  the projected gap changes linearly in time). 0 while they touch, inf if they never
  meet or either car is not racing. Unlike an along-track gap / closing speed, it also
  sees a car drifting sideways into its neighbour.
- **Close calls** (`close_calls`): episodes with TTC below a threshold (1.5 s); dips
  separated by at most `merge_gap_s` (1 s) of TTC at or above it are one event.
- **Lane-keeping error** (`lane_keeping_error`): RMS lateral distance [m] of the car's
  centre from its assigned lane's centre line, from `Track.project`, over racing steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cosim.scenario.schema import LANE_INDEX
from cosim.scene.track import Track

T, X, Y, YAW, SPEED, STATUS = range(6)  # trajectory columns
RACING_CODE = 0
CAR_LENGTH_M = 3.6  # SkyCar (cosim.vehicle.dynamics.VehicleParams)
CAR_WIDTH_M = 1.6


@dataclass(frozen=True)
class CloseCall:
    """One close-call episode: TTC below the threshold from `start_s` to `end_s`."""

    start_s: float  # first step below the threshold [s]
    end_s: float  # last step below the threshold [s]
    min_ttc_s: float  # least TTC within the episode [s]


def _check_traj(traj: np.ndarray, name: str) -> np.ndarray:
    a = np.asarray(traj, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 6:
        raise ValueError(f"{name} must have shape (T, 6), got {a.shape}")
    return a


def _half_extent(axis: np.ndarray, heading: np.ndarray, length: float, width: float) -> np.ndarray:
    """Half the projection [m] of rectangles with unit `heading` (T, 2) on unit `axis`."""
    along = np.abs(np.sum(axis * heading, axis=1))
    across = np.abs(axis[:, 0] * -heading[:, 1] + axis[:, 1] * heading[:, 0])
    return 0.5 * length * along + 0.5 * width * across


def time_to_collision(
    a: np.ndarray,
    b: np.ndarray,
    *,
    length_m: float = CAR_LENGTH_M,
    width_m: float = CAR_WIDTH_M,
) -> np.ndarray:
    """(T,) constant-velocity TTC [s] between the cars of trajectories `a` and `b`.

    0 = touching now, inf = never on the current motion or a car not racing (module doc).
    """
    a, b = _check_traj(a, "a"), _check_traj(b, "b")
    if a.shape != b.shape or not np.allclose(a[:, T], b[:, T]):
        raise ValueError("trajectories must share the same time grid")
    if not (length_m > 0 and width_m > 0):
        raise ValueError(f"length_m and width_m must be > 0, got {length_m}, {width_m}")
    ha = np.column_stack([np.cos(a[:, YAW]), np.sin(a[:, YAW])])
    hb = np.column_stack([np.cos(b[:, YAW]), np.sin(b[:, YAW])])
    rel_p = b[:, X:YAW] - a[:, X:YAW]
    rel_v = hb * b[:, SPEED, None] - ha * a[:, SPEED, None]
    lo = np.zeros(len(a))
    hi = np.full(len(a), np.inf)
    for axis in (ha, hb, ha[:, ::-1] * [-1.0, 1.0], hb[:, ::-1] * [-1.0, 1.0]):
        reach = _half_extent(axis, ha, length_m, width_m) + _half_extent(
            axis, hb, length_m, width_m
        )
        gap = np.sum(rel_p * axis, axis=1)  # centre separation on this axis [m]
        rate = np.sum(rel_v * axis, axis=1)  # its rate of change [m/s]
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (-reach - gap) / rate
            t2 = (reach - gap) / rate
        still = np.abs(rate) < 1e-12
        enter = np.where(still, np.where(np.abs(gap) <= reach, -np.inf, np.inf), np.minimum(t1, t2))
        leave = np.where(still, np.where(np.abs(gap) <= reach, np.inf, -np.inf), np.maximum(t1, t2))
        lo = np.maximum(lo, enter)
        hi = np.minimum(hi, leave)
    ttc = np.where(lo <= hi, lo, np.inf)
    racing = (a[:, STATUS] == RACING_CODE) & (b[:, STATUS] == RACING_CODE)
    return np.where(racing, ttc, np.inf)


def close_calls(
    time_s: np.ndarray,
    ttc_s: np.ndarray,
    *,
    threshold_s: float = 1.5,
    merge_gap_s: float = 1.0,
) -> list[CloseCall]:
    """Episodes of `ttc_s` < `threshold_s`; dips at most `merge_gap_s` apart are one event."""
    t = np.asarray(time_s, dtype=np.float64)
    ttc = np.asarray(ttc_s, dtype=np.float64)
    if t.shape != ttc.shape or t.ndim != 1:
        raise ValueError(f"time_s and ttc_s must be 1-D of one length, got {t.shape}, {ttc.shape}")
    if threshold_s <= 0 or merge_gap_s < 0:
        raise ValueError("threshold_s must be > 0 and merge_gap_s >= 0")
    below = np.flatnonzero(ttc < threshold_s)
    if len(below) == 0:
        return []
    # runs of consecutive steps below the threshold
    breaks = np.flatnonzero(np.diff(below) > 1)
    starts = np.concatenate([[below[0]], below[breaks + 1]])
    ends = np.concatenate([below[breaks], [below[-1]]])
    events: list[list[int]] = [[int(starts[0]), int(ends[0])]]
    for s, e in zip(starts[1:], ends[1:], strict=True):
        if t[s] - t[events[-1][1]] <= merge_gap_s + 1e-9:
            events[-1][1] = int(e)
        else:
            events.append([int(s), int(e)])
    return [CloseCall(float(t[s]), float(t[e]), float(ttc[s : e + 1].min())) for s, e in events]


def lane_keeping_error(
    track: Track,
    traj: np.ndarray,
    lane: int | str,
    *,
    s_range_m: tuple[float, float] | None = None,
) -> float:
    """RMS distance [m] of the car's centre from its lane's centre line while racing.

    `s_range_m` = (low, high) keeps only the samples with arc length in it (e.g. the part
    of the course before the boxes, so that swerving around them is not counted); nan if
    no sample is left.
    """
    traj = _check_traj(traj, "traj")
    k = LANE_INDEX.get(lane, -1) if isinstance(lane, str) else int(lane)
    if not 0 <= k < track.n_lanes:
        raise ValueError(f"lane must be 'right', 'left' or 0..{track.n_lanes - 1}, got {lane!r}")
    rows = traj[traj[:, STATUS] == RACING_CODE]
    if len(rows) == 0:
        return float("nan")
    s, d, _ = track.project(np.ascontiguousarray(rows[:, X:YAW]))
    if s_range_m is not None:
        lo, hi = s_range_m
        if not lo < hi:
            raise ValueError(f"s_range_m must be (low, high) with low < high, got {s_range_m}")
        keep = (s >= lo) & (s <= hi)
        s, d = s[keep], d[keep]
        if len(s) == 0:
            return float("nan")
    centre = np.interp(s, track.s, track.lane_offsets_m[k])
    return float(np.sqrt(np.mean((d - centre) ** 2)))


def pair_safety(
    a: np.ndarray, b: np.ndarray, *, threshold_s: float = 1.5, merge_gap_s: float = 1.0
) -> tuple[float, int]:
    """(min TTC [s], number of close calls) between two trajectories of one race."""
    ttc = time_to_collision(a, b)
    events = close_calls(np.asarray(a)[:, T], ttc, threshold_s=threshold_s, merge_gap_s=merge_gap_s)
    return float(ttc.min()) if len(ttc) else float("inf"), len(events)
