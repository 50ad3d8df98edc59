"""`coopdrive train --backend ray`: PPO's worlds in Ray actors (one SUMO each).

The Ray VecEnv gives the observations of the local `BatchedVecEnv` for the same seeds and
actions; a tiny stage-1 training runs on 2 local workers; a dead actor is a one-line error
that takes the other actors down; Ctrl-C saves, stops the actors and leaves no process.
Ray is an optional extra: these tests are skipped without it."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, time_limit

pytest.importorskip("ray")
pytestmark = [pytest.mark.ray]

from agents.cli import main  # noqa: E402
from agents.training.ray_env import RayVecEnv, split_worlds, worker_seed  # noqa: E402
from agents.training.vec_env import BatchedVecEnv  # noqa: E402
from cosim.errors import CoopDriveError  # noqa: E402

STAGE1 = REPO / "scenarios" / "training" / "stage1_train.toml"


@pytest.fixture(scope="module")
def local_ray():
    """One local Ray instance with 2 CPUs for the in-process tests."""
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def gone(pids: list[int], within_s: float = 15.0) -> bool:
    """True once none of `pids` is a running process (zombies count as gone)."""
    end = time.monotonic() + within_s
    while time.monotonic() < end:
        alive = []
        for pid in pids:
            try:
                state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
            except (FileNotFoundError, ProcessLookupError):
                continue
            if state != "Z":
                alive.append(pid)
        if not alive:
            return True
        time.sleep(0.2)
    return False


def tiny_curriculum(folder: Path, ppo_steps: int) -> Path:
    """Stage 1 of the shipped curriculum: 4 worlds, no imitation, `ppo_steps` PPO steps."""
    text = (REPO / "scenarios" / "curriculum.toml").read_text()
    text = text[: text.index("[[stages]]", text.index("[[stages]]") + 1)]
    scen = REPO / "scenarios"
    text = text.replace('scenario = "training/', f'scenario = "{scen}/training/')
    text = text.replace('eval_scenario = "', f'eval_scenario = "{scen}/')
    for a, b in (
        ("n_worlds = 16", "n_worlds = 4"),
        ("n_steps = 640 ", "n_steps = 256 "),
        ("batch_size = 1024", "batch_size = 256"),
        ("iterations = 10", "enabled = false\niterations = 10"),
        ("critic_warmup_updates = 5", "critic_warmup_updates = 0"),
        ("ppo_steps = 400_000", f"ppo_steps = {ppo_steps}"),
        ("min_ppo_steps = 200_000", "min_ppo_steps = 0"),
        ("eval_every_steps = 100_000", "eval_every_steps = 1_000_000"),
        ("eval_laps = 20", "eval_laps = 1"),
    ):
        assert a in text, a
        text = text.replace(a, b, 1)
    path = folder / "tiny_ray.toml"
    path.write_text(text)
    return path


def test_split_and_seeds() -> None:
    assert split_worlds(16, 2) == [8, 8] and split_worlds(5, 3) == [2, 2, 1]
    assert worker_seed(7, 0) == 7 and worker_seed(7, 1) != worker_seed(7, 2)
    with pytest.raises(ValueError):
        split_worlds(2, 3)


def test_ray_env_gives_the_local_observations(local_ray) -> None:
    """2 workers x 2 worlds = the local env of worker i's seed, for the same actions."""
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (60, 4, 2))
    env = RayVecEnv(STAGE1, 4, "blue", workers=2, seed=5)
    try:
        obs = [env.reset()]
        rews, dones = [], []
        for a in actions:
            o, r, d, _ = env.step(a)
            obs.append(o)
            rews.append(r)
            dones.append(d)
        pids = env.pids
    finally:
        env.close()
    assert gone(pids) and env.actors == []
    for i in range(2):
        local = BatchedVecEnv(STAGE1, 2, "blue", seed=worker_seed(5, i))
        try:
            mine = [local.reset()]
            for t, a in enumerate(actions):
                o, r, d, _ = local.step(a[2 * i : 2 * i + 2])
                mine.append(o)
                np.testing.assert_array_equal(r, rews[t][2 * i : 2 * i + 2])
                np.testing.assert_array_equal(d, dones[t][2 * i : 2 * i + 2])
        finally:
            local.close()
        np.testing.assert_array_equal(np.stack(mine), np.stack(obs)[:, 2 * i : 2 * i + 2])


