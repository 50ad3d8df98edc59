"""The fused per-step kernels give what their unfused numpy references give: scoring
(gates, progress, partners, terms, sums), episode flags, crash codes, action clipping."""

from __future__ import annotations

import numpy as np
import pytest

from cosim import checkpoints, rewards, scoring
from cosim.observation import fill_own_payload
from cosim.scenario.schema import RewardConfig
from cosim.scene.shapes import KIND_CONTROLLED, KIND_OBSTACLE, KIND_SUMO, _crash_codes
from cosim.vehicle import dynamics
from cosim.vehicle.actions import clip_finite

B, V = 3, 2
N = B * V


def _scene(seed: int) -> dict:
    rng = np.random.default_rng(seed)
    gates = np.arange(5.0, 100.0, 5.0)
    state = np.zeros((N, dynamics.STATE_DIM))
    state[:, dynamics.VX] = rng.uniform(-1, 11, N)
    state[:, dynamics.VY] = rng.uniform(-1, 1, N)
    state[:, dynamics.STEER] = rng.uniform(-0.4, 0.4, N)
    s = rng.uniform(0, 110, N)
    return {
        "s": s,
        "racing": rng.random(N) < 0.8,
        "timed": rng.random(N) < 0.9,
        "lane_now": rng.integers(-1, 2, N),
        "lane": np.tile([0, 1], B).astype(np.int64),
        "crash": np.where(rng.random(N) < 0.3, rng.integers(1, 4, N), 0).astype(np.int64),
        "gates": gates,
        "finish": 90.0,
        "last_gate": rng.integers(-1, 10, N).astype(np.int64),
        "best_s": s - rng.uniform(-3, 3, N),
        "state": state,
        "prev_steer": state[:, dynamics.STEER] + rng.normal(0, 0.01, N),
        "partners": np.array([[0.0, 1.0], [1.0, 0.0]]),
    }


def _vehicles(sc: dict) -> scoring.ScoreVehicles:
    """`score_step`'s per-vehicle inputs from a scene."""
    keys = ("s", "racing", "timed", "lane_now", "lane", "crash", "state")
    return scoring.ScoreVehicles(*(sc[k] for k in keys))


