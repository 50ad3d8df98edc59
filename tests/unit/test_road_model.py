"""The road model on networks of the kinds real courses have (built here with netconvert):
coarse polylines with 20-40 deg vertices, smooth courses with hairpins, an OSM extract.

Properties, over seeded random shapes: every point of each lane centre line is at least half
a lane width from both borders; the borders never cross themselves; each gate crosses its
lane's centre line once; (s, d) round-trips across the road.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import track_courses as tc

from cosim.scene import lane_lines as lines
from cosim.scene import polyline as geo
from cosim.scene.lane_plan import lane_plan
from cosim.scene.track import Track, load_track
from cosim.vehicle.dynamics import VehicleParams
from sumo_net import build, design
from sumo_net.design import Arc, Straight

GRID_TOL_M = 0.03  # lines are sampled on the 0.5 m grid: a sharp corner is cut by < 3 cm


def seg_dist(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance [m] of each point to the polyline (brute force)."""
    a, b = poly[:-1], poly[1:]
    ab = b - a
    l2 = np.maximum((ab**2).sum(1), 1e-12)
    out = np.empty(len(pts))
    for i in range(0, len(pts), 256):
        p = pts[i : i + 256, None, :]
        t = np.clip(((p - a) * ab).sum(2) / l2, 0.0, 1.0)
        out[i : i + 256] = np.sqrt(((p - (a + t[..., None] * ab)) ** 2).sum(2)).min(1)
    return out


