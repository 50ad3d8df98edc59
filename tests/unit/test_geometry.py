"""cosim.scene.polyline against analytic values: arcs, circles, an L-shaped polyline."""

from __future__ import annotations

import numpy as np
import pytest

from cosim.scene import polyline as geo
from cosim.scene import projection as proj


def _circle(radius: float, n: int, ccw: bool = True, span_rad: float = np.pi) -> np.ndarray:
    th = np.linspace(0.0, span_rad, n)
    pts = np.column_stack([radius * np.cos(th), radius * np.sin(th)])
    return pts if ccw else pts[:, ::-1] * [1.0, 1.0]  # mirror: swap x, y reverses the turn


L_SHAPE = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])


def test_arc_length_and_segments() -> None:
    poly = np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 10.0]])
    assert np.allclose(geo.arc_length(poly), [0.0, 5.0, 11.0])
    segs = geo.polyline_to_segments(poly)
    assert segs.shape == (2, 4)
    assert np.array_equal(segs, [[0, 0, 3, 4], [3, 4, 3, 10]])


def test_resample_uniform_keeps_ends_and_stays_on_polyline() -> None:
    out = geo.resample(L_SHAPE, 0.3)
    assert np.array_equal(out[0], L_SHAPE[0]) and np.array_equal(out[-1], L_SHAPE[-1])
    s = geo.arc_length(geo.resample(L_SHAPE, 1.0))
    assert np.allclose(np.diff(s), 1.0)  # 20 m in 20 steps, corner is a vertex
    spacing = 20.0 / (len(out) - 1)
    assert spacing <= 0.3 and len(out) == 68  # ceil(20 / 0.3) = 67 steps
    on_first = np.isclose(out[:, 1], 0.0) & (out[:, 0] <= 10.0)
    on_second = np.isclose(out[:, 0], 10.0)
    assert np.all(on_first | on_second)
    with pytest.raises(ValueError, match="step_m"):
        geo.resample(L_SHAPE, 0.0)
    with pytest.raises(ValueError, match="zero length"):
        geo.resample(np.zeros((3, 2)), 1.0)


def test_headings_of_circle_and_l_shape() -> None:
    pts = _circle(10.0, 61)
    th = np.linspace(0.0, np.pi, 61)
    expect = np.angle(np.exp(1j * (th + np.pi / 2)))
    assert np.allclose(geo.headings(pts)[1:-1], expect[1:-1], atol=1e-12)
    assert np.allclose(geo.headings(L_SHAPE), [0.0, np.pi / 4, np.pi / 2])
    back = np.array([[0.0, 0.0], [-1.0, 0.0]])  # heading west is +pi, never -pi
    assert np.allclose(geo.headings(back), [np.pi, np.pi])


def test_offset_circle_gives_concentric_circle() -> None:
    pts = _circle(20.0, 181)  # counter-clockwise: left is towards the centre
    inner = geo.offset_polyline(pts, 3.0)
    outer = geo.offset_polyline(pts, np.full(len(pts), -3.0))
    assert np.allclose(np.hypot(*inner[1:-1].T), 17.0, atol=1e-9)
    assert np.allclose(np.hypot(*outer[1:-1].T), 23.0, atol=1e-9)
    seg = pts[1] - pts[0]  # the end normal is the first segment's own normal
    assert np.allclose(inner[0], pts[0] + 3.0 * np.array([-seg[1], seg[0]]) / np.hypot(*seg))
    with pytest.raises(ValueError, match="d_left_m"):
        geo.offset_polyline(pts, np.zeros(3))


@pytest.mark.parametrize("span", [1, 3])
def test_curvature_of_arcs_is_exact(span: int) -> None:
    left = _circle(15.0, 120)
    assert np.allclose(geo.curvature(left, span), 1.0 / 15.0, rtol=1e-9)
    right = left[::-1]  # the same arc driven clockwise
    assert np.allclose(geo.curvature(right, span), -1.0 / 15.0, rtol=1e-9)
    th = np.sort(np.random.default_rng(3).uniform(0.0, 1.0, 50))  # uneven spacing
    uneven = np.column_stack([80 * np.cos(th), 80 * np.sin(th)])
    assert np.allclose(geo.curvature(uneven, span), 1.0 / 80.0, rtol=1e-9)
    assert np.allclose(geo.curvature(np.column_stack([np.arange(9.0), np.zeros(9)])), 0.0)


def test_curvature_of_straight_then_arc_switches_at_the_joint() -> None:
    straight = np.column_stack([np.linspace(-10.0, 0.0, 21), np.full(21, -20.0)])
    th = np.linspace(-np.pi / 2, 0.0, 60)
    arc = np.column_stack([20 * np.cos(th), 20 * np.sin(th)])
    k = geo.curvature(np.concatenate([straight, arc[1:]]), 2)
    assert np.allclose(k[:18], 0.0) and np.allclose(k[24:], 0.05)


