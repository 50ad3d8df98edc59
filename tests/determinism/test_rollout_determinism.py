"""Same scenario + same seed = the same rollout, bit for bit; another seed = another one."""

from __future__ import annotations

import contextlib
import io

import numpy as np
from conftest import STAGE4, write_scenario

from agents.cli import main
from cosim.envs.gym_env import CoopDriveEnv
from cosim.scenario.loader import load_scenario
from cosim.world.batch import WorldBatch

N_STEPS = 600


def _world_rollout(
    seed: int, n_worlds: int = 1, n_steps: int = N_STEPS
) -> list[tuple[np.ndarray, ...]]:
    """Stage 4 with both AVs on lane_keeping: (state, observation, reward) every step."""
    world = WorldBatch(load_scenario(STAGE4), n_worlds, agents=())
    try:
        obs = world.reset(seed)
        out = [(world.vehicles.state.copy(), obs.copy(), np.zeros((n_worlds, world.V)))]
        for _ in range(n_steps):
            res = world.step()
            out.append((world.vehicles.state.copy(), res.observation.copy(), res.reward.copy()))
    finally:
        world.close()
    return out


def _assert_same(a: list, b: list) -> None:
    assert len(a) == len(b)
    for k, (x, y) in enumerate(zip(a, b, strict=True)):
        for u, v in zip(x, y, strict=True):
            assert np.array_equal(u, v), f"step {k} differs"


def test_world_rollout_is_bit_identical() -> None:
    a = _world_rollout(seed=9)
    b = _world_rollout(seed=9)
    _assert_same(a, b)
    # the cars really drove (a trajectory, not a standstill)
    assert np.hypot(*(a[-1][0][0, :2] - a[0][0][0, :2])) > 50.0


def test_batched_rollout_is_bit_identical() -> None:
    _assert_same(_world_rollout(4, 3, n_steps=250), _world_rollout(4, 3, n_steps=250))


def test_another_seed_gives_another_rollout() -> None:
    a = _world_rollout(seed=9)
    b = _world_rollout(seed=10)
    assert not np.array_equal(a[0][0], b[0][0])  # the start is moved by the seed
    assert not np.array_equal(a[-1][0], b[-1][0])


def test_env_rollout_with_seeded_actions(closer) -> None:
    """The gym env, random (seeded) actions, crashes and restarts included: identical twice."""
    env = closer(CoopDriveEnv(STAGE4, trainee="blue"))
    runs = []
    for _ in range(2):
        obs, _ = env.reset(seed=13)
        rng = np.random.default_rng(5)
        rows = [(obs.copy(), env.world.vehicles.state.copy())]
        for _ in range(N_STEPS):
            obs, r, term, trunc, _info = env.step(rng.uniform(-1, 1, 2))
            rows.append((obs.copy(), env.world.vehicles.state.copy(), np.array([r])))
            if term or trunc:
                break
        runs.append(rows)
    _assert_same(runs[0], runs[1])
    assert len(runs[0]) == N_STEPS + 1


def test_cli_results_csv_is_byte_identical(tmp_path) -> None:
    """`coopdrive run SCENARIO --laps 2 --seed 3` twice writes the same results.csv."""
    path = write_scenario(tmp_path, STAGE4, "[episode]\ntime_limit_s = 40.0\n")
    outs = [tmp_path / "A", tmp_path / "B"]
    for out in outs:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            argv = ["run", str(path), "--laps", "2", "--seed", "3", "--out", str(out), "--quiet"]
            rc = main(argv)
        assert rc == 0
    a, b = ((o / "results.csv").read_bytes() for o in outs)
    assert a == b
    assert len(a.decode().splitlines()) == 1 + 2 * 2
    c = tmp_path / "C"
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        assert main(["run", str(path), "--laps", "2", "--seed", "4", "--out", str(c)]) == 0
    assert (c / "results.csv").read_bytes() != a
