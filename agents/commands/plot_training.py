"""`coopdrive plot-training DIR [--out FILE.png]`: training curves of a training folder."""

from __future__ import annotations

import argparse
from pathlib import Path

from agents.commands.options import SubParsers, command
from agents.runs.limits import check_range
from cosim.errors import ConfigError

HELP = "plot the training curves of a `coopdrive train --out` folder (PNG)"
DESCRIPTION = """Per stage of a training folder (DIR/<stage>/episodes.csv): the episode reward
against PPO steps with a rolling mean over episodes (paper Figure A.5), the evaluations'
crash-free share, and the mean per-episode sum of each reward term, stacked. Writes one PNG."""
EPILOG = "Example: coopdrive plot-training runs/curriculum --out curves.png"


def add_parser(sub: SubParsers) -> argparse.ArgumentParser:
    """Register the `plot-training` subcommand (light: no heavy imports here)."""
    p = command(sub, "plot-training", help=HELP, description=DESCRIPTION, epilog=EPILOG)
    p.add_argument("folder", help="training output folder (holds <stage>/episodes.csv)")
    p.add_argument(
        "--out", default=None, help="PNG file to write (default: DIR/training_curves.png)"
    )
    p.add_argument(
        "--window", type=int, default=50, help="episodes in the rolling mean (default: 50)"
    )
    p.add_argument(
        "--bins", type=int, default=20, help="step bins of the reward terms (default: 20)"
    )
    return p


def run(args: argparse.Namespace) -> int:
    """Check the arguments, then write the PNG and say where."""
    from agents.report.training_plots import stage_folders, training_figure

    folder = Path(args.folder)
    for key in ("window", "bins"):
        if getattr(args, key) < 1:
            raise ConfigError("command line", f"--{key}", f"must be >= 1, got {getattr(args, key)}")
    check_range("--window", args.window, 1, 1_000_000)
    check_range("--bins", args.bins, 1, 1000)
    out = Path(args.out) if args.out else folder / "training_curves.png"
    if out.suffix.lower() != ".png":
        raise ConfigError("command line", "--out", f"must be a .png file, got {out}")
    if out.is_dir():
        raise ConfigError("command line", "--out", f"{out} is a folder")
    stages = stage_folders(folder)  # one-line error for a folder without stages
    training_figure(folder, out, window=args.window, bins=args.bins)
    print(f"wrote {out} ({len(stages)} stages: {', '.join(s.name for s in stages)})")
    return 0
