"""PPO training throughput on the stage-1 task against a zero-cost env, in one run.

Both runs use the curriculum's PPO settings (scenarios/curriculum.toml: 16 worlds,
n_steps 640, batch 1024, 3 epochs, 3 x 256 SiLU actor and critic, the anchor pass) and
the same spaces; the zero-cost env returns zeros at once, so its rate is the ceiling
that PPO's own work (inference, GAE, gradient steps) allows. Repetitions alternate
between the two so machine noise hits both alike.

    python benchmarks/train_throughput.py [--updates 2] [--reps 3]
    python benchmarks/train_throughput.py --ray [--reps 3]   # + train --backend ray, 1 vs 2
    python benchmarks/train_throughput.py --ray-only           # only the Ray part

`--ray` also measures `train --backend ray`'s env (agents.training.ray_env.RayVecEnv: the
16 worlds in 1 Ray actor, or 8 + 8 in 2) on a local Ray: env steps/s of collection alone
(vec.step with fixed actions) and of the whole PPO loop, and the ratio 2 / 1 workers.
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
        self._obs = np.zeros((like.num_envs, *like.observation_space.shape), dtype=np.float32)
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


def ray_rates(cur, stage, reps: int, updates: int) -> dict[str, list[float]]:
    """Env steps/s of RayVecEnv with 1 and with 2 workers: collection alone and PPO."""
    import ray

    from agents.training.ray_env import RayVecEnv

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
        rates: dict[str, list[float]] = {}
        for _ in range(reps):
            for w, env in envs.items():
                env.reset()
                t0 = time.perf_counter()
                for _ in range(500):
                    env.step(act)
                rates.setdefault(f"ray {w} worker(s), env only", []).append(
                    500 * cur.n_worlds / (time.perf_counter() - t0)
                )
                rates.setdefault(f"ray {w} worker(s), PPO", []).append(
                    steps_per_second(models[w], steps)
                )
    finally:
        for env in envs.values():
            env.close()
        ray.shutdown()
    return rates


def main(argv: list[str] | None = None) -> int:
    """Measure and print both rates and their ratio."""
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--updates", type=int, default=2, help="PPO updates per repetition")
    p.add_argument("--reps", type=int, default=3, help="interleaved repetitions")
    p.add_argument("--ray", action="store_true", help="also train --backend ray, 1 vs 2 workers")
    p.add_argument("--ray-only", action="store_true", help="only train --backend ray, 1 vs 2")
    args = p.parse_args(argv)
    cur = load_curriculum(ROOT / "scenarios" / "curriculum.toml")
    stage = cur.stages[0]
    from cosim.scenario.loader import load_scenario

    if args.ray_only:
        return print_ray(cur, stage, args.reps, args.updates)
    task = BatchedVecEnv(load_scenario(stage.scenario), cur.n_worlds, stage.trainee, seed=0)
    zero = ZeroCostVecEnv(task)
    models = {
        name: make_model(env, cur.ppo, 0, None)
        for name, env in (("stage1", task), ("zero-cost", zero))
    }
    for m in models.values():
        m.set_anchor()
        m.anchor_coef = cur.ppo.anchor_coef
        m.critic_warmup_updates = 0
    steps = args.updates * cur.ppo.n_steps * cur.n_worlds
    for m in models.values():  # warm-up: compile kernels, first allocations
        m.learn(cur.ppo.n_steps * cur.n_worlds)
    rates: dict[str, list[float]] = {k: [] for k in models}
    for _ in range(args.reps):
        for name, m in models.items():
            rates[name].append(steps_per_second(m, steps))
    task.close()
    med = {k: statistics.median(v) for k, v in rates.items()}
    print(f"PPO throughput, {args.reps} interleaved repetitions of {steps} steps, medians:")
    for k, v in rates.items():
        print(f"  {k:10s} {med[k]:8.0f} steps/s   [{min(v):.0f} - {max(v):.0f}]")
    ratio = med["stage1"] / med["zero-cost"]
    print(f"  ratio stage1 / zero-cost = {ratio:.2f}   (goal >= 0.60)")
    return print_ray(cur, stage, args.reps, args.updates) if args.ray else 0


def print_ray(cur, stage, reps: int, updates: int) -> int:
    """Measure and print the Ray rates, 1 and 2 workers, and their ratios."""
    import os

    rates = ray_rates(cur, stage, reps, updates)
    med = {k: statistics.median(v) for k, v in rates.items()}
    print(f"train --backend ray on a local Ray ({os.cpu_count()} cores, load "
          f"{os.getloadavg()[0]:.2f}), env steps/s, medians of {reps}:")  # fmt: skip
    for k, v in rates.items():
        print(f"  {k:28s} {med[k]:8.0f}   [{min(v):.0f} - {max(v):.0f}]")
    for part in ("env only", "PPO"):
        r = med[f"ray 2 worker(s), {part}"] / med[f"ray 1 worker(s), {part}"]
        print(f"  ratio 2 / 1 workers, {part}: {r:.2f}x   (goal >= 1.7x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