def test_ray_env_with_two_trainees_per_world(local_ray) -> None:
    """B x T entries over the actors in world order, and the padding flags come back."""
    stage4 = REPO / "scenarios" / "training" / "stage4_train.toml"
    env = RayVecEnv(stage4, 3, ("blue", "red"), workers=2, seed=1)
    try:
        assert env.num_envs == 6 and list(env.bounds) == [0, 4, 6]
        assert env.reset().shape == (6, 37) and len(env.seed(3)) == 6
        env.reset()
        obs, rew, done, infos = env.step(np.tile([0.0, 0.4], (6, 1)))
        assert obs.shape == (6, 37) and rew.shape == done.shape == (6,) and len(infos) == 6
        assert env.active.shape == (6,) and env.active.all()
    finally:
        env.close()


def test_ppo_collects_whole_rollouts_in_the_actors(local_ray) -> None:
    """PPO on RayVecEnv asks each actor for a whole rollout (one call per rollout, not per
    step); the actors' parts are their worlds' own (worker i's seed), joined in order."""
    from agents.training.config import PPOConfig
    from agents.training.model import make_model
    from agents.training.remote_rollout import WorkerPolicy

    env = RayVecEnv(STAGE1, 4, "blue", workers=2, seed=5)
    calls: list[tuple[int, int]] = []
    real = env.collect

    def spy(policy: WorkerPolicy, n_steps: int, seed: int, rollout: int):
        calls.append((n_steps, rollout))
        part = real(policy, n_steps, seed, rollout)
        assert part.observations.shape == (n_steps, 4, 37) and len(part.infos) == n_steps
        return part

    env.collect = spy  # type: ignore[method-assign]
    try:
        cfg = PPOConfig(n_steps=32, batch_size=64, n_epochs=1, hidden=(32, 32))
        model = make_model(env, cfg, 0, None)
        model.learn(3 * 32 * 4)
        assert calls == [(32, 0), (32, 1), (32, 2)] and model.num_timesteps == 3 * 32 * 4
        assert np.isfinite(model.rollout_buffer.returns).all()
    finally:
        env.close()


def _zip_data(path: Path) -> dict:
    """The `data` entry of an SB3 zip (the model's saved attributes)."""
    import zipfile

    with zipfile.ZipFile(path) as z:
        return json.loads(z.read("data"))


def _stacked(policy) -> list[np.ndarray]:
    return [w.numpy().copy() for w in policy.net.weights]


def test_overlapped_rollouts_run_one_update_behind(local_ray, tmp_path) -> None:
    """`overlap_rollouts`: the actors start rollout k + 1 (its own seed, as without the
    overlap) with the weights the driver has before it trains on rollout k; none is
    started past the last one, and one started before a stop is dropped at the end."""
    from stable_baselines3.common.callbacks import BaseCallback

    from agents.training.config import PPOConfig
    from agents.training.model import make_model

    env = RayVecEnv(STAGE1, 4, "blue", workers=2, seed=5)
    seen: list[tuple[str, int, list[np.ndarray]]] = []
    real_collect, real_start, real_finish = env.collect, env.collect_start, env.collect_finish

    def collect(policy, n_steps, seed, rollout):
        seen.append(("collect", rollout, _stacked(policy)))
        return real_collect(policy, n_steps, seed, rollout)

    def start(policy, n_steps, seed, rollout):
        seen.append(("start", rollout, _stacked(policy)))
        return real_start(policy, n_steps, seed, rollout)

    def finish(pending):
        seen.append(("finish", -1, []))
        return real_finish(pending)

    env.collect, env.collect_start = collect, start  # type: ignore[method-assign]
    env.collect_finish = finish  # type: ignore[method-assign]
    try:
        cfg = PPOConfig(n_steps=32, batch_size=64, n_epochs=1, hidden=(32, 32),
                        overlap_rollouts=True)  # fmt: skip
        model = make_model(env, cfg, 0, None)
        model.learn(3 * 32 * 4)
        kinds = [(k, r) for k, r, _ in seen]
        # collect() is start + finish: rollout 0 at once, 1 and 2 ahead, nothing past 2
        assert kinds == [("collect", 0), ("start", 0), ("finish", -1), ("start", 1),
                         ("finish", -1), ("start", 2), ("finish", -1)]  # fmt: skip
        w0, w1, w2 = seen[1][2], seen[3][2], seen[5][2]
        assert all(np.array_equal(a, b) for a, b in zip(w0, w1, strict=True))  # before update 0
        assert not all(np.array_equal(a, b) for a, b in zip(w1, w2, strict=True))
        assert model.num_timesteps == 3 * 32 * 4 and model._ahead is None

        class StopInSecondRollout(BaseCallback):
            saved = False

            def _on_step(self) -> bool:
                if not self.saved:  # a checkpoint while a rollout runs ahead
                    self.model.save(tmp_path / "mid.zip")
                    self.saved = True
                return self.num_timesteps < 3 * 32 * 4 + 2 * 4

        seen.clear()
        model.learn(10 * 32 * 4, callback=StopInSecondRollout(), reset_num_timesteps=False)
        # stopped in rollout 3: rollout 4, started ahead, is waited for and dropped
        assert [(k, r) for k, r, _ in seen] == [("collect", 3), ("start", 3), ("finish", -1),
                                               ("start", 4), ("finish", -1)]  # fmt: skip
        assert model._ahead is None
        assert "_ahead" not in json.dumps(_zip_data(tmp_path / "mid.zip"))
        env.reset()  # the actors are idle again
    finally:
        env.close()


