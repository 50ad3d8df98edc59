"""Trained policies on disk: plain numpy arrays (``.npz``) plus a JSON manifest.

A policy file never executes code when loaded: it is read with
``numpy.load(allow_pickle=False)`` and every array is checked by name, dtype and shape.
Layout: ``pi_w{k}``, ``pi_b{k}`` (actor layers), ``vf_w{k}``, ``vf_b{k}`` (critic layers,
optional for inference), ``log_std`` (2,), and ``activation`` (a string array). The
actor maps the observation to the mean action; `coopdrive` drives with the mean, clipped
to [-1, 1].
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

ACTIVATIONS = ("silu", "tanh", "relu")
MODELS_DIR = Path(__file__).resolve().parent / "models"
MAX_POLICY_BYTES = 256 << 20  # a policy file is an MLP: far below this


class PolicyFileError(ValueError):
    """A policy file is missing, corrupt or not a coopdrive policy."""


@dataclass(frozen=True)
class PolicyWeights:
    """An MLP policy (and optionally its value function) as numpy arrays."""

    pi: tuple[tuple[np.ndarray, np.ndarray], ...]  # (W (in, out), b (out,)) per layer
    vf: tuple[tuple[np.ndarray, np.ndarray], ...]
    log_std: np.ndarray
    activation: str

    @property
    def obs_dim(self) -> int:
        """Length of the observation vector the policy takes."""
        return int(self.pi[0][0].shape[0])

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Mean actions (n, 2) for observations (n, obs_dim), clipped to [-1, 1]."""
        x = np.asarray(obs, dtype=np.float32)
        for k, (w, b) in enumerate(self.pi):
            x = x @ w + b
            if k < len(self.pi) - 1:
                x = _activate(x, self.activation)
        return np.clip(x, -1.0, 1.0)


def _activate(x: np.ndarray, name: str) -> np.ndarray:
    if name == "silu":
        return x * (0.5 + 0.5 * np.tanh(0.5 * x))  # x * sigmoid(x), no overflow in exp
    if name == "tanh":
        return np.tanh(x)
    return np.maximum(x, 0.0)


def save_policy(path: Path, weights: PolicyWeights) -> Path:
    """Write `weights` to `path` (.npz) atomically (temporary file + rename)."""
    arrays: dict[str, np.ndarray] = {"activation": np.array(weights.activation)}
    for prefix, layers in (("pi", weights.pi), ("vf", weights.vf)):
        for k, (w, b) in enumerate(layers):
            arrays[f"{prefix}_w{k}"] = np.asarray(w, dtype=np.float32)
            arrays[f"{prefix}_b{k}"] = np.asarray(b, dtype=np.float32)
    arrays["log_std"] = np.asarray(weights.log_std, dtype=np.float32)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}.npz")
    np.savez(tmp, **arrays)
    os.replace(tmp, path)
    return path


def _layers(data: Any, prefix: str, path: Path) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    layers = []
    k = 0
    while f"{prefix}_w{k}" in data.files:
        w, b = (
            data[f"{prefix}_w{k}"],
            data[f"{prefix}_b{k}"] if f"{prefix}_b{k}" in data.files else None,
        )
        if b is None or w.ndim != 2 or b.shape != (w.shape[1],) or w.dtype != np.float32:
            raise PolicyFileError(f"{path}: layer {prefix}_{k} has a bad shape or dtype")
        if layers and layers[-1][0].shape[1] != w.shape[0]:
            raise PolicyFileError(f"{path}: layer {prefix}_{k} does not fit the layer before it")
        if not (np.isfinite(w).all() and np.isfinite(b).all()):
            raise PolicyFileError(f"{path}: layer {prefix}_{k} holds NaN or inf")
        layers.append((w, b))
        k += 1
    return tuple(layers)


def unpacked_bytes(path: Path) -> int:
    """Total size of an .npz's arrays once decompressed (0 if it is not a zip archive), so a
    small file that would unpack to gigabytes is refused before numpy reads it."""
    import zipfile

    try:
        with zipfile.ZipFile(path) as z:
            return sum(info.file_size for info in z.infolist())
    except (zipfile.BadZipFile, OSError, ValueError):
        return 0


