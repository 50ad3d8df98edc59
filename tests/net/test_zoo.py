"""The track zoo: committed seed sets (disjoint), valid courses, the urban track in test."""

from __future__ import annotations

from pathlib import Path

import pytest

from agents.cli import main
from sumo_net.generator import GeneratorParams, draw_course, min_clearance_m
from sumo_net.zoo import zoo_courses, zoo_entries


def test_sets_are_committed_and_disjoint() -> None:
    train, test = zoo_entries("train"), zoo_entries("test")
    assert len(train) == 200 and len(test) == 20
    assert not {e.seed for e in train} & {e.seed for e in test}
    assert len({e.seed for e in train}) == 200
    assert train[0].params == GeneratorParams()


def test_zoo_lists_seeds(capsys) -> None:
    assert main(["net", "zoo", "test", "--limit", "3"]) == 0
    assert capsys.readouterr().out.splitlines() == [
        "test seed 9000",
        "test seed 9001",
        "test seed 9002",
    ]
    assert main(["net", "zoo", "test", "--limit", "0"]) == 2


@pytest.mark.slow
def test_every_test_course_builds_and_drives_as_a_track(tmp_path: Path, monkeypatch) -> None:
    from cosim.scene.track import Track

    monkeypatch.setenv("COOPDRIVE_CACHE", str(tmp_path))
    from cosim.scenario.schema import PhysicsConfig
    from cosim.scene.track_report import drivability_problem
    from cosim.vehicle.params import vehicle_params

    car = vehicle_params(PhysicsConfig())
    for c in zoo_courses("test"):
        track = Track.from_net(c.net_file, c.route)
        assert track.n_lanes == 2
        checked = Track.from_net(c.net_file, c.route, start_s_m=5.0, finish_from_end_m=10.0)
        assert drivability_problem(checked, car) is None, c.name  # `check` accepts it
        if c.name != "urban_track":
            course = draw_course(int(c.name.split("_")[1]), first_attempt=c.attempt)
            assert 400 <= course.length_m <= 1200
            assert course.min_lane_radius_m >= 15.0
            assert min_clearance_m(course.atoms, 7.0) >= 10.0
            assert track.length_m == pytest.approx(course.length_m, rel=0.02)
