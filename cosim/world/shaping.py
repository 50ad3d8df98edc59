"""The `box_in_path` reward term: dense shaping for getting round boxes (issue 12).

With crash and gate rewards alone, a partial dodge hits the box just as no dodge does, so
only a full lane change begun early enough pays, and PPO rarely finds one by chance. This
term charges, per second, how much a box ahead blocks the car's path:

    exposure = overlap * closeness, in [0, 1], the largest over the boxes ahead, where
    overlap   = lateral overlap of the car's and the box's widths (plus a margin) / that sum
    closeness = 1 - gap / horizon  (gap: bumper to box, along the track, 0 at contact)

so every step of a dodge lowers it at once, and a box passed or left in the other lane
costs nothing. Two forms, either or both: `box_in_path_per_s` charges the exposure per
second; `box_in_path_potential` pays the change of exposure from one step to the next
(potential-based shaping, Ng et al. 1999: its sum over an episode is the weight times the
last exposure minus the first, so it rewards each step of a dodge at once without making
standing still or slowing down near a box pay). That sum is not policy-neutral when a
run ends in front of a box: the last exposure stays charged, so a box crash costs up to
the weight more than a border crash; `box_in_path_zero_at_end` sets the potential to 0
where a run ends (a crash or the finish), Ng et al.'s condition for a terminal state, and
then a dodge still pays step by step but failing costs only the crash. The term is
added after the scoring pass, by both world steps alike, and only when a weight is
non-zero (scenarios without it give the same numbers as before).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numba
import numpy as np

from cosim.rewards import CRASH_NONE, TERM_INDEX

if TYPE_CHECKING:
    from cosim.world.batch import WorldBatch

LATERAL_MARGIN_M = 0.3  # clearance counted as still in the path
_COLUMN = TERM_INDEX["box_in_path"]


@numba.njit(cache=True)
def exposure(
    i: int,
    w: int,
    s_m: np.ndarray,
    d_m: np.ndarray,
    half_length_m: np.ndarray,
    half_width_m: np.ndarray,
    boxes: np.ndarray,
    box_count: np.ndarray,
    horizon_m: float,
) -> float:
    """How much the boxes of world `w` ahead block vehicle i's path (0 to 1, the largest).

    `boxes` (B, M, 4): s, d, half length, half width [m] of world w's first
    `box_count[w]` boxes.
    """
    worst = 0.0
    for k in range(box_count[w]):
        gap = boxes[w, k, 0] - s_m[i] - boxes[w, k, 2] - half_length_m[i]
        if gap < -2.0 * boxes[w, k, 2] - 2.0 * half_length_m[i] or gap > horizon_m:
            continue  # passed, or too far ahead
        reach = boxes[w, k, 3] + half_width_m[i] + LATERAL_MARGIN_M
        lateral = reach - abs(d_m[i] - boxes[w, k, 1])
        if lateral <= 0.0:
            continue
        e = min(lateral / reach, 1.0) * (1.0 - max(gap, 0.0) / horizon_m)
        if e > worst:
            worst = e
    return worst


@numba.njit(cache=True)
def box_in_path_step(
    n_vehicles: int,
    s_m: np.ndarray,
    d_m: np.ndarray,
    racing: np.ndarray,
    steps: np.ndarray,
    half_length_m: np.ndarray,
    half_width_m: np.ndarray,
    boxes: np.ndarray,
    box_count: np.ndarray,
    horizon_m: float,
    weight_dt: float,
    weight_potential: float,
    previous: np.ndarray,
    column: int,
    terms: np.ndarray,
    term_sums: np.ndarray,
    reward: np.ndarray,
    zero_at_end: bool,
    crash: np.ndarray,
    finished: np.ndarray,
) -> None:
    """Write the term of every vehicle and add it to its reward: `weight_dt` * exposure
    plus `weight_potential` * (exposure - last step's exposure).

    `previous` (N,) holds last step's exposure, NaN where there is none (not racing then,
    or the world's first step: `steps` == 1); vehicle i belongs to world i // `n_vehicles`.
    `zero_at_end`: the potential is 0 where a run ends this step, i.e. for a car with a
    `crash` code (N,) or `finished` (N,) now (false: that step's exposure counts as any).
    """
    for i in range(s_m.shape[0]):
        value = 0.0
        if racing[i]:
            w = i // n_vehicles
            e = exposure(i, w, s_m, d_m, half_length_m, half_width_m, boxes, box_count, horizon_m)
            value = weight_dt * e
            if zero_at_end and (crash[i] != CRASH_NONE or finished[i]):
                e = 0.0  # the terminal state's potential (Ng et al. 1999)
            if steps[w] > 1 and not math.isnan(previous[i]):
                value += weight_potential * (e - previous[i])
            previous[i] = e
        else:
            previous[i] = math.nan
        terms[i, column] = value
        term_sums[i, column] += value
        reward[i] += value


class BoxInPath:
    """The term for one `WorldBatch`: its box table, rebuilt when a world's boxes change."""

    def __init__(self, world: WorldBatch):
        cfg = world.cfg.rewards
        self.world = world
        self.active = cfg.box_in_path_per_s != 0.0 or cfg.box_in_path_potential != 0.0
        self.weight_dt = float(cfg.box_in_path_per_s) * float(world.dt_s)
        self.weight_potential = float(cfg.box_in_path_potential)
        self._previous = np.full(world.N, np.nan)
        self.horizon_m = float(cfg.box_in_path_horizon_m)
        self.zero_at_end = bool(cfg.box_in_path_zero_at_end)
        self._seen: list[object] = [None] * world.B
        self._boxes = np.zeros((world.B, 0, 4))
        self._count = np.zeros(world.B, dtype=np.int64)
        self._half: tuple[np.ndarray, np.ndarray] | None = None  # car half length, width

    def _table(self) -> np.ndarray:
        """(B, M, 4) s, d, half length, half width of each world's boxes (cached)."""
        w = self.world
        if all(a is b for a, b in zip(w.obstacle_sd, self._seen, strict=True)):
            return self._boxes
        most = max(len(sd) for sd in w.obstacle_sd)
        if most > self._boxes.shape[1]:
            self._boxes = np.zeros((w.B, most, 4))
        for b, (sd, boxes) in enumerate(zip(w.obstacle_sd, w.obstacle_boxes, strict=True)):
            k = len(sd)
            self._count[b] = k
            if k:
                self._boxes[b, :k, :2] = sd
                self._boxes[b, :k, 2] = 0.5 * boxes[:, 3]
                self._boxes[b, :k, 3] = 0.5 * boxes[:, 4]
        self._seen = list(w.obstacle_sd)
        return self._boxes

    def apply(
        self,
        racing: np.ndarray,
        terms: np.ndarray,
        reward: np.ndarray,
        crash: np.ndarray,
        finished: np.ndarray,
    ) -> None:
        """Add the term to this step's `terms`, `reward` and the episode sums (if weighted);
        `crash` (N,) this step's crash codes, `finished` (N,) who crossed the finish now."""
        if not self.active:
            return
        w, veh = self.world, self.world.vehicles
        if self._half is None:
            self._half = (0.5 * w.geometry._length, 0.5 * w.geometry._width)
        box_in_path_step(
            w.V, veh.s, veh.d, racing, w.steps, self._half[0], self._half[1], self._table(),
            self._count, self.horizon_m, self.weight_dt, self.weight_potential, self._previous,
            _COLUMN,
            terms, veh.term_sums, reward, self.zero_at_end, crash, finished,
        )  # fmt: skip