def safe_reason(err: BaseException) -> str:
    """numpy's reason for refusing a file, without its hint to load pickles unsafely."""
    text = " ".join(str(err).split())
    if "pickle" in text.lower():
        return "it holds pickled Python objects, which are never loaded: plain arrays only"
    return text[:200]


def require_policy_file(path: Path) -> None:
    """PolicyFileError unless `path` is an existing regular file (saying what it is)."""
    if not path.is_file():
        what = "is a directory" if path.is_dir() else "is not a regular file"
        raise PolicyFileError(
            f"policy file not found: {path}" if not path.exists() else f"{path} {what}"
        )


def load_policy(path: str | Path) -> PolicyWeights:
    """Read a policy file; any problem raises PolicyFileError with a clear message."""
    path = Path(path)
    require_policy_file(path)
    if max(path.stat().st_size, unpacked_bytes(path)) > MAX_POLICY_BYTES:
        raise PolicyFileError(f"{path}: larger than {MAX_POLICY_BYTES >> 20} MiB, not a policy")
    try:
        with np.load(path, allow_pickle=False) as data:
            pi = _layers(data, "pi", path)
            vf = _layers(data, "vf", path)
            if not pi:
                raise PolicyFileError(
                    f"{path}: no actor layers (pi_w0...) - not a coopdrive policy"
                )
            if "log_std" not in data.files or "activation" not in data.files:
                raise PolicyFileError(f"{path}: missing log_std or activation")
            log_std = np.asarray(data["log_std"], dtype=np.float32)
            activation = str(data["activation"])
    except PolicyFileError:
        raise
    except (OSError, ValueError, KeyError, EOFError) as err:
        raise PolicyFileError(f"{path}: not a readable policy file ({safe_reason(err)})") from None
    if pi[-1][0].shape[1] != 2 or log_std.shape != (2,):
        raise PolicyFileError(f"{path}: the policy must output 2 actions (steer, throttle)")
    if activation not in ACTIVATIONS:
        raise PolicyFileError(f"{path}: unknown activation {activation!r}")
    return PolicyWeights(pi, vf, log_std, activation)


def shipped_models() -> dict[str, Path]:
    """Shipped model names -> policy files (agents/models/<name>/policy.npz)."""
    if not MODELS_DIR.is_dir():
        return {}
    return {p.parent.name: p for p in sorted(MODELS_DIR.glob("*/policy.npz")) if p.parent.is_dir()}


SHIPPED_FILES = {"npz": "policy.npz", "sb3": "policy.zip"}


def shipped_model_file(name: str, fmt: str = "npz") -> Path:
    """The file of shipped model `name`: ``npz`` (coopdrive's) or ``sb3`` (a zip that
    ``stable_baselines3.PPO.load`` reads). ValueError for an unknown name or format."""
    models = shipped_models()
    if name not in models:
        raise ValueError(f"unknown model {name!r}; shipped models: {', '.join(models) or 'none'}")
    if fmt not in SHIPPED_FILES:
        raise ValueError(f"shipped formats are {', '.join(SHIPPED_FILES)}, not {fmt!r}")
    return models[name].with_name(SHIPPED_FILES[fmt])


def resolve_model(name: str | None, path: str | None) -> Path:
    """The policy file for driver options ``model = NAME`` or ``model_path = PATH``."""
    if (name is None) == (path is None):
        raise ValueError(
            "give exactly one of the policy options 'model' (a shipped model) or 'model_path'"
        )
    if path is not None:
        try:
            return Path(path).expanduser()
        except RuntimeError as err:  # ~user of a user that does not exist
            raise ValueError(f"model_path {path[:80]!r}: {err}") from None
    models = shipped_models()
    if name not in models:
        known = ", ".join(models) or "none shipped yet (train with `coopdrive train`)"
        raise ValueError(f"unknown model {name!r}; shipped models: {known}")
    return models[name]


def read_manifest(policy_file: Path) -> dict[str, Any]:
    """The manifest.json beside a policy file ({} if there is none)."""
    m = policy_file.with_name("manifest.json")
    if not m.is_file():
        return {}
    try:
        return json.loads(m.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise PolicyFileError(f"{m}: unreadable manifest ({err})") from None
