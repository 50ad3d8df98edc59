"""PPO training throughput on the stage-1 task against a zero-cost env, in one run.

Every run uses the curriculum's PPO settings (scenarios/curriculum.toml: 16 worlds,
n_steps 640, batch 1024, 3 epochs, 3 x 256 SiLU actor and critic, the anchor pass) and
the same spaces; the zero-cost env returns zeros at once, so its rate is the ceiling
that PPO's own work (inference, GAE, gradient steps) allows. Two learning loops, side by
side: "sb3" is the loop before (stable-baselines3's own `collect_rollouts` and its Adam,
a loop over the parameters), "fast" is today's (`agents.training.rollout`: one stacked
actor-critic forward for all entries, no per-step distribution objects, arrays written
straight into the buffer; Adam's fused kernel), with the update on `--update-threads`
torch threads. "4 AVs" is the four-AV world of
scenarios/training/four_avs_train.toml with all four AVs trainees of one shared policy
(4 worlds x 4 = 16 entries, every AV's sample counted). Repetitions alternate between
all cases so machine noise hits them alike; the load average is printed.

    python benchmarks/train_throughput.py [--updates 2] [--reps 3] [--update-threads 2]
    python benchmarks/train_throughput.py --ray [--reps 3]   # + train --backend ray, 1 vs 2
    python benchmarks/train_throughput.py --ray-only           # only the Ray part

`--ray` also measures `train --backend ray`'s env (agents.training.ray_env.RayVecEnv: the
16 worlds in 1 Ray actor, or 8 + 8 in 2) on a local Ray: env steps/s of collection alone
and of the whole PPO loop, each step by step (a round trip to the actors per env step, the
loop before), in whole rollouts (each actor collects its rollout with a copy of the
policy, agents.training.remote_rollout) and in whole rollouts overlapped with the update
(`[ppo] overlap_rollouts`: the actors collect the next rollout while the driver trains),
and the ratios 2 / 1 workers.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from agents.training.config import load_curriculum  # noqa: E402
from agents.training.model import make_model  # noqa: E402
from agents.training.vec_env import BatchedVecEnv  # noqa: E402


class ZeroCostVecEnv(VecEnv):
    """Same spaces as the task; every step costs (almost) nothing."""

    render_mode = None

    def __init__(self, like: VecEnv, episode_len: int = 700):
        super().__init__(like.num_envs, like.observation_space, like.action_space)
        shape = tuple(like.observation_space.shape or ())
        self._obs = np.zeros((like.num_envs, *shape), dtype=np.float32)
        self._t = np.zeros(like.num_envs, dtype=np.int64)
        self._len = episode_len

    def reset(self):
        self._t[:] = 0
        return self._obs.copy()

    def step_async(self, actions):
        pass

    def step_wait(self):
        self._t += 1
        done = self._t >= self._len
        self._t[done] = 0
        infos = [{"terminal_observation": self._obs[0]} if d else {} for d in done]
        return self._obs.copy(), np.zeros(self.num_envs, np.float32), done, infos

    def close(self):
        pass

    def get_attr(self, attr_name, indices=None):
        return [None] * self.num_envs

    def set_attr(self, attr_name, value, indices=None):
        pass

    def env_method(self, method_name, *args, indices=None, **kwargs):
        return [None] * self.num_envs

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * self.num_envs

    def seed(self, seed=None):
        return [seed] * self.num_envs


def steps_per_second(model, steps: int) -> float:
    """PPO steps per second of `learn(steps)` (collection + updates)."""
    t0 = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    return steps / (time.perf_counter() - t0)


def wall_and_cpu_rates(model, steps: int) -> tuple[float, float]:
    """Env steps per second of `learn(steps)`, per wall second and per CPU second of this
    process (SUMO, numba and torch all run in it, torch on one thread): on a shared
    machine the CPU rate says what the loop costs, the wall rate what it got."""
    t0, c0 = time.perf_counter(), time.process_time()
    model.learn(steps, reset_num_timesteps=False)
    return steps / (time.perf_counter() - t0), steps / (time.process_time() - c0)


def ray_rates(cur, stage, reps: int, updates: int) -> dict[str, list[float]]:
    """Env steps/s of RayVecEnv with 1 and with 2 workers: collection alone and PPO, each
    step by step (a round trip to the actors per env step: the loop before) and in whole
    rollouts (each actor collects its rollout itself, `agents.training.remote_rollout`)."""
    import ray

    from agents.training.ray_env import RayVecEnv
    from agents.training.remote_rollout import worker_policy

    ray.init(num_cpus=3, include_dashboard=False, log_to_driver=False)  # 1 + 2 actors
    envs = {w: RayVecEnv(stage.scenario, cur.n_worlds, stage.trainee, workers=w, seed=0)
            for w in (1, 2)}  # fmt: skip
    try:
        models = {w: make_model(env, cur.ppo, 0, None) for w, env in envs.items()}
        for m in models.values():
            m.set_anchor()
            m.anchor_coef = cur.ppo.anchor_coef
            m.critic_warmup_updates = 0
            m.learn(cur.ppo.n_steps * cur.n_worlds)  # warm-up
        act = np.zeros((cur.n_worlds, 2))
        act[:, 1] = 0.3
        steps = updates * cur.ppo.n_steps * cur.n_worlds
        n_collect = cur.ppo.n_steps
        rates: dict[str, list[float]] = {}

        def add(name: str, value: float) -> None:
            rates.setdefault(name, []).append(value)

        for _ in range(reps):
            for w, env in envs.items():
                m = models[w]
                env.reset()
                t0 = time.perf_counter()
                for _ in range(n_collect):
                    env.step(act)
                add(f"ray {w} worker(s), collect, step by step",
                    n_collect * cur.n_worlds / (time.perf_counter() - t0))  # fmt: skip
                policy = worker_policy(m, ())
                t0 = time.perf_counter()
                env.collect(policy, n_collect, 0, 0)
                add(f"ray {w} worker(s), collect, whole rollouts",
                    n_collect * cur.n_worlds / (time.perf_counter() - t0))  # fmt: skip
                for remote, overlap in ((False, False), (True, False), (True, True)):
                    m.remote_collection, m.overlap_rollouts = remote, overlap
                    how = "whole rollouts" if remote else "step by step"
                    how += ", overlapped" if overlap else ""
                    add(f"ray {w} worker(s), PPO, {how}", steps_per_second(m, steps))
                m.overlap_rollouts = False
    finally:
        for env in envs.values():
            env.close()
        ray.shutdown()
    return rates


def _model(env, ppo, cur, fast: bool):
    """A PPO model of the curriculum's settings, anchor pass on, no critic warm-up."""
    m = make_model(env, ppo, 0, None)
    m.set_anchor()
    m.anchor_coef = cur.ppo.anchor_coef
    m.critic_warmup_updates = 0
    m.fast_collection = fast
    if not fast:  # the loop before: SB3's collection and SB3's Adam (a loop over parameters)
        import torch

        m.policy.optimizer = torch.optim.Adam(m.policy.parameters(), lr=ppo.learning_rate, eps=1e-5)
    return m


