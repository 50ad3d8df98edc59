"""`coopdrive export MODEL --format sb3|onnx|torchscript|npz --out FILE`."""

from __future__ import annotations

import argparse
from pathlib import Path

from agents.commands.options import SubParsers, command
from cosim.errors import ConfigError

HELP = "write a trained model as an SB3 zip, ONNX, TorchScript, torch.export or .npz"
DESCRIPTION = """Convert a model (a shipped name, see `coopdrive models`, or a .npz / SB3 .zip
file) for other tools: sb3 (PPO.load reads it), onnx (the actor: input 'obs' (batch, 37) ->
output 'action' (batch, 2), the clipped mean action, for onnxruntime), torchscript
(torch.jit.load; deprecated by torch 2.13), torch-export (.pt2, torch.export.load), npz
(coopdrive's own)."""
EPILOG = "Example: coopdrive export stage4 --format onnx --out stage4.onnx"


def add_parser(sub: SubParsers) -> argparse.ArgumentParser:
    """The `export` subcommand."""
    from agents.policy_formats import FORMATS

    p = command(sub, "export", help=HELP, description=DESCRIPTION, epilog=EPILOG)
    p.add_argument("model", help="shipped model name (e.g. stage4) or a .npz / .zip file")
    p.add_argument("--format", required=True, choices=FORMATS, help="output format")
    p.add_argument("--out", required=True, help="file to write (e.g. stage4.onnx)")
    return p


def model_file(ref: str) -> Path:
    """A shipped model's policy.npz, or `ref` as a path."""
    from agents.policy_io import shipped_models

    path = Path(ref).expanduser()
    if path.is_file():
        return path
    models = shipped_models()
    if ref in models:
        return models[ref]
    known = ", ".join(models) or "none"
    raise ConfigError("command line", "MODEL", f"no file and no shipped model {ref!r}; "
                      f"shipped: {known}")  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """Read the model, write it in the asked format, print what was written."""
    from agents.policy_formats import export, load_weights
    from agents.policy_io import PolicyFileError, read_manifest

    src = model_file(args.model)
    out = Path(args.out)
    if out.is_dir():
        raise ConfigError("command line", "--out", f"{out} is a folder; give a file name")
    try:
        weights = load_weights(src)
    except PolicyFileError as err:
        raise ConfigError(str(src), "", str(err)) from None
    manifest = read_manifest(src) if src.suffix == ".npz" else {}
    from agents.provenance import package_version

    meta = {"model": args.model, "obs_dim": weights.obs_dim, "coopdrive": package_version()}
    if manifest.get("name"):
        meta["trainee"] = manifest.get("trainee")
    export(weights, args.format, out, meta)
    print(f"wrote {out} ({args.format}, {weights.obs_dim} observations -> 2 actions)")
    return 0
