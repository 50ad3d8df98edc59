"""Boxes anywhere along a course: curves, straights, either side of junctions, 0-4 of them."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from agents.cli import main
from cosim.scenario.loader import load_scenario
from cosim.world.batch import WorldBatch
from cosim.world.layout import Slots, draw_layout
from cosim.world.obstacle_slots import junction_spans_m

sys.path.insert(0, str(Path(__file__).resolve().parent))
from osm_fixture import write_osm

BOXES = '\n[obstacles]\nmode = "random"\nplacement = "course"\ncount = 0\nmax_count = 4\n'


def _scenario(folder: Path, made: Path) -> Path:
    text = (made / "scenario.toml").read_text()
    head, _, _ = text.partition("[obstacles]")
    vehicles = text[text.index("[[vehicles]]") :]
    path = made / "boxes.toml"
    path.write_text(head + BOXES.lstrip("\n") + "min_gap_m = 20.0\n\n" + vehicles)
    return path


def test_slots_leave_out_blocked_spans() -> None:
    slots = Slots(10.0, 30.0, (((14.5, 16.2),), ()))
    lane0 = slots.lane_slots(0)
    assert 15.0 not in lane0 and 16.0 not in lane0 and 14.0 in lane0 and 17.0 in lane0
    assert len(slots.lane_slots(1)) == 21


def test_count_range_and_lanes_drawn() -> None:
    from cosim.scenario.placement_tables import ObstacleConfig

    oc = ObstacleConfig(placement="course", count=0, max_count=4, min_gap_m=10.0)
    slots = Slots(20.0, 400.0, ((), ()))
    rng = np.random.default_rng(1)
    layouts = [draw_layout(oc, rng, "t", slots) for _ in range(300)]
    assert {len(lay) for lay in layouts} == {0, 1, 2, 3, 4}
    assert {b.lane for lay in layouts for b in lay} == {0, 1}
    with pytest.raises(ValueError, match="Slots"):
        draw_layout(oc, rng, "t", None)


@pytest.mark.parametrize("kind", ["generated", "osm"])
def test_boxes_are_placed_in_sumo_on_every_reset(tmp_path: Path, closer, kind: str) -> None:
    out = tmp_path / kind
    if kind == "generated":  # seed 2: hairpins, chicane, an angular junction
        assert main(["net", "generate", "--seed", "2", "--out", str(out)]) == 0
    else:
        osm = write_osm(tmp_path / "town.osm")
        assert main(["net", "import-osm", str(osm), "--out", str(out)]) == 0
    cfg = load_scenario(_scenario(tmp_path, out))
    world = closer(WorldBatch(cfg, 1))
    world.reset(0)
    track = world.track
    spans = [junction_spans_m(track, k) for k in range(2)]
    assert any(b - a > 1.0 for a, b in spans[0])  # real junctions are crossed
    placed = []
    for _ in range(20):
        world.step(np.zeros((1, 0, 2)))
        for box in world.episodes.layouts[0]:
            assert all(not (a - 1.0 <= box.s_m <= b + 1.0) for a, b in spans[box.lane])
            placed.append(box)
        world.reset_worlds([0])
    s = np.array([b.s_m for b in placed])
    assert {b.lane for b in placed} == {0, 1}
    assert s.min() < 0.3 * track.length_m and s.max() > 0.7 * track.length_m
    big = [(a, b) for a, b in spans[0] + spans[1] if b - a > 1.0]
    near = [any(a - 10.0 < x < a or b < x < b + 10.0 for a, b in big) for x in s]
    assert any(near)  # right before or after a real junction
    if kind == "generated":
        k = np.clip(np.searchsorted(track.s, s), 0, len(track.s) - 1)
        curv = np.abs(track.lane_curvature[0, k])
        assert (curv > 1 / 100).any() and (curv < 1 / 1000).any()  # curves and straights
