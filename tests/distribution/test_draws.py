"""[draws]: per world and episode, how many vehicles race, who drives the partners (a
population: the seat's own driver, scripted and human drivers, an empty seat) and the V2V
channel's loss, latency and range; all from the batch's seeded RNG."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import NO_JITTER, STAGE4, write_scenario

from cosim.errors import ConfigError
from cosim.scenario.loader import load_scenario
from cosim.world.batch import WorldBatch
from cosim.world.status import OUT, RACING

TWO = (
    NO_JITTER
    + """
[obstacles]
mode = "none"
[[vehicles]]
name = "blue"
lane = "right"
[[vehicles]]
name = "red"
lane = "left"
"""
)

FOUR = (
    TWO
    + """[[vehicles]]
name = "blue2"
lane = "right"
start_offset_m = 30.0
[[vehicles]]
name = "red2"
lane = "left"
start_offset_m = 30.0
[v2v]
topology = "all"
"""
)

DRAWS = (
    FOUR
    + """
[draws]
vehicles = [1, 4]
v2v_loss_prob = [0.0, 0.5]
v2v_latency_steps = [0, 3]
v2v_range_m = [20.0, 200.0]
[[draws.partners]]
driver = "seat"
weight = 2.0
[[draws.partners]]
driver = "human"
driver_options = { preset = "beginner", behaviours = ["aggressive"] }
[[draws.partners]]
driver = "idle"
[[draws.partners]]
driver = "absent"
"""
)


def _snapshot(world: WorldBatch) -> list:
    out = []
    for w in range(world.B):
        d = world.episodes.draws[w]
        kinds = tuple(type(world.drivers[g]).__name__ if g in world.drivers else "-"
                      for g in range(w * world.V, (w + 1) * world.V))  # fmt: skip
        out.append((d.present, kinds, d.v2v))
    return out


def test_seats_partners_and_channel_drawn_per_world(tmp_path, closer) -> None:
    cfg = load_scenario(write_scenario(tmp_path, STAGE4, DRAWS))
    world = closer(WorldBatch(cfg, 12, agents=("blue",)))
    world.reset(4)
    first = _snapshot(world)
    counts = {sum(p) for p, _, _ in first}
    assert len(counts) >= 3 and counts <= {1, 2, 3, 4}
    kinds = {k for _, ks, _ in first for k in ks[1:]}
    assert {"LaneKeepingDriver", "HumanDriver", "IdleDriver"} <= kinds, kinds
    for w, (present, ks, (loss, lat, rng_m)) in enumerate(first):
        assert present[0] and ks[0] == "-"  # the agent always races, driven by the caller
        for v in range(4):
            g = w * 4 + v
            assert world.vehicles.status[g] == (RACING if present[v] else OUT)
            assert (world.sumo.vehicle_id(w, world.names[v]) in world.sumo._controlled) == present[
                v
            ]
        assert 0 <= loss <= 0.5 and 0 <= lat <= 3 and 20 <= rng_m <= 200
        mine = world.v2v.link_world == w
        assert np.all(world.v2v.latency_steps[mine] == lat)
        assert np.allclose(world.v2v.loss_prob[mine], loss)
    for _ in range(30):  # absent seats stay out, the rest drive
        world.step(np.zeros((12, 1, 2)))
    world.reset(4)
    assert _snapshot(world) == first  # the same seed, the same draws
    world.reset_worlds(list(range(12)))
    assert _snapshot(world) != first


def test_v2v_latency_drawn_per_world_delays_delivery(tmp_path, closer) -> None:
    """Two worlds with latency 0 and 3 steps: messages arrive at the first exchange in
    one, three exchanges later in the other."""
    body = FOUR + "[draws]\nv2v_latency_steps = [0, 3]\n"
    cfg = load_scenario(write_scenario(tmp_path, STAGE4, body))
    world = closer(WorldBatch(cfg, 2, agents=()))
    world.reset(0)
    world.v2v.set_world(0, 0.0, 0, np.inf)
    world.v2v.set_world(1, 0.0, 3, np.inf)
    delivered = []
    for _ in range(5):
        world.step()
        delivered.append(world.v2v.delivered.copy())
    assert delivered[0][0] == 12 and delivered[0][1] == 0  # 4 cars, 12 directed links
    assert delivered[2][1] == 0 and delivered[3][1] == 12


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ("[draws]\nvehicles = [1, 5]\n", "[draws].vehicles"),
        ("[draws]\nvehicles = [3, 2]\n", "vehicles"),
        ("[draws]\nv2v_loss_prob = [0.0, 1.5]\n", "v2v_loss_prob"),
        ("[draws]\nlane_swap_prob = 1.5\n", "lane_swap_prob"),
        ("[draws]\nsurprise = 1\n", "surprise"),
        ('[draws]\npartner_seats = ["green"]\n', "[draws].partner_seats[0]"),
        ('[[draws.partners]]\ndriver = "human"\ndriver_options = { preset = "x" }\n', "partners"),
    ],
)
def test_bad_draws_are_refused(tmp_path, body, field) -> None:
    from cosim.world.batch import WorldBatch

    with pytest.raises(ConfigError, match=field.replace("[", "\\[").replace("]", "\\]")):
        cfg = load_scenario(write_scenario(tmp_path, STAGE4, FOUR + body))
        WorldBatch(cfg, 1, agents=()).close()


def test_partner_seats_keep_the_other_seats_drivers(tmp_path) -> None:
    """With no agent (an evaluation) every seat is drawn, the evaluated one included,
    unless `partner_seats` names the seats to draw: then the others keep their drivers."""
    body = DRAWS.replace("vehicles = [1, 4]\n", "")
    kept = body.replace("[draws]\n", '[draws]\npartner_seats = ["red", "red2"]\n')
    seen = {}
    for name, text in (("all", body), ("named", kept)):
        world = WorldBatch(load_scenario(write_scenario(tmp_path, STAGE4, text)), 8, agents=())
        try:
            world.reset(seed=3)
            seen[name] = [d.partners for d in world.episodes.draws]
        finally:
            world.close()  # libsumo: one simulation per process
    assert any(row[0] is not None or row[2] is not None for row in seen["all"])  # by default
    # blue and blue2 (slots 0, 2) are drawn too
    assert all(row[0] is None and row[2] is None for row in seen["named"])  # kept
    assert any(row[1] is not None or row[3] is not None for row in seen["named"])
    # with [draws] vehicles too: the seats not named always race
    counted = kept.replace("[draws]\n", "[draws]\nvehicles = [1, 2]\n")
    world = WorldBatch(load_scenario(write_scenario(tmp_path, STAGE4, counted)), 8, agents=())
    try:
        world.reset(seed=3)
        present = [d.present for d in world.episodes.draws]
    finally:
        world.close()
    assert all(p[0] and p[2] for p in present) and not all(p[1] and p[3] for p in present)


def test_a_frozen_checkpoint_partner_from_a_path(tmp_path, closer) -> None:
    """A partner member `policy` with a model_path relative to the scenario file: the
    path is resolved like the vehicles' and the seat is driven by that policy."""
    import shutil

    from conftest import REPO

    shutil.copy(REPO / "agents" / "models" / "stage1" / "policy.npz", tmp_path / "old.npz")
    body = (
        FOUR
        + '[[draws.partners]]\ndriver = "policy"\ndriver_options = { model_path = "old.npz" }\n'
    )
    cfg = load_scenario(write_scenario(tmp_path, STAGE4, body))
    opts = cfg.draws.partners[0].driver_options
    assert opts["model_path"] == str((tmp_path / "old.npz").resolve())
    world = closer(WorldBatch(cfg, 1, agents=("blue",)))
    world.reset(0)
    assert {type(world.drivers[g]).__name__ for g in (1, 2, 3)} == {"PolicyDriver"}