@pytest.mark.parametrize("seed", range(6))
def test_score_step_equals_the_unfused_reference(seed: int) -> None:
    cfg = RewardConfig()
    w, sc = rewards.weights(cfg), _scene(seed)
    smooth_rad = float(np.radians(cfg.smooth_max_steer_change_deg))
    # reference: the separate kernels and numpy, as the world did before fusing them
    ref = {k: np.copy(v) for k, v in sc.items() if isinstance(v, np.ndarray)}
    own, other = np.zeros(N, np.int64), np.zeros(N, np.int64)
    fin, prog = np.zeros(N, bool), np.zeros(N)
    checkpoints.progress_step(
        ref["s"], ref["racing"], ref["lane_now"], ref["lane"], ref["crash"], ref["gates"],
        sc["finish"], ref["last_gate"], ref["best_s"], own, other, fin, prog,
    )  # fmt: skip
    partners = (fin.reshape(B, V).astype(float) @ ref["partners"]).reshape(-1)
    st = ref["state"]
    want_terms = rewards.compute_terms(
        cfg,
        rewards.StepInputs(
            racing=ref["racing"],
            timed=ref["timed"],
            own_gates=own,
            other_gates=other,
            finished_now=fin,
            crash=ref["crash"],
            steer_change_rad=st[:, dynamics.STEER] - ref["prev_steer"],
            speed_mps=np.hypot(st[:, dynamics.VX], st[:, dynamics.VY]),
            partners_finished=partners,
            progress_m=prog,
        ),
        dt_s=0.1,
    )
    # fused
    got = {k: np.copy(v) for k, v in sc.items() if isinstance(v, np.ndarray)}
    n_terms = len(rewards.TERMS)
    terms, sums, reward = np.empty((N, n_terms)), np.ones((N, n_terms)), np.empty(N)
    g_own, g_other, g_fin = np.zeros(N, np.int64), np.zeros(N, np.int64), np.zeros(N, bool)
    any_fin = scoring.score_step(
        _vehicles(got),
        scoring.ScoreMemory(got["last_gate"], got["best_s"], got["prev_steer"], sums),
        scoring.TrackGates(got["gates"], sc["finish"]),
        scoring.RewardConstants(V, got["partners"], w, 0.1, smooth_rad, cfg.smooth_min_speed_mps),
        scoring.ScoreOut(np.zeros((4, N)), g_own, g_other, g_fin, terms, reward),
    )
    assert any_fin == bool(fin.any())
    np.testing.assert_array_equal(g_own, own)
    np.testing.assert_array_equal(g_other, other)
    np.testing.assert_array_equal(g_fin, fin)
    np.testing.assert_array_equal(got["last_gate"], ref["last_gate"])
    np.testing.assert_array_equal(got["best_s"], ref["best_s"])
    np.testing.assert_allclose(terms, want_terms, rtol=0, atol=1e-12)
    np.testing.assert_allclose(reward, want_terms.sum(axis=1), rtol=0, atol=1e-9)
    np.testing.assert_allclose(sums, 1.0 + want_terms, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(got["prev_steer"], st[:, dynamics.STEER])


def test_score_step_pays_caring_when_a_partner_finishes() -> None:
    sc = _scene(0)
    sc["racing"][:] = True
    sc["crash"][:] = 0
    sc["s"][:] = 50.0
    sc["best_s"][:] = 50.0
    sc["s"][2] = 95.0  # world 1, vehicle 0 crosses the finish (90 m)
    terms = np.empty((N, len(rewards.TERMS)))
    fin = np.zeros(N, bool)
    cfg = RewardConfig()
    scoring.score_step(
        _vehicles(sc),
        scoring.ScoreMemory(sc["last_gate"], sc["best_s"], sc["prev_steer"], np.zeros_like(terms)),
        scoring.TrackGates(sc["gates"], sc["finish"]),
        scoring.RewardConstants(V, sc["partners"], rewards.weights(cfg), 0.1, 0.1, 1.0),
        scoring.ScoreOut(
            np.zeros((4, N)), np.zeros(N, np.int64), np.zeros(N, np.int64), fin, terms, np.empty(N)
        ),
    )
    caring = terms[:, rewards.TERM_INDEX["caring"]]
    assert fin.tolist() == [False, False, True, False, False, False]
    assert caring.tolist() == [0.0, 0.0, 0.0, cfg.caring, 0.0, 0.0]  # only its partner


def test_episode_flags() -> None:
    status = np.array([2, 0, 3, 2, 0, 1], dtype=np.int8)  # FINISHED=2, OUT=3
    unwatched = np.array([False, True, False, False, False, False])
    steps = np.array([5, 5, 100], dtype=np.int64)
    done, trunc, over = np.empty(N, bool), np.empty(B, bool), np.empty(B, bool)
    scoring.episode_flags(V, status, 2, unwatched, steps, 100, done, trunc, over)
    assert done.tolist() == [True, False, True, True, False, False]
    assert over.tolist() == [True, True, True]  # world 0: vehicle 1 unwatched; 1: all done
    assert trunc.tolist() == [False, False, True]  # world 2: by the time limit only


def test_crash_codes_priority_and_off_road() -> None:
    kind = np.array([KIND_CONTROLLED, KIND_CONTROLLED, KIND_OBSTACLE, KIND_SUMO])
    hit_static = np.array([True, True, True, False, False, True])
    hit_rect = np.array([2, 3, -1, -1, 1, 2])
    racing = np.array([True, True, True, True, True, False])
    lane_now = np.array([0, 0, 1, -1, 0, 0])
    out = np.empty(6, np.int64)
    _crash_codes(hit_static, hit_rect, kind, racing, lane_now, out)
    assert out.tolist() == [
        rewards.CRASH_OBSTACLE,
        rewards.CRASH_VEHICLE,
        rewards.CRASH_BORDER,
        rewards.CRASH_BORDER,  # off the road
        rewards.CRASH_VEHICLE,
        rewards.CRASH_NONE,  # not racing
    ]


def test_clip_finite_and_own_payload() -> None:
    a = np.array([-3.0, -1.0, 0.25, 1.0, 7.0])
    out = np.empty(5)
    assert clip_finite(a, out) == -1
    assert out.tolist() == [-1.0, -1.0, 0.25, 1.0, 1.0]
    for bad in (np.nan, np.inf, -np.inf):
        a[3] = bad
        assert clip_finite(a, out) == 3
    rays = np.array([[50.0, 12.5], [0.0, 25.0]])
    payload = np.empty((2, 3), np.float32)
    fill_own_payload(rays, np.array([3.0, 30.0]), np.array([4.0, 0.0]), 50.0, 10.0, payload)
    np.testing.assert_allclose(payload, [[1.0, 0.25, 0.5], [0.0, 0.5, 1.0]])
