"""`coopdrive train CURRICULUM [--stage N] [--resume] [--out DIR] [--ship]
[--backend local|ray [--workers N] [--ray-address ADDR]]`."""

from __future__ import annotations

import argparse
import shutil
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from agents.commands.options import SubParsers, add_out_folder, add_quiet, command
from cosim.errors import ConfigError

HELP = "train the four-stage PPO curriculum (imitation warm-up, PPO, evaluation)"
DESCRIPTION = """Train the stages of a curriculum file in order, each from the previous stage's
weights. Writes per stage: episodes.csv, evals.csv, checkpoints, policy.npz and manifest.json;
TensorBoard logs under OUT/tensorboard. Ctrl-C saves; --resume continues."""


def add_parser(sub: SubParsers) -> argparse.ArgumentParser:
    """Register `train` (its arguments; nothing heavy imported here)."""
    p = command(sub, "train", help=HELP, description=DESCRIPTION)
    p.add_argument("curriculum", help="curriculum file, e.g. scenarios/curriculum.toml")
    p.add_argument(
        "--stage", type=int, default=1, help="start at stage N (earlier stages from --out)"
    )
    p.add_argument("--resume", action="store_true", help="continue an interrupted run in --out")
    add_out_folder(p, "runs/train/<name>")
    p.add_argument(
        "--ship", action="store_true", help="copy the trained models to agents/models/"
    )
    add_quiet(p)
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                       help="where PPO's worlds run: this process, or Ray actors")  # fmt: skip
    p.add_argument("--workers", type=int, default=None,
                       help="Ray actors (own process and SUMO each) sharing the worlds "
                       "(default 2; needs --backend ray)")  # fmt: skip
    p.add_argument("--ray-address", default=None,
                       help="join this Ray cluster (default: a local Ray instance)")  # fmt: skip
    return p


class _StopFlag:
    """Set by SIGINT / SIGTERM: the trainer saves and stops at the next step."""

    def __init__(self) -> None:
        self.stop = False

    def __call__(self, signum: int, frame: object) -> None:
        if self.stop:  # a second Ctrl-C: give up at once
            raise KeyboardInterrupt
        self.stop = True
        print(
            "\ncoopdrive: stopping after this step (saving); Ctrl-C again to abort", file=sys.stderr
        )


def ship(out: Path, names: list[str]) -> list[Path]:
    """Copy the stages' policy.npz, manifest.json and training logs (episodes.csv,
    evals.csv and, when present, the imitation logs: the training curves) into
    agents/models/<stage>/, and write the policy as an SB3 zip beside them (policy.zip,
    for PPO.load)."""
    from agents.policy_formats import save_sb3
    from agents.policy_io import MODELS_DIR, load_policy

    shipped = []
    for name in names:
        src = out / name
        dst = MODELS_DIR / name
        dst.mkdir(parents=True, exist_ok=True)
        for f in ("policy.npz", "manifest.json", "episodes.csv", "evals.csv"):
            shutil.copyfile(src / f, dst / f)
        for f in ("imitation.csv", "imitation_episodes.csv"):  # the curves' imitation part
            if (src / f).exists():
                shutil.copyfile(src / f, dst / f)
        save_sb3(load_policy(dst / "policy.npz"), dst / "policy.zip", {"model": name})
        shipped.append(dst)
    return shipped


def check_can_ship(curriculum: Path | None, stages: list[str]) -> None:
    """ConfigError unless agents/models/ lies in a source checkout (never site-packages)
    and no stage would replace a shipped model that another curriculum trained."""
    from agents.policy_io import MODELS_DIR, read_manifest
    from agents.training.stage_files import REPO_ROOT
    from cosim.catalog import is_source_checkout

    if not is_source_checkout(MODELS_DIR):
        raise ConfigError(
            "command line", "--ship", f"writes into a source checkout's agents/models/, and "
            f"{MODELS_DIR} is an installed package; train without --ship and pass the "
            "policy file as model_path"
        )  # fmt: skip
    for name in stages:
        theirs = read_manifest(MODELS_DIR / name / "policy.npz").get("curriculum")
        if theirs and curriculum and (REPO_ROOT / theirs).resolve() != Path(curriculum).resolve():
            raise ConfigError(
                "command line", "--ship", f"agents/models/{name}/ holds the model of {theirs}; "
                "rename this curriculum's stage or move that folder first"
            )  # fmt: skip


