"""The scenario file format: frozen dataclasses, one per TOML table, units in the docs.

`docs/scenario_format.md` is generated from these definitions
(`python -m cosim.scenario.docs`), so the documentation cannot drift from the code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from cosim.scenario.draws import DrawsConfig
from cosim.scenario.placement_tables import ObstacleConfig, StartConfig
from cosim.scenario.traffic_tables import (
    NAME_PATTERN,
    PopulationConfig,
    SumoConfig,
    TrafficConfig,
    empty_mapping,
)
from cosim.scenario.validate import spec


@dataclass(frozen=True)
class CourseGeneratorConfig:
    """A generated course (`coopdrive net generate`), or a seeded draw from a set of them.

    Give exactly one of `seed`, `seeds` or `zoo`; courses are built once into the cache.
    """

    seed: int | None = spec(None, doc="one course: the generator seed", ge=0, lt=2**31)
    seeds: tuple[int, ...] = spec(
        (), doc="draw the course from these seeds", ge=0, lt=2**31, max_len=100000
    )
    zoo: Literal["none", "train", "validation", "test"] = spec(
        "none",
        doc="draw from the track zoo's set (with the set's own parameters): 'train' to "
        "train, 'validation' to select weights, 'test' to evaluate",
    )
    draw: Literal["world", "episode"] = spec(
        "world",
        doc="with seeds or zoo: 'world' = one course per env, picked by its index and the "
        "scenario seed; 'episode' = a new course at every full reset (docs/tracks.md)",
    )
    courses_at_once: int = spec(
        1,
        doc="with seeds or zoo: a BatchedVecEnv splits its worlds into this many processes "
        "(one SUMO each), each on its own course; 1 = every world on one course",
        ge=1,
        le=64,
    )
    redraw_every_episodes: int = spec(
        0,
        doc="with courses_at_once > 1 and draw = 'episode': a group of worlds moves to a new "
        "course after this many of its episodes end (its running episodes are cut as by a "
        "time limit); 0 = only at full resets",
        ge=0,
        le=100000,
    )
    min_length_m: float = spec(400.0, doc="shortest course", unit="m", ge=400, le=1200)
    max_length_m: float = spec(1200.0, doc="longest course", unit="m", ge=400, le=1200)
    min_radius_m: float = spec(15.0, doc="tightest arc at a lane centre", unit="m", ge=15)
    max_radius_m: float = spec(80.0, doc="widest arc at a lane centre", unit="m", le=500)
    features: tuple[str, ...] = spec(
        ("straight", "arc", "hairpin", "chicane", "sbend", "polyline"),
        doc="pieces drawn: straight, arc, hairpin, chicane, sbend, polyline",
        min_len=1,
    )

    def __post_init__(self) -> None:
        given = [self.seed is not None, bool(self.seeds), self.zoo != "none"]
        if sum(given) != 1:
            raise ValueError("seed: give exactly one of seed, seeds or zoo")
        if self.min_length_m >= self.max_length_m:
            raise ValueError("max_length_m: must be greater than min_length_m")
        if self.min_radius_m >= self.max_radius_m:
            raise ValueError("max_radius_m: must be greater than min_radius_m")


@dataclass(frozen=True)
class TrackConfig:
    """The road: a SUMO network and the route of edges the AVs drive (or a generator)."""

    net: Path | None = spec(
        None, doc="SUMO .net.xml file, relative to the scenario file (omit with generator)"
    )
    route: tuple[str, ...] = spec(
        (), doc="edge ids of the course, in driving order (omit with generator)", min_len=1
    )
    generator: CourseGeneratorConfig | None = spec(
        None, doc="a generated course instead of net + route, e.g. {seed = 7} or {zoo = 'train'}"
    )
    start_s_m: float = spec(5.0, doc="start line, arc length from the route start", unit="m", ge=0)
    finish_from_end_m: float = spec(
        10.0, doc="finish line, distance before the route end", unit="m", ge=0
    )
    gate_spacing_m: float = spec(
        5.0, doc="checkpoint gate spacing along each lane", unit="m", ge=0.5, le=100
    )

    def __post_init__(self) -> None:
        if self.generator is None:
            for key, given in (("net", self.net is not None), ("route", bool(self.route))):
                if not given:
                    raise ValueError(f"{key}: is required but missing (or give a generator)")


@dataclass(frozen=True)
class PhysicsConfig:
    """Control step, physics sub-steps and the SkyCar numbers that scenarios may change."""

    control_dt_s: float = spec(0.1, doc="control (and SUMO) step", unit="s", ge=0.01, le=0.5)
    substeps: int = spec(5, doc="physics steps per control step", ge=1, le=50)
    friction_peak: float = spec(
        0.3, doc="tyre-road friction at the extremum slip (paper: 0.3)", gt=0, le=1.5
    )
    friction_slide: float = spec(
        0.25, doc="tyre-road friction when sliding (paper: 0.25)", gt=0, le=1.5
    )
    top_speed_kmh: float = spec(
        40.0, doc="governed top speed (paper: 40)", unit="km/h", gt=0, le=200
    )
    max_steer_deg: float = spec(
        25.0, doc="road-wheel steering lock (paper: 25)", unit="deg", gt=0, le=45
    )

    def __post_init__(self) -> None:
        if self.friction_slide > self.friction_peak:
            raise ValueError(
                f"friction_slide: must not exceed friction_peak ({self.friction_peak:g}), "
                f"got {self.friction_slide:g}"
            )


@dataclass(frozen=True)
class SensorConfig:
    """Raycast distance sensors of every vehicle."""

    ray_angles_deg: tuple[float, ...] | None = spec(
        None,
        doc="ray directions relative to the heading, + = left; omitted = the default 16-ray layout",
        unit="deg",
        ge=-180,
        le=180,
        min_len=1,
        max_len=64,
    )
    range_m: float = spec(50.0, doc="ray range (paper: 50)", unit="m", gt=0, le=500)


@dataclass(frozen=True)
class V2VConfig:
    """Who receives whose rays, speed and position, and how good the radio is."""

    topology: Literal["none", "unidirectional", "bidirectional", "all", "custom"] = spec(
        "none",
        doc="none; unidirectional (sender -> receiver); bidirectional (the two vehicles); "
        "all (every vehicle with every other); custom (the links below)",
    )
    sender: str | None = spec(None, doc="unidirectional: the vehicle that sends")
    receiver: str | None = spec(None, doc="unidirectional: the vehicle that receives")
    links: tuple[tuple[str, str], ...] = spec((), doc="custom: directed links [sender, receiver]")
    latency_steps: int = spec(0, doc="delivery delay in control steps", ge=0, le=100)
    loss_prob: float = spec(0.0, doc="probability that a message is lost", ge=0, le=1)
    range_m: float = spec(
        math.inf,
        doc="radio range (inf = unlimited); messages beyond it are lost",
        unit="m",
        gt=0,
        allow_inf=True,
    )
    partner_slots: int = spec(
        1, doc="partner blocks in the observation (1 gives the paper's 37 numbers)", ge=0, le=8
    )


LANE_INDEX = {"right": 0, "left": 1}  # the one lane map: lane index = lane flag
WEIGHT_LIMIT = 1e4  # |reward weight|: far above the paper's (100), finite over any run


def _weight(default: float, doc: str, unit: str = "", **bounds: float) -> Any:
    """A reward weight: finite and at most WEIGHT_LIMIT in size (unless `bounds` say)."""
    limits = {"ge": -WEIGHT_LIMIT, "le": WEIGHT_LIMIT} | bounds
    return spec(default, doc=doc, unit=unit, **limits)


@dataclass(frozen=True)
class RewardConfig:
    """Weights of the named reward terms (the paper's Table 1); see docs/choices.md."""

    time_per_s: float = _weight(
        -1.0, "lap time term per second of driving (sums to -lap time)", unit="1/s"
    )
    checkpoint_own: float = _weight(1.0, "per gate of the assigned lane passed")
    checkpoint_other: float = _weight(-2.0, "per gate of the other lane passed")
    finish: float = _weight(100.0, "crossing the finish line")
    hit_obstacle: float = _weight(-5.0, "touching a static obstacle (a crash)")
    hit_border: float = _weight(-10.0, "touching a road border (a crash)")
    hit_vehicle: float = _weight(-20.0, "touching another vehicle (worse than the border)")
    smooth: float = _weight(0.1, "per step of smooth driving while moving")
    smooth_max_steer_change_deg: float = spec(
        1.0,
        doc="a step is smooth if the road-wheel angle changed less than this since the "
        "step before (the car's wheel, not the raw action: docs/choices.md)",
        unit="deg",
        gt=0,
        le=45,
    )
    smooth_min_speed_mps: float = spec(
        1.0,
        doc="no smooth bonus below this speed (standing still earns nothing)",
        unit="m/s",
        ge=0,
        le=100,
    )
    caring: float = _weight(0.0, "when a V2V partner reaches the finish (paper: 100 with caring)")
    progress_per_m: float = _weight(
        0.0, "optional dense progress shaping along the track", unit="1/m"
    )
    box_in_path_per_s: float = _weight(
        0.0,
        "optional dense shaping: per second with a box ahead in the car's path, times how "
        "centred on it and how close it is (0 to 1; a partial dodge pays in part)",
        unit="1/s",
    )
    box_in_path_potential: float = _weight(
        0.0,
        "optional potential-based form of box_in_path: times the change of that exposure "
        "from one step to the next (a dodge pays at once; its episode sum is fixed by the "
        "first and last exposure)",
    )
    box_in_path_horizon_m: float = spec(
        30.0, doc="box_in_path: how far ahead a box counts", unit="m", gt=0, le=200
    )
    box_in_path_zero_at_end: bool = spec(
        False,
        doc="box_in_path_potential: the potential is 0 when the car's run ends (a crash or "
        "the finish; Ng et al.'s terminal condition), so a crash with a box ahead costs only "
        "the crash; false: the last exposure stays charged (a box crash costs more than a "
        "border crash)",
    )


@dataclass(frozen=True)
class EpisodeConfig:
    """How long a race lasts and what a crash does."""

    time_limit_s: float = spec(180.0, doc="race / episode time limit", unit="s", gt=0, le=3600)
    end_on_crash: bool = spec(
        False,
        doc="true: a crash ends that vehicle's episode (training); "
        "false: it goes back to the start line",
    )


@dataclass(frozen=True)
class VehicleConfig:
    """One controlled vehicle (AV or human-driven) and who drives it."""

    name: str = spec(doc="unique id (plots, tables, V2V links)", pattern=NAME_PATTERN)
    lane: Literal["right", "left"] = spec(doc="assigned lane (lane flag 0 = right, 1 = left)")
    kind: Literal["av", "human"] = spec("av", doc="autonomous or human-driven (tables, colours)")
    driver: str = spec(
        "lane_keeping",
        doc="registered driver name (`coopdrive drivers` lists them); 'agent' = the learner",
        pattern=r"[a-z][a-z0-9_]{0,63}",
    )
    driver_options: dict[str, Any] = spec(
        doc="options for the driver, checked by the driver", default_factory=empty_mapping
    )
    color: str | None = spec(
        None,
        doc="plot colour: #rrggbb or a CSS colour name (default: blue, red, then a palette)",
        pattern=r"#[0-9a-fA-F]{6}|[a-z]{3,20}",
    )
    start_offset_m: float = spec(
        0.0, doc="start this far ahead of the start line (+) or behind it (-)", unit="m"
    )

    def __post_init__(self) -> None:
        _check_colour(self.color)


def _check_colour(name: str | None) -> None:
    """ValueError unless `name` is #rrggbb or a CSS4 colour name."""
    if name is None or name.startswith("#"):
        return
    from matplotlib.colors import CSS4_COLORS

    if name not in CSS4_COLORS:
        raise ValueError(f"color: {name!r} is not a CSS colour name (e.g. 'tomato') or #rrggbb")


@dataclass(frozen=True)
class ScenarioConfig:
    """A whole experiment: track, physics, sensors, V2V, rewards, vehicles, obstacles."""

    name: str = spec(doc="scenario name", pattern=r"[A-Za-z0-9_.\-]{1,64}")
    track: TrackConfig = spec(doc="[track] table")
    vehicles: tuple[VehicleConfig, ...] = spec(doc="[[vehicles]] tables", min_len=1, max_len=64)
    description: str = spec(
        "", doc="one line shown by the CLI (at most 200 characters)", pattern=r"[^\n\r]{0,200}"
    )
    seed: int = spec(0, doc="base seed of the runs (the CLI's --seed overrides)", ge=0, lt=2**31)
    laps: int = spec(10, doc="races per run (the CLI's --laps overrides)", ge=1, le=100000)
    physics: PhysicsConfig = spec(doc="[physics] table", default_factory=PhysicsConfig)
    sensors: SensorConfig = spec(doc="[sensors] table", default_factory=SensorConfig)
    v2v: V2VConfig = spec(doc="[v2v] table", default_factory=V2VConfig)
    rewards: RewardConfig = spec(doc="[rewards] table", default_factory=RewardConfig)
    episode: EpisodeConfig = spec(doc="[episode] table", default_factory=EpisodeConfig)
    start: StartConfig = spec(doc="[start] table", default_factory=StartConfig)
    obstacles: ObstacleConfig = spec(doc="[obstacles] table", default_factory=ObstacleConfig)
    sumo: SumoConfig = spec(doc="[sumo] table", default_factory=SumoConfig)
    traffic: TrafficConfig = spec(doc="[traffic] table", default_factory=TrafficConfig)
    population: PopulationConfig | None = spec(None, doc="[population] table (human participants)")
    draws: DrawsConfig | None = spec(
        None, doc="[draws] table: per world and episode draws (a training distribution)"
    )
    file: Path | None = field(default=None, metadata={"internal": True})

    def vehicle(self, name: str) -> VehicleConfig:
        """The vehicle called `name` (KeyError if none)."""
        for v in self.vehicles:
            if v.name == name:
                return v
        raise KeyError(name)

    @property
    def vehicle_names(self) -> tuple[str, ...]:
        """Names in file order; index = the vehicle's slot in a world."""
        return tuple(v.name for v in self.vehicles)
