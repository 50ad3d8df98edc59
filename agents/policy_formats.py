"""Trained policies in other formats: SB3 zips, ONNX, TorchScript and torch.export
programs, read and written.

Reading never unpickles: an SB3 zip's ``policy.pth`` is read with
``torch.load(weights_only=True)`` and its activation from the zip's JSON text; ONNX runs
in onnxruntime; TorchScript loads with ``torch.jit.load`` (a TorchScript archive, not a
pickle of Python objects). Writing an SB3 zip goes through SB3 itself, so ``PPO.load``
reads it (SB3's own format pickles the spaces in its ``data`` entry: load only zips you
trust with ``PPO.load``).
"""

from __future__ import annotations

import io
import json
import warnings
import zipfile
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from agents.policy_io import PolicyFileError, PolicyWeights, load_policy, require_policy_file

FORMATS = ("npz", "sb3", "onnx", "torchscript", "torch-export")
SUFFIXES = {
    ".npz": "npz",
    ".zip": "sb3",
    ".onnx": "onnx",
    ".pt": "torchscript",
    ".ts": "torchscript",
    ".pt2": "torch-export",
}
_META = "coopdrive.json"  # extra entry in the SB3 zips we write (SB3 ignores it)
_ACTIVATION_NAMES = {"SiLU": "silu", "Tanh": "tanh", "ReLU": "relu"}


class Actor(Protocol):
    """What the `policy` driver needs: the observation length and mean actions."""

    @property
    def obs_dim(self) -> int:
        """Length of the observation vector."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Mean actions (n, 2) in [-1, 1] for observations (n, obs_dim)."""


def format_of(path: Path) -> str:
    """The format a file's suffix names; PolicyFileError for an unknown one."""
    fmt = SUFFIXES.get(path.suffix.lower())
    if fmt is None:
        known = ", ".join(sorted(SUFFIXES))
        raise PolicyFileError(f"{path}: unknown policy file type {path.suffix!r}; known: {known}")
    return fmt


def load_actor(path: str | Path) -> Actor:
    """Any policy file as an actor: .npz, SB3 .zip, .onnx, TorchScript .pt."""
    path = Path(path)
    require_policy_file(path)
    if path.suffix.lower() == ".npy":
        return load_policy(path)  # numpy's reader (no pickles) says what the file is not
    fmt = format_of(path)
    if fmt == "onnx":
        return OnnxActor(path)
    if fmt == "torchscript":
        return TorchScriptActor(path)
    if fmt == "torch-export":
        return TorchExportActor(path)
    return load_weights(path)


def load_weights(path: str | Path) -> PolicyWeights:
    """The numpy weights of an .npz or an SB3 .zip policy file."""
    path = Path(path)
    fmt = format_of(path)
    if fmt == "npz":
        return load_policy(path)
    if fmt == "sb3":
        return _read_sb3(path)
    raise PolicyFileError(f"{path}: a {fmt} file holds no editable weights; export from .npz/.zip")


# --- SB3 ---------------------------------------------------------------------------------


def _read_sb3(path: Path) -> PolicyWeights:
    import torch

    try:
        with zipfile.ZipFile(path) as zf:
            names = set(zf.namelist())
            if "policy.pth" not in names:
                raise PolicyFileError(f"{path}: no policy.pth - not a stable-baselines3 zip")
            state = torch.load(
                io.BytesIO(zf.read("policy.pth")), map_location="cpu", weights_only=True
            )
            activation = _sb3_activation(zf, names)
    except (zipfile.BadZipFile, OSError, RuntimeError, KeyError) as err:
        raise PolicyFileError(f"{path}: not a readable stable-baselines3 zip ({err})") from None

    def layers(prefix: str, head: str) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
        keys = sorted(
            {int(k.split(".")[2]) for k in state if k.startswith(prefix) and k.endswith("weight")}
        )
        mods = [f"{prefix}{i}" for i in keys] + [head]
        out = []
        for m in mods:
            if f"{m}.weight" not in state:
                raise PolicyFileError(f"{path}: {m}.weight missing (not an SB3 MlpPolicy?)")
            w = state[f"{m}.weight"].numpy().T.astype(np.float32).copy()
            out.append((w, state[f"{m}.bias"].numpy().astype(np.float32).copy()))
        return tuple(out)

    pi = layers("mlp_extractor.policy_net.", "action_net")
    vf = layers("mlp_extractor.value_net.", "value_net")
    log_std = state["log_std"].numpy().astype(np.float32) if "log_std" in state else None
    if log_std is None or pi[-1][0].shape[1] != 2:
        raise PolicyFileError(f"{path}: the policy must be a Gaussian MlpPolicy with 2 actions")
    return PolicyWeights(pi, vf, log_std, activation)


