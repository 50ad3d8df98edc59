"""What an interrupted DAgger warm-up needs to continue: saved atomically, loaded safely.

One file (``imitation_state.pt``) holds the round and step reached, the aggregated
dataset, the policy and optimiser state, the kept best iterate and the random state.
It is written with `torch.save` to a temporary file and renamed into place (a kill never
leaves half a file) and read with ``torch.load(weights_only=True)`` (no arbitrary
unpickling); the small scalars travel as JSON inside it.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

FORMAT = 1


@dataclass
class DaggerProgress:
    """The scalars of a DAgger run in progress (the arrays live beside them)."""

    iteration: int = 1  # the iteration being collected or fitted (1-based)
    phase: str = "collect"  # "collect": gathering this iteration's data; "fit": data complete
    step_in_iteration: int = 0  # batched env steps of this iteration already collected
    # samples of this iteration kept (padding of trainees already out is left out);
    # None in files written before shared-policy DAgger: then one per entry and step
    samples_in_iteration: int | None = None
    env_steps: int = 0  # trainee steps driven so far (all worlds)
    episodes: int = 0  # the policy's own episodes in this iteration
    clean: int = 0  # of which crash-free and finished
    loss: float = float("nan")
    best_crash_free: float | None = None
    rng_state: dict = field(default_factory=dict)
    resumed: int = 0  # how many times this run was continued
    wall_s: float = 0.0  # wall time spent before the last save


@dataclass
class DaggerSnapshot:
    """Everything saved: progress, data, weights, optimiser, best and previous iterates."""

    progress: DaggerProgress
    x: np.ndarray  # (N, obs) aggregated observations
    y: np.ndarray  # (N, 2) expert labels
    policy: dict[str, torch.Tensor]
    optimizer: dict[str, Any]
    previous: dict[str, torch.Tensor]
    best: dict[str, torch.Tensor] | None


def save_snapshot(path: Path, snap: DaggerSnapshot) -> None:
    """Write `snap` to `path` atomically (temporary file, then rename)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": FORMAT,
        "progress": json.dumps(asdict(snap.progress)),
        "x": torch.as_tensor(np.ascontiguousarray(snap.x, dtype=np.float32)),
        "y": torch.as_tensor(np.ascontiguousarray(snap.y, dtype=np.float32)),
        "policy": snap.policy,
        "optimizer": snap.optimizer,
        "previous": snap.previous,
        "best": snap.best if snap.best is not None else {},
        "has_best": snap.best is not None,
    }
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    torch.save(payload, tmp)
    os.replace(tmp, path)


def load_snapshot(path: Path) -> DaggerSnapshot:
    """Read a snapshot written by `save_snapshot` (ValueError if it is not one)."""
    payload = torch.load(path, map_location="cpu", weights_only=True)
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise ValueError(f"{path}: not a DAgger state file of format {FORMAT}")
    progress = DaggerProgress(**json.loads(payload["progress"]))
    return DaggerSnapshot(
        progress=progress,
        x=payload["x"].numpy(),
        y=payload["y"].numpy(),
        policy=payload["policy"],
        optimizer=payload["optimizer"],
        previous=payload["previous"],
        best=payload["best"] if payload["has_best"] else None,
    )
