"""One numba pass over every vehicle for the scoring stage of a world step.

`score_step` chains `checkpoints.progress_step` (gates, finish, progress) and
`rewards.terms_step` (the weighted reward terms) with the small per-vehicle arithmetic
between and after them (speeds, steering change, V2V partners that finished, running term
sums, the reward, episode flags), which as separate numpy calls cost more than the
kernels themselves on a world of two vehicles.

Its arguments come in five groups (named tuples, which numba passes and builds as plain
structs): this step's per-vehicle inputs (`ScoreVehicles`), what a vehicle carries from
step to step (`ScoreMemory`), the track's gates (`TrackGates`), the reward constants
(`RewardConstants`) and the arrays the step writes (`ScoreOut`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from cosim.checkpoints import progress_step
from cosim.rewards import StepInputs, terms_step
from cosim.vehicle.dynamics import STEER, VX, VY


class ScoreVehicles(NamedTuple):
    """This step's per-vehicle inputs, N = B * V rows (read only)."""

    s_m: np.ndarray  # (N,) arc length on the track [m]
    racing: np.ndarray  # (N,) bool
    timed: np.ndarray  # (N,) bool: the clock runs (racing, or waiting to restart)
    lane_now: np.ndarray  # (N,) int64: lane the vehicle is in now (-1 off the road)
    lane_assigned: np.ndarray  # (N,) int64: the vehicle's own lane
    crash: np.ndarray  # (N,) int64 CRASH_* code of this step
    state: np.ndarray  # (N, 7) vehicle state (cosim.vehicle.state columns)


class ScoreMemory(NamedTuple):
    """What each vehicle carries from step to step (updated in place)."""

    last_gate: np.ndarray  # (N,) int64: index of the last gate passed
    best_s_m: np.ndarray  # (N,) furthest arc length reached this lap [m]
    prev_steer_rad: np.ndarray  # (N,) steering angle of the step before [rad]
    term_sums: np.ndarray  # (N, n_terms) running sums of the weighted terms


class TrackGates(NamedTuple):
    """The track's gates and finish line."""

    gate_s_m: np.ndarray  # (G,) sorted arc lengths of the gates [m]
    finish_s_m: float  # arc length of the finish line [m]


class RewardConstants(NamedTuple):
    """The world's reward constants."""

    n_vehicles: int  # V, vehicles per world
    partner_matrix: np.ndarray  # (V, V) float: 1 where two vehicles are V2V partners
    weights: np.ndarray  # (n_terms,) from `rewards.weights`
    dt_s: float  # step length [s]
    smooth_max_change_rad: float  # steering change per step that counts as smooth [rad]
    smooth_min_speed_mps: float  # below this speed smoothness is not scored [m/s]


class ScoreOut(NamedTuple):
    """The arrays one scoring step writes."""

    scratch: np.ndarray  # (4, N): progress [m], partners finished, steer change [rad], speed [m/s]
    own_gates: np.ndarray  # (N,) int64: own-lane gates passed this step
    other_gates: np.ndarray  # (N,) int64: other-lane gates passed this step
    finished_now: np.ndarray  # (N,) bool
    terms: np.ndarray  # (N, n_terms) this step's weighted terms
    reward: np.ndarray  # (N,) this step's reward


@numba.njit(cache=True)
def score_step(
    vehicles: ScoreVehicles,
    memory: ScoreMemory,
    gates: TrackGates,
    constants: RewardConstants,
    out: ScoreOut,
) -> bool:
    """Score one step of N = B * V vehicles in place; True if any finished now.

    `memory.prev_steer_rad` becomes this step's steering angle; `memory.term_sums` gains
    this step's terms.
    """
    v, m, c, o = vehicles, memory, constants, out
    progress = o.scratch[0]
    partners = o.scratch[1]
    steer_change = o.scratch[2]
    speed = o.scratch[3]
    progress_step(
        v.s_m, v.racing, v.lane_now, v.lane_assigned, v.crash, gates.gate_s_m,
        gates.finish_s_m, m.last_gate, m.best_s_m, o.own_gates, o.other_gates,
        o.finished_now, progress,
    )  # fmt: skip
    any_finished = _partners_finished(c.n_vehicles, o.finished_now, c.partner_matrix, partners)
    _steer_and_speed(v.state, m.prev_steer_rad, steer_change, speed)
    inputs = StepInputs(
        v.racing, v.timed, o.own_gates, o.other_gates, o.finished_now, v.crash, steer_change,
        speed, partners, progress,
    )  # fmt: skip
    terms_step(c.weights, c.dt_s, c.smooth_max_change_rad, c.smooth_min_speed_mps, inputs, o.terms)
    _sum_terms(o.terms, m.term_sums, o.reward)
    return any_finished


@numba.njit(cache=True)
def _partners_finished(
    n_vehicles: int, finished_now: np.ndarray, partner_matrix: np.ndarray, partners: np.ndarray
) -> bool:
    """`partners[w, v]` = sum over u of finished[w, u] * partner_matrix[u, v] (0 where no
    vehicle finished); True if any vehicle finished now."""
    n = finished_now.shape[0]
    any_finished = False
    for i in range(n):
        partners[i] = 0.0
        if finished_now[i]:
            any_finished = True
    if any_finished:
        for i in range(n):
            base = (i // n_vehicles) * n_vehicles
            v = i - base
            acc = 0.0
            for u in range(n_vehicles):
                if finished_now[base + u]:
                    acc += partner_matrix[u, v]
            partners[i] = acc
    return any_finished


@numba.njit(cache=True)
def _steer_and_speed(
    state: np.ndarray, prev_steer_rad: np.ndarray, steer_change: np.ndarray, speed: np.ndarray
) -> None:
    """This step's steering change [rad] and speed [m/s]; `prev_steer_rad` becomes the
    steering angle now."""
    for i in range(state.shape[0]):
        steer = state[i, STEER]
        steer_change[i] = steer - prev_steer_rad[i]
        prev_steer_rad[i] = steer
        speed[i] = math.hypot(state[i, VX], state[i, VY])


@numba.njit(cache=True)
def _sum_terms(terms: np.ndarray, term_sums: np.ndarray, reward: np.ndarray) -> None:
    """Each vehicle's reward (its terms summed in order) and running term sums."""
    n_terms = terms.shape[1]
    for i in range(terms.shape[0]):
        total = 0.0
        for k in range(n_terms):
            total += terms[i, k]
            term_sums[i, k] += terms[i, k]
        reward[i] = total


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