def ppo_env_factory(args: argparse.Namespace, n_worlds: int) -> Callable[..., Any] | None:
    """The Ray backend's PPO env factory for `--backend ray`, None for local; checks
    --workers and --ray-address."""
    backend = getattr(args, "backend", "local")
    workers = getattr(args, "workers", None)
    address = getattr(args, "ray_address", None)
    if backend != "ray":
        for flag, value in (("--workers", workers), ("--ray-address", address)):
            if value is not None:
                raise ConfigError("command line", flag, "needs --backend ray")
        return None
    workers = 2 if workers is None else workers
    if not 1 <= workers <= n_worlds:
        raise ConfigError(
            "command line", "--workers", f"must be 1..{n_worlds} (n_worlds), got {workers}"
        )
    from agents.evaluation.ray_backend import import_ray

    import_ray()  # a one-line error now if Ray is missing

    def make(scenario, partners, n, trainee, seed):
        from agents.training.ray_env import RayVecEnv

        env = RayVecEnv(scenario, n, trainee, workers=workers, seed=seed, partners=partners,
                        address=address)  # fmt: skip
        sizes = " + ".join(map(str, env.sizes))
        print(f"PPO worlds on Ray: {workers} workers ({sizes} worlds), pids "
              f"{' '.join(map(str, env.pids))}", file=sys.stderr, flush=True)  # fmt: skip
        return env

    return make


def run(args: argparse.Namespace) -> int:
    """Validate the curriculum, then train (Ctrl-C saves; --resume continues)."""
    from agents.training.config import load_curriculum
    from agents.training.curriculum import CurriculumRunner
    from agents.training.evaluation import check_selection, check_training_courses
    from cosim.scenario.loader import load_scenario

    cfg = load_curriculum(args.curriculum)
    if args.ship:
        check_can_ship(cfg.file, [st.name for st in cfg.stages])
    make_ppo_env = ppo_env_factory(args, cfg.n_worlds)
    if cfg.ppo.overlap_rollouts and make_ppo_env is None:
        raise ConfigError(
            str(args.curriculum), "[ppo].overlap_rollouts", "needs --backend ray (the actors "
            "collect while this process updates; the local env steps in this process)"
        )  # fmt: skip
    n = len(cfg.stages)
    if not 1 <= args.stage <= n:
        raise ConfigError("command line", "--stage", f"must be 1..{n}, got {args.stage}")
    for i, st in enumerate(cfg.stages):
        for key in ("scenario", "eval_scenario"):
            sc = load_scenario(getattr(st, key))
            for name in st.learners:
                if name not in sc.vehicle_names:
                    field = "trainee" if name == st.trainee else "trainees"
                    raise ConfigError(
                        str(args.curriculum),
                        f"[stages[{i}]].{field}",
                        f"{name!r} is not a vehicle of {getattr(st, key).name}",
                    )
            if key == "eval_scenario":
                check_selection(sc, str(args.curriculum), f"[stages[{i}]].eval_scenario")
            else:
                check_training_courses(sc, str(args.curriculum), f"[stages[{i}]].scenario")
    out = Path(args.out) if args.out else Path("runs") / "train" / cfg.name
    from agents.runs.store import check_out_folder

    check_out_folder(out)
    if args.stage > 1:
        prev = out / cfg.stages[args.stage - 2].name / "policy.npz"
        if not prev.exists():
            raise ConfigError(
                "command line",
                "--stage",
                f"stage {args.stage} starts from {prev}, which does not exist",
            )
    flag = _StopFlag()
    old_int = signal.signal(signal.SIGINT, flag)
    old_term = signal.signal(signal.SIGTERM, flag)
    try:
        runner = CurriculumRunner(
            cfg,
            out,
            first_stage=args.stage,
            resume=args.resume,
            should_stop=lambda: flag.stop,
            log=lambda m: print(m, file=sys.stderr, flush=True),
            progress=not args.quiet,
            make_ppo_env=make_ppo_env,
        )
        complete = runner.run()
    finally:
        signal.signal(signal.SIGINT, old_int)
        signal.signal(signal.SIGTERM, old_term)
    if not complete:
        print(
            f"interrupted; continue with: coopdrive train {args.curriculum} --out {out} --resume",
            file=sys.stderr,
        )
        return 130
    print(f"trained {', '.join(s.name for s in cfg.stages[args.stage - 1 :])} into {out}")
    if args.ship:
        for p in ship(out, [s.name for s in cfg.stages[args.stage - 1 :]]):
            print(f"shipped {p}")
    return 0
