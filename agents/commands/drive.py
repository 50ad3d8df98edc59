"""`coopdrive drive`: a person drives one vehicle of a scenario with the keyboard, in a
pygame window, in real time; the races are recorded and written exactly as `run` does."""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING

from agents.commands.options import SubParsers, add_out_folder, add_seed, command
from cosim.errors import ConfigError, CoopDriveError
from cosim.scenario.loader import load_scenario
from cosim.scenario.schema import ScenarioConfig

if TYPE_CHECKING:
    from agents.runs.races import RaceResult
    from cosim.world.batch import WorldBatch

WINDOW = (960, 640)
MINIMAP = (300, 110)
KEYBOARD = "keyboard"
HOLD_S = 2.0  # [s] the last frame of a race stays up this long before the next race


HELP = "drive a vehicle of a scenario yourself with the keyboard (needs a display)"
DESCRIPTION = """Open a window and drive one vehicle of a scenario with the arrow keys or WASD
(up/W throttle, down/S brake, left/A and right/D steer), in real time at the scenario's 10 Hz
control, beside the scenario's other vehicles and their drivers. Esc or closing the window ends
(finished races are kept). Writes the same results.csv, results.json, trajectories.png and
replays/ as `coopdrive run`."""
EPILOG = "Example: coopdrive drive scenarios/stage4_bidirectional.toml --vehicle red"


def add_parser(sub: SubParsers) -> argparse.ArgumentParser:
    """Register `drive` (its arguments; nothing heavy imported here)."""
    p = command(sub, "drive", help=HELP, description=DESCRIPTION, epilog=EPILOG)
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument(
        "--vehicle",
        default=None,
        help="the vehicle you drive (default: the first human-kind vehicle, else the first)",
    )
    p.add_argument("--laps", type=int, default=1, help="number of races (default: 1)")
    add_seed(p)
    add_out_folder(p, "runs/drive_<scenario name>")
    p.add_argument("--rays", action="store_true", help="draw the vehicles' rays")
    p.add_argument(
        "--force", action="store_true", help="replace what an earlier run wrote into --out"
    )
    p.add_argument(
        "--speed", type=float, default=1.0, help="time scale: 0.5 = half speed (default: 1)"
    )
    return p


class _QuitRequestedError(Exception):
    """Esc or the window's close button: stop after the races finished so far."""


def has_display() -> bool:
    """True if SDL can open a window: an X / Wayland display, or SDL_VIDEODRIVER is set."""
    env = os.environ
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY") or env.get("SDL_VIDEODRIVER"))


def pick_vehicle(cfg: ScenarioConfig, name: str | None) -> str:
    """The vehicle to drive: `name`, else the first human-kind vehicle, else the first."""
    names = list(cfg.vehicle_names)
    if name is not None:
        if name not in names:
            raise ConfigError(str(cfg.file), "--vehicle", f"no vehicle {name!r}; vehicles: {names}")
        return name
    humans = [v.name for v in cfg.vehicles if v.kind == "human"]
    return humans[0] if humans else names[0]


def keyboard_scenario(cfg: ScenarioConfig, vehicle: str) -> ScenarioConfig:
    """`cfg` with `vehicle` driven by the keyboard driver and no population (one driver)."""
    vehicles = tuple(
        replace(v, driver=KEYBOARD, driver_options=MappingProxyType({})) if v.name == vehicle else v
        for v in cfg.vehicles
    )
    return replace(cfg, vehicles=vehicles, population=None)


