"""The stage callback: episode CSV, periodic evaluation and promotion, checkpoints, stop.

TensorBoard gets, besides SB3's scalars, each reward term's episode sum
(``reward_terms/<term>``), crashes per episode and the evaluations (``eval/crash_free``,
``eval/mean_lap_time_s``, ...).

One SB3 callback does the per-step bookkeeping of a stage so that its order is plain:
log finished episodes; every `eval_every_steps` export the policy, evaluate it in the
evaluator process and promote (stop the stage) when the criterion holds; every
`checkpoint_every_steps` save the model atomically; stop when asked (Ctrl-C, SIGTERM),
also in the middle of an evaluation.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from cosim.rewards import TERMS

# the vehicle last: with several trainees (one shared policy) each episode says whose it was
EPISODE_COLUMNS = [
    "stage", "timesteps", "reward", "length", "status", "crashes", *TERMS, "vehicle",
]  # fmt: skip


def log_evaluation(model: Any, result: dict[str, Any]) -> None:
    """The evaluation's numbers as TensorBoard scalars (``eval/...``) at the model's step
    (from the first PPO update on: before learn() the model has no logger)."""
    if getattr(model, "_logger", None) is None:
        return
    keys = ("crash_free", "crashed_laps", "finished", "accidents", "mean_lap_time_s")
    for key in (*keys, "own_lane_share"):
        value = result.get(key)
        if isinstance(value, int | float):
            model.logger.record(f"eval/{key}", float(value))
    model.logger.dump(model.num_timesteps)


def save_atomic(model: Any, path: Path) -> None:
    """model.save to a temporary file, then rename into place."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}.zip")
    model.save(tmp)
    os.replace(tmp, path)


def episode_row(stage: str, timesteps: int, info: dict[str, Any]) -> list[object]:
    """One episodes.csv row (EPISODE_COLUMNS) from a finished episode's info."""
    ep = info["episode"]
    terms = info.get("episode_reward_terms", {})
    return [
        stage,
        timesteps,
        f"{ep['r']:.4f}",
        ep["l"],
        info.get("status", ""),
        info.get("crashes", 0),
        *(f"{terms.get(t, 0.0):.4f}" for t in TERMS),
        info.get("vehicle", ""),
    ]


class CsvLog:
    """Rows appended to a CSV file (header written when the file is new), each flushed
    at once: the imitation logs, which must survive an interruption."""

    def __init__(self, path: Path, columns: list[str]):
        self.path = path
        self.columns = columns

    def _write(self, values: list[object]) -> None:
        new = not self.path.exists()
        with self.path.open("a", newline="") as fh:
            w = csv.writer(fh)
            if new:
                w.writerow(self.columns)
            w.writerow(values)

    def row(self, row: dict[str, Any]) -> None:
        """Append a row given by column name."""
        self._write([row.get(c, "") for c in self.columns])

    def episode(self, stage: str) -> Callable[[dict[str, Any], int], None]:
        """A callback `(info, timesteps)` that appends the finished episode's row."""
        return lambda info, steps: self._write(episode_row(stage, steps, info))


@dataclass(frozen=True)
class StagePlan:
    """What a stage's callback does and where it writes: its episodes CSV and checkpoint,
    how often it checkpoints and evaluates, and the curriculum's hooks (`evaluate(steps)`
    True when the stage is promoted, `should_stop()`, `progress(new_steps)`)."""

    stage: str
    episodes_csv: Path
    checkpoint: Path
    checkpoint_every_steps: int
    eval_every_steps: int
    evaluate: Callable[[int], bool]
    should_stop: Callable[[], bool]
    progress: Callable[[int], None]


class StageCallback(BaseCallback):
    """Bookkeeping of one stage's PPO run; see the module docstring."""

    def __init__(self, plan: StagePlan):
        super().__init__()
        self.plan = plan
        self.promoted = False
        self.interrupted = False
        self._last_eval = 0
        self._last_ckpt = 0
        self._last_seen = 0
        self._fh = None
        self._writer = None

    def _on_training_start(self) -> None:
        new = not self.plan.episodes_csv.exists()
        self.plan.episodes_csv.parent.mkdir(parents=True, exist_ok=True)
        self._fh = self.plan.episodes_csv.open("a", newline="")
        self._writer = csv.writer(self._fh)
        if new:
            self._writer.writerow(EPISODE_COLUMNS)
        self._last_eval = self._last_ckpt = self._last_seen = self.num_timesteps

    def _on_step(self) -> bool:
        for info in self.locals.get("infos", []):
            if not info or info.get("episode") is None:
                continue
            terms = info.get("episode_reward_terms", {})
            for t in TERMS:  # TensorBoard: each reward term's episode sum (mean per rollout)
                self.logger.record_mean(f"reward_terms/{t}", float(terms.get(t, 0.0)))
            self.logger.record_mean("episode/crashes", float(info.get("crashes", 0)))
            self._writer.writerow(episode_row(self.plan.stage, self.num_timesteps, info))
        self.plan.progress(self.num_timesteps - self._last_seen)
        self._last_seen = self.num_timesteps
        if self.plan.should_stop():
            self.interrupted = True
            return False
        if self.num_timesteps - self._last_ckpt >= self.plan.checkpoint_every_steps:
            self._fh.flush()
            save_atomic(self.model, self.plan.checkpoint)
            self._last_ckpt = self.num_timesteps
        if self.num_timesteps - self._last_eval >= self.plan.eval_every_steps:
            self._last_eval = self.num_timesteps
            self._fh.flush()
            if self.plan.evaluate(self.num_timesteps):
                self.promoted = True
                return False
            if self.plan.should_stop():  # stopped during the evaluation (it is redone on resume)
                self.interrupted = True
                return False
        return True

    def _on_training_end(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None
