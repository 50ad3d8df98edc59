"""V2V delivery (latency, loss, range) and the observation layout, by hand and in a world."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import NO_JITTER, STAGE1, STAGE4, write_scenario

from cosim.observation import POSITION_SCALE_M, ObservationLayout, build_observations
from cosim.scenario.loader import load_scenario
from cosim.scenario.schema import V2VConfig
from cosim.v2v import V2VChannel, links_for
from cosim.vehicle import dynamics
from cosim.world.batch import WorldBatch

NAMES = ("a", "b")


def _tagged(step: int, n: int = 2) -> np.ndarray:
    """Payloads (n, 2) that say who sent them and when: [step, vehicle]."""
    return np.array([[step, v] for v in range(n)], dtype=np.float32)


def _exchange(ch: V2VChannel, step: int, pos=None, active=None, rng=None, n: int = 2):
    pos = np.zeros((n, 2)) if pos is None else np.asarray(pos, dtype=np.float64)
    active = np.ones(n, dtype=bool) if active is None else active
    return ch.exchange(_tagged(step, n), pos, active, rng or np.random.default_rng(0))


def test_links_of_each_topology() -> None:
    names = ("a", "b", "c")
    assert links_for(V2VConfig(), names) == ()
    uni = V2VConfig(topology="unidirectional", sender="c", receiver="a")
    assert links_for(uni, names) == ((2, 0),)
    assert links_for(V2VConfig(topology="bidirectional"), NAMES) == ((0, 1), (1, 0))
    assert len(links_for(V2VConfig(topology="all"), names)) == 6
    custom = V2VConfig(topology="custom", links=(("b", "c"),))
    assert links_for(custom, names) == ((1, 2),)


@pytest.mark.parametrize("latency", [0, 1, 3, 7])
def test_latency_delivers_exactly_l_steps_later(latency: int) -> None:
    ch = V2VChannel(V2VConfig(topology="bidirectional", latency_steps=latency), NAMES, 1, 2)
    for step in range(20):
        recv, payload, _, sender = _exchange(ch, step)
        if step < latency:
            assert len(recv) == 0
            continue
        assert sorted(recv.tolist()) == [0, 1]
        for r, p, s in zip(recv, payload, sender, strict=True):
            assert p[0] == step - latency  # sent exactly L steps ago
            assert p[1] == s and s == 1 - r


def test_position_travels_with_the_message() -> None:
    ch = V2VChannel(V2VConfig(topology="unidirectional", sender="a", receiver="b",
                              latency_steps=2), NAMES, 1, 2)  # fmt: skip
    for step in range(6):
        recv, _, pos, _ = _exchange(ch, step, pos=[[step, 10.0 * step], [0.0, 0.0]])
        if step >= 2:
            assert recv.tolist() == [1]
            assert pos[0].tolist() == [step - 2, 10.0 * (step - 2)]


@pytest.mark.parametrize(("loss", "low", "high"), [(0.0, 1.0, 1.0), (1.0, 0.0, 0.0),
                                                   (0.3, 0.67, 0.73)])  # fmt: skip
def test_loss_probability(loss: float, low: float, high: float) -> None:
    ch = V2VChannel(V2VConfig(topology="bidirectional", loss_prob=loss), NAMES, 1, 2)
    rng = np.random.default_rng(42)
    got = sum(len(_exchange(ch, k, rng=rng)[0]) for k in range(2000))
    assert low <= got / 4000 <= high
    assert ch.sent[0] == 4000 and ch.delivered[0] == got


def test_range_cuts_links() -> None:
    ch = V2VChannel(V2VConfig(topology="bidirectional", range_m=50.0), NAMES, 1, 2)
    assert len(_exchange(ch, 0, pos=[[0.0, 0.0], [30.0, 40.0]])[0]) == 2  # 50 m: in range
    assert len(_exchange(ch, 1, pos=[[0.0, 0.0], [30.0, 40.1]])[0]) == 0
    assert len(_exchange(ch, 2, pos=[[0.0, 0.0], [-10.0, 5.0]])[0]) == 2


def test_range_is_judged_when_sent() -> None:
    ch = V2VChannel(V2VConfig(topology="bidirectional", range_m=50.0, latency_steps=1),
                    NAMES, 1, 2)  # fmt: skip
    _exchange(ch, 0, pos=[[0.0, 0.0], [100.0, 0.0]])  # sent out of range
    assert len(_exchange(ch, 1, pos=[[0.0, 0.0], [1.0, 0.0]])[0]) == 0
    assert len(_exchange(ch, 2, pos=[[0.0, 0.0], [1.0, 0.0]])[0]) == 2


def test_inactive_vehicles_neither_send_nor_receive() -> None:
    ch = V2VChannel(V2VConfig(topology="bidirectional"), NAMES, 1, 2)
    recv, *_ = _exchange(ch, 0, active=np.array([True, False]))
    assert len(recv) == 0
    assert ch.sent[0] == 0
    # latency 1: b stops (finishes) while messages are in flight; b receives nothing, a
    # still gets the message b sent while it was racing
    ch2 = V2VChannel(V2VConfig(topology="bidirectional", latency_steps=1), NAMES, 1, 2)
    _exchange(ch2, 0)
    recv, payload, _, sender = _exchange(ch2, 1, active=np.array([True, False]))
    assert recv.tolist() == [0] and sender.tolist() == [1] and payload[0, 0] == 0.0


def test_worlds_do_not_talk_to_each_other_and_reset_drops_messages() -> None:
    ch = V2VChannel(V2VConfig(topology="bidirectional", latency_steps=1), NAMES, 3, 2)
    payload = np.arange(6, dtype=np.float32)[:, None].repeat(2, axis=1)
    pos, act, rng = np.zeros((6, 2)), np.ones(6, dtype=bool), np.random.default_rng(0)
    ch.exchange(payload, pos, act, rng)
    ch.reset_worlds(np.array([1]))
    recv, p, _, sender = ch.exchange(payload, pos, act, rng)
    assert sorted(recv.tolist()) == [0, 1, 4, 5]  # world 1 (vehicles 2, 3) lost its messages
    assert all(r // 2 == s // 2 for r, s in zip(recv, sender, strict=True))
    assert np.array_equal(p[:, 0], sender.astype(np.float32))


def test_layout_sizes() -> None:
    lay = ObservationLayout(16, 1)
    assert (lay.own_dim, lay.payload_dim, lay.slot_dim, lay.dim) == (17, 17, 19, 37)
    assert lay.slot_start(0) == 18
    assert ObservationLayout(16, 2).dim == 56 and ObservationLayout(16, 0).dim == 18


def test_observation_by_hand() -> None:
    """Ego at (10, 20) heading north; sender at (13, 24): 4 m ahead, 3 m to the right."""
    lay = ObservationLayout(16, 1)
    own = np.zeros((2, 17), dtype=np.float32)
    own[0, :16] = np.linspace(0.0, 1.0, 16)
    own[0, 16] = 0.25
    own[1, :] = 0.5
    pose = np.array([[10.0, 20.0, math.pi / 2], [13.0, 24.0, 0.0]])
    arrivals = (np.array([0]), own[1:2].copy(), np.array([[13.0, 24.0]]), np.array([1]))
    obs = build_observations(lay, own, np.array([0, 1]), pose, arrivals)
    assert obs.shape == (2, 37) and obs.dtype == np.float32
    assert np.array_equal(obs[0, :17], own[0]) and obs[0, 17] == 0.0
    assert np.array_equal(obs[0, 18:35], own[1])
    assert obs[0, 35] == pytest.approx(4.0 / POSITION_SCALE_M)
    assert obs[0, 36] == pytest.approx(-3.0 / POSITION_SCALE_M)
    # vehicle 1 received nothing: its partner block is zero; its lane flag is 1
    assert obs[1, 17] == 1.0 and np.all(obs[1, 18:] == 0.0)


def test_far_partner_position_saturates() -> None:
    lay = ObservationLayout(16, 1)
    own = np.zeros((2, 17), dtype=np.float32)
    pose = np.array([[0.0, 0.0, 0.0], [-250.0, 30.0, 0.0]])
    arrivals = (np.array([0]), own[1:2], pose[1:2, :2].copy(), np.array([1]))
    obs = build_observations(lay, own, np.array([0, 1]), pose, arrivals)
    assert obs[0, 35] == -1.0 and obs[0, 36] == pytest.approx(0.3)


def test_two_slots_nearest_first() -> None:
    """Three senders, K = 2: the two nearest fill the slots, nearest first."""
    lay = ObservationLayout(16, 2)
    own = np.zeros((4, 17), dtype=np.float32)
    for v in range(4):
        own[v] = v / 10.0
    pose = np.array([[0, 0, 0], [30, 0, 0], [-5, 0, 0], [10, 0, 0]], dtype=np.float64)
    recv = np.array([0, 0, 0])
    senders = np.array([1, 2, 3])
    arrivals = (recv, own[senders], pose[senders, :2].copy(), senders)
    obs = build_observations(lay, own, np.zeros(4, dtype=np.int64), pose, arrivals)
    assert obs.shape == (4, 56)
    s0, s1 = lay.slot_start(0), lay.slot_start(1)
    assert np.allclose(obs[0, s0 : s0 + 17], 0.2)  # vehicle 2, 5 m behind
    assert obs[0, s0 + 17] == pytest.approx(-0.05)
    assert np.allclose(obs[0, s1 : s1 + 17], 0.3)  # vehicle 3, 10 m ahead
    assert obs[0, s1 + 17] == pytest.approx(0.1)
    assert np.all(obs[1:, 18:] == 0.0)


def _world(cfg, n_worlds: int = 1) -> WorldBatch:
    return WorldBatch(cfg, n_worlds, agents=())


def test_world_partner_block_is_the_partners_message(closer) -> None:
    """Stage 4, latency 0: blue's partner block is red's own rays and speed of this step
    and red's position in blue's frame (hand-computed from the states)."""
    world = closer(_world(load_scenario(STAGE4)))
    obs = world.reset(3)
    assert np.all(obs[0, :, 18:] == 0.0)  # nothing sent before the first step
    for k in range(120):
        obs = world.step().observation[0]
        if k % 10:
            continue
        for ego, other in ((0, 1), (1, 0)):
            assert np.array_equal(obs[ego, 18:35], obs[other, :17])
            x, y, yaw = world.vehicles.state[ego, :3]
            dx, dy = world.vehicles.state[other, :2] - (x, y)
            fwd = (math.cos(yaw) * dx + math.sin(yaw) * dy) / POSITION_SCALE_M
            left = (-math.sin(yaw) * dx + math.cos(yaw) * dy) / POSITION_SCALE_M
            assert obs[ego, 35] == pytest.approx(fwd, abs=1e-6)
            assert obs[ego, 36] == pytest.approx(left, abs=1e-6)
        assert obs[0, 17] == 0.0 and obs[1, 17] == 1.0
        speed = np.hypot(world.vehicles.state[:, dynamics.VX], world.vehicles.state[:, dynamics.VY])
        assert np.allclose(obs[:, 16], speed / world.params.top_speed_mps, atol=1e-6)
        assert np.allclose(obs[:, :16], world.rays_m / world.range_m, atol=1e-6)
    # red drives in the left lane beside blue: to blue's left
    assert obs[0, 36] > 0.0


def test_world_latency_and_no_v2v(tmp_path, closer) -> None:
    path = write_scenario(tmp_path, STAGE4, "[v2v]\nlatency_steps = 3\n")
    world = closer(_world(load_scenario(path)))
    world.reset(0)
    history = []
    for k in range(8):
        obs = world.step().observation[0]
        history.append(obs.copy())
        if k < 3:
            assert np.all(obs[:, 18:] == 0.0), k
        else:  # what red observed of itself 3 steps earlier
            assert np.array_equal(obs[0, 18:35], history[k - 3][1, :17])
    world.close()
    path = write_scenario(tmp_path, STAGE4, "[v2v]\ntopology = 'none'\n", name="none.toml")
    world = closer(_world(load_scenario(path)))
    world.reset(0)
    for _ in range(20):
        obs = world.step().observation[0]
        assert obs.shape == (2, 37) and np.all(obs[:, 18:] == 0.0)


def test_world_two_slots_nearest_first(tmp_path, closer) -> None:
    """Three AVs, topology 'all', K = 2: blue's slots hold the nearer partner first."""
    body = NO_JITTER + "[obstacles]\nmode = 'none'\n[v2v]\ntopology = 'all'\npartner_slots = 2\n"
    body += '[[vehicles]]\nname = "blue"\nlane = "right"\n'
    body += '[[vehicles]]\nname = "red"\nlane = "left"\nstart_offset_m = 40.0\n'
    body += '[[vehicles]]\nname = "green"\nlane = "left"\nstart_offset_m = 10.0\n'
    world = closer(_world(load_scenario(write_scenario(tmp_path, STAGE1, body))))
    world.reset(0)
    obs = world.step().observation[0]
    assert obs.shape == (3, 56)
    lay = world.layout
    s0, s1 = lay.slot_start(0), lay.slot_start(1)
    assert np.array_equal(obs[0, s0 : s0 + 17], obs[2, :17])  # green, 10 m ahead
    assert np.array_equal(obs[0, s1 : s1 + 17], obs[1, :17])  # red, 40 m ahead
    assert 0.09 < obs[0, s0 + 17] < 0.11 and 0.39 < obs[0, s1 + 17] < 0.41
