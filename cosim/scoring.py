"""One numba pass over every vehicle for the scoring stage of a world step.

`score_step` chains `checkpoints.progress_step` (gates, finish, progress) and
`rewards.terms_step` (the weighted reward terms) with the small per-vehicle arithmetic
between and after them (speeds, steering change, V2V partners that finished, running term
sums, the reward, episode flags), which as separate numpy calls cost more than the
kernels themselves on a world of two vehicles.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from cosim.checkpoints import progress_step
from cosim.rewards import terms_step
from cosim.vehicle.dynamics import STEER, VX, VY


@numba.njit(cache=True)
def score_step(
    n_vehicles: int,
    s_m: np.ndarray,
    racing: np.ndarray,
    timed: np.ndarray,
    lane_now: np.ndarray,
    lane_assigned: np.ndarray,
    crash: np.ndarray,
    gate_s_m: np.ndarray,
    finish_s_m: float,
    last_gate: np.ndarray,
    best_s_m: np.ndarray,
    state: np.ndarray,
    prev_steer_rad: np.ndarray,
    partner_matrix: np.ndarray,
    weights: np.ndarray,
    dt_s: float,
    smooth_max_change_rad: float,
    smooth_min_speed_mps: float,
    scratch: np.ndarray,
    own_gates: np.ndarray,
    other_gates: np.ndarray,
    finished_now: np.ndarray,
    terms: np.ndarray,
    term_sums: np.ndarray,
    reward: np.ndarray,
) -> bool:
    """Score one step of N = B * `n_vehicles` vehicles in place; True if any finished now.

    `partner_matrix` (V, V) float: 1 where two vehicles are V2V partners (for caring);
    `scratch` (4, N) float: progress [m], partners finished, steering change [rad] and
    speed [m/s] of this step. `prev_steer_rad` becomes this step's steering angle.
    """
    n = s_m.shape[0]
    progress = scratch[0]
    partners = scratch[1]
    steer_change = scratch[2]
    speed = scratch[3]
    progress_step(
        s_m,
        racing,
        lane_now,
        lane_assigned,
        crash,
        gate_s_m,
        finish_s_m,
        last_gate,
        best_s_m,
        own_gates,
        other_gates,
        finished_now,
        progress,
    )
    any_finished = False
    for i in range(n):
        partners[i] = 0.0
        if finished_now[i]:
            any_finished = True
    if any_finished:  # partners[w, v] = sum over u of finished[w, u] * partner_matrix[u, v]
        for i in range(n):
            base = (i // n_vehicles) * n_vehicles
            v = i - base
            acc = 0.0
            for u in range(n_vehicles):
                if finished_now[base + u]:
                    acc += partner_matrix[u, v]
            partners[i] = acc
    for i in range(n):
        steer = state[i, STEER]
        steer_change[i] = steer - prev_steer_rad[i]
        prev_steer_rad[i] = steer
        speed[i] = math.hypot(state[i, VX], state[i, VY])
    terms_step(
        weights,
        dt_s,
        smooth_max_change_rad,
        smooth_min_speed_mps,
        racing,
        timed,
        own_gates,
        other_gates,
        finished_now,
        crash,
        steer_change,
        speed,
        partners,
        progress,
        terms,
    )
    n_terms = terms.shape[1]
    for i in range(n):
        total = 0.0
        for k in range(n_terms):
            total += terms[i, k]
            term_sums[i, k] += terms[i, k]
        reward[i] = total
    return any_finished


@numba.njit(cache=True)
def episode_flags(
    n_vehicles: int,
    status: np.ndarray,
    done_from_status: int,
    unwatched: np.ndarray,
    steps: np.ndarray,
    limit_steps: int,
    done: np.ndarray,
    truncated: np.ndarray,
    over: np.ndarray,
) -> None:
    """Per vehicle `done` (status >= `done_from_status`); per world `over` (time limit
    reached, or every watched vehicle done) and `truncated` (over by the time limit only)."""
    for w in range(steps.shape[0]):
        all_done = True
        for v in range(n_vehicles):
            i = w * n_vehicles + v
            d = status[i] >= done_from_status
            done[i] = d
            if not d and not unwatched[i]:
                all_done = False
        limit = steps[w] >= limit_steps
        truncated[w] = limit and not all_done
        over[w] = limit or all_done