def learning_cases(cur, stage, update_threads: int) -> tuple[dict, list]:
    """The models to time in this process, by case name, and the envs to close."""
    from dataclasses import replace

    from cosim.scenario.loader import load_scenario

    task = BatchedVecEnv(load_scenario(stage.scenario), cur.n_worlds, stage.trainee, seed=0)
    zero = ZeroCostVecEnv(task)
    fast_ppo = replace(cur.ppo, update_threads=update_threads)
    cases = {
        "stage1, sb3 loop": (task, cur.ppo, False),
        "zero-cost, sb3 loop": (zero, cur.ppo, False),
        "stage1, fast loop": (task, fast_ppo, True),
        "zero-cost, fast loop": (zero, fast_ppo, True),
    }
    return {k: _model(env, ppo, cur, fast) for k, (env, ppo, fast) in cases.items()}, [task]


def _four_avs_worker(conn, update_threads: int) -> None:
    """Child process (libsumo: one simulation per process): the four-AV world, all four
    AVs trainees of one shared policy (4 worlds x 4 = 16 entries); times learn(steps)
    for every `steps` it receives, until None."""
    from dataclasses import replace

    cur = load_curriculum(ROOT / "scenarios" / "curriculum.toml")
    four = ROOT / "scenarios" / "training" / "four_avs_train.toml"
    env = BatchedVecEnv(four, cur.n_worlds // 4, ("blue", "red", "blue2", "red2"), seed=0)
    m = _model(env, replace(cur.ppo, update_threads=update_threads), cur, True)
    m.learn(cur.ppo.n_steps * cur.n_worlds)
    conn.send("ready")
    while (steps := conn.recv()) is not None:
        conn.send(wall_and_cpu_rates(m, steps))
    env.close()


class FourAvsCase:
    """The four-AV case in its own process, timed when asked (so it interleaves)."""

    def __init__(self, update_threads: int):
        import multiprocessing as mp

        ctx = mp.get_context("spawn")
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_four_avs_worker, args=(child, update_threads))
        self.proc.start()
        if self.conn.recv() != "ready":
            raise RuntimeError("the four-AV worker did not start")

    def learn(self, steps: int, reset_num_timesteps: bool = False) -> None:
        """Ignored (the worker warmed up on its own)."""

    def rate(self, steps: int) -> tuple[float, float]:
        self.conn.send(steps)
        return self.conn.recv()

    def close(self) -> None:
        self.conn.send(None)
        self.proc.join(timeout=30)


