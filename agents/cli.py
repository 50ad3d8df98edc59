"""The `coopdrive` command line: subcommands in one place, ``main(argv) -> exit status``.

Exit status: 0 done; 1 a runtime failure (SUMO died, a file could not be written: one
line saying what failed); 2 bad input (scenario, paths, options: one line on stderr naming
the file and the field, no traceback, nothing written); 130 interrupted (Ctrl-C / SIGINT:
the races finished so far are kept, `--resume` continues).
"""

from __future__ import annotations

import argparse
import os
import pathlib
import sys
import typing
from collections.abc import Sequence

from cosim.errors import CoopDriveError, one_line

EXIT_OK, EXIT_FAILURE, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line usage error (the command's --help has the rest)."""

    def error(self, message: str) -> typing.NoReturn:
        """Print one line and exit 2 (argparse prints the whole usage)."""
        line = one_line(f"{self.prog}: error: {message} (see {self.prog} --help)", 300)
        self.exit(EXIT_USAGE, line + "\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="coopdrive",
        description="SUMO-based co-simulation for cooperative autonomous driving with deep RL. "
        "Each experiment is a scenario file (TOML); the bundled ones run by name "
        "(`coopdrive scenarios` lists them).",
        epilog="Example: coopdrive run stage4_bidirectional --laps 10 --out runs/stage4",
    )
    p.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    p.add_argument(
        "-q", "--quiet", dest="global_quiet", action="store_true",
        help="no progress bars, no warnings (errors still print)",
    )  # fmt: skip
    p.add_argument(
        "-v", "--verbose", dest="verbosity", action="count", default=0,
        help="more log output (-v info, -vv debug)",
    )  # fmt: skip
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    run = sub.add_parser(
        "run",
        help="run the races of a scenario and write per-lap results and a trajectory plot",
        description="Run the races of a scenario: each race starts every vehicle at the start "
        "line and ends when all have finished or the time limit is reached. Prints a per-lap "
        "table and writes results.csv, results.json and trajectories.png into --out. Each race "
        "is stored in OUT/races/ as it ends: after an interruption (exit 130), the same command "
        "with --resume runs only the rest. Exit status: 0 done, 1 runtime failure (SUMO died, "
        "I/O), 2 bad input (nothing written), 130 interrupted.",
    )
    run.add_argument(
        "scenario", help="scenario name (e.g. stage4_bidirectional) or file (TOML)"
    )
    run.add_argument(
        "--laps", type=int, default=None, help="number of races (default: the file's laps)"
    )
    run.add_argument("--seed", type=int, default=None, help="run seed (default: the file's seed)")
    run.add_argument("--out", default=None, help="output folder (default: runs/<scenario name>)")
    run.add_argument("--gui", action="store_true", help="watch in sumo-gui (needs a display)")
    run.add_argument(
        "--delay", type=float, default=None, metavar="MS",
        help="with --gui: wait MS milliseconds per 0.1 s step (default 100: real time)",
    )  # fmt: skip
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.add_argument(
        "--no-record", action="store_true", help="do not write replays/race_NNNN.npz recordings"
    )
    again = run.add_mutually_exclusive_group()
    again.add_argument(
        "--resume",
        action="store_true",
        help="continue the interrupted run in --out: only the races not yet stored there run "
        "(same results as an uninterrupted run)",
    )
    again.add_argument(
        "--force",
        action="store_true",
        help="replace what an earlier run wrote into --out (a non-empty --out is refused "
        "otherwise)",
    )
    run.set_defaults(func=_cmd_run)

    train = sub.add_parser(
        "train",
        help="train the four-stage PPO curriculum (imitation warm-up, PPO, evaluation)",
        description="Train the stages of a curriculum file in order, each from the previous "
        "stage's weights. Writes per stage: episodes.csv, evals.csv, checkpoints, policy.npz "
        "and manifest.json; TensorBoard logs under OUT/tensorboard. Ctrl-C saves; --resume "
        "continues.",
    )
    train.add_argument("curriculum", help="curriculum file, e.g. scenarios/curriculum.toml")
    train.add_argument(
        "--stage", type=int, default=1, help="start at stage N (earlier stages from --out)"
    )
    train.add_argument("--resume", action="store_true", help="continue an interrupted run in --out")
    train.add_argument("--out", default=None, help="output folder (default: runs/train/<name>)")
    train.add_argument(
        "--ship", action="store_true", help="copy the trained models to agents/models/"
    )
    train.add_argument("--quiet", action="store_true", help="no progress bar")
    train.add_argument("--backend", choices=("local", "ray"), default="local",
                       help="where PPO's worlds run: this process, or Ray actors")  # fmt: skip
    train.add_argument("--workers", type=int, default=None,
                       help="Ray actors (own process and SUMO each) sharing the worlds "
                       "(default 2; needs --backend ray)")  # fmt: skip
    train.add_argument("--ray-address", default=None,
                       help="join this Ray cluster (default: a local Ray instance)")  # fmt: skip
    train.set_defaults(func=_cmd_train)

    replay = sub.add_parser(
        "replay",
        help="an animated GIF of a recorded race of a `run` output folder",
        description="Draw race N of a `coopdrive run` output folder (its replays/race_NNNN.npz) "
        "top-down into an animated GIF: track, lanes, obstacles, the controlled vehicles, "
        "SUMO's own cars (orange), optionally the rays, and a HUD. For SUMO's own view, set "
        "[sumo] fcd_output = true in the scenario: `run` then also writes each race's "
        "--fcd-output into OUT/fcd/race_NNNN.fcd.xml (open it with sumo-gui or SUMO's tools).",
        epilog="Example: coopdrive replay runs/stage4 --race 1 --out race1.gif --rays",
    )
    replay.add_argument("results", help="output folder of `coopdrive run` (holds replays/)")
    replay.add_argument("--race", type=int, default=1, help="race number, 1-based (default: 1)")
    replay.add_argument("--out", required=True, help="GIF file to write, e.g. race1.gif")
    replay.add_argument("--rays", action="store_true", help="draw each vehicle's rays")
    replay.add_argument(
        "--fps", type=float, default=10.0, help="playback frames per second (default: 10)"
    )
    replay.add_argument(
        "--every",
        type=int,
        default=2,
        help="draw every K-th 0.1 s step (default: 2; with --fps 10 that is 2x real time)",
    )
    replay.add_argument("--size", default="640x480", help="frame size WxH in px (default: 640x480)")
    view = replay.add_mutually_exclusive_group()
    view.add_argument(
        "--follow", default=None, metavar="NAME", help="follow this vehicle (default: the first)"
    )
    view.add_argument(
        "--whole-track", action="store_true", help="show the whole track instead of following"
    )
    replay.set_defaults(func=_cmd_replay)

    drive = sub.add_parser(
        "drive",
        help="drive a vehicle of a scenario yourself with the keyboard (needs a display)",
        description="Open a window and drive one vehicle of a scenario with the arrow keys or "
        "WASD (up/W throttle, down/S brake, left/A and right/D steer), in real time at the "
        "scenario's 10 Hz control, beside the scenario's other vehicles and their drivers. "
        "Esc or closing the window ends (finished races are kept). Writes the same "
        "results.csv, results.json, trajectories.png and replays/ as `coopdrive run`.",
        epilog="Example: coopdrive drive scenarios/stage4_bidirectional.toml --vehicle red",
    )
    drive.add_argument("scenario", help="scenario file (TOML)")
    drive.add_argument(
        "--vehicle",
        default=None,
        help="the vehicle you drive (default: the first human-kind vehicle, else the first)",
    )
    drive.add_argument("--laps", type=int, default=1, help="number of races (default: 1)")
    drive.add_argument("--seed", type=int, default=None, help="run seed (default: the file's seed)")
    drive.add_argument(
        "--out", default=None, help="output folder (default: runs/drive_<scenario name>)"
    )
    drive.add_argument("--rays", action="store_true", help="draw the vehicles' rays")
    drive.add_argument(
        "--force", action="store_true", help="replace what an earlier run wrote into --out"
    )
    drive.add_argument(
        "--speed", type=float, default=1.0, help="time scale: 0.5 = half speed (default: 1)"
    )
    drive.set_defaults(func=_cmd_drive)

    from agents.commands.catalog import add_parser as add_scenarios
    from agents.commands.export import add_parser as add_export
    from agents.commands.plot_training import add_parser as add_plot_training
    from agents.commands.reproduce import add_parser as add_reproduce

    add_reproduce(sub)
    add_plot_training(sub)
    add_export(sub)
    add_scenarios(sub)

    from agents.commands.net import add_parser as add_net

    add_net(sub)

    check = sub.add_parser("check", help="validate a scenario file and say what it sets up")
    check.add_argument("scenario", help="scenario name or file (TOML)")
    check.set_defaults(func=_cmd_check)

    from agents.commands.evaluate import add_evaluate_parser

    add_evaluate_parser(sub).set_defaults(func=_cmd_evaluate)

    drivers = sub.add_parser("drivers", help="list the registered drivers")
    drivers.set_defaults(func=_cmd_drivers)
    models = sub.add_parser("models", help="list the shipped trained models and how they were made")
    models.set_defaults(func=_cmd_models)
    return p


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("coopdrive")
    except PackageNotFoundError:
        return "unknown"


def _cmd_run(args: argparse.Namespace) -> int:
    from agents.commands.run import run_command

    return run_command(args)


def _cmd_train(args: argparse.Namespace) -> int:
    from agents.commands.train import train_command

    return train_command(args)


def _cmd_replay(args: argparse.Namespace) -> int:
    from agents.commands.replay import replay_command

    return replay_command(args)


def _cmd_drive(args: argparse.Namespace) -> int:
    from agents.commands.drive import drive_command

    return drive_command(args)


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from agents.commands.evaluate import evaluate_command

    return evaluate_command(args)


def _cmd_check(args: argparse.Namespace) -> int:
    from agents.commands.check import check_command

    return check_command(args)


def _cmd_models(args: argparse.Namespace) -> int:
    from agents.policy_io import read_manifest, shipped_models

    found = shipped_models()
    if not found:
        print("no shipped models (train with: coopdrive train scenarios/curriculum.toml --ship)")
    for name, path in found.items():
        m = read_manifest(path)
        ev = m.get("evaluation") or {}
        steps = (m.get("steps") or {}).get("total", "?")
        crash_free, lap = ev.get("crash_free"), ev.get("mean_lap_time_s")
        crash_free_s = f"{100 * crash_free:.0f} %" if isinstance(crash_free, float | int) else "?"
        lap_s = f"{lap:.2f} s" if isinstance(lap, float | int) else "-"
        print(
            f"{name:16s} trainee {m.get('trainee', '?')}, {steps} steps, "
            f"{m.get('wall_time_s', '?')} s, commit {str(m.get('commit', '?'))[:10]}, "
            f"eval {crash_free_s} crash-free of {ev.get('laps', '?')} laps, mean lap {lap_s}"
        )
        start = _start_evaluation(m, path)
        if start is not None:
            what = "imitation only" if m.get("mode", "imitation_ppo") != "pure_ppo" else "start"
            kept = ev.get("timesteps", "?")
            lap0 = start.get("mean_lap_time_s")
            lap0_s = f"{lap0:.2f} s" if isinstance(lap0, float | int) else "-"
            print(
                f"{'':16s} same evaluation: {what} (PPO step 0) {_pct(start.get('crash_free'))}"
                f" crash-free, lap {lap0_s}; shipped (PPO step {kept}) {crash_free_s}, "
                f"lap {lap_s}"
            )
        sel = m.get("selection")
        if isinstance(sel, dict):
            chosen = f"{sel.get('layouts', '?')} layouts of {sel.get('scenario', '?')}"
        else:  # made before validation layouts existed
            chosen = f"{m.get('eval_scenario', '?')} (no selection record: the test layouts)"
        print(f"{'':16s} mode {m.get('mode', 'imitation_ppo')}, weights selected on {chosen}")
        if path.with_name("policy.zip").is_file():
            print(f"{'':16s} files: {path} (.npz), {path.with_name('policy.zip')} (PPO.load)")
    return EXIT_OK


def _pct(x: object) -> str:
    return f"{100 * x:.0f} %" if isinstance(x, float | int) else "?"


def _start_evaluation(manifest: dict, policy: pathlib.Path) -> dict | None:
    """The stage's evaluation before any PPO update (the imitation result, or the start
    weights in pure-PPO mode): the manifest's ``start_evaluation``, else the step-0 row of
    the evals.csv beside the policy (older manifests); None if neither has it."""
    start = manifest.get("start_evaluation")
    if isinstance(start, dict):
        return start
    evals = policy.with_name("evals.csv")
    if not evals.is_file():
        return None
    import csv

    with evals.open(newline="") as fh:
        for row in csv.DictReader(fh):
            if row.get("timesteps") == "0":
                try:
                    lap = row.get("mean_lap_time_s") or None
                    return {
                        "crash_free": float(row["crash_free"]),
                        "mean_lap_time_s": float(lap) if lap else None,
                    }
                except (KeyError, ValueError):
                    return None
    return None


def _cmd_drivers(args: argparse.Namespace) -> int:
    from cosim.drivers import available_drivers

    for name, desc in available_drivers().items():
        print(f"{name:16s} {desc}")
    print(f"{'agent':16s} the learning agent (actions from the trainer or the caller)")
    return EXIT_OK


def _verbosity(args: argparse.Namespace) -> None:
    """Apply -q / -v: logging level, warnings, the commands' own --quiet."""
    import logging
    import warnings

    if args.global_quiet:
        if hasattr(args, "quiet"):
            args.quiet = True
        warnings.simplefilter("ignore")
        logging.basicConfig(level=logging.ERROR)
    elif args.verbosity:
        logging.basicConfig(level=logging.DEBUG if args.verbosity > 1 else logging.INFO)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI with `argv` (default: sys.argv[1:]); returns the exit status."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad usage, 0 on --help
        return int(exc.code or 0)
    if not getattr(args, "func", None):
        parser.print_help()
        return EXIT_USAGE
    _verbosity(args)
    try:
        return int(args.func(args))
    except CoopDriveError as err:
        status = int(getattr(err, "exit_status", EXIT_USAGE))
        kind = "error" if status == EXIT_USAGE else "failed"
        print(one_line(f"coopdrive: {kind}: {err}"), file=sys.stderr)
        return status
    except KeyboardInterrupt:
        print("coopdrive: interrupted (exit 130)", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # `coopdrive ... | head`: the reader has gone, so stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
    except OSError as err:  # disk full, permissions, a vanished folder
        print(one_line(f"coopdrive: failed: I/O error: {err}; nothing else was changed"),
              file=sys.stderr)  # fmt: skip
        return EXIT_FAILURE
    except Exception as err:  # a bug: one line (COOPDRIVE_DEBUG=1 shows the traceback)
        if os.environ.get("COOPDRIVE_DEBUG"):
            raise
        print(one_line(f"coopdrive: failed: internal error {type(err).__name__}: {err} "
                       "(a bug: please report it; COOPDRIVE_DEBUG=1 shows the traceback)"),
              file=sys.stderr)  # fmt: skip
        return EXIT_FAILURE


if __name__ == "__main__":
    sys.exit(main())