def _sb3_activation(zf: zipfile.ZipFile, names: set[str]) -> str:
    """The activation from our meta entry, else from SB3's readable policy_kwargs text."""
    if _META in names:
        return str(json.loads(zf.read(_META))["activation"])
    data = json.loads(zf.read("data")) if "data" in names else {}
    text = str((data.get("policy_kwargs") or {}).get("activation_fn", ""))
    for cls, name in _ACTIVATION_NAMES.items():
        if f".{cls}'" in text:
            return name
    return "tanh"  # SB3's default for PPO's MlpPolicy


class _SpacesOnly:
    """A stand-in env with the right spaces, so SB3 can build a model without SUMO."""

    def __init__(self, obs_dim: int):
        import gymnasium as gym

        self.env = gym.Env()
        self.env.observation_space = gym.spaces.Box(-1.0, 1.0, (obs_dim,), np.float32)
        self.env.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)


def save_sb3(weights: PolicyWeights, out: Path, meta: dict[str, Any] | None = None) -> Path:
    """Write `weights` as an SB3 PPO zip that ``PPO.load(out)`` reads."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    from agents.training.model import ACTIVATION_FNS, import_weights

    stand_in = _SpacesOnly(weights.obs_dim).env
    hidden_pi = [int(w.shape[1]) for w, _ in weights.pi[:-1]]
    hidden_vf = [int(w.shape[1]) for w, _ in weights.vf[:-1]] if weights.vf else hidden_pi
    model = PPO(
        "MlpPolicy",
        DummyVecEnv([lambda: stand_in]),
        device="cpu",
        n_steps=64,
        batch_size=64,
        policy_kwargs={
            "net_arch": {"pi": hidden_pi, "vf": hidden_vf},
            "activation_fn": ACTIVATION_FNS[weights.activation],
        },
    )
    with torch.no_grad():
        import_weights(model, weights)
    out.parent.mkdir(parents=True, exist_ok=True)
    model.save(out)
    with zipfile.ZipFile(out, "a") as zf:
        zf.writestr(_META, json.dumps({"activation": weights.activation, **(meta or {})}))
    return out


# --- ONNX --------------------------------------------------------------------------------

ONNX_OPSET = 17


def save_onnx(weights: PolicyWeights, out: Path, meta: dict[str, Any] | None = None) -> Path:
    """Write the actor as ONNX: input ``obs`` (batch, obs_dim) float32, output ``action``
    (batch, 2), the mean action clipped to [-1, 1] (the same as `PolicyWeights.act`)."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    inits, nodes = [], []
    x = "obs"
    for k, (w, b) in enumerate(weights.pi):
        inits += [numpy_helper.from_array(w, f"w{k}"), numpy_helper.from_array(b, f"b{k}")]
        nodes += [
            helper.make_node("MatMul", [x, f"w{k}"], [f"mm{k}"]),
            helper.make_node("Add", [f"mm{k}", f"b{k}"], [f"z{k}"]),
        ]
        x = f"z{k}"
        if k < len(weights.pi) - 1:
            if weights.activation == "silu":
                nodes += [
                    helper.make_node("Sigmoid", [x], [f"sg{k}"]),
                    helper.make_node("Mul", [x, f"sg{k}"], [f"h{k}"]),
                ]
            else:
                op = {"tanh": "Tanh", "relu": "Relu"}[weights.activation]
                nodes.append(helper.make_node(op, [x], [f"h{k}"]))
            x = f"h{k}"
    lo = numpy_helper.from_array(np.array(-1.0, np.float32), "lo")
    hi = numpy_helper.from_array(np.array(1.0, np.float32), "hi")
    nodes.append(helper.make_node("Clip", [x, "lo", "hi"], ["action"]))
    graph = helper.make_graph(
        nodes,
        "coopdrive_policy",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["batch", weights.obs_dim])],
        [helper.make_tensor_value_info("action", TensorProto.FLOAT, ["batch", 2])],
        [*inits, lo, hi],
    )
    model = helper.make_model(
        graph, opset_imports=[helper.make_opsetid("", ONNX_OPSET)], producer_name="coopdrive"
    )
    model.ir_version = 8  # readable by onnxruntime >= 1.10
    props = {"activation": weights.activation, **{k: str(v) for k, v in (meta or {}).items()}}
    helper.set_model_props(model, props)
    onnx.checker.check_model(model)
    out.parent.mkdir(parents=True, exist_ok=True)
    onnx.save(model, str(out))
    return out


