"""scenarios/matrices/generalisation.toml: every cell races on the zoo's test courses, a
course drawn per race from the race's seed (in `coopdrive evaluate`'s workers too), with
the conditions the issue names."""

from __future__ import annotations

from pathlib import Path

from conftest import REPO

from agents.evaluation.matrix import load_matrix
from agents.evaluation.worker import close_world, run_task
from cosim.scenario.loader import load_scenario

MATRIX = REPO / "scenarios" / "matrices" / "generalisation.toml"


def test_every_cell_draws_a_test_course_per_race() -> None:
    m = load_matrix(MATRIX)
    labels = {c.label for c in m.cells}
    assert {"gen_boxes_anywhere", "gen_staggered", "gen_four_avs", "gen_sumo_traffic",
            "gen_humans", "gen_everything"} <= labels  # fmt: skip
    for c in m.cells:
        cfg = load_scenario(c.scenario, overrides=c.scenario_overrides())
        g = cfg.track.generator
        assert g is not None and g.zoo == "test" and g.draw == "episode", c.label
        assert set(c.models) <= set(cfg.vehicle_names)
    every = load_scenario(REPO / "scenarios" / "generalisation" / "gen_everything.toml")
    assert every.obstacles.placement == "course" and every.obstacles.count == 3
    assert every.start.stagger_m == (5.0, 30.0) and len(every.vehicles) == 4
    assert every.traffic.scatter is not None and every.traffic.scatter.count == (30, 60)
    humans = next(c for c in m.cells if c.label == "gen_humans")
    assert {p for _, p in humans.participants} == {"pro", "intermediate", "beginner"}


def test_the_worker_drives_each_race_on_its_own_course(tmp_path: Path) -> None:
    """Two races of one cell in one worker: each on the course its seed draws (not the
    first race's), the same course when a race is run again."""
    scen = tmp_path / "s.toml"
    scen.write_text(
        f'extends = "{(REPO / "scenarios" / "beyond" / "zoo_test_lane_keeping.toml").resolve()}"\n'
        'name = "s"\n[episode]\ntime_limit_s = 2.0\n[obstacles]\nmode = "none"\n',
        encoding="utf-8",
    )
    (tmp_path / "m.toml").write_text(
        f'name = "m"\nraces = 4\n[[cells]]\nlabel = "c"\nscenario = "{scen}"\n', encoding="utf-8"
    )
    cell = load_matrix(tmp_path / "m.toml").cells[0]
    from agents.evaluation import worker

    nets = []
    try:
        for race in (0, 1, 2, 3, 1):
            run_task(cell, 0, race, 0, str(tmp_path))
            nets.append(worker._WORLD["world"].cfg.track.net)
    finally:
        close_world()
    assert len(set(nets[:4])) > 1
    assert nets[4] == nets[1]
