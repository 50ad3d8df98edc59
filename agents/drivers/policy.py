"""The frozen-policy driver: a trained model drives a vehicle from its observation.

Options (scenario ``driver_options``): ``model = "stage1"`` (a shipped model, see
`coopdrive models`) or ``model_path = "runs/x/stage1/policy.npz"``: a coopdrive ``.npz``,
an SB3 ``.zip``, an ``.onnx`` (onnxruntime) or a TorchScript ``.pt`` file
(`agents.policy_formats`). Inference of .npz and .zip is plain numpy (no torch),
batched over every vehicle that uses the same file.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from agents.policy_formats import Actor, load_actor
from agents.policy_io import resolve_model
from cosim.drivers import DriverContext, DriverView

_OPTIONS = ("model", "model_path")


@lru_cache(maxsize=32)
def _cached(path: str, mtime_ns: int) -> Actor:
    return load_actor(path)


def policy_from_file(path: Path) -> Actor:
    """Load (cached by path and modification time) a policy file of any format."""
    p = path.resolve()
    if not p.is_file():
        return load_actor(p)  # raises the clear error
    return _cached(str(p), p.stat().st_mtime_ns)


class PolicyDriver:
    """Drives with the mean action of a trained policy."""

    observation_only = True  # reads nothing of its view but the observation

    def __init__(self, path: Path):
        self.path = path
        self.weights = policy_from_file(path)

    @property
    def observation_size(self) -> int:
        """Length of the observation the policy takes (checked against the scenario)."""
        return self.weights.obs_dim

    def reset(self, ctx: DriverContext) -> None:
        """Nothing to prepare (the policy is stateless)."""

    def act(self, view: DriverView) -> tuple[float, float]:
        """Mean action of the policy for this observation."""
        self._check(view.observation)
        a = self.weights.act(view.observation[None, :])[0]
        return float(a[0]), float(a[1])

    def _check(self, obs: np.ndarray) -> None:
        if obs.shape[-1] != self.weights.obs_dim:
            raise ValueError(
                f"policy {self.path} takes {self.weights.obs_dim} observations, the scenario "
                f"gives {obs.shape[-1]} (rays / partner slots differ from training)"
            )

    @staticmethod
    def act_batch(drivers: Sequence[PolicyDriver], views: Sequence[DriverView]) -> np.ndarray:
        """One forward pass per policy file for all vehicles driven by it."""
        out = np.zeros((len(drivers), 2))
        groups: dict[int, list[int]] = {}
        for i, d in enumerate(drivers):
            groups.setdefault(id(d.weights), []).append(i)
        for idx in groups.values():
            first = drivers[idx[0]]
            obs = np.stack([views[i].observation for i in idx])
            first._check(obs)
            out[idx] = first.weights.act(obs)
        return out


def make_policy_driver(options: Mapping[str, Any]) -> PolicyDriver:
    """Factory registered as ``policy``; ValueError on bad options or a bad model file."""
    unknown = sorted(set(options) - set(_OPTIONS))
    if unknown:
        raise ValueError(f"unknown policy option(s) {unknown}; known: {list(_OPTIONS)}")
    for key in _OPTIONS:
        if key in options and not isinstance(options[key], str):
            raise ValueError(f"policy option {key!r} must be a string")
    path = resolve_model(options.get("model"), options.get("model_path"))
    return PolicyDriver(path)