class OnnxActor:
    """An ONNX policy (input ``obs``, output the action) run by onnxruntime on the CPU."""

    def __init__(self, path: Path):
        try:
            import onnxruntime as ort
        except ImportError:
            raise PolicyFileError(
                f"{path}: running ONNX policies needs onnxruntime (pip install 'coopdrive[onnx]')"
            ) from None
        try:
            self._session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
        except Exception as err:  # onnxruntime raises its own exception types
            raise PolicyFileError(f"{path}: not a loadable ONNX model ({err})") from None
        inp = self._session.get_inputs()[0]
        self._input = inp.name
        self._obs_dim = int(inp.shape[-1])
        self.path = path

    @property
    def obs_dim(self) -> int:
        """Length of the observation vector."""
        return self._obs_dim

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Mean actions (n, 2) for observations (n, obs_dim), clipped to [-1, 1]."""
        x = np.asarray(obs, dtype=np.float32).reshape(-1, self._obs_dim)
        out = self._session.run(None, {self._input: x})[0]
        return np.clip(np.asarray(out, dtype=np.float64)[:, :2], -1.0, 1.0)


# --- TorchScript -------------------------------------------------------------------------


def _torch_actor(weights: PolicyWeights):
    import torch

    from agents.training.model import ACTIVATION_FNS

    mods: list[torch.nn.Module] = []
    for k, (w, b) in enumerate(weights.pi):
        lin = torch.nn.Linear(w.shape[0], w.shape[1])
        with torch.no_grad():
            lin.weight.copy_(torch.as_tensor(w.T))
            lin.bias.copy_(torch.as_tensor(b))
        mods.append(lin)
        if k < len(weights.pi) - 1:
            mods.append(ACTIVATION_FNS[weights.activation]())
    mods.append(torch.nn.Hardtanh(-1.0, 1.0))  # the clip to [-1, 1]
    return torch.nn.Sequential(*mods).eval()


def save_torchscript(weights: PolicyWeights, out: Path) -> Path:
    """Write the actor as a TorchScript module: (batch, obs_dim) -> (batch, 2).

    torch 2.13 deprecates TorchScript (its warning is silenced here: the user asked for
    the format); ``torch-export`` writes its successor."""
    import torch

    net = _torch_actor(weights)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        scripted = torch.jit.trace(net, torch.zeros(1, weights.obs_dim))
    out.parent.mkdir(parents=True, exist_ok=True)
    scripted.save(str(out))
    return out


def save_torch_export(weights: PolicyWeights, out: Path) -> Path:
    """Write the actor as a ``torch.export`` program (.pt2) with a dynamic batch size."""
    import torch

    net = _torch_actor(weights)
    batch = torch.export.Dim("batch")
    program = torch.export.export(
        net, (torch.zeros(2, weights.obs_dim),), dynamic_shapes=({0: batch},)
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    torch.export.save(program, str(out))
    return out


class _TorchModuleActor:
    """A loaded torch policy module (obs -> mean actions) run on the CPU."""

    def __init__(self, module: Any, path: Path):
        self._module = module
        first = next(p for p in module.parameters())
        self._obs_dim = int(first.shape[1])
        self.path = path

    @property
    def obs_dim(self) -> int:
        """Length of the observation vector."""
        return self._obs_dim

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Mean actions (n, 2) for observations (n, obs_dim)."""
        import torch

        with torch.no_grad():
            # a copy: drivers' observations are read-only views of the world's rows
            x = torch.from_numpy(np.array(obs, dtype=np.float32).reshape(-1, self._obs_dim))
            out = self._module(x).numpy()
        return np.clip(out.astype(np.float64), -1.0, 1.0)


class TorchExportActor(_TorchModuleActor):
    """A ``torch.export`` program (.pt2) run by torch on the CPU."""

    def __init__(self, path: Path):
        import torch

        try:
            module = torch.export.load(str(path)).module()
        except Exception as err:  # torch raises several types for a bad archive
            raise PolicyFileError(f"{path}: not a loadable torch.export program ({err})") from None
        super().__init__(module, path)


class TorchScriptActor(_TorchModuleActor):
    """A TorchScript policy module run by torch on the CPU."""

    def __init__(self, path: Path):
        import torch

        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DeprecationWarning)  # torch 2.13: deprecated
                module = torch.jit.load(str(path), map_location="cpu").eval()
        except (RuntimeError, ValueError) as err:
            raise PolicyFileError(f"{path}: not a loadable TorchScript module ({err})") from None
        super().__init__(module, path)


def export(weights: PolicyWeights, fmt: str, out: Path, meta: dict[str, Any] | None = None) -> Path:
    """Write `weights` in format `fmt` (one of FORMATS) to `out`."""
    if fmt == "npz":
        from agents.policy_io import save_policy

        return save_policy(out, weights)
    if fmt == "sb3":
        return save_sb3(weights, out, meta)
    if fmt == "onnx":
        return save_onnx(weights, out, meta)
    if fmt == "torchscript":
        return save_torchscript(weights, out)
    if fmt == "torch-export":
        return save_torch_export(weights, out)
    raise ValueError(f"unknown format {fmt!r}; known: {', '.join(FORMATS)}")