def test_a_dead_worker_is_an_error_that_stops_the_others(local_ray) -> None:
    env = RayVecEnv(STAGE1, 4, "blue", workers=2, seed=0)
    pids = env.pids
    try:
        env.reset()
        os.kill(pids[1], signal.SIGKILL)
        with pytest.raises(CoopDriveError, match="Ray worker failed"):
            env.step(np.zeros((4, 2)))
        assert env.actors == []
    finally:
        env.close()
    assert gone(pids)


def test_train_on_two_ray_workers(local_ray, tmp_path) -> None:
    out = tmp_path / "out"
    with time_limit(120):
        rc = main(["train", str(tiny_curriculum(tmp_path, 2048)), "--backend", "ray",
                   "--workers", "2", "--out", str(out), "--quiet"])  # fmt: skip
    assert rc == 0
    m = json.loads((out / "stage1" / "manifest.json").read_text())
    assert m["complete"] and m["steps"]["ppo"] >= 2048 and m["steps"]["imitation"] == 0
    rows = (out / "stage1" / "episodes.csv").read_text().splitlines()
    assert rows[0].startswith("stage,timesteps,reward")


def test_bad_backend_flags_exit_2(tmp_path, capsys) -> None:
    cur = tiny_curriculum(tmp_path, 256)
    assert main(["train", str(cur), "--workers", "2", "--out", str(tmp_path / "a")]) == 2
    assert main(["train", str(cur), "--backend", "ray", "--workers", "9",
                 "--out", str(tmp_path / "b")]) == 2  # fmt: skip
    overlap = tmp_path / "overlap.toml"
    overlap.write_text(cur.read_text().replace("[ppo]", "[ppo]\noverlap_rollouts = true", 1))
    assert main(["train", str(overlap), "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert "--workers" in err and "needs --backend ray" in err and "1..4" in err
    assert "[ppo].overlap_rollouts: needs --backend ray" in err
    assert not any((tmp_path / d).exists() for d in ("a", "b", "c"))


# slow (25 s: a local Ray cluster per run): the default suite keeps to ~5 min
@pytest.mark.slow
def test_ctrl_c_saves_and_leaves_no_worker(tmp_path) -> None:
    """Ctrl-C in a terminal (SIGINT to the trainer's whole process group, its own local
    Ray included): exit 130, checkpoint saved, actors gone."""
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "agents.cli", "train", str(tiny_curriculum(tmp_path, 10**6)),
           "--backend", "ray", "--workers", "2", "--out", str(out), "--quiet"]  # fmt: skip
    proc = subprocess.Popen(
        cmd, stderr=subprocess.PIPE, text=True, cwd=REPO, start_new_session=True
    )
    pids: list[int] = []
    try:
        with time_limit(90):
            for line in proc.stderr:
                if line.startswith("PPO worlds on Ray"):
                    pids = [int(x) for x in line.split("pids")[1].split()]
                if "PPO, up to" in line:
                    break
            time.sleep(3.0)  # a few PPO steps
            os.killpg(proc.pid, signal.SIGINT)
            rest = proc.stderr.read()
            rc = proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert rc == 130, rest[-2000:]
    assert len(pids) == 2 and gone(pids)
    assert (out / "stage1" / "checkpoint.zip").exists()
