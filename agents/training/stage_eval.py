"""A stage's periodic evaluation: race the candidate weights, log them, keep the best.

`StageEvaluation` is what `CurriculumRunner` hands PPO's callback as ``evaluate``: it
saves the model's weights as ``candidate.npz``, races them in the evaluation process,
appends a row to ``evals.csv``, copies better weights to ``best.npz`` and says whether
the stage may be promoted. Its bookkeeping lives in the stage's ``state`` dict so that
``--resume`` redoes an evaluation a stop cut short.
"""

from __future__ import annotations

import csv
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.policy_io import save_policy
from agents.training.callbacks import log_evaluation
from agents.training.config import CurriculumConfig, StageConfig
from agents.training.evaluation import Evaluator
from agents.training.model import WarmupPPO, export_weights

EVAL_SEED_OFFSET = 7  # evaluation races use seed curriculum.seed + this
EVAL_COLUMNS = [
    "stage",
    "timesteps",
    "crash_free",
    "crashed_laps",
    "finished",
    "accidents",
    "mean_lap_time_s",
    "own_lane_share",  # share of the trainee's racing steps in its assigned lane
]


def in_lane(res: dict[str, Any], min_share: float) -> bool:
    """The evaluation's trainee kept to its lane enough (`min_own_lane_share`; an
    evaluation without the share counts as 0)."""
    return min_share <= 0 or (res.get("own_lane_share") or 0.0) >= min_share


def is_better(res: dict[str, Any], best: dict[str, Any] | None, min_share: float = 0.0) -> bool:
    """An evaluation in lane beats one out of lane; then more crash-free races wins; at a
    tie, the shorter mean lap (none counts as 1e9 s)."""
    if best is not None and in_lane(res, min_share) != in_lane(best, min_share):
        return in_lane(res, min_share)
    return (
        best is None
        or res["crash_free"] > best["crash_free"]
        or (
            res["crash_free"] == best["crash_free"]
            and (res["mean_lap_time_s"] or 1e9) < (best["mean_lap_time_s"] or 1e9)
        )
    )


def append_eval_row(evals_csv: Path, stage: str, steps: int, res: dict[str, Any]) -> None:
    """One row of ``evals.csv`` (the header first when the file is new)."""
    new = not evals_csv.exists()
    columns = EVAL_COLUMNS
    if not new:  # a resumed run keeps its file's columns (older files lack the last)
        with evals_csv.open(newline="") as fh:
            columns = next(csv.reader(fh), EVAL_COLUMNS)
    with evals_csv.open("a", newline="") as fh:
        w = csv.writer(fh)
        if new:
            w.writerow(columns)
        w.writerow([stage, steps, *(res.get(c) for c in columns[2:])])


@dataclass
class StageEvaluation:
    """Evaluates `model` at a step count for `stage`; see the module docstring."""

    cfg: CurriculumConfig
    stage: StageConfig
    model: WarmupPPO
    sdir: Path
    partners: dict[str, Path]
    evaluator: Evaluator
    state: dict[str, Any]
    save_state: Callable[[Path, dict[str, Any]], None]
    should_stop: Callable[[], bool]
    log: Callable[[str], None]

    def __call__(self, steps: int) -> bool:
        """Evaluate at `steps`; True when the stage meets its promotion bar."""
        stage, sdir, state = self.stage, self.sdir, self.state
        cand = save_policy(
            sdir / "candidate.npz", export_weights(self.model, self.cfg.ppo.activation)
        )
        state["pending_eval_steps"] = steps  # redone on resume if a stop cuts it short
        res = self.evaluator.evaluate(
            stage.eval_scenario,
            {**dict.fromkeys(stage.learners, cand), **self.partners},  # one shared policy
            stage.trainee,
            stage.eval_laps,
            EVAL_SEED_OFFSET + self.cfg.seed,
            should_stop=self.should_stop,
        )
        if res is None:
            self.log(f"  eval at {steps} steps stopped; it is redone on --resume")
            return False
        state.pop("pending_eval_steps", None)
        append_eval_row(sdir / "evals.csv", stage.name, steps, res)
        state["last_eval_steps"] = steps
        if steps == 0:  # before any PPO update: the imitation result (or the start)
            state["start_evaluation"] = {**res, "timesteps": 0}
        log_evaluation(self.model, res)
        if is_better(res, state.get("best"), stage.min_own_lane_share):
            shutil.copyfile(cand, sdir / "best.npz")
            state["best"] = {**res, "timesteps": steps}
            self.save_state(sdir, state)
        self.log(f"  eval at {steps} steps: {eval_summary(res)}")
        return (
            steps >= stage.min_ppo_steps
            and res["crash_free"] >= stage.promote_crash_free
            and in_lane(res, stage.min_own_lane_share)
        )


def eval_summary(res: dict[str, Any]) -> str:
    """One line of an evaluation for the training log: crash-free share, laps, mean lap
    time and own-lane share, rounded (none where no lap finished or none was counted)."""
    lap = res.get("mean_lap_time_s")
    lane = res.get("own_lane_share")
    lap_txt = "none" if lap is None else f"{float(lap):.1f} s"
    lane_txt = "none" if lane is None else f"{float(lane):.2f}"
    return (
        f"{100 * res['crash_free']:.0f} % crash-free of {res['laps']} laps, "
        f"mean lap {lap_txt}, own lane {lane_txt}"
    )
