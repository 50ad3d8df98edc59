"""`coopdrive check` measures the track (length, lanes, tightest radius per lane, narrowest
road, friction limits) and refuses one the car cannot drive: one line, exit 2."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import track_courses as tc
from conftest import STAGE1

from agents.cli import main
from cosim.scene.track import Track
from sumo_net.design import Arc, Straight


def _scenario(folder: Path, net: Path) -> Path:
    t = Track.from_net(net, tc.chain_route(net))
    path = folder / "course.toml"
    path.write_text(tc.scenario_text(net, tc.chain_route(net), t.length_m, boxes=False))
    return path


def test_check_reports_the_urban_track(capfd) -> None:
    assert main(["check", str(STAGE1)]) == 0
    out = capfd.readouterr().out
    assert "course: 597.7 m route" in out and "2 lanes" in out
    assert "narrowest road: 7.00 m" in out
    for lane in (0, 1):
        line = next(ln for ln in out.splitlines() if f"lane {lane} (" in ln)
        assert "tightest radius 1" in line and "friction limit" in line and "km/h" in line


def test_check_reports_a_coarse_polyline_course(tmp_path: Path, capfd) -> None:
    net = tc.write_course(tmp_path, tc.polyline_edges([0.0, -40.0, 0.0, 0.0, 20.0, 0.0], 25.0, 3))
    assert main(["check", str(_scenario(tmp_path, net))]) == 0
    out = capfd.readouterr().out
    line = next(ln for ln in out.splitlines() if "lane 0 (right)" in ln)
    radius = float(line.split("tightest radius ")[1].split(" m")[0])
    assert 8.0 < radius < 11.0  # the 40 deg vertex, rounded within the lane
    assert "(edge 'e0')" in line  # the vertex inside e0


def test_check_refuses_a_pinching_course(tmp_path: Path, capfd) -> None:
    edges = tc.polyline_edges([0.0, 10.0, 0.0, -10.0, 0.0], 30.0, 2)
    net = tc.write_course(tmp_path, edges, lane_widths_m={"e1": 0.8})
    scenario = _scenario(tmp_path, net)
    assert main(["check", str(scenario)]) == 2
    cap = capfd.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and cap.out == ""
    assert str(scenario) in lines[0] and "course.net.xml cannot be driven" in lines[0]
    assert "1.60 m wide at s = " in lines[0] and "(edge 'e1')" in lines[0]


def test_check_refuses_a_course_too_tight_to_turn(tmp_path: Path, capfd) -> None:
    edges = tc.piece_edges([Straight(40.0), Arc(5.0, 90.0, "left"), Straight(40.0)])
    net = tc.write_course(tmp_path, edges)
    assert main(["check", str(_scenario(tmp_path, net))]) == 2
    err = capfd.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot be driven" in err[0] and "at s = " in err[0]
    assert "radius" in err[0] or "folds" in err[0]


@pytest.mark.parametrize("width", [3.0, 3.5])
def test_check_accepts_narrow_but_drivable_lanes(tmp_path: Path, width: float, capfd) -> None:
    edges = tc.polyline_edges([0.0, 20.0, 0.0], 30.0, 1)
    net = tc.write_course(tmp_path, edges, lane_widths_m={"e1": width})
    assert main(["check", str(_scenario(tmp_path, net))]) == 0
    out = capfd.readouterr().out
    assert f"narrowest road: {2 * width:.2f} m" in out
    assert np.isfinite(width)
