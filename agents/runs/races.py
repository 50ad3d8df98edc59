"""Races of a scenario: every vehicle driven by its named driver, one race per lap.

A race starts all vehicles at the start line (moved as the scenario's [start] says) and
ends when every vehicle has finished or the time limit is reached. A crash sends a
vehicle back to the start line and marks its lap as crashed (``end_on_crash = false``).
The winner is the first vehicle over the finish line; a race with any crash is an
accident. Race i uses a seed drawn from the run's seed, so a run is reproducible.

With a ``[population]`` table, each participant (a human-driver preset with its own
parameters) drives `laps_per_participant` races in the population's vehicle.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType

import numpy as np

from cosim.scenario.schema import ScenarioConfig
from cosim.sumo.outputs import output_args
from cosim.vehicle import dynamics
from cosim.world.batch import WorldBatch
from cosim.world.draws import WorldDraw
from cosim.world.status import FINISHED, STATUS_NAMES


@dataclass(frozen=True)
class LapRecord:
    """One vehicle in one race."""

    race: int
    seed: int
    vehicle: str
    kind: str
    lane: str
    driver: str
    finished: bool
    lap_time_s: float | None  # start to finish [s], crashes and restarts included
    crashes: int
    crash_border: int
    crash_obstacle: int
    crash_vehicle: int
    winner: bool
    reward: float
    status: str
    participant: int = 0  # 1.. for a population's participant, else 0
    skill: str = ""  # the participant's preset
    drawn_driver: str = ""  # [draws]: who drove this seat this race ("" = the seat's own driver)


@dataclass
class RaceResult:
    """A race: per-vehicle records, the trajectories and the obstacle layout."""

    race: int
    seed: int
    records: list[LapRecord]
    winner: str | None
    accident: bool
    duration_s: float
    obstacles: np.ndarray  # (M, 5) x, y, yaw, length, width
    trajectories: dict[str, np.ndarray] = field(default_factory=dict)  # name -> (T, 6)
    # trajectory columns: time [s], x, y [m], yaw [rad], speed [m/s], status code
    sumo_cars: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))
    # SUMO car rows: step, x, y [m], yaw [rad], length, width [m], speed [m/s]
    rays: np.ndarray | None = None  # (T, V, R) ray distances [m], when recorded
    participant: int = 0
    skill: str = ""


def race_seeds(seed: int, laps: int) -> list[int]:
    """The per-race seeds of a run (fixed by the run's seed)."""
    rng = np.random.default_rng(seed)
    return [int(s) for s in rng.integers(0, 2**31 - 1, size=laps)]


class _Recorder:
    """Collects poses, SUMO's cars and (optionally) rays at every step of a race."""

    def __init__(self, world: WorldBatch, rays: bool):
        self.world = world
        self.poses: list[np.ndarray] = []
        self.cars: list[np.ndarray] = []
        self.rays: list[np.ndarray] | None = [] if rays else None

    def snap(self) -> None:
        w = self.world.snapshot()
        n = w.n_vehicles
        st = w.state[:n]
        speed = np.hypot(st[:, dynamics.VX], st[:, dynamics.VY])
        t = np.full(n, w.time_s(0))
        self.poses.append(
            np.column_stack(
                [
                    t,
                    st[:, dynamics.X],
                    st[:, dynamics.Y],
                    st[:, dynamics.YAW],
                    speed,
                    w.status[:n],
                ]
            )
        )
        c = w.sumo_cars
        if len(c.ids):
            step = np.full(len(c.ids), len(self.poses) - 1, dtype=np.float64)
            self.cars.append(
                np.column_stack([step, c.x, c.y, c.yaw, c.length_m, c.width_m, c.speed_mps])
            )
        if self.rays is not None:
            self.rays.append(w.rays_m[:n].astype(np.float32))

    def trajectories(self) -> dict[str, np.ndarray]:
        arr = np.stack(self.poses, axis=1)  # (V, T, 6)
        return {name: arr[v] for v, name in enumerate(self.world.snapshot().names)}


def run_race(
    world: WorldBatch,
    race: int,
    seed: int,
    record: bool = True,
    record_rays: bool = False,
    on_step: Callable[[WorldBatch], None] | None = None,
) -> RaceResult:
    """Drive one race in a single-world batch whose vehicles all have drivers.

    `on_step(world)` is called after every step (a live view, real-time pacing); an
    exception it raises ends the race and propagates."""
    cfg = world.cfg
    world.reset(seed)
    rec = _Recorder(world, record_rays) if record else None
    if rec is not None:
        rec.snap()
    while True:
        res = world.step()
        if rec is not None:
            rec.snap()
        if on_step is not None:
            on_step(world)
        if res.over[0]:
            break
    snap = world.snapshot()
    n = snap.n_vehicles
    finish = snap.finish_step[:n]
    finished = snap.status[:n] == FINISHED
    winner = None
    if finished.any():
        first = int(np.min(finish[finished]))
        leaders = [v for v in range(n) if finished[v] and finish[v] == first]
        winner = snap.names[leaders[0]] if len(leaders) == 1 else "tie"
    draw = world.episodes.draws[0]
    records = []
    for v, vc in enumerate(cfg.vehicles):
        c = snap.crashes[v]
        records.append(
            LapRecord(
                race=race,
                seed=seed,
                vehicle=vc.name,
                kind=vc.kind,
                lane=("right", "left")[int(snap.lane[v])],
                driver=vc.driver,
                finished=bool(finished[v]),
                lap_time_s=round(float(finish[v]) * snap.dt_s, 3) if finished[v] else None,
                crashes=int(c.sum()),
                crash_border=int(c[1]),
                crash_obstacle=int(c[2]),
                crash_vehicle=int(c[3]),
                winner=winner == vc.name,
                reward=round(float(snap.term_sums[v].sum()), 4),
                status=STATUS_NAMES[int(snap.status[v])],
                drawn_driver=drawn_label(draw, v),
            )
        )
    return RaceResult(
        race=race,
        seed=seed,
        records=records,
        winner=winner,
        accident=bool(snap.crashes[:n].sum() > 0),
        duration_s=snap.time_s(0),
        obstacles=snap.obstacle_boxes[0].copy(),
        trajectories=rec.trajectories() if rec is not None else {},
        sumo_cars=np.concatenate(rec.cars) if rec is not None and rec.cars else np.zeros((0, 7)),
        rays=np.stack(rec.rays) if rec is not None and rec.rays is not None else None,
    )


def drawn_label(draw: WorldDraw | None, v: int) -> str:
    """Who `[draws]` put in seat `v` this race: "absent", the drawn driver with its
    options ("policy model=dist_stage3", "human preset=pro"), or "" for the seat's own."""
    if draw is None:
        return ""
    if not draw.present[v]:
        return "absent"
    pick = draw.partners[v]
    if pick is None:
        return ""
    opts = sorted(pick.driver_options.items())
    options = " ".join(f"{k}={_option_text(k, val)}" for k, val in opts)
    return f"{pick.driver} {options}".strip()


def _option_text(key: str, value: object) -> str:
    """A driver option as a label shows it: a list comma-joined, a path by its file name."""
    if isinstance(value, (list, tuple)):
        return ",".join(str(v) for v in value)
    return Path(str(value)).name if key.endswith("_path") else str(value)


def participants(cfg: ScenarioConfig) -> list[tuple[int, str]]:
    """(participant number, preset) of the scenario's population, in the paper's order."""
    from agents.drivers.human_params import population

    pop = cfg.population
    if pop is None:
        return []
    return population({"pro": pop.pro, "intermediate": pop.intermediate, "beginner": pop.beginner})


def with_participant(cfg: ScenarioConfig, number: int, preset: str) -> ScenarioConfig:
    """`cfg` with the population's vehicle driven by participant `number`."""
    pop = cfg.population
    if pop is None:
        raise ValueError("the scenario has no [population]")
    options = {
        "preset": preset,
        "participant": number,
        "population_seed": pop.seed,
        "behaviours": list(pop.behaviours),
    }
    vehicles = tuple(
        replace(v, driver="human", driver_options=MappingProxyType(options))
        if v.name == pop.vehicle
        else v
        for v in cfg.vehicles
    )
    return replace(cfg, vehicles=vehicles)


def on_drawn_course(world: WorldBatch, cfg: ScenarioConfig, seed: int, gui: bool) -> WorldBatch:
    """With ``[track] generator`` ``draw = "episode"``: the world on race `seed`'s course."""
    from cosim.scene.courses import episode_course_seed, is_distribution, with_course

    g = cfg.track.generator
    if not is_distribution(cfg) or g is None or g.draw != "episode":
        return world
    drawn = with_course(cfg, episode_course_seed(cfg, np.random.default_rng(seed)))
    if drawn.track.net == world.cfg.track.net:
        return world
    world.close()
    return WorldBatch(drawn, 1, agents=(), gui=gui)


def run_races(
    cfg: ScenarioConfig,
    laps: int,
    seed: int,
    *,
    gui: bool = False,
    fcd_dir: Path | None = None,
    outputs_dir: Path | None = None,
    on_race: Callable[[RaceResult], None] | None = None,
    record: bool = True,
    record_rays: bool = False,
    on_step: Callable[[WorldBatch], None] | None = None,
    skip: frozenset[int] | set[int] = frozenset(),
    keep: bool = True,
) -> list[RaceResult]:
    """Run the races of `cfg` in this process (one SUMO at a time), in order.

    Without a population: `laps` races. With one: `laps` races per participant, race
    numbers running on across participants. `fcd_dir` gets SUMO's --fcd-output per race,
    `outputs_dir` the scenario's ``[sumo] outputs`` (`cosim.sumo.outputs`).
    `on_step(world)` is called after every step of every race (see `run_race`). Races
    numbered in `skip` (0-based) are not run (already done: every race restarts SUMO
    from its own seed, so the others come out the same). `keep = False`: the results
    are only handed to `on_race`, not kept in memory (the returned list is empty).
    """
    groups: list[tuple[ScenarioConfig, int, str]] = [(cfg, 0, "")]
    if cfg.population is not None:
        groups = [(with_participant(cfg, n, p), n, p) for n, p in participants(cfg)]
    seeds = race_seeds(seed, laps * len(groups))
    results: list[RaceResult] = []
    for g, (gcfg, number, skill) in enumerate(groups):
        todo = [k for k in range(laps) if g * laps + k not in skip]
        if not todo:
            continue
        world = WorldBatch(gcfg, 1, agents=(), gui=gui)
        try:
            for k in todo:
                i = g * laps + k
                world = on_drawn_course(world, gcfg, seeds[i], gui)
                if fcd_dir is not None:
                    fcd_dir.mkdir(parents=True, exist_ok=True)
                    world.sumo.fcd_output = fcd_dir / f"race_{i + 1:04d}.fcd.xml"
                if outputs_dir is not None and gcfg.sumo.outputs:
                    outputs_dir.mkdir(parents=True, exist_ok=True)
                    extra = output_args(gcfg.sumo, outputs_dir, i + 1)
                    world.sumo.extra_args = (*world.sumo.base_args, *extra)
                res = run_race(
                    world, i, seeds[i], record=record, record_rays=record_rays, on_step=on_step
                )
                if number:
                    res.participant, res.skill = number, skill
                    res.records = [
                        replace(r, participant=number, skill=skill)
                        if r.vehicle == cfg.population.vehicle  # type: ignore[union-attr]
                        else r
                        for r in res.records
                    ]
                if keep:
                    results.append(res)
                if on_race is not None:
                    on_race(res)
        finally:
            world.close()
    return results
