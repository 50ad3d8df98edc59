"""Checkpoint gates (once each, own vs other lane), finish detection, reward term weights."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import NO_JITTER, STAGE1, LaneKeepingPilot, write_scenario

from cosim import checkpoints
from cosim.rewards import (
    CRASH_BORDER,
    CRASH_NONE,
    CRASH_OBSTACLE,
    CRASH_VEHICLE,
    TERM_INDEX,
    TERMS,
    StepInputs,
    compute_terms,
)
from cosim.scenario.loader import load_scenario
from cosim.scenario.schema import RewardConfig
from cosim.world.batch import WorldBatch
from cosim.world.status import FINISHED

GATES = np.array([10.0, 15.0, 20.0, 25.0])


def test_gates_count_once_back_and_forth() -> None:
    last = checkpoints.first_gate_index(GATES, np.array([5.0]))
    assert last.tolist() == [-1]
    seq = [(12.0, 1), (16.0, 1), (14.0, 0), (16.0, 0), (9.0, 0), (16.0, 0), (20.0, 1),
           (19.9, 0), (26.0, 1), (40.0, 0)]  # fmt: skip
    for s, new in seq:
        assert checkpoints.gates_passed(GATES, np.array([s]), last).tolist() == [new], s
    assert last.tolist() == [3]


def test_several_gates_in_one_step_and_vectorised() -> None:
    last = np.array([-1, 0, 3], dtype=np.int64)
    new = checkpoints.gates_passed(GATES, np.array([26.0, 21.0, 30.0]), last)
    assert new.tolist() == [4, 2, 0] and last.tolist() == [3, 2, 3]


def test_gates_behind_the_start_are_spent() -> None:
    # starting on a gate counts it as passed (side="right"), so it is never paid
    assert checkpoints.first_gate_index(GATES, np.array([15.0, 14.99, 30.0])).tolist() == [1, 0, 3]
    last = checkpoints.first_gate_index(GATES, np.array([15.0]))
    assert checkpoints.gates_passed(GATES, np.array([15.5]), last).tolist() == [0]


def test_finish_detection() -> None:
    got = checkpoints.crossed_finish(100.0, np.array([99.99, 100.0, 150.0, -1.0]))
    assert got.tolist() == [False, True, True, False]


def test_reward_terms_weighting() -> None:
    cfg = RewardConfig(
        time_per_s=-2.0, checkpoint_own=3.0, checkpoint_other=-4.0, finish=50.0,
        hit_obstacle=-6.0, hit_border=-7.0, hit_vehicle=-8.0, smooth=0.5,
        smooth_max_steer_change_deg=1.0, smooth_min_speed_mps=1.0, caring=11.0,
        progress_per_m=0.25,
    )  # fmt: skip
    small, big = math.radians(0.5), math.radians(1.5)
    racing = np.array([True, True, False, True, True, True])
    inputs = StepInputs(
        racing=racing,
        timed=racing,
        own_gates=np.array([2, 0, 0, 0, 0, 0]),
        other_gates=np.array([0, 1, 0, 0, 0, 0]),
        finished_now=np.array([False, False, False, True, False, False]),
        crash=np.array(
            [CRASH_NONE, CRASH_BORDER, CRASH_NONE, CRASH_NONE, CRASH_OBSTACLE, CRASH_VEHICLE]
        ),
        steer_change_rad=np.array([small, -small, 0.0, big, 0.0, 0.0]),
        speed_mps=np.array([5.0, 5.0, 5.0, 5.0, 0.5, 5.0]),
        partners_finished=np.array([0.0, 0.0, 1.0, 1.0, 0.0, 0.0]),
        progress_m=np.array([4.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
    )
    terms = compute_terms(cfg, inputs, dt_s=0.1)
    assert terms.shape == (6, len(TERMS))

    def row(**kw: float) -> list[float]:
        out = [0.0] * len(TERMS)
        for k, v in kw.items():
            out[TERM_INDEX[k]] = v
        return out

    expected = [
        row(time=-0.2, checkpoint_own=6.0, smooth=0.5, progress=1.0),
        row(time=-0.2, checkpoint_other=-4.0, hit_border=-7.0),  # a crash step is not smooth
        row(),  # not racing: nothing, not even caring
        row(time=-0.2, finish=50.0, caring=11.0),  # steering jerked by 1.5 deg: not smooth
        row(time=-0.2, hit_obstacle=-6.0),  # too slow for the smooth bonus
        row(time=-0.2, hit_vehicle=-8.0),
    ]
    assert np.allclose(terms, expected)


def _world(tmp_path, body: str) -> WorldBatch:
    cfg = load_scenario(write_scenario(tmp_path, STAGE1, NO_JITTER + body))
    return WorldBatch(cfg, 1, agents=("blue",))


def test_world_gates_in_the_other_lane_are_charged(tmp_path, closer) -> None:
    """Blue (assigned the right lane) driven along the left lane: gates there cost -2 each;
    every gate is paid once, in one lane or the other."""
    world = closer(_world(tmp_path, "[obstacles]\nmode = 'none'\n"))
    world.reset(0)
    pilot = LaneKeepingPilot(world, 0, lane=1)
    pilot.reset()
    own = other = 0.0
    for _ in range(300):
        res = world.step(pilot.actions().reshape(1, 1, 2))
        own += res.terms[0, 0, TERM_INDEX["checkpoint_own"]]
        other += res.terms[0, 0, TERM_INDEX["checkpoint_other"]]
        assert res.crash[0, 0] == CRASH_NONE
    gates = world.track.gate_s_m
    n_gates = int(np.sum((gates > world.track.start_s_m) & (gates <= world.vehicles.best_s[0])))
    assert n_gates > 30
    assert own + other / -2.0 == n_gates
    assert other / -2.0 >= n_gates - 4  # after the lane change every gate is the other lane's
    assert world.vehicles.d[0] > 0.0  # in the left lane


def test_world_crash_restart_does_not_pay_gates_again(tmp_path, closer) -> None:
    body = "[obstacles]\nmode = 'none'\n[rewards]\nprogress_per_m = 1.0\n"
    world = closer(_world(tmp_path, body))
    world.reset(0)
    s_start = float(world.vehicles.s[0])
    pilot = LaneKeepingPilot(world, 0)
    pilot.reset()
    sums = np.zeros(len(TERMS))

    def drive(n: int, action=None) -> None:
        nonlocal sums
        for _ in range(n):
            act = pilot.actions() if action is None else np.array([action])
            res = world.step(act.reshape(1, 1, 2))
            sums += res.terms[0, 0]
            if action is not None and res.crash[0, 0] != CRASH_NONE:
                return

    drive(120)
    best = float(world.vehicles.best_s[0])
    assert best > 60.0
    drive(200, action=(1.0, 1.0))  # full left lock into the border
    veh = world.vehicles
    assert veh.crashes[0].sum() == 1 and veh.s[0] == pytest.approx(s_start, abs=1e-6)
    paid = sums[TERM_INDEX["checkpoint_own"]]
    drive(60)  # back along the same stretch: nothing new to be paid yet
    assert float(world.vehicles.s[0]) < best
    assert sums[TERM_INDEX["checkpoint_own"]] == paid
    drive(200)
    gates = world.track.gate_s_m
    expected = int(np.sum((gates > s_start) & (gates <= world.vehicles.best_s[0])))
    paid_all = sums[TERM_INDEX["checkpoint_own"]] + sums[TERM_INDEX["checkpoint_other"]] / -2
    assert paid_all == expected
    # progress shaping pays each metre once: best s minus the start
    progress = sums[TERM_INDEX["progress"]]
    assert progress == pytest.approx(world.vehicles.best_s[0] - s_start, rel=1e-9)
    assert sums[TERM_INDEX["hit_border"]] == -10.0
    assert np.allclose(sums, world.vehicles.term_sums[0])


def test_world_finish_detection(tmp_path, closer) -> None:
    world = closer(_world(tmp_path, "[obstacles]\nmode = 'none'\n[rewards]\nfinish = 42.0\n"))
    world.reset(0)
    pilot = LaneKeepingPilot(world, 0)
    pilot.reset()
    finish = world.track.finish_s_m
    for _ in range(1500):
        prev_s = float(world.vehicles.s[0])
        res = world.step(pilot.actions().reshape(1, 1, 2))
        if res.finished_now[0, 0]:
            break
        assert res.terms[0, 0, TERM_INDEX["finish"]] == 0.0
    assert prev_s < finish <= world.vehicles.s[0]
    assert res.terms[0, 0, TERM_INDEX["finish"]] == 42.0
    assert res.done[0, 0] and res.over[0] and not res.truncated[0]
    assert world.vehicles.status[0] == FINISHED
    assert world.vehicles.finish_step[0] == world.steps[0]
    assert "w0_blue" not in world.sumo.bridge.vehicles.controlled_ids  # out of SUMO once finished
    assert world.vehicles.term_sums[0, TERM_INDEX["time"]] == pytest.approx(-0.1 * world.steps[0])


def test_world_time_weight_from_the_scenario(tmp_path, closer) -> None:
    world = closer(_world(tmp_path, "[rewards]\ntime_per_s = -3.0\nsmooth = 0.0\n"))
    world.reset(0)
    for _ in range(5):
        res = world.step(np.zeros((1, 1, 2)))
        assert res.terms[0, 0, TERM_INDEX["time"]] == pytest.approx(-0.3)
        assert res.reward[0, 0] == pytest.approx(-0.3)
