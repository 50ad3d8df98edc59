"""A curriculum stage's files: its resumable state (``state.json``) and the manifest
that says how its weights were made (``manifest.json``; no machine paths)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from agents.provenance import git_commit, git_dirty, provenance, relative_path
from agents.training.config import CurriculumConfig, StageConfig
from agents.training.evaluation import selection_set
from agents.training.stage_eval import EVAL_SEED_OFFSET
from cosim.scenario.loader import load_scenario

REPO_ROOT = Path(__file__).resolve().parents[2]  # the checkout (manifests name paths from it)


def _shown(path: Path | str) -> str:
    """A path for the manifest: relative to the repository root when inside it, else the
    bundled name or the bare file name (never a machine's absolute path)."""
    p = Path(path).resolve()
    try:
        return p.relative_to(REPO_ROOT).as_posix()
    except ValueError:
        return p.name


def load_state(sdir: Path) -> dict[str, Any]:
    """The stage's saved state (empty before its first save)."""
    p = sdir / "state.json"
    return json.loads(p.read_text()) if p.exists() else {}


def save_state(sdir: Path, state: dict[str, Any]) -> None:
    """Write the state atomically (a crash leaves the previous one)."""
    tmp = sdir / ".state.json.tmp"
    tmp.write_text(json.dumps(state, indent=2))
    tmp.replace(sdir / "state.json")


def stage_manifest(
    cfg: CurriculumConfig,
    stage: StageConfig,
    sdir: Path,
    partners: dict[str, Path],
    state: dict[str, Any],
    start_stage: str | None,
) -> dict[str, Any]:
    """The manifest of a finished stage: how (seed, steps, wall time, commit, selection)
    and from what (`start_stage`'s weights, the partners) its kept weights were made."""
    imitation = state.get("imitation", {})
    ppo = cfg.ppo_for(stage)
    return {
        "complete": True,
        "name": stage.name,
        "curriculum": None if cfg.file is None else _shown(cfg.file),
        "scenario": _shown(stage.scenario),
        "eval_scenario": _shown(stage.eval_scenario),
        "trainee": stage.trainee,
        "trainees": list(stage.learners),  # every one's samples trained the policy
        "partners": {k: relative_path(v, sdir) for k, v in partners.items()},
        "start_from": start_stage,  # whose weights the stage began with
        "start_log_std": stage.start_log_std,  # None: the starting weights' own
        "selection_min_own_lane_share": stage.min_own_lane_share,
        "seed": cfg.seed,
        "steps": {
            "imitation": int(imitation.get("env_steps", 0)),
            "ppo": int(state.get("ppo_steps", 0)),
            "total": int(imitation.get("env_steps", 0)) + int(state.get("ppo_steps", 0)),
        },
        "mode": cfg.mode,
        "selection": {  # what picked these weights (never the test layouts)
            "scenario": _shown(stage.eval_scenario),
            "layouts": selection_set(load_scenario(stage.eval_scenario)),
            "races": stage.eval_laps,
            "seed": EVAL_SEED_OFFSET + cfg.seed,
            "confirm_top": stage.confirm_top,  # 0: the best periodic evaluation kept
        },
        "promoted": bool(state.get("promoted", False)),
        "wall_time_s": round(float(state.get("wall_s_before", 0.0)), 1),
        "commit": git_commit(),
        "commit_dirty": git_dirty(),
        "provenance": provenance(stage.scenario),
        "evaluation": state.get("kept", state.get("best")),  # the kept weights' own
        "confirmation": state.get("confirmation"),  # None without confirm_top
        # the same evaluation before any PPO update: imitation only (pure PPO: the start)
        "start_evaluation": state.get("start_evaluation"),
        "imitation": imitation,
        "ppo": {k: getattr(ppo, k) for k in ppo.__dataclass_fields__},  # this stage's
    }


def write_manifest(sdir: Path, manifest: dict[str, Any]) -> None:
    """Write ``manifest.json`` atomically."""
    tmp = sdir / ".manifest.json.tmp"
    tmp.write_text(json.dumps(manifest, indent=2, default=str) + "\n")
    tmp.replace(sdir / "manifest.json")