def main(argv: list[str] | None = None) -> int:
    """Measure and print the rates and their ratios to the zero-cost ceiling."""
    import os

    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--updates", type=int, default=2, help="PPO updates per repetition")
    p.add_argument("--reps", type=int, default=3, help="interleaved repetitions")
    p.add_argument(
        "--update-threads", type=int, default=1, help="torch threads of the fast loop's update"
    )
    p.add_argument("--ray", action="store_true", help="also train --backend ray, 1 vs 2 workers")
    p.add_argument("--ray-only", action="store_true", help="only train --backend ray, 1 vs 2")
    args = p.parse_args(argv)
    cur = load_curriculum(ROOT / "scenarios" / "curriculum.toml")
    stage = cur.stages[0]
    if args.ray_only:
        return print_ray(cur, stage, args.reps, args.updates)
    load0 = os.getloadavg()[0]
    four = FourAvsCase(args.update_threads)
    models, envs = learning_cases(cur, stage, args.update_threads)
    steps = args.updates * cur.ppo.n_steps * cur.n_worlds
    for m in models.values():  # warm-up: compile kernels, first allocations
        m.learn(cur.ppo.n_steps * cur.n_worlds)
    rates: dict[str, list[tuple[float, float]]] = {
        k: [] for k in [*models, "4 AVs shared, fast loop"]
    }
    for _ in range(args.reps):
        for name, m in models.items():
            rates[name].append(wall_and_cpu_rates(m, steps))
        rates["4 AVs shared, fast loop"].append(four.rate(steps))
    four.close()
    for env in envs:
        env.close()
    wall = {k: statistics.median(r[0] for r in v) for k, v in rates.items()}
    cpu = {k: statistics.median(r[1] for r in v) for k, v in rates.items()}
    print(f"PPO throughput, {args.reps} interleaved repetitions of {steps} env steps, medians "
          f"({os.cpu_count()} cores, load {load0:.2f} -> {os.getloadavg()[0]:.2f}; fast loop's "
          f"update on {args.update_threads} torch thread(s)):")  # fmt: skip
    print(f"  {'case':24s} {'per wall s':>10s} {'[min - max]':>17s} {'per CPU s':>10s}")
    for k, v in rates.items():
        lo, hi = min(r[0] for r in v), max(r[0] for r in v)
        print(f"  {k:24s} {wall[k]:10.0f} {f'[{lo:.0f} - {hi:.0f}]':>17s} {cpu[k]:10.0f}")
    for loop in ("sb3", "fast"):
        a, b = f"stage1, {loop} loop", f"zero-cost, {loop} loop"
        print(f"  ratio stage1 / zero-cost, {loop} loop = {wall[a] / wall[b]:.2f} per wall s, "
              f"{cpu[a] / cpu[b]:.2f} per CPU s   (goal >= 0.80)")  # fmt: skip
    a, b = "stage1, fast loop", "stage1, sb3 loop"
    print(f"  stage1 fast / sb3 loop = {wall[a] / wall[b]:.2f}x per wall s, "
          f"{cpu[a] / cpu[b]:.2f}x per CPU s   (goal: >= 10k env steps/s)")  # fmt: skip
    return print_ray(cur, stage, args.reps, args.updates) if args.ray else 0


def print_ray(cur, stage, reps: int, updates: int) -> int:
    """Measure and print the Ray rates, 1 and 2 workers, and their ratios."""
    import os

    rates = ray_rates(cur, stage, reps, updates)
    med = {k: statistics.median(v) for k, v in rates.items()}
    print(f"train --backend ray on a local Ray ({os.cpu_count()} cores, load "
          f"{os.getloadavg()[0]:.2f}), env steps/s, medians of {reps}:")  # fmt: skip
    for k, v in rates.items():
        print(f"  {k:42s} {med[k]:8.0f}   [{min(v):.0f} - {max(v):.0f}]")
    for part, hows in (
        ("collect", ("step by step", "whole rollouts")),
        ("PPO", ("step by step", "whole rollouts", "whole rollouts, overlapped")),
    ):
        for how in hows:
            r = med[f"ray 2 worker(s), {part}, {how}"] / med[f"ray 1 worker(s), {part}, {how}"]
            print(f"  ratio 2 / 1 workers, {part}, {how}: {r:.2f}x   (goal >= 1.7x)")
    for w in (1, 2):
        ppo = f"ray {w} worker(s), PPO"
        r = med[f"{ppo}, whole rollouts"] / med[f"{ppo}, step by step"]
        print(f"  {w} worker(s): PPO whole rollouts / step by step = {r:.2f}x")
        r = med[f"{ppo}, whole rollouts, overlapped"] / med[f"{ppo}, whole rollouts"]
        print(f"  {w} worker(s): PPO overlapped / whole rollouts = {r:.2f}x   "
              f"(goal of the loop: >= 10k env steps/s)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
