"""cosim.scene.track on the urban track and on networks this file builds itself with our builder."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

from cosim.errors import NetworkError
from cosim.scene import polyline as geo
from cosim.scene.track import Track, load_track
from sumo_net import build, design

ROUTE = tuple(design.route())
HALF_M = 1.75  # half lane width of the urban track [m]


# ------------------------------------------------------------------ fixtures


def _write_net(
    folder: Path,
    edges: Sequence[tuple[str, np.ndarray, int]],
    width_m: float,
    extra_args: Sequence[str] = (),
) -> Path:
    """Build a chain of edges (id, centre-line shape, lanes) with our builder into folder."""
    folder.mkdir(parents=True, exist_ok=True)

    def fmt(pts: np.ndarray) -> str:
        return " ".join(f"{x:.4f},{y:.4f}" for x, y in pts)

    ends = [edges[0][1][0]] + [shape[-1] for _, shape, _ in edges]
    nodes = "".join(
        f'<node id="n{i}" x="{p[0]:.4f}" y="{p[1]:.4f}"/>\n' for i, p in enumerate(ends)
    )
    edg = "".join(
        f'<edge id="{eid}" from="n{i}" to="n{i + 1}" type="t" numLanes="{lanes}"'
        f' spreadType="center" shape="{fmt(shape)}"/>\n'
        for i, (eid, shape, lanes) in enumerate(edges)
    )
    (folder / "t.nod.xml").write_text(f"<nodes>\n{nodes}</nodes>\n")
    (folder / "t.edg.xml").write_text(f"<edges>\n{edg}</edges>\n")
    (folder / "t.typ.xml").write_text(
        f'<types><type id="t" numLanes="3" width="{width_m}" speed="13.9" priority="1"/></types>\n'
    )
    return build.build_network(
        folder / "t.nod.xml",
        folder / "t.edg.xml",
        folder / "t.typ.xml",
        folder / "t.net.xml",
        extra_args=extra_args,
    )


def _three_lane_edges(kink_rad: float = 0.0) -> list[tuple[str, np.ndarray, int]]:
    """L-then-S road: 60 m east, left R30 90 deg, then 10 m + right R40 60 deg + 20 m."""
    a, x, y, yaw = design.sample_pieces([design.Straight(60.0)], 0.0, 0.0, 0.0)
    b, x, y, yaw = design.sample_pieces([design.Arc(30.0, 90.0, "left")], x, y, yaw)
    pieces = [design.Straight(10.0), design.Arc(40.0, 60.0, "right"), design.Straight(20.0)]
    c, *_ = design.sample_pieces(pieces, x, y, yaw - kink_rad)
    return [("a", a, 3), ("b", b, 3), ("c", c, 3)]


@pytest.fixture(scope="module")
def urban() -> Track:
    return load_track(build.urban_track_net(), ROUTE)


@pytest.fixture(scope="module")
def three_lane(tmp_path_factory: pytest.TempPathFactory) -> Track:
    net = _write_net(tmp_path_factory.mktemp("three"), _three_lane_edges(), 3.2)
    return Track.from_net(net, ["a", "b", "c"], start_s_m=2.0, gate_spacing_m=4.0)


def _max_gap_ok(track: Track, border: np.ndarray, d_border: np.ndarray, tol_m: float) -> bool:
    """Consecutive border points no further apart than the grid step stretched by curvature."""
    gaps = np.hypot(*np.diff(border, axis=0).T)
    kappa = np.abs(geo.curvature(track.reference, 1))
    bound = np.diff(track.s) * (1.0 + np.abs(d_border[:-1]) * np.maximum(kappa[:-1], kappa[1:]))
    return bool(np.all(gaps <= bound + np.abs(np.diff(d_border)) + tol_m))


# ------------------------------------------------------------------ the urban track


def test_urban_length_lanes_and_lines(urban: Track) -> None:
    assert 590.0 <= urban.length_m <= 620.0
    assert urban.length_m == urban.s[-1] and urban.s[0] == 0.0
    assert urban.n_lanes == 2 and urban.route == ROUTE
    assert urban.ds_m <= 0.5 and np.allclose(
        np.diff(urban.s), urban.ds_m, rtol=3e-3
    )  # chords across the net's arc vertices are a little shorter than the arc
    assert np.allclose(urban.lane_widths_m, 3.5)
    assert np.allclose(urban.lane_offsets_m[0], -HALF_M, atol=0.01)
    assert np.allclose(urban.lane_offsets_m[1], HALF_M, atol=0.01)
    assert np.allclose(urban.right_border_d_m, -3.5, atol=0.01)
    assert np.allclose(urban.left_border_d_m, 3.5, atol=0.01)
    # the same, measured in the world: distances of the lines from the reference
    for line, d in (
        (urban.lane_centres[0], -HALF_M),
        (urban.lane_centres[1], HALF_M),
        (urban.right_border, -3.5),
        (urban.left_border, 3.5),
    ):
        _, dd, _ = urban.project(line)
        assert np.allclose(dd, d, atol=0.01)
    assert np.allclose(urban.reference[0], [0.0, 0.0], atol=1e-3)  # first edge's start
    assert urban.reference_yaw[0] == pytest.approx(0.0, abs=1e-6)


def test_urban_borders_are_continuous(urban: Track) -> None:
    for border, d in (
        (urban.right_border, urban.right_border_d_m),
        (urban.left_border, urban.left_border_d_m),
    ):
        gaps = np.hypot(*np.diff(border, axis=0).T)
        # 0.5 m grid: only the outer side of the R15 turns stretches to 0.5 * 18.5 / 15 m
        assert gaps.max() < 0.5 * (15.0 + 3.5) / 15.0 + 0.005
        assert _max_gap_ok(urban, border, d, 0.005)
        straight = np.abs(urban.lane_curvature[0]) < 1e-6
        assert gaps[straight[:-1]].max() < 0.6
    # around each junction (section ends) gaps stay below 0.6 m
    lengths = [sum(design.piece_length_m(p) for p in s.pieces) for s in design.URBAN_TRACK]
    joints = np.cumsum(lengths)
    for s_j in joints[:-1]:
        near = np.abs(urban.s[:-1] - s_j) < 3.0
        for border in (urban.right_border, urban.left_border):
            assert np.hypot(*np.diff(border, axis=0).T)[near].max() < 0.6


def test_urban_curvature_matches_design(urban: Track) -> None:
    s0 = 0.0
    checked = 0
    for sec in design.URBAN_TRACK:
        for piece in sec.pieces:
            length = design.piece_length_m(piece)
            inside = (urban.s > s0 + 0.1 * length) & (urban.s < s0 + 0.9 * length)
            if isinstance(piece, design.Arc):
                sign = 1.0 if piece.turn == "left" else -1.0
                ref_k = geo.curvature(urban.reference, 2)[inside]
                # raw 1 m stencil: the tiny junctions between an arc's edges add small kinks
                assert np.allclose(ref_k, sign / piece.radius_m, rtol=0.15)
                for lane, d in ((0, -HALF_M), (1, HALF_M)):
                    radius = piece.radius_m - sign * d  # the lane's own radius
                    assert np.allclose(urban.lane_curvature[lane][inside], sign / radius, rtol=0.05)
                checked += 1
            else:
                assert np.allclose(urban.lane_curvature[:, inside], 0.0, atol=1e-3)
            s0 += length
    assert checked == 6


def test_urban_round_trip_and_hinted_projection(urban: Track) -> None:
    rng = np.random.default_rng(7)
    s = rng.uniform(0.0, urban.length_m, 2000)
    d = rng.uniform(-3.5, 3.5, 2000)
    x, y = urban.point_at(s, d)
    ps, pd, idx = urban.project(np.column_stack([x, y]))
    assert np.allclose(ps, s, atol=1e-6) and np.allclose(pd, d, atol=1e-6)
    moved = np.column_stack(urban.point_at(s + 0.3, d))  # one step later, hinted
    hs, hd, _ = urban.project(moved, hint=idx)
    assert np.allclose(hs, s + 0.3, atol=1e-6) and np.allclose(hd, d, atol=1e-6)


def test_urban_poses_lanes_gates_and_lines(urban: Track) -> None:
    x, y, yaw = urban.pose_on_lane(0, 5.0)
    assert (x, y, yaw) == pytest.approx((5.0, -HALF_M, 0.0), abs=1e-6)
    x, y, yaw = urban.pose_on_lane(1, 5.0, d_extra_m=-0.5)
    assert (x, y) == pytest.approx((5.0, HALF_M - 0.5), abs=1e-6)
    s_end = urban.length_m - 1.0  # final straight heads east again
    _, _, yaw = urban.pose_on_lane(1, s_end)
    assert yaw == pytest.approx(0.0, abs=1e-4)
    xs, ys, yaws = urban.pose_on_lane(0, urban.s)
    assert np.allclose(np.column_stack([xs, ys]), urban.lane_centres[0], atol=1e-9)
    assert np.allclose(np.angle(np.exp(1j * (yaws - urban.reference_yaw))), 0.0, atol=0.01)
    assert list(urban.lane_of([100.0] * 5, [-3.0, -1.0, 1.0, 3.0, 3.6])) == [0, 0, 1, 1, -1]
    assert urban.lane_of(300.0, -3.51) == -1
    assert np.allclose(urban.lane_bounds(100.0), [[-3.5, 0.0], [0.0, 3.5]], atol=0.01)
    assert urban.start_s_m == 5.0
    assert urban.finish_s_m == pytest.approx(urban.length_m - 10.0)
    assert urban.gate_s_m[0] == pytest.approx(10.0)
    assert np.allclose(np.diff(urban.gate_s_m), 5.0) and urban.gate_s_m[-1] <= urban.finish_s_m
    assert urban.finish_s_m - urban.gate_s_m[-1] < 5.0
    for lane in (0, 1):
        gates = urban.gate_segments(lane)
        assert gates.shape == (len(urban.gate_s_m), 4)
        assert np.allclose(
            np.hypot(gates[:, 2] - gates[:, 0], gates[:, 3] - gates[:, 1]), 3.5, atol=0.02
        )
        gs, gd, _ = urban.project(gates[:, :2])
        assert np.allclose(gs, urban.gate_s_m, atol=1e-6)
        assert np.allclose(gd, -3.5 + 3.5 * lane, atol=0.01)
    start = urban.line_across(urban.start_s_m)
    assert np.allclose(start, [5.0, -3.5, 5.0, 3.5], atol=1e-6)
    finish = urban.line_across(urban.finish_s_m)
    assert np.hypot(finish[2] - finish[0], finish[3] - finish[1]) == pytest.approx(7.0, abs=0.02)
    with pytest.raises(ValueError, match="lane"):
        urban.gate_segments(2)


def test_urban_border_segments_and_readonly(urban: Track) -> None:
    segs = urban.border_segments
    n = len(urban.s) - 1
    assert segs.shape == (2 * n + 2, 4)
    assert np.array_equal(segs[:n, :2], urban.right_border[:-1])
    assert np.array_equal(segs[n : 2 * n, 2:], urban.left_border[1:])
    assert np.allclose(segs[-2], [*urban.right_border[0], *urban.left_border[0]])
    assert np.allclose(segs[-1], [*urban.right_border[-1], *urban.left_border[-1]])
    with pytest.raises(ValueError, match="read-only"):
        urban.s[0] = 1.0


def test_load_track_caches(urban: Track) -> None:
    assert load_track(build.urban_track_net(), list(ROUTE)) is urban
    other = load_track(build.urban_track_net(), ROUTE, gate_spacing_m=10.0)
    assert other is not urban and np.allclose(np.diff(other.gate_s_m), 10.0)


# ------------------------------------------------------------------ networks built here


def test_three_lane_network(three_lane: Track) -> None:
    t = three_lane
    assert t.n_lanes == 3
    assert np.allclose(t.lane_widths_m, 3.2)
    for lane, d in enumerate((-1.6, 1.6, 4.8)):
        assert np.allclose(t.lane_offsets_m[lane], d, atol=0.01)
    assert np.allclose(t.right_border_d_m, -3.2, atol=0.01)
    assert np.allclose(t.left_border_d_m, 6.4, atol=0.01)
    # the reference is the lane 0 / lane 1 divider, 1.6 m right of the road centre
    expect = 60.0 + 31.6 * np.pi / 2 + 10.0 + 38.4 * np.pi / 3 + 20.0
    assert t.length_m == pytest.approx(expect, abs=0.3)
    ref_k = geo.curvature(t.reference, 2)
    left_arc = (t.s > 65.0) & (t.s < 105.0)
    right_arc = (t.s > 125.0) & (t.s < 155.0)
    assert np.allclose(ref_k[left_arc], 1 / 31.6, rtol=0.05)
    assert np.allclose(ref_k[right_arc], -1 / 38.4, rtol=0.05)
    assert np.allclose(t.lane_curvature[2][left_arc], 1 / 26.8, rtol=0.05)
    assert np.allclose(t.lane_curvature[2][right_arc], -1 / 43.2, rtol=0.05)
    assert t.reference_yaw[-1] == pytest.approx(np.pi / 2 - np.pi / 3, abs=1e-3)
    for border, d in ((t.right_border, t.right_border_d_m), (t.left_border, t.left_border_d_m)):
        assert np.hypot(*np.diff(border, axis=0).T).max() < 0.6
        assert _max_gap_ok(t, border, d, 0.005)
    assert t.gate_s_m[0] == pytest.approx(6.0) and np.allclose(np.diff(t.gate_s_m), 4.0)
    assert np.allclose(
        np.hypot(*(t.gate_segments(2)[:, 2:] - t.gate_segments(2)[:, :2]).T), 3.2, atol=0.02
    )
    assert list(t.lane_of(30.0, [-3.0, 0.5, 4.0, 6.0, 7.0])) == [0, 1, 2, 2, -1]
    rng = np.random.default_rng(1)
    s, d = rng.uniform(0, t.length_m, 500), rng.uniform(-3.2, 6.4, 500)
    ps, pd, _ = t.project(np.column_stack(t.point_at(s, d)))
    assert np.allclose(ps, s, atol=1e-6) and np.allclose(pd, d, atol=1e-6)


@pytest.mark.parametrize("internal_links", [True, False])
def test_kinked_junction_with_and_without_internal_links(
    tmp_path: Path, internal_links: bool
) -> None:
    extra = () if internal_links else ("--no-internal-links", "true")
    net = _write_net(tmp_path, _three_lane_edges(kink_rad=0.35), 3.2, extra)
    t = Track.from_net(net, ["a", "b", "c"])
    assert t.n_lanes == 3
    for border, d in ((t.right_border, t.right_border_d_m), (t.left_border, t.left_border_d_m)):
        assert _max_gap_ok(t, border, d, 0.005)
        assert np.hypot(*np.diff(border, axis=0).T).max() < 2.5
    # the outer border is mitered at the kink (as SUMO builds lanes): it sticks out there by
    # up to 1 / cos(kink / 2) of the offset, never in
    assert np.all(t.left_border_d_m > 6.4 - 0.1)
    assert np.all(t.left_border_d_m < 6.4 / np.cos(0.35 / 2) + 0.1)
    rng = np.random.default_rng(2)
    s, d = rng.uniform(0, t.length_m, 300), rng.uniform(-2.5, 6.0, 300)
    ps, pd, _ = t.project(np.column_stack(t.point_at(s, d)))
    assert np.allclose(ps, s, atol=1e-6) and np.allclose(pd, d, atol=1e-6)


def test_lane_count_changes_along_the_route(tmp_path: Path) -> None:
    # 2 lanes, then 3 (the extra lane on the left: the edge is shifted by a lane), then 2
    a = np.array([[0.0, 0.0], [50.0, 0.0]])
    b = np.array([[50.0, 1.5], [100.0, 1.5]])
    c = np.array([[100.0, 0.0], [150.0, 0.0]])
    net = _write_net(tmp_path, [("a", a, 2), ("b", b, 3), ("c", c, 2)], 3.0)
    t = Track.from_net(net, ["a", "b", "c"])
    assert t.n_lanes == 2
    assert np.allclose(t.lane_offsets_m, [[-1.5], [1.5]], atol=0.01)
    assert np.allclose(t.right_border_d_m, -3.0, atol=0.01)
    mid = np.abs(t.s - 75.0) < 15.0
    assert np.allclose(t.left_border_d_m[mid], 6.0, atol=0.01)  # the real outer lane
    assert np.allclose(t.left_border_d_m[t.s < 40.0], 3.0, atol=0.01)
    assert list(t.lane_of(75.0, [-2.0, 1.0, 4.5, 6.5])) == [0, 1, 1, -1]
    assert list(t.lane_of(20.0, [4.5])) == [-1]


# ------------------------------------------------------------------ errors


def test_errors(tmp_path: Path) -> None:
    net = build.urban_track_net()
    with pytest.raises(NetworkError, match="not found"):
        Track.from_net(tmp_path / "missing.net.xml", ROUTE)
    with pytest.raises(NetworkError, match="not found"):
        load_track(tmp_path / "missing.net.xml", ROUTE)
    with pytest.raises(NetworkError, match="'nope' is not in the network"):
        Track.from_net(net, ["straight_1", "nope"])
    with pytest.raises(NetworkError, match="not connected"):
        Track.from_net(net, ["straight_1", "sharp_1"])
    with pytest.raises(NetworkError, match="internal"):
        Track.from_net(net, [":gentle_4_sharp_1_0"])
    with pytest.raises(NetworkError, match="empty"):
        Track.from_net(net, [])
    with pytest.raises(ValueError, match="sequence of edge ids"):
        Track.from_net(net, "straight_1")
    with pytest.raises(ValueError, match="resolution_m"):
        Track.from_net(net, ROUTE, resolution_m=0.0)
    with pytest.raises(ValueError, match="before the finish"):
        Track.from_net(net, list(ROUTE[:6]), start_s_m=145.0)
    garbage = tmp_path / "bad.net.xml"
    garbage.write_text("<net><edge id='x'")
    with pytest.raises(NetworkError, match="not a readable SUMO network"):
        Track.from_net(garbage, ["x"])


def test_point_at_of_one_point_is_the_array_path_bit_for_bit(urban: Track) -> None:
    """Drivers ask for one point per step through a float fast path; it must give the
    array path's bits (races repeat exactly), before the start, past the end, on vertices."""
    rng = np.random.default_rng(5)
    s = np.concatenate([rng.uniform(-20.0, urban.length_m + 20.0, 3000), urban.s[:200]])
    d = np.concatenate([rng.uniform(-6.0, 6.0, 3000), np.zeros(200)])
    xs, ys = urban.point_at(s, d)
    for k in range(len(s)):
        x, y = urban.point_at(float(s[k]), float(d[k]))
        assert isinstance(x, float) and (x, y) == (xs[k], ys[k]), k
    assert urban.point_at(s[7], d[7]) == (xs[7], ys[7])  # numpy scalars take it too
    assert all(math.isnan(v) for v in urban.point_at(math.nan, 0.0))