def test_race_records_name_the_drawn_driver(tmp_path, closer) -> None:
    """A race's records say who `[draws]` put in each seat (results.csv `drawn_driver`):
    "absent", the drawn driver with its options, "" for a seat racing its own driver."""
    from agents.runs.races import run_race

    body = DRAWS.replace("vehicles = [1, 4]\n", 'partner_seats = ["red", "red2"]\n')
    world = closer(WorldBatch(load_scenario(write_scenario(tmp_path, STAGE4, body)), 1, agents=()))
    labels = set()
    for seed in range(6):
        res = run_race(world, 0, seed, record=False)
        drawn = {r.vehicle: r.drawn_driver for r in res.records}
        assert drawn["blue"] == drawn["blue2"] == ""  # not named: their own drivers
        for name in ("red", "red2"):
            rec = next(r for r in res.records if r.vehicle == name)
            assert (rec.status == "out") == (drawn[name] == "absent")
        labels |= {drawn["red"], drawn["red2"]}
    assert labels <= {"", "absent", "idle", "human behaviours=aggressive preset=beginner"}
    assert len(labels) >= 3  # drawn, not fixed


def _lanes_now(world: WorldBatch) -> np.ndarray:
    """(N,) the lane each vehicle's centre is in now."""
    return world.track.lane_of(world.vehicles.s, world.vehicles.d)


def test_lane_swap_moves_start_flag_and_paying_gates(tmp_path, closer) -> None:
    """`lane_swap_prob`: a swapped world's cars start in, are told (lane flag), drive and are
    paid for the other lane; the draw repeats with the seed."""
    from cosim import rewards

    cfg = load_scenario(write_scenario(tmp_path, STAGE4, TWO + "[draws]\nlane_swap_prob = 0.5\n"))
    world = closer(WorldBatch(cfg, 16, agents=()))
    world.reset(3)
    swapped = np.array([world.episodes.draws[w].lanes_swapped for w in range(16)])
    assert 3 <= swapped.sum() <= 13
    expect = np.tile([0, 1], 16) ^ np.repeat(swapped, 2)
    assert np.array_equal(world.vehicles.lane, expect)
    assert np.array_equal(_lanes_now(world), expect)  # the start pose is on the drawn lane
    flag = world.layout.own_dim  # index of the lane flag
    assert np.array_equal(world.observation[:, flag], expect.astype(np.float32))
    for _ in range(60):  # scripted drivers follow the lane they were given
        world.step()
    assert np.array_equal(_lanes_now(world), expect)
    own, other = rewards.TERM_INDEX["checkpoint_own"], rewards.TERM_INDEX["checkpoint_other"]
    sums = world.vehicles.term_sums
    assert np.all(sums[:, own] > 0) and np.all(sums[:, other] == 0)
    assert world.snapshot().lane.tolist() == expect.tolist()
    world.reset(3)
    assert [world.episodes.draws[w].lanes_swapped for w in range(16)] == swapped.tolist()


@pytest.mark.parametrize(("prob", "swapped"), [(0.0, False), (1.0, True)])
def test_lane_swap_never_and_always(tmp_path, closer, prob, swapped) -> None:
    body = TWO + f"[draws]\nlane_swap_prob = {prob}\n"
    world = closer(WorldBatch(load_scenario(write_scenario(tmp_path, STAGE4, body)), 2, agents=()))
    world.reset(0)
    assert world.vehicles.lane.tolist() == ([1, 0, 1, 0] if swapped else [0, 1, 0, 1])
