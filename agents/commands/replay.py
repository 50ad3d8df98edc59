"""`coopdrive replay`: an animated GIF of one recorded race of a `coopdrive run` folder."""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

import numpy as np

from agents.commands.options import SubParsers, command
from agents.runs.limits import MAX_LAPS, check_range
from cosim.errors import ConfigError, CoopDriveError, clip

DEFAULT_SIZE = (640, 480)
MAX_SIDE_PX = 4096


HELP = "an animated GIF of a recorded race of a `run` output folder"
DESCRIPTION = """Draw race N of a `coopdrive run` output folder (its replays/race_NNNN.npz)
top-down into an animated GIF: track, lanes, obstacles, the controlled vehicles, SUMO's own cars
(orange), optionally the rays, and a HUD. For SUMO's own view, set [sumo] fcd_output = true in
the scenario: `run` then also writes each race's --fcd-output into OUT/fcd/race_NNNN.fcd.xml
(open it with sumo-gui or SUMO's tools)."""
EPILOG = "Example: coopdrive replay runs/stage4 --race 1 --out race1.gif --rays"


def add_parser(sub: SubParsers) -> argparse.ArgumentParser:
    """Register `replay` (its arguments; nothing heavy imported here)."""
    p = command(sub, "replay", help=HELP, description=DESCRIPTION, epilog=EPILOG)
    p.add_argument("results", help="output folder of `coopdrive run` (holds replays/)")
    p.add_argument("--race", type=int, default=1, help="race number, 1-based (default: 1)")
    p.add_argument("--out", required=True, help="GIF file to write, e.g. race1.gif")
    p.add_argument("--rays", action="store_true", help="draw each vehicle's rays")
    p.add_argument(
        "--fps", type=float, default=10.0, help="playback frames per second (default: 10)"
    )
    p.add_argument(
        "--every",
        type=int,
        default=2,
        help="draw every K-th 0.1 s step (default: 2; with --fps 10 that is 2x real time)",
    )
    p.add_argument("--size", default="640x480", help="frame size WxH in px (default: 640x480)")
    view = p.add_mutually_exclusive_group()
    view.add_argument(
        "--follow", default=None, metavar="NAME", help="follow this vehicle (default: the first)"
    )
    view.add_argument(
        "--whole-track", action="store_true", help="show the whole track instead of following"
    )
    return p


def parse_size(text: str) -> tuple[int, int]:
    """'640x480' -> (640, 480); ConfigError naming --size otherwise."""
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text or "")
    if not m:
        raise ConfigError(
            "command line", "--size", f"expected WIDTHxHEIGHT, e.g. 640x480, got {clip(text)}"
        )
    w, h = int(m.group(1)), int(m.group(2))
    if not (64 <= w <= MAX_SIDE_PX and 64 <= h <= MAX_SIDE_PX):
        raise ConfigError(
            "command line", "--size", f"each side must be 64..{MAX_SIDE_PX} px, got {w}x{h}"
        )
    return w, h


def write_gif(
    frames,
    out: Path,
    *,
    size: tuple[int, int],
    every: int = 2,
    fps: float = 10.0,
    rays: bool = False,
    follow: int | None = 0,
) -> int:
    """Render every `every`-th frame of a `ReplayFrames` to a palette GIF at `fps`; returns
    the number of frames written. `follow`: vehicle index to follow, None = whole track."""
    from PIL import Image

    from agents.viz.frames import follow_camera, whole_track_camera
    from agents.viz.render import Renderer, surface_rgb

    renderer = Renderer(size, rays=rays)
    import pygame

    surf = pygame.Surface(size)
    steps = list(range(0, len(frames), every))
    if steps[-1] != len(frames) - 1:
        steps.append(len(frames) - 1)  # always show the end of the race
    whole = whole_track_camera(frames.track, size) if follow is None else None
    images: list[Image.Image] = []
    palette: Image.Image | None = None
    for s in steps:
        f = frames.frame(s)
        cam = whole if whole is not None else follow_camera(f, follow)  # type: ignore[arg-type]
        renderer.draw(f, cam, surf)
        img = Image.frombytes("RGB", size, surface_rgb(surf))
        if palette is None:  # one palette for the whole GIF: fast, no flicker
            palette = gif_palette([renderer.colour(f, v) for v in range(len(f.names))])
        images.append(img.quantize(palette=palette, dither=Image.Dither.NONE))
    duration_ms = max(20, round(1000.0 / fps / 10) * 10)  # GIF delays are in 1/100 s
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.stem}.tmp.gif")
    images[0].save(
        tmp, save_all=True, append_images=images[1:], duration=duration_ms, loop=0,
        optimize=False, disposal=1,
    )  # fmt: skip
    tmp.replace(out)
    return len(images)