def test_project_known_points_on_l_shape() -> None:
    fine = geo.resample(L_SHAPE, 0.5)  # the corner (10, 0) stays a vertex
    s_ref = geo.arc_length(fine)
    pts = np.array(
        [
            [5.25, 2.0],  # left of the first leg
            [5.25, -3.0],  # right of it
            [12.0, 5.25],  # right of the northbound leg
            [-2.0, 1.0],  # before the start: s extrapolates
            [10.0, 13.0],  # past the end
            [12.0, -2.0],  # outside the corner: on the corner's bisector normal
        ]
    )
    s, d, idx = proj.project_points(fine, s_ref, pts)
    assert np.allclose(s, [5.25, 5.25, 15.25, -2.0, 23.0, 10.0])
    assert np.allclose(d, [2.0, -3.0, -2.0, 1.0, 0.0, -2.0 * np.sqrt(2.0)])
    assert list(idx) == [10, 10, 30, 0, 39, 19]
    assert np.allclose(proj.point_at(fine, s_ref, s, d), pts)
    # on the coarse L the ends and the corner bisector are exact too
    s_c, d_c, _ = proj.project_points(L_SHAPE, geo.arc_length(L_SHAPE), pts[3:])
    assert np.allclose(s_c, s[3:]) and np.allclose(d_c, d[3:])


def test_project_circle_points_radially_and_round_trip() -> None:
    th_v = np.linspace(0.0, 1.5 * np.pi, 400)
    ref = _circle(30.0, 400, span_rad=1.5 * np.pi)
    s_ref = geo.arc_length(ref)
    th, r = th_v[5:395:10], np.linspace(24.0, 36.0, 39)  # points on vertex normals
    s, d, _ = proj.project_points(ref, s_ref, np.column_stack([r * np.cos(th), r * np.sin(th)]))
    assert np.allclose(d, 30.0 - r, atol=1e-9)  # left of a ccw circle = towards the centre
    assert np.allclose(s, s_ref[5:395:10], atol=1e-9)
    # between vertices the frame stays radial: the foot and the point are on one ray
    p = np.array([[27.0 * np.cos(0.3), 27.0 * np.sin(0.3)]])
    s1, d1, _ = proj.project_points(ref, s_ref, p)
    foot = proj.point_at(ref, s_ref, s1, 0.0)[0]
    assert foot[0] * p[0, 1] - foot[1] * p[0, 0] == pytest.approx(0.0, abs=1e-9)
    assert d1[0] == pytest.approx(np.hypot(*foot) - 27.0, abs=1e-9)
    rng = np.random.default_rng(0)
    ss, dd = rng.uniform(0.0, s_ref[-1], 200), rng.uniform(-8.0, 8.0, 200)
    s2, d2, _ = proj.project_points(ref, s_ref, proj.point_at(ref, s_ref, ss, dd))
    assert np.allclose(s2, ss, atol=1e-9) and np.allclose(d2, dd, atol=1e-9)


def test_hinted_search_is_local() -> None:
    ref = geo.resample(np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 20.0], [0.0, 20.0]]), 0.5)
    s_ref, nrm = geo.arc_length(ref), geo.normals(ref)
    pts = np.array([[50.0, 3.0], [50.0, 17.0]])  # near the first leg / the last leg
    s_g, d_g, i_g = proj.project_points(ref, s_ref, pts, normals=nrm)
    assert np.allclose(s_g, [50.0, 170.0]) and np.allclose(d_g, [3.0, 3.0])  # west: left = south
    s_h, d_h, i_h = proj.project_points(ref, s_ref, pts, hint=i_g + 7, window=20, normals=nrm)
    assert np.allclose(s_h, s_g) and np.allclose(d_h, d_g) and np.array_equal(i_h, i_g)
    # hint on the first leg for the point near the last leg: the local answer is the first leg
    s_l, d_l, _ = proj.project_points(ref, s_ref, pts[1:], hint=i_g[:1], window=20)
    assert s_l[0] == pytest.approx(50.0) and d_l[0] == pytest.approx(17.0)
    with pytest.raises(ValueError, match="hint"):
        proj.project_points(ref, s_ref, pts, hint=np.zeros(3, dtype=int))


def test_project_sequence_matches_global() -> None:
    ref = geo.resample(_circle(12.0, 50, span_rad=2 * np.pi - 0.5), 0.5)
    s_ref = geo.arc_length(ref)
    chain = geo.offset_polyline(ref, -2.5)[::2]  # outside of the circle, in driving order
    s_q, d_q, i_q = proj.project_sequence(ref, s_ref, chain, window=10)
    s_g, d_g, i_g = proj.project_points(ref, s_ref, chain)
    assert np.allclose(s_q, s_g) and np.allclose(d_q, d_g) and np.array_equal(i_q, i_g)
    assert np.allclose(d_q[1:-1], -2.5)


def test_input_checks() -> None:
    with pytest.raises(ValueError, match=r"shape \(P, 2\)"):
        geo.arc_length(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="NaN"):
        geo.headings(np.array([[0.0, 0.0], [np.nan, 1.0]]))
    with pytest.raises(ValueError, match="ref_s"):
        proj.project_points(L_SHAPE, np.zeros(2), np.zeros((1, 2)))
    with pytest.raises(ValueError, match="points"):
        proj.project_points(L_SHAPE, geo.arc_length(L_SHAPE), np.zeros(2))
    with pytest.raises(ValueError, match="span"):
        geo.curvature(L_SHAPE, 0)
    assert np.array_equal(geo.dedupe(np.array([[0, 0], [0, 1e-9], [1, 0]])), [[0, 0], [1, 0]])
