"""The imitation warm-up's collection, timed: DAgger on the zoo's stage 3 (16 worlds on one
course, the lane_keeping expert labelling red, the shipped dist_stage1 policy driving blue,
the policy's own actions executed). Used by ab_checkouts.py (case ``dagger``); run from a
checkout's root with it on PYTHONPATH (the ``_Dagger`` internals are that checkout's own).
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path


def rates(cpu_clock: bool = False, reps: int = 3, steps: int = 300) -> list[float]:
    """Env steps/s of `reps` collections of `steps` vec steps (after a warm-up)."""
    from agents.training.config import load_curriculum
    from agents.training.evaluation import with_policies
    from agents.training.imitation import _Dagger
    from agents.training.model import make_model
    from agents.training.vec_env import BatchedVecEnv
    from cosim.scenario.loader import load_scenario
    from cosim.scene.courses import in_one_process

    clock = time.thread_time if cpu_clock else time.perf_counter
    cur = load_curriculum(Path("scenarios/curriculum_dist.toml"))
    stage = cur.stages[2]
    partners = {k: Path(f"agents/models/{v}/policy.npz") for k, v in stage.partners.items()}
    cfg = with_policies(load_scenario(stage.scenario), partners)
    env = BatchedVecEnv(in_one_process(cfg), cur.n_worlds, stage.learners, seed=3000)
    try:
        model = make_model(env, cur.ppo, 0, None)
        run = _Dagger(model, env, cur.imitation, 0)
        run.p.iteration = cur.imitation.expert_iterations + 1  # the policy drives
        run.cfg = replace(cur.imitation, steps_per_iteration=100)
        run.collect(lambda: False, lambda info, n: None)  # warm-up: reset, numba, SUMO
        out = []
        for _ in range(reps):
            run.p.step_in_iteration = 0
            run.cfg = replace(cur.imitation, steps_per_iteration=steps)
            t0 = clock()
            run.collect(lambda: False, lambda info, n: None)
            out.append(steps * env.num_envs / (clock() - t0))
        return out
    finally:
        env.close()
