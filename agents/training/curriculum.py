"""Runs the curriculum: stages in order, each from the previous stage's weights.

Per stage, in `OUT/<stage>/`: imitation warm-up (``imitation.zip``), PPO with periodic
evaluation in a separate process (``evals.csv``, ``episodes.csv``, TensorBoard under
``OUT/tensorboard``), a rolling checkpoint (``checkpoint.zip``), and at the end the
stage's model: ``policy.npz`` (the best evaluated weights) and ``manifest.json``.
An interrupted run (Ctrl-C, SIGTERM) saves its checkpoint; ``--resume`` continues.
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Callable
from dataclasses import KW_ONLY, dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from agents.policy_io import PolicyWeights, load_policy
from agents.training.callbacks import (
    EPISODE_COLUMNS,
    CsvLog,
    StageCallback,
    StagePlan,
    save_atomic,
)
from agents.training.config import CurriculumConfig, StageConfig
from agents.training.evaluation import Evaluator, with_policies
from agents.training.imitation import run_dagger
from agents.training.model import (
    ScaledReward,
    WarmupPPO,
    import_weights,
    input_rows,
    make_model,
    set_log_std,
    silence_inputs,
)
from agents.training.stage_eval import StageEvaluation
from agents.training.stage_files import load_state, save_state, stage_manifest, write_manifest
from agents.training.vec_env import BatchedVecEnv
from cosim.scenario.loader import load_scenario
from cosim.scene.courses import in_one_process
from cosim.world.checks import observation_layout

IMITATION_CSV = "imitation.csv"  # one row per DAgger iteration (its env steps: curves' x axis)
IMITATION_EPISODES_CSV = "imitation_episodes.csv"  # episodes driven during imitation
# what a stage run leaves in its folder: a run without --resume starts without any of it
# (an old state.json made a fresh run keep the earlier run's best weights)
STAGE_OUTPUTS = (
    "state.json", "evals.csv", "confirm.csv", "episodes.csv", "best.npz",
    "candidate.npz", "checkpoint.zip", "final.zip", "policy.npz", "manifest.json",
    "imitation.zip", "imitation_state.pt", IMITATION_CSV, IMITATION_EPISODES_CSV,
)  # fmt: skip
IMITATION_COLUMNS = [
    "iteration",
    "env_steps",
    "expert_share",
    "samples",
    "loss",
    "own_episodes",
    "clean_share",
]


@dataclass
class StageOutcome:
    """How a stage ended."""

    interrupted: bool


@dataclass(eq=False)  # identity equality and hashing, as a plain class
class CurriculumRunner:
    """Trains the stages of `cfg` into `out`, from `first_stage` (continuing a stopped run
    with `resume`); `make_ppo_env` is PPO's env factory (scenario, partners, n_worlds,
    trainee, seed), e.g. the Ray backend's; None: PPO runs on the in-process env that
    imitation used."""

    cfg: CurriculumConfig
    out: Path
    _: KW_ONLY
    first_stage: int = 1
    resume: bool = False
    should_stop: Callable[[], bool] = lambda: False
    log: Callable[[str], None] = print
    progress: bool = True
    make_ppo_env: Callable[..., Any] | None = None

    def stage_dir(self, stage: StageConfig) -> Path:
        """Output folder of a stage."""
        return self.out / stage.name

    def run(self) -> bool:
        """Train the stages; False if interrupted (state saved for --resume)."""
        self.out.mkdir(parents=True, exist_ok=True)
        with Evaluator() as evaluator:
            for i, stage in enumerate(self.cfg.stages, start=1):
                if i < self.first_stage:
                    continue
                done = self.stage_dir(stage) / "manifest.json"
                if self.resume and done.exists() and json.loads(done.read_text()).get("complete"):
                    self.log(f"{stage.name}: already complete, skipped")
                    continue
                outcome = self._run_stage(i, stage, self._start_weights(stage), evaluator)
                if outcome.interrupted:
                    return False
        return True

    def _start_weights(self, stage: StageConfig) -> PolicyWeights | None:
        """The kept weights (policy.npz) of the stage `stage` starts from; None: nothing."""
        source = self._start_stage(stage)
        if source is None:
            return None
        return load_policy(self.stage_dir(self.cfg.stage(source)) / "policy.npz")

    def _start_stage(self, stage: StageConfig) -> str | None:
        """The stage whose weights `stage` starts from (None: the first, from nothing)."""
        if stage.start_from is not None:
            return stage.start_from
        i = [s.name for s in self.cfg.stages].index(stage.name)
        return self.cfg.stages[i - 1].name if i > 0 else None

    # -- one stage -----------------------------------------------------------------------
    def _partner_policies(self, stage: StageConfig) -> dict[str, Path]:
        out = {}
        for vehicle, source in stage.partners.items():
            path = self.stage_dir(self.cfg.stage(source)) / "policy.npz"
            if not path.exists():
                raise FileNotFoundError(
                    f"{stage.name}: partner {vehicle} needs {path} (train {source} first)"
                )
            out[vehicle] = path
        return out

    def _run_stage(
        self, index: int, stage: StageConfig, init: PolicyWeights | None, evaluator: Evaluator
    ) -> StageOutcome:
        t0 = time.perf_counter()
        sdir = self.stage_dir(stage)
        sdir.mkdir(parents=True, exist_ok=True)
        if not self.resume:  # a fresh stage: nothing of an earlier run in this folder
            for f in [*STAGE_OUTPUTS, *(p.name for p in sdir.glob("top_*.npz"))]:
                (sdir / f).unlink(missing_ok=True)
        seed = self.cfg.seed + 1000 * index
        partners = self._partner_policies(stage)
        train_cfg = with_policies(load_scenario(stage.scenario), partners)
        # the imitation warm-up needs its worlds in this process (one course at a time);
        # a stage resumed past it (checkpoint or imitation result saved) goes to PPO's
        imitating = self.cfg.imitates(stage) and self._saved_start(sdir) is None
        one = in_one_process(train_cfg) if imitating else train_cfg
        env = BatchedVecEnv(one, self.cfg.n_worlds, stage.learners, seed=seed)
        state = load_state(sdir)
        ppo = self.cfg.ppo_for(stage)
        outcome = StageOutcome(True)
        try:
            model = self._warm_start(stage, env, sdir, seed, init, state)
            if model is not None:
                model.anchor_coef = ppo.anchor_coef
                model.update_threads = ppo.update_threads
                imitation_zip = sdir / "imitation.zip"
                if imitation_zip.exists() and model.num_timesteps > 0:  # resumed mid-PPO
                    model.set_anchor(WarmupPPO.load(imitation_zip, device="cpu"))
                else:
                    model.set_anchor()  # the policy PPO starts from (after imitation)
                if self.make_ppo_env is not None:  # imitation needs the in-process worlds only
                    env.close()
                    env = self.make_ppo_env(
                        stage.scenario, partners, self.cfg.n_worlds, stage.learners, seed
                    )
                    model.set_env(env)
                elif one is not train_cfg:  # PPO on several courses at once again
                    env.close()
                    env = BatchedVecEnv(train_cfg, self.cfg.n_worlds, stage.learners, seed=seed)
                    model.set_env(env)
                if ppo.reward_scale != 1.0:  # PPO only: imitation has no reward
                    env = ScaledReward(env, ppo.reward_scale)
                    model.set_env(env)
                outcome = self._ppo(stage, model, sdir, partners, evaluator, state)
        finally:
            env.close()
            state["wall_s_before"] = state.get("wall_s_before", 0.0) + time.perf_counter() - t0
            save_state(sdir, state)
        if outcome.interrupted:
            return outcome
        self._write_manifest(stage, sdir, partners, state, model)
        return StageOutcome(False)

    def _saved_start(self, sdir: Path) -> tuple[Path, str] | None:
        """The saved model --resume continues stage folder `sdir` from (the PPO checkpoint,
        else the imitation result) and its log line; None: nothing to resume."""
        if self.resume:
            for name, what in (("checkpoint.zip", "resumed at {} PPO steps"),
                               ("imitation.zip", "imitation done")):  # fmt: skip
                if (sdir / name).exists():
                    return sdir / name, what
        return None

    def _warm_start(
        self,
        stage: StageConfig,
        env: BatchedVecEnv,
        sdir: Path,
        seed: int,
        init: PolicyWeights | None,
        state: dict[str, Any],
    ) -> WarmupPPO | None:
        """The model PPO starts from: the resumed checkpoint, the saved imitation result,
        or a new one (previous stage's weights, then the DAgger warm-up unless the
        curriculum is pure PPO). None if a stop request interrupted the imitation (its
        state is saved in ``imitation_state.pt`` for --resume)."""
        imitation_zip = sdir / "imitation.zip"
        dagger_file = sdir / "imitation_state.pt"
        saved = self._saved_start(sdir)
        if saved is not None:
            path, what = saved
            model = WarmupPPO.load(path, env=env, device="cpu")
            model.critic_warmup_updates = self.cfg.ppo_for(stage).critic_warmup_updates
            self.log(f"{stage.name}: {what.format(model.num_timesteps)}, loaded {path.name}")
            return model
        model = make_model(env, self.cfg.ppo_for(stage), seed, self.out / "tensorboard")
        if init is not None:
            layout = observation_layout(load_scenario(stage.scenario))
            import_weights(model, silence_inputs(init, input_rows(layout, stage.silent_inputs)))
        if stage.start_log_std is not None:
            set_log_std(model, stage.start_log_std)
        if self.cfg.imitates(stage):  # a fresh stage's folder was cleared in _run_stage
            self.log(f"{stage.name}: imitation warm-up ({' + '.join(stage.learners)})")
            rep = run_dagger(
                model,
                env,
                self.cfg.imitation,
                seed,
                self.log,
                self.should_stop,
                state_file=dagger_file,
                on_episode=CsvLog(sdir / IMITATION_EPISODES_CSV, EPISODE_COLUMNS).episode(
                    stage.name
                ),
                on_iteration=CsvLog(sdir / IMITATION_CSV, IMITATION_COLUMNS).row,
            )
            state["imitation"] = rep.__dict__
            if rep.interrupted:
                self.log(
                    f"{stage.name}: imitation interrupted at {rep.env_steps} env steps; "
                    "saved, use --resume"
                )
                return None
        save_atomic(model, imitation_zip)
        save_state(sdir, state)
        dagger_file.unlink(missing_ok=True)  # imitation.zip now holds its result
        return model

    def _ppo(
        self,
        stage: StageConfig,
        model: WarmupPPO,
        sdir: Path,
        partners: dict[str, Path],
        evaluator: Evaluator,
        state: dict[str, Any],
    ) -> StageOutcome:
        evaluate = StageEvaluation(
            self.cfg, stage, model, sdir, partners, evaluator, state,
            save_state, self.should_stop, self.log,
        )  # fmt: skip
        promoted = bool(state.get("promoted"))  # a stop in the confirmation round: no more PPO
        if "best" not in state and model.num_timesteps == 0:
            evaluate(0)  # what imitation alone achieved
        elif state.get("pending_eval_steps") == model.num_timesteps:
            promoted = evaluate(model.num_timesteps)  # the one a stop cut short
        if self.should_stop():
            save_atomic(model, sdir / "checkpoint.zip")
            self.log(f"{stage.name}: stopped at {model.num_timesteps} PPO steps; saved")
            return StageOutcome(True)
        remaining = 0 if promoted else max(0, stage.ppo_steps - model.num_timesteps)
        bar = tqdm(
            total=stage.ppo_steps,
            initial=model.num_timesteps,
            unit="step",
            desc=stage.name,
            disable=not self.progress,
            leave=False,
        )
        cb = StageCallback(
            StagePlan(
                stage=stage.name,
                episodes_csv=sdir / "episodes.csv",
                checkpoint=sdir / "checkpoint.zip",
                checkpoint_every_steps=max(stage.eval_every_steps, 10_000),
                eval_every_steps=stage.eval_every_steps,
                evaluate=evaluate,
                should_stop=self.should_stop,
                progress=bar.update,
            )
        )
        shared = f" ({' + '.join(stage.learners)}, one shared policy)" if stage.trainees else ""
        self.log(f"{stage.name}: PPO, up to {stage.ppo_steps} steps{shared}")
        if remaining > 0:
            model.learn(remaining, callback=cb, reset_num_timesteps=False, tb_log_name=stage.name)
        bar.close()
        state["ppo_steps"] = int(model.num_timesteps)
        if cb.interrupted:
            save_atomic(model, sdir / "checkpoint.zip")
            self.log(
                f"{stage.name}: interrupted at {model.num_timesteps} steps; saved, use --resume"
            )
            return StageOutcome(True)
        promoted = promoted or cb.promoted
        if not promoted and state.get("last_eval_steps") != model.num_timesteps:
            evaluate(model.num_timesteps)
            if self.should_stop():
                save_atomic(model, sdir / "checkpoint.zip")
                return StageOutcome(True)
        save_atomic(model, sdir / "final.zip")
        state["promoted"] = promoted
        kept = sdir / "best.npz"
        if stage.confirm_top > 0:
            save_state(sdir, state)
            confirmed = evaluate.confirm()
            if confirmed is None:
                save_atomic(model, sdir / "checkpoint.zip")
                return StageOutcome(True)
            kept = confirmed
        shutil.copyfile(kept, sdir / "policy.npz")
        return StageOutcome(False)

    # -- state and manifests ---------------------------------------------------------------
    def _write_manifest(
        self,
        stage: StageConfig,
        sdir: Path,
        partners: dict[str, Path],
        state: dict[str, Any],
        model: Any,
    ) -> None:
        manifest = stage_manifest(self.cfg, stage, sdir, partners, state, self._start_stage(stage))
        write_manifest(sdir, manifest)
        self.log(
            f"{stage.name}: done in {manifest['wall_time_s']} s, "
            f"{manifest['steps']['total']} steps, kept weights' evaluation {manifest['evaluation']}"
        )