class _Window:
    """The drive window: follow camera on the driven vehicle, a track minimap, pacing."""

    def __init__(self, cfg: ScenarioConfig, me: int, colours: tuple[str, ...], rays: bool,
                 period_s: float, laps: int):  # fmt: skip
        from agents.viz.render import Renderer, pygame

        pygame.display.init()
        self.pg = pygame
        self.screen = pygame.display.set_mode(WINDOW)
        pygame.display.set_caption(f"coopdrive drive - {cfg.name}")
        self.view = Renderer(WINDOW, rays=rays)
        self.mini = Renderer(MINIMAP, hud=False)
        self.mini_surf = pygame.Surface(MINIMAP)
        self.me, self.colours, self.laps = me, colours, laps
        self.period_s = period_s
        self.race = 1
        self.track = None
        self.mini_cam = None
        self.next_t = time.perf_counter()
        self.font = pygame.font.Font(None, 22)
        self.splash("starting SUMO ...")

    def splash(self, text: str) -> None:
        """A plain screen with one line of text (while SUMO starts)."""
        from agents.viz.render import BACKGROUND

        self.screen.fill(BACKGROUND)
        img = self.font.render(text, True, (40, 40, 40))
        self.screen.blit(img, img.get_rect(center=(WINDOW[0] // 2, WINDOW[1] // 2)))
        self.pg.display.flip()
        self.poll()

    def poll(self) -> None:
        """Handle window events; Esc or close raises _QuitRequestedError."""
        pg = self.pg
        for event in pg.event.get():
            if event.type == pg.QUIT or (event.type == pg.KEYDOWN and event.key == pg.K_ESCAPE):
                raise _QuitRequestedError

    def hold(self, seconds: float) -> None:
        """Keep the window responsive (Esc works) while showing the last frame."""
        end = time.perf_counter() + seconds
        while True:
            self.poll()
            left = end - time.perf_counter()
            if left <= 0:
                break
            time.sleep(min(0.05, left))
        self.next_t = time.perf_counter()

    def on_step(self, world: WorldBatch) -> None:
        """Draw the world after a step, handle events, wait for the next real-time tick."""
        from agents.viz.frames import (
            TrackLines,
            follow_camera,
            frame_from_world,
            whole_track_camera,
        )

        snap = world.snapshot()
        if self.track is None:
            self.track = TrackLines.from_track(snap.track)
            self.mini_cam = whole_track_camera(self.track, MINIMAP, margin_px=6)
        title = f"race {self.race}/{self.laps}  you: {snap.names[self.me]}"
        frame = frame_from_world(snap, self.colours, self.track, title=title)
        self.view.draw(frame, follow_camera(frame, self.me), self.screen)
        self.mini.draw(frame, self.mini_cam, self.mini_surf)
        pos = (WINDOW[0] - MINIMAP[0] - 8, 8)
        self.screen.blit(self.mini_surf, pos)
        self.pg.draw.rect(self.screen, (40, 40, 40), (*pos, *MINIMAP), 1)
        hint = self.font.render("arrows / WASD drive, Esc quits", True, (40, 40, 40))
        self.screen.blit(hint, (8, WINDOW[1] - 24))
        self.pg.display.flip()
        self.poll()
        self.next_t += self.period_s
        wait = self.next_t - time.perf_counter()
        if wait > 0:
            time.sleep(wait)
        else:
            self.next_t = time.perf_counter()  # fell behind: do not try to catch up

    def close(self) -> None:
        """Close the window."""
        self.pg.display.quit()


def run(args: argparse.Namespace) -> int:
    """Validate, open the window, race with the keyboard driver, write what finished."""
    from agents.runs.checks import check_laps_and_seed, check_scenario, refuse_agents
    from agents.runs.output import replay_saver, write_results
    from agents.runs.races import run_races
    from agents.viz.plots import vehicle_colours

    cfg = load_scenario(args.scenario)
    seed = cfg.seed if args.seed is None else args.seed
    check_laps_and_seed(args.laps, seed)
    if not (math.isfinite(args.speed) and 0.1 <= args.speed <= 50.0):
        raise ConfigError("command line", "--speed", f"must be in 0.1..50, got {args.speed}")
    vehicle = pick_vehicle(cfg, args.vehicle)
    cfg = keyboard_scenario(cfg, vehicle)
    refuse_agents(cfg, args.scenario, "`drive` needs a driver for every other vehicle")
    out = Path(args.out) if args.out else Path("runs") / f"drive_{cfg.name}"
    from agents.runs.store import check_out_folder, clear_out

    check_out_folder(out)
    if not has_display():
        raise CoopDriveError(
            "drive needs a display (DISPLAY is not set); run it on a desktop, or set "
            "SDL_VIDEODRIVER=dummy to drive blind"
        )
    probe = check_scenario(cfg)
    clear_out(out, force=getattr(args, "force", False))
    colour_map = vehicle_colours(list(cfg.vehicle_names), {v.name: v.color for v in cfg.vehicles})
    colours = tuple(colour_map[n] for n in cfg.vehicle_names)
    me = cfg.vehicle_names.index(vehicle)
    print(
        f"{cfg.name}: you drive {vehicle!r} ({args.laps} races, seed {seed}); "
        "arrows / WASD, Esc ends",
        file=sys.stderr,
    )
    save = replay_saver(out, cfg, probe, colour_map)
    done: list[RaceResult] = []
    from agents.viz.render import pygame

    try:
        window = _Window(cfg, me, colours, args.rays, cfg.physics.control_dt_s / args.speed,
                         args.laps)  # fmt: skip
    except pygame.error as err:  # SDL could not open a window
        raise CoopDriveError(f"drive could not open a window: {err}") from None

    def finished(result: RaceResult) -> None:
        save(result)
        done.append(result)
        window.race += 1
        if len(done) < args.laps:
            window.hold(HOLD_S / args.speed)  # a look at the result before the next start

    quit_early = False
    try:
        run_races(
            cfg, args.laps, seed, fcd_dir=out / "fcd" if cfg.sumo.fcd_output else None,
            outputs_dir=out / "sumo" if cfg.sumo.outputs else None, on_race=finished,
            record_rays=True, on_step=window.on_step,
        )  # fmt: skip
    except (_QuitRequestedError, KeyboardInterrupt):
        quit_early = True
    finally:
        window.close()
    if quit_early:
        print(f"stopped after {len(done)} of {args.laps} races", file=sys.stderr)
    if not done:
        print("no race was completed; nothing written", file=sys.stderr)
        return 0
    write_results(
        out,
        cfg,
        done,
        scenario_file=str(args.scenario),
        laps=args.laps,
        seed=seed,
        track=probe.track,
        colours=colour_map,
        recorded=True,
        meta_extra={"command": "drive", "keyboard_vehicle": vehicle, "races_done": len(done)},
    )
    return 0