def crossings(p0: np.ndarray, p1: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """For each segment p0[k]-p1[k], how many segments of poly it properly crosses."""
    a, b = poly[:-1], poly[1:]
    r = (p1 - p0)[:, None, :]
    s_ = (b - a)[None, :, :]
    qp = a[None, :, :] - p0[:, None, :]
    den = r[..., 0] * s_[..., 1] - r[..., 1] * s_[..., 0]
    with np.errstate(all="ignore"):
        t = (qp[..., 0] * s_[..., 1] - qp[..., 1] * s_[..., 0]) / den
        u = (qp[..., 0] * r[..., 1] - qp[..., 1] * r[..., 0]) / den
    return ((den != 0) & (t >= 0) & (t <= 1) & (u >= 0) & (u < 1)).sum(1)


def self_crossings(poly: np.ndarray) -> int:
    """Proper crossings between non-adjacent segments of a polyline."""
    n = 0
    for i in range(len(poly) - 3):
        n += int(crossings(poly[i : i + 1], poly[i + 1 : i + 2], poly[i + 2 :])[0])
    return n


def assert_road_holds(t: Track) -> None:
    """The issue's properties, on one track."""
    for k in range(t.n_lanes):
        half = t.lane_widths_m[k] / 2.0
        for border in (t.right_border, t.left_border):
            gap = seg_dist(t.lane_centres[k], border) - half
            assert gap.min() > -GRID_TOL_M, (k, float(gap.min()), float(t.s[np.argmin(gap)]))
        g = t.gate_segments(k)
        n = crossings(g[:, :2], g[:, 2:], t.lane_centres[k])
        assert np.all(n == 1), (k, t.gate_s_m[n != 1])
    for border in (t.right_border, t.left_border):
        assert self_crossings(border) == 0
    width = t.left_border_d_m - t.right_border_d_m
    assert width.min() > 0.99 * t.lane_widths_m.sum(axis=0).min() - GRID_TOL_M
    rng = np.random.default_rng(0)
    s = rng.uniform(0.0, t.length_m, 400)
    d = rng.uniform(-0.99, 0.99, 400) * np.interp(
        s, t.s, np.maximum(-t.right_border_d_m, t.left_border_d_m)
    )
    d = np.clip(d, np.interp(s, t.s, t.right_border_d_m), np.interp(s, t.s, t.left_border_d_m))
    ps, pd, _ = t.project(np.column_stack(t.point_at(s, d)))
    assert np.allclose(ps, s, atol=1e-5) and np.allclose(pd, d, atol=1e-5)


def _coarse(rng: np.random.Generator) -> list[tc.Edge]:
    n = int(rng.integers(10, 16))
    turns = rng.uniform(20.0, 40.0, n) * rng.choice([-1.0, 1.0], n)
    turns[rng.random(n) < 0.2] = 0.0
    return tc.polyline_edges(list(turns), float(rng.uniform(18.0, 30.0)), int(rng.integers(1, 4)))


def _smooth(rng: np.random.Generator) -> list[tc.Edge]:
    pieces: list = [Straight(30.0)]
    for _ in range(4):
        radius = float(rng.uniform(tc.lane_centre_radius(15.0), 40.0))
        turn = str(rng.choice(["left", "right"]))
        pieces += [
            Arc(radius, float(rng.uniform(45.0, 120.0)), turn),
            Straight(float(rng.uniform(5.0, 30.0))),
        ]
    return tc.piece_edges(pieces)


@pytest.mark.parametrize("seed", range(4))
def test_coarse_polylines_hold(tmp_path: Path, seed: int) -> None:
    edges = _coarse(np.random.default_rng(seed))
    net = tc.write_course(tmp_path, edges)
    assert_road_holds(Track.from_net(net, tc.chain_route(net)))


@pytest.mark.parametrize("seed", range(3))
def test_smooth_courses_hold(tmp_path: Path, seed: int) -> None:
    net = tc.write_course(tmp_path, _smooth(np.random.default_rng(100 + seed)))
    assert_road_holds(Track.from_net(net, tc.chain_route(net)))


def test_left_hairpin_and_chicane_hold(tmp_path: Path) -> None:
    for name, pieces in (("hairpin", tc.LEFT_HAIRPIN), ("chicane", tc.CHICANE)):
        net = tc.write_course(tmp_path / name, tc.piece_edges(pieces))
        t = Track.from_net(net, tc.chain_route(net))
        assert_road_holds(t)
        # the 15 m arcs at the inner lane centre are measured as such
        radius = 1.0 / np.abs(t.lane_curvature).max()
        assert 14.0 < radius < 15.5


def test_osm_extract_holds(tmp_path: Path) -> None:
    net = tc.osm_course(tmp_path)
    route = tc.chain_route(net)
    t = Track.from_net(net, route)
    assert len(route) == 3 and t.n_lanes == 2
    assert_road_holds(t)


def test_the_urban_track_is_unchanged() -> None:
    # the borders, lanes and reference stay on the urban track's design (within 1 cm)
    t = load_track(build.urban_track_net(), tuple(design.route()))
    assert np.allclose(t.lane_offsets_m, [[-1.75], [1.75]], atol=0.01)
    assert np.allclose(t.right_border_d_m, -3.5, atol=0.01)
    assert np.allclose(t.left_border_d_m, 3.5, atol=0.01)
    for k in range(2):  # the drivable line is the lane centre (its turns are all >= 13 m)
        plan = lane_plan(t, k, VehicleParams().width_m)
        assert np.abs(plan.d_m - t.lane_offsets_m[k]).max() < 0.05
    assert_road_holds(t)


def test_drivable_line_rounds_sharp_vertices_within_the_lane(tmp_path: Path) -> None:
    net = tc.write_course(tmp_path, tc.polyline_edges([40.0, -40.0, 30.0, 0.0], 25.0, 2))
    t = Track.from_net(net, tc.chain_route(net))
    width = VehicleParams().width_m
    for k in range(2):
        plan = lane_plan(t, k, width)
        assert np.abs(plan.d_m - t.lane_offsets_m[k]).max() <= plan.corridor_m + 1e-9
        radius, _ = plan.tightest(t.s, t.start_s_m, t.finish_s_m)
        # a 40 deg corner rounded within (3.5 - 1.6) / 2 - 0.3 = 0.65 m: R = 0.65 / (sec 20 - 1)
        assert 8.5 < radius < 10.5, radius
    # the centre line itself has the kink
    assert 1.0 / np.abs(t.lane_curvature).max() < 3.0


def test_offset_mitered_keeps_the_distance_and_drops_folds() -> None:
    corner = np.array([[0.0, 0.0], [20.0, 0.0], [20.0 + 20 * np.cos(0.6), 20 * np.sin(0.6)]])
    for d in (-1.75, 1.75, 3.5):
        off = geo.resample(lines.offset_mitered(corner, d), 0.1)
        dist = seg_dist(off, corner)  # parallel segments at |d|, the outer miter further out
        assert dist.min() > abs(d) - 1e-6 and np.median(dist) == pytest.approx(abs(d))
    # a corner cut into two 45 deg vertices 0.7 m apart, tighter than the offset: the inside
    # offset folds back over itself there, and the fold is dropped
    cut = np.array([[0.0, 0.0], [10.0, 0.0], [10.5, 0.5], [10.5, 10.0]])
    raw, _ = lines._miter_points(cut, np.full(3, 2.0))
    assert self_crossings(raw) == 1
    off = lines.offset_mitered(cut, 2.0)
    assert self_crossings(off) == 0
    assert seg_dist(geo.resample(off, 0.1), cut).min() > 2.0 - 0.05


def test_smooth_frame_bounds_the_turn_rate() -> None:
    corner = np.array([[0.0, 0.0], [20.0, 0.0], [20.0, 20.0]])
    frame = lines.smooth_frame(corner, 0.5, 5.5)
    assert lines.turn_rate(frame).max() <= 1.001 / 5.5
    assert np.allclose(frame[[0, -1]], corner[[0, -1]])