def gif_palette(colours: list[tuple[int, int, int]]):
    """A fixed 256-colour palette: the drawing colours exactly, then greys and a colour
    cube (entries too close to a drawing colour left out, so that Pillow's approximate
    lookup maps every drawing colour to itself)."""
    from PIL import Image

    from agents.viz import render

    hud = [tuple(round(c * 105 / 255) for c in base) for base in (render.BACKGROUND, render.ROAD)]
    fixed = [
        render.BACKGROUND, render.ROAD, render.BORDER, render.DIVIDER, render.START,
        render.OBSTACLE, render.SUMO_CAR, render.HUMAN, (0, 0, 0), (255, 255, 255), *hud,
    ]  # fmt: skip
    for col in colours:
        fixed += [col, tuple(int(c + (255 - c) * 0.45) for c in col)]
    exact = np.array(list(dict.fromkeys(fixed)), dtype=np.int64)
    levels = range(0, 256, 51)
    cube = [(r, g, b) for r in levels for g in levels for b in levels]
    greys = [(v, v, v) for v in range(10, 250, 10)]
    extra = np.array(cube + greys, dtype=np.int64)
    far = np.abs(extra[:, None, :] - exact[None, :, :]).max(axis=2).min(axis=1) >= 9
    table = np.concatenate([exact, extra[far]])[:256]
    flat = table.astype(np.uint8).ravel().tolist()
    flat += [0] * (768 - len(flat))
    pal = Image.new("P", (1, 1))
    pal.putpalette(flat)
    return pal


def run(args: argparse.Namespace) -> int:
    """Check the inputs, then render race --race of RESULTS into --out."""
    from agents.runs.replay_io import load_replay, replay_path
    from agents.viz.frames import ReplayFrames

    folder = Path(args.results)
    if not folder.is_dir():
        raise ConfigError("command line", "results", f"{folder} is not a folder (the --out of run)")
    if args.race < 1:
        raise ConfigError("command line", "--race", f"must be at least 1, got {args.race}")
    check_range("--race", args.race, 1, MAX_LAPS)
    check_range("--every", args.every, 1, 10_000)
    if not 0.5 <= args.fps <= 50:
        raise ConfigError("command line", "--fps", f"must be in 0.5..50, got {args.fps}")
    size = parse_size(args.size)
    out = Path(args.out)
    if out.suffix.lower() != ".gif":
        raise ConfigError("command line", "--out", f"must end in .gif, got {out}")
    if out.is_dir():
        raise ConfigError("command line", "--out", f"{out} is a folder")
    path = replay_path(folder, args.race)
    if not path.is_file():
        have = sorted((folder / "replays").glob("race_*.npz"))
        hint = (
            f"{len(have)} recorded races"
            if have
            else "no replays/ recordings: was it run with --no-record?"
        )
        raise ConfigError(str(folder), "--race", f"race {args.race} not found ({hint})")
    try:
        replay = load_replay(path)
    except ValueError as err:
        raise CoopDriveError(str(err)) from None
    follow: int | None = 0
    if args.whole_track:
        follow = None
    elif args.follow is not None:
        if args.follow not in replay.names:
            raise ConfigError(
                str(path), "--follow", f"no vehicle {args.follow!r}; vehicles: {list(replay.names)}"
            )
        follow = replay.names.index(args.follow)
    if args.rays and replay.rays is None:
        print("coopdrive: note: this recording has no rays; drawing without", file=sys.stderr)
    t0 = time.perf_counter()
    frames = ReplayFrames(replay)
    n = write_gif(
        frames, out, size=size, every=args.every, fps=args.fps, rays=args.rays, follow=follow
    )
    took = time.perf_counter() - t0
    kb = out.stat().st_size / 1024
    print(
        f"wrote {out}: {n} frames, {size[0]}x{size[1]}, {args.fps:g} fps "
        f"({args.fps * args.every * replay.dt_s:g}x real time), {kb:.0f} KiB in {took:.1f} s"
    )
    return 0
