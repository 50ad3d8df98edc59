"""The course generator's geometry: closed, in range, clear of itself, deterministic."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sumo_net.course import edge_shapes, render_sources
from sumo_net.design import Arc
from sumo_net.generator import (
    FEATURES,
    GeneratorParams,
    Kink,
    _advance,
    centre_points,
    draw_course,
    dubins_csc,
    min_clearance_m,
    signed_turn_rad,
)

SEEDS = range(12)


@pytest.fixture(scope="module")
def courses():
    return {s: draw_course(s) for s in SEEDS}


def test_courses_close_tangentially_and_keep_the_rules(courses) -> None:
    p = GeneratorParams()
    for seed, c in courses.items():
        x, y, _ = _advance(c.atoms, 0.0, 0.0, 0.0)
        assert math.hypot(x, y) < 1e-6, seed
        turns = sum(signed_turn_rad(a) for a in c.atoms)
        assert abs(abs(turns) - 2 * math.pi) < 1e-6, seed  # one loop, either way round
        assert p.min_length_m <= c.length_m <= p.max_length_m
        assert c.min_lane_radius_m >= p.min_radius_m - 1e-9
        assert min_clearance_m(c.atoms, 2 * p.lane_width_m) >= p.min_clearance_m
        kinks = [a for a in c.atoms if isinstance(a, Kink)]
        assert all(20.0 <= k.angle_deg <= p.max_kink_deg for k in kinks)


def test_every_feature_and_both_turn_directions_occur(courses) -> None:
    seen = {f for c in courses.values() for f in c.features}
    assert set(FEATURES) <= seen
    arcs = [a for c in courses.values() for a in c.atoms if isinstance(a, Arc)]
    assert {a.turn for a in arcs} == {"left", "right"}
    tight = min(a.radius_m - 1.75 for a in arcs)
    assert 15.0 <= tight < 17.0  # the generator does reach the tightest radius


def test_same_seed_same_course_and_sources() -> None:
    a, b = draw_course(5), draw_course(5)
    assert a == b
    assert render_sources(a) == render_sources(b)
    assert draw_course(6).atoms != a.atoms


def test_edges_are_short_and_meet_end_to_start() -> None:
    shapes = edge_shapes(draw_course(3))
    for a, b in zip(shapes, shapes[1:] + shapes[:1], strict=True):
        assert np.allclose(a[-1], b[0])
        seg = np.hypot(*np.diff(a, axis=0).T)
        assert seg.sum() <= 25.0 + 1e-6
        assert seg.min() > 1e-3


def test_dubins_reaches_the_goal_pose() -> None:
    for goal in [(100.0, 50.0, 1.0), (-40.0, 10.0, -2.5), (5.0, 80.0, math.pi)]:
        path = dubins_csc((0.0, 0.0, 0.3), goal, 20.0)
        assert path is not None
        x, y, yaw = _advance(path, 0.0, 0.0, 0.3)
        assert math.hypot(x - goal[0], y - goal[1]) < 1e-6
        assert abs(math.remainder(yaw - goal[2], 2 * math.pi)) < 1e-9


def test_clearance_sees_a_figure_eight() -> None:
    # two full circles that touch: the centre lines cross at the origin
    eight = (Arc(30.0, 359.9, "left"), Arc(30.0, 359.9, "right"))
    assert min_clearance_m(eight, 7.0) < 0
    assert len(centre_points(eight)) > 300


@pytest.mark.parametrize(
    ("kw", "word"),
    [
        ({"max_length_m": 1500.0}, "length"),
        ({"min_length_m": 300.0}, "length"),
        ({"min_radius_m": 10.0}, "radius"),
        ({"features": ("loop",)}, "features"),
        ({"features": ()}, "features"),
    ],
)
def test_bad_params_are_refused(kw, word) -> None:
    with pytest.raises(ValueError, match=word):
        GeneratorParams(**kw)


def test_bad_seed_is_refused() -> None:
    with pytest.raises(ValueError, match="seed"):
        draw_course(-1)


def test_a_feature_subset_gives_only_those_features() -> None:
    c = draw_course(4, GeneratorParams(features=("arc", "straight")))
    assert set(c.features) <= {"arc", "straight", "closure"}
    assert not any(isinstance(a, Kink) for a in c.atoms)
