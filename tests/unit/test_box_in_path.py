"""The `box_in_path` shaping term (`cosim.world.shaping`): what a box ahead costs, by how
centred on it and how close the car is, and that a passed box or one in the other lane
costs nothing."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.rewards import CRASH_NONE, CRASH_OBSTACLE, TERM_INDEX, TERMS
from cosim.world.shaping import LATERAL_MARGIN_M, box_in_path_step

COL = TERM_INDEX["box_in_path"]
HALF_LEN, HALF_WID = 2.0, 0.9  # the car
BOX = (100.0, -1.75, 1.0, 1.0)  # s, d, half length, half width [m]
NO_END = (False, np.array([CRASH_NONE]), np.zeros(1, dtype=np.bool_))  # zero_at_end off


def _term(s_m: float, d_m: float, racing: bool = True, boxes=(BOX,), horizon_m=30.0) -> float:
    terms = np.full((1, len(TERMS)), np.nan)
    terms[0, :COL] = 0.0
    sums = np.zeros((1, len(TERMS)))
    reward = np.array([1.0])
    table = np.array(boxes, dtype=float).reshape(1, -1, 4)
    box_in_path_step(
        1, np.array([s_m]), np.array([d_m]), np.array([racing]), np.array([5]),
        np.array([HALF_LEN]), np.array([HALF_WID]), table, np.array([len(boxes)]),
        horizon_m, -0.5, 0.0, np.full(1, np.nan), COL, terms, sums, reward, *NO_END,
    )  # fmt: skip
    assert sums[0, COL] == terms[0, COL] and reward[0] == pytest.approx(1.0 + terms[0, COL])
    return float(terms[0, COL])


def test_centred_at_contact_costs_the_full_weight() -> None:
    contact_s = BOX[0] - BOX[2] - HALF_LEN
    assert _term(contact_s, BOX[1]) == pytest.approx(-0.5)


def test_cost_falls_with_distance_and_vanishes_past_the_horizon() -> None:
    contact_s = BOX[0] - BOX[2] - HALF_LEN
    near, mid = _term(contact_s - 5.0, BOX[1]), _term(contact_s - 20.0, BOX[1])
    assert -0.5 < near < mid < 0.0
    assert mid == pytest.approx(-0.5 * (1.0 - 20.0 / 30.0))
    assert _term(contact_s - 31.0, BOX[1]) == 0.0


def test_a_partial_dodge_pays_in_part_and_the_other_lane_costs_nothing() -> None:
    s = BOX[0] - 20.0
    reach = BOX[3] + HALF_WID + LATERAL_MARGIN_M
    costs = [_term(s, BOX[1] + dy) for dy in (0.0, 0.5, 1.0, 1.5, 2.0, reach)]
    assert costs == sorted(costs) and costs[0] < costs[2] < 0.0 and costs[-1] == 0.0
    assert _term(s, 1.75) == 0.0  # the box is in the right lane, the car in the left


def test_passed_boxes_non_racing_cars_and_the_nearest_threat() -> None:
    assert _term(BOX[0] + 2 * BOX[2] + 2 * HALF_LEN + 0.1, BOX[1]) == 0.0
    assert _term(BOX[0] - 10.0, BOX[1], racing=False) == 0.0
    far = (BOX[0] + 25.0, BOX[1], 1.0, 1.0)
    assert _term(BOX[0] - 10.0, BOX[1], boxes=(far, BOX)) == _term(BOX[0] - 10.0, BOX[1])


def test_the_potential_form_pays_each_change_and_sums_to_last_minus_first() -> None:
    """Potential-based: nothing on the first step (or after not racing), then the weight
    times the change of exposure; the sum telescopes to the last minus the first."""
    n_steps, weight = 12, -10.0
    table = np.array([BOX], dtype=float).reshape(1, 1, 4)
    previous = np.full(1, np.nan)
    sums = np.zeros((1, len(TERMS)))
    paid, seen = [], []
    for k in range(n_steps):
        s_m = BOX[0] - 28.0 + 2.0 * k
        d_m = BOX[1] + 0.15 * k  # a dodge under way
        terms = np.zeros((1, len(TERMS)))
        box_in_path_step(
            1, np.array([s_m]), np.array([d_m]), np.array([k != 6]), np.array([k + 1]),
            np.array([HALF_LEN]), np.array([HALF_WID]), table, np.array([1]), 30.0, 0.0,
            weight, previous, COL, terms, sums, np.zeros(1), *NO_END,
        )  # fmt: skip
        paid.append(float(terms[0, COL]))
        seen.append(float(previous[0]))
    assert paid[0] == 0.0 and paid[6] == 0.0 and paid[7] == 0.0  # first, not racing, after
    assert np.isnan(seen[6]) and all(paid[k] > 0.0 for k in (8, 9, 10, 11))  # dodging pays
    assert sum(paid[:6]) == pytest.approx(weight * (seen[5] - seen[0]))
    assert sum(paid[7:]) == pytest.approx(weight * (seen[-1] - seen[7]))


def _approach(weight: float, ended_at_contact: bool | None) -> tuple[list[float], float]:
    """A car driving straight into the box: the potential term of each step and the last
    exposure; `ended_at_contact`: the run ends at the last step (None: the option off)."""
    table = np.array([BOX], dtype=float).reshape(1, 1, 4)
    previous, sums, paid = np.full(1, np.nan), np.zeros((1, len(TERMS))), []
    contact_s = BOX[0] - BOX[2] - HALF_LEN
    steps = [contact_s - 25.0 + 5.0 * k for k in range(6)]  # the last one at contact
    for k, s_m in enumerate(steps):
        terms = np.zeros((1, len(TERMS)))
        last = k == len(steps) - 1
        crashed = CRASH_OBSTACLE if last and ended_at_contact else CRASH_NONE
        end = (ended_at_contact is not None, np.array([crashed]), np.zeros(1, dtype=np.bool_))
        box_in_path_step(
            1, np.array([s_m]), np.array([BOX[1]]), np.array([True]), np.array([k + 1]),
            np.array([HALF_LEN]), np.array([HALF_WID]), table, np.array([1]), 30.0, 0.0,
            weight, previous, COL, terms, sums, np.zeros(1), *end,
        )  # fmt: skip
        paid.append(float(terms[0, COL]))
    return paid, float(previous[0])


def test_zero_at_end_refunds_the_exposure_of_a_run_that_ends_in_front_of_a_box() -> None:
    """Ng et al.'s terminal condition: with the potential 0 where the run ends, a crash
    into the box costs no shaping at all (only the crash), as a border crash; without
    it the box crash also pays weight x its last exposure (here the full weight)."""
    weight = -20.0
    kept, last = _approach(weight, None)
    assert last == pytest.approx(1.0) and sum(kept) == pytest.approx(weight * (1.0 - 1 / 6))
    zeroed, last_zeroed = _approach(weight, True)
    assert zeroed[:-1] == kept[:-1] and last_zeroed == 0.0
    assert sum(zeroed) == pytest.approx(0.0 - weight * (1.0 / 6))  # first exposure only
    assert _approach(weight, False) == (kept, last)  # not ended: the same as off
