"""The fused world step (`cosim.world.fused`) gives bit for bit what the reference step
(`WorldBatch.reference_step`, the separate stages) gives: every array a step returns or
changes, over a few hundred steps with crashes, respawns, finishes, resets, several
worlds, drivers, V2V latency and loss, SUMO traffic, and more moved cars than the
bridge converts with `math`."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SCENARIOS, STAGE4, write_scenario

from cosim.scenario.loader import load_scenario
from cosim.world.batch import WorldBatch

TRAFFIC = """
[[traffic.vtypes]]
id = "car"
max_speed_mps = 11.0

[[traffic.flows]]
vtype = "car"
vehicles_per_hour = 2400.0
depart_lane = "random"
depart_speed_mps = 8.0
begin_s = 0.0
"""
LOSSY = "[v2v]\nlatency_steps = 2\nloss_prob = 0.3\n"


def _many_avs(n: int) -> str:
    lines = []
    for i in range(n):
        lane = "right" if i % 2 == 0 else "left"
        lines += ["[[vehicles]]", f'name = "av{i:02d}"', f'lane = "{lane}"', 'driver = "agent"',
                  f"start_offset_m = {8.0 * i:.1f}", ""]  # fmt: skip
    return "\n".join(lines)


def _record(world: WorldBatch, res, out: list) -> None:
    v = world.vehicles
    arrays = [res.observation, res.reward, res.terms, res.done, res.crash, res.finished_now,
              res.truncated, res.over, v.state, v.s, v.d, v.hint,
              world.rays_m, world.ray_hit, v.status, v.term_sums, v.crashes,
              v.best_s, v.last_gate, v.prev_steer, v.finish_step,
              world.v2v.sent, world.v2v.delivered, world.geometry.sumo_cars.x]  # fmt: skip
    out.append([np.ascontiguousarray(a).tobytes() for a in arrays])


def _run(cfg, n_worlds: int, agents, fused: bool, steps: int, seed: int) -> list:
    world = WorldBatch(cfg, n_worlds, agents=agents)
    world.fused = fused
    rng = np.random.default_rng(seed)
    out: list = []
    try:
        world.reset(seed=seed)
        for _ in range(steps):
            acts = rng.uniform(-1.0, 1.0, (n_worlds, len(world.agent_names), 2))
            acts[..., 1] = 0.3 + 0.7 * np.abs(acts[..., 1])  # mostly forward: crashes, laps
            acts[..., 0] *= 0.25
            res = world.step(acts)
            _record(world, res, out)
            if res.over.any():
                world.reset_worlds(np.flatnonzero(res.over))
    finally:
        world.close()
    return out


def _same(cfg, n_worlds: int, agents, steps: int = 250, seed: int = 3) -> None:
    ref = _run(cfg, n_worlds, agents, False, steps, seed)
    fused = _run(cfg, n_worlds, agents, True, steps, seed)
    for k, (a, b) in enumerate(zip(ref, fused, strict=True)):
        bad = [i for i, (x, y) in enumerate(zip(a, b, strict=True)) if x != y]
        assert not bad, f"step {k}: arrays {bad} differ"


def test_stage4_agents_crash_and_respawn() -> None:
    cfg = load_scenario(SCENARIOS / "stage4_bidirectional.toml")
    _same(cfg, 1, ("blue", "red"))


def test_three_worlds_end_on_crash_and_time_limit(tmp_path) -> None:
    body = "[episode]\nend_on_crash = true\ntime_limit_s = 8.0\n"
    cfg = load_scenario(write_scenario(tmp_path, SCENARIOS / "stage4_bidirectional.toml", body))
    _same(cfg, 3, ("blue", "red"))


def test_drivers_traffic_and_lossy_v2v(tmp_path) -> None:
    body = TRAFFIC + LOSSY + "[episode]\ntime_limit_s = 12.0\n"
    cfg = load_scenario(write_scenario(tmp_path, STAGE4, body))
    _same(cfg, 2, ("blue",), steps=200)


@pytest.mark.slow  # ~900 steps twice: the laps must finish
def test_scripted_laps_finish() -> None:
    _same(load_scenario(STAGE4), 2, (), steps=900)


def test_more_moved_cars_than_math_converts(tmp_path) -> None:
    path = write_scenario(tmp_path, SCENARIOS / "stage1_blue_solo.toml", _many_avs(5))
    cfg = load_scenario(path)
    _same(cfg, 2, cfg.vehicle_names, steps=150)  # 12 moved cars: numpy's conversion


def test_bad_actions_raise_as_before(tmp_path) -> None:
    cfg = load_scenario(SCENARIOS / "stage4_bidirectional.toml")
    world = WorldBatch(cfg, 1, agents=("blue", "red"))
    try:
        world.reset(seed=1)
        errors = []
        for fused in (False, True):
            world.fused = fused
            for acts in (np.array([[[np.nan, 0.0], [0.0, 0.0]]]), np.zeros(3), None):
                with pytest.raises(ValueError) as err:
                    world.step(acts)
                errors.append(str(err.value))
        assert errors[:3] == errors[3:]
    finally:
        world.close()


DRAWS = """
[rewards]
box_in_path_per_s = -5.0
box_in_path_potential = -20.0

[episode]
time_limit_s = 15.0
end_on_crash = true

[start]
stagger_m = [0.0, 30.0]
stagger_lead = "either"
abreast_prob = 0.3

[obstacles]
mode = "random"
placement = "course"
count = 0
max_count = 4
min_gap_m = 30.0
lanes = "any"
layout_set = "train"

[draws]
vehicles = [1, 2]
v2v_loss_prob = [0.0, 0.3]
v2v_latency_steps = [0, 3]
v2v_range_m = [50.0, 500.0]

[[draws.partners]]
driver = "seat"
[[draws.partners]]
driver = "human"
driver_options = { preset = "beginner" }
[[draws.partners]]
driver = "absent"

[[traffic.vtypes]]
id = "car"
max_speed_mps = 9.0

[traffic.scatter]
vtype = "car"
count = [0, 12]
"""


def test_training_draws_per_world_and_episode(tmp_path) -> None:
    """[draws] (seats, partners, per-link V2V), staggered starts, boxes anywhere (with the
    box_in_path term) and scattered SUMO cars, redrawn at every reset: fused and reference
    steps agree."""
    cfg = load_scenario(write_scenario(tmp_path, STAGE4, DRAWS))
    _same(cfg, 3, ("blue",), steps=300)


def test_box_in_path_zero_at_end_agrees(tmp_path) -> None:
    """The potential set to 0 where a run ends (crash or finish): fused and reference
    steps agree with it too."""
    draws = DRAWS.replace(
        "box_in_path_potential = -20.0\n",
        "box_in_path_potential = -20.0\nbox_in_path_zero_at_end = true\n",
    )
    cfg = load_scenario(write_scenario(tmp_path, STAGE4, draws))
    assert cfg.rewards.box_in_path_zero_at_end
    _same(cfg, 3, ("blue",), steps=300)
