"""A stage's periodic evaluation: race the candidate weights, log them, keep the best.

`StageEvaluation` is what `CurriculumRunner` hands PPO's callback as ``evaluate``: it
saves the model's weights as ``candidate.npz``, races them in the evaluation process,
appends a row to ``evals.csv``, copies better weights to ``best.npz`` and says whether
the stage may be promoted. Its bookkeeping lives in the stage's ``state`` dict so that
``--resume`` redoes an evaluation a stop cut short.

With ``confirm_top = K`` it also keeps the K best evaluated weights (``top_<steps>.npz``),
and `confirm` races them again after PPO on ``confirm_laps`` fresh validation races (its
own seed) and names the best of that round: the best of many short evaluations is the
luckiest as often as the best (measured: 55 % of 20 races, 34 % of 100), and a second,
longer round on the same validation scenario removes that bias without a test course.
"""

from __future__ import annotations

import csv
import functools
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
CONFIRM_SEED_OFFSET = 8  # the confirmation round's races: other races than the periodic ones
CONFIRM_CSV = "confirm.csv"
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
        if stage.confirm_top > 0:
            self._keep_top(cand, {**res, "timesteps": steps})
        self.log(f"  eval at {steps} steps: {eval_summary(res)}")
        return (
            steps >= stage.min_ppo_steps
            and res["crash_free"] >= stage.promote_crash_free
            and in_lane(res, stage.min_own_lane_share)
        )

    def _rank(self, rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
        """`rows` best first, by `is_better` (the lane rule, crash-free share, lap time)."""
        share = self.stage.min_own_lane_share

        def order(a: dict[str, Any], b: dict[str, Any]) -> int:
            return -1 if is_better(a, b, share) else (1 if is_better(b, a, share) else 0)

        return sorted(rows, key=functools.cmp_to_key(order))

    def _keep_top(self, cand: Path, res: dict[str, Any]) -> None:
        """Keep the candidate's weights if it is among the stage's `confirm_top` best."""
        sdir, state = self.sdir, self.state
        name = f"top_{res['timesteps']}.npz"
        tops = [t for t in state.get("tops", []) if t["timesteps"] != res["timesteps"]]
        tops = self._rank([*tops, {**res, "file": name}])
        kept, dropped = tops[: self.stage.confirm_top], tops[self.stage.confirm_top :]
        if any(t["file"] == name for t in kept):
            shutil.copyfile(cand, sdir / name)
        for t in dropped:
            (sdir / t["file"]).unlink(missing_ok=True)
        state["tops"] = kept
        self.save_state(sdir, state)

    def confirm(self) -> Path | None:
        """Race every kept top candidate on `confirm_laps` races (seed curriculum.seed +
        CONFIRM_SEED_OFFSET; rows in ``confirm.csv``) and return the best one's weights;
        None if a stop cut the round short (the races done are kept for --resume)."""
        stage, sdir, state = self.stage, self.sdir, self.state
        if not state.get("tops"):  # a stage begun before confirm_top was set
            self.log("  no candidates kept for a confirmation round; keeping best.npz")
            return sdir / "best.npz"
        done = state.setdefault("confirmed", {})
        for top in state["tops"]:
            key = str(top["timesteps"])
            if key in done:
                continue
            res = self.evaluator.evaluate(
                stage.eval_scenario,
                {**dict.fromkeys(stage.learners, sdir / top["file"]), **self.partners},
                stage.trainee,
                stage.confirm_laps,
                CONFIRM_SEED_OFFSET + self.cfg.seed,
                should_stop=self.should_stop,
            )
            if res is None:
                self.log("  confirmation stopped; it goes on with --resume")
                return None
            append_eval_row(sdir / CONFIRM_CSV, stage.name, top["timesteps"], res)
            done[key] = {**res, "timesteps": top["timesteps"]}
            self.save_state(sdir, state)
            self.log(f"  confirm {top['timesteps']} steps: {eval_summary(res)}")
        ranked = self._rank([done[str(t["timesteps"])] for t in state["tops"]])
        kept = next(t for t in state["tops"] if t["timesteps"] == ranked[0]["timesteps"])
        state["confirmation"] = {
            "races": stage.confirm_laps,
            "seed": CONFIRM_SEED_OFFSET + self.cfg.seed,
            "kept_timesteps": kept["timesteps"],
            "candidates": [
                {"timesteps": t["timesteps"], "evaluation": _short(t),
                 "confirmation": _short(done[str(t["timesteps"])])}
                for t in state["tops"]
            ],
        }  # fmt: skip
        state["kept"] = {k: v for k, v in kept.items() if k != "file"}
        self.save_state(sdir, state)
        return sdir / kept["file"]


def _short(res: dict[str, Any]) -> dict[str, Any]:
    """The figures of an evaluation a manifest lists for each confirmed candidate."""
    return {k: res.get(k) for k in ("laps", "crash_free", "accidents", "mean_lap_time_s")}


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
