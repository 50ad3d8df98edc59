"""Named reward terms (the paper's Table 1) and their weights from the scenario file.

Every term is computed for every vehicle at every step as a contribution already
multiplied by its weight; the reward is their sum, and `info["reward_terms"]` holds
the per-step contributions and `info["episode_reward_terms"]` their sums over the
episode, so that curves can show each term. Semantics (docs/choices.md):

- ``time``: ``time_per_s * dt`` per step while racing, so it sums to minus the lap time;
- ``checkpoint_own`` / ``checkpoint_other``: per gate passed in the assigned / other lane;
- ``finish``: once, at the finish line;
- ``hit_obstacle`` / ``hit_border`` / ``hit_vehicle``: once per crash, by what was hit;
- ``smooth``: per step in which the road-wheel angle changed by less than
  ``smooth_max_steer_change_deg`` while faster than ``smooth_min_speed_mps`` (judged on
  what the car does, not on the raw action, and never for standing still);
- ``caring``: when a V2V partner (linked either way) reaches the finish;
- ``progress``: optional dense shaping, per metre of new progress along the track;
- ``box_in_path``: optional dense shaping, per second with a box ahead in the car's path
  (`cosim.shaping`; added after the scoring pass, zero unless weighted).
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from cosim.scenario.schema import RewardConfig

TERMS: tuple[str, ...] = (
    "time",
    "checkpoint_own",
    "checkpoint_other",
    "finish",
    "hit_obstacle",
    "hit_border",
    "hit_vehicle",
    "smooth",
    "caring",
    "progress",
    "box_in_path",
)
TERM_INDEX = {name: i for i, name in enumerate(TERMS)}

CRASH_NONE, CRASH_BORDER, CRASH_OBSTACLE, CRASH_VEHICLE = 0, 1, 2, 3
CRASH_NAMES = {
    CRASH_NONE: "",
    CRASH_BORDER: "border",
    CRASH_OBSTACLE: "obstacle",
    CRASH_VEHICLE: "vehicle",
}


class StepInputs(NamedTuple):
    """One step's per-vehicle inputs to the reward terms, N rows (numba passes and builds
    it as a plain struct)."""

    racing: np.ndarray  # (N,) bool: drove this step (not finished before it)
    timed: np.ndarray  # (N,) bool: the clock runs (racing, or waiting to restart after a crash)
    own_gates: np.ndarray  # (N,) own-lane gates passed this step
    other_gates: np.ndarray  # (N,) other-lane gates passed this step
    finished_now: np.ndarray  # (N,) bool: reached the finish this step
    crash: np.ndarray  # (N,) int64 CRASH_* code of this step
    steer_change_rad: np.ndarray  # (N,) change of the road-wheel angle this step [rad]
    speed_mps: np.ndarray  # (N,) speed [m/s]
    partners_finished: np.ndarray  # (N,) V2V partners that reached the finish now
    progress_m: np.ndarray  # (N,) new progress along the track [m]


# the dtype of each `StepInputs` field, in order, as `compute_terms` hands it to `terms_step`
_B, _I, _F = np.bool_, np.int64, np.float64
_INPUT_DTYPES = (_B, _B, _F, _F, _B, _I, _F, _F, _F, _F)


def compute_terms(cfg: RewardConfig, inputs: StepInputs, *, dt_s: float) -> np.ndarray:
    """Weighted term contributions (N, len(TERMS)) of one step."""
    out = np.zeros((len(inputs.racing), len(TERMS)), dtype=np.float64)
    terms_step(
        weights(cfg),
        float(dt_s),
        float(np.radians(cfg.smooth_max_steer_change_deg)),
        float(cfg.smooth_min_speed_mps),
        StepInputs(*(np.asarray(a, t) for a, t in zip(inputs, _INPUT_DTYPES, strict=True))),
        out,
    )
    return out


def weights(cfg: RewardConfig) -> np.ndarray:
    """The weight of each term, in TERMS order (for `terms_step`)."""
    return np.array(
        [
            cfg.time_per_s,
            cfg.checkpoint_own,
            cfg.checkpoint_other,
            cfg.finish,
            cfg.hit_obstacle,
            cfg.hit_border,
            cfg.hit_vehicle,
            cfg.smooth,
            cfg.caring,
            cfg.progress_per_m,
            cfg.box_in_path_per_s,
        ]
    )


@numba.njit(cache=True)
def terms_step(
    w: np.ndarray,
    dt_s: float,
    smooth_max_change_rad: float,
    smooth_min_speed_mps: float,
    inputs: StepInputs,
    out: np.ndarray,
) -> None:
    """`compute_terms` for the per-step hot loop (numba, in place; `w` from `weights`)."""
    x = inputs
    for i in range(x.racing.shape[0]):
        r = 1.0 if x.racing[i] else 0.0
        c = x.crash[i]
        out[i, 0] = w[0] * dt_s if x.timed[i] else 0.0
        out[i, 1] = w[1] * x.own_gates[i] * r
        out[i, 2] = w[2] * x.other_gates[i] * r
        out[i, 3] = w[3] if x.finished_now[i] else 0.0
        out[i, 4] = w[4] if c == CRASH_OBSTACLE else 0.0
        out[i, 5] = w[5] if c == CRASH_BORDER else 0.0
        out[i, 6] = w[6] if c == CRASH_VEHICLE else 0.0
        smooth = (
            abs(x.steer_change_rad[i]) < smooth_max_change_rad
            and x.speed_mps[i] > smooth_min_speed_mps
            and c == CRASH_NONE
        )
        out[i, 7] = w[7] * r if smooth else 0.0
        out[i, 8] = w[8] * x.partners_finished[i] * r
        out[i, 9] = w[9] * x.progress_m[i] * r
        out[i, 10] = 0.0  # box_in_path: cosim.shaping adds it after the scoring pass
