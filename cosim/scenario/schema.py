"""The scenario file format: frozen dataclasses, one per TOML table, units in the docs.

`docs/scenario_format.md` is generated from these definitions
(`python -m cosim.scenario.docs`), so the documentation cannot drift from the code.
"""

from __future__ import annotations

import math
import types
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from cosim.errors import clip
from cosim.scenario.validate import FieldError, spec

NAME_PATTERN = r"[a-z][a-z0-9_]{0,31}"


def _empty() -> types.MappingProxyType:
    return types.MappingProxyType({})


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
        doc="a step is smooth if the road-wheel angle changed less than this",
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
class StartConfig:
    """Where vehicles start: the start line, optionally moved at random from the seed."""

    s_jitter_m: float = spec(0.0, doc="start moved forward by U(0, this)", unit="m", ge=0, le=200)
    lateral_jitter_m: float = spec(0.0, doc="lateral offset U(-this, this)", unit="m", ge=0, le=1)
    yaw_jitter_deg: float = spec(0.0, doc="heading offset U(-this, this)", unit="deg", ge=0, le=15)
    stagger_m: tuple[float, float] = spec(
        (0.0, 0.0),
        doc="per world and episode: the cars of one lane (`stagger_lead`) start U(low, high) "
        "ahead of the other lane's; [0, 0] = abreast",
        unit="m",
        ge=0,
        le=100,
    )
    stagger_lead: Literal["either", "right", "left"] = spec(
        "either", doc="the lane whose cars start ahead: drawn per world and episode, or fixed"
    )
    abreast_prob: float = spec(
        0.0, doc="with stagger_m: the share of starts that stay abreast", ge=0, le=1
    )

    def __post_init__(self) -> None:
        lo, hi = self.stagger_m
        if hi < lo:
            raise ValueError(
                f"stagger_m: must be [low, high] with high >= low, got [{lo:g}, {hi:g}]"
            )

    @property
    def staggered(self) -> bool:
        """True if starts may be staggered (a draw per world and episode)."""
        return self.stagger_m[1] > 0.0 and self.abreast_prob < 1.0


@dataclass(frozen=True)
class ObstaclePlacement:
    """One static obstacle at a fixed place."""

    lane: Literal["right", "left"] = spec(doc="lane it blocks")
    s_m: float = spec(doc="arc length of its centre", unit="m", ge=0)


@dataclass(frozen=True)
class ObstacleConfig:
    """Static boxes blocking a lane (SUMO stopped vehicles), fixed or drawn from the seed."""

    mode: Literal["none", "fixed", "random"] = spec(
        "random", doc="no obstacles, the list, or drawn"
    )
    count: int = spec(2, doc="random mode: number of boxes", ge=0, le=20)
    length_m: float = spec(2.0, doc="box length along the road", unit="m", gt=0.1, le=10)
    width_m: float = spec(2.0, doc="box width", unit="m", gt=0.1, le=3.4)
    s_range_m: tuple[float, float] = spec(
        (460.0, 570.0), doc="random mode: where along the track boxes may be", unit="m", ge=0
    )
    min_gap_m: float = spec(30.0, doc="random mode: least distance between boxes", unit="m", ge=0)
    lanes: Literal["any", "right", "left"] = spec("any", doc="random mode: lanes boxes may block")
    layout_set: Literal["train", "validation", "heldout", "any"] = spec(
        "any",
        doc="random mode: draw from the training layouts, the validation ones (model "
        "selection), the held-out ones (tests), or any; the three sets are disjoint",
    )
    heldout_layouts: int = spec(
        50,
        doc="size of the fixed held-out layout set (never used with layout_set='train')",
        ge=1,
        le=1000,
    )
    placements: tuple[ObstaclePlacement, ...] = spec((), doc="fixed mode: the boxes", max_len=100)
    validation_layouts: int = spec(
        50,
        doc="size of the fixed validation layout set (drawn apart from the held-out one)",
        ge=1,
        le=1000,
    )
    placement: Literal["range", "course"] = spec(
        "range",
        doc="random mode: 'range' = within s_range_m; 'course' = anywhere from the start "
        "area to the finish (straights, curves, between junctions; never inside one)",
    )
    max_count: int | None = spec(
        None, doc="random mode: if set, each layout has count..max_count boxes", ge=0, le=20
    )

    def __post_init__(self) -> None:
        if self.max_count is not None and self.max_count < self.count:
            raise ValueError(f"max_count: must be >= count ({self.count}), got {self.max_count}")
        lo, hi = self.s_range_m
        if hi <= lo:
            raise ValueError(
                f"s_range_m: must be [low, high] with high > low, got [{lo:g}, {hi:g}]"
            )
        if self.mode == "fixed" and not self.placements:
            raise FieldError(
                "placements", "mode = 'fixed' needs at least one [[obstacles.placements]]", "mode"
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
        doc="options for the driver, checked by the driver", default_factory=_empty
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


CAR_FOLLOW_MODELS = ("Krauss", "IDM", "EIDM", "ACC", "CACC", "Wiedemann", "W99", "KraussPS")


@dataclass(frozen=True)
class VehicleTypeConfig:
    """A SUMO vehicle type for background traffic (car-following model and its parameters).

    Defaults are SUMO's passenger car (Krauss: accel 2.6, decel 4.5, sigma 0.5, tau 1).
    """

    id: str = spec(doc="type id used by flows and vehicles", pattern=NAME_PATTERN)
    car_follow_model: Literal[CAR_FOLLOW_MODELS] = spec("Krauss", doc="SUMO car-following model")  # type: ignore[valid-type]
    length_m: float = spec(4.5, doc="length", unit="m", gt=1, le=20)
    width_m: float = spec(1.8, doc="width", unit="m", gt=0.5, le=3.4)
    max_speed_mps: float = spec(13.9, doc="top speed", unit="m/s", gt=0, le=60)
    accel_mps2: float = spec(2.6, doc="maximum acceleration", unit="m/s^2", gt=0, le=10)
    decel_mps2: float = spec(4.5, doc="comfortable deceleration", unit="m/s^2", gt=0, le=10)
    tau_s: float = spec(1.0, doc="desired time headway", unit="s", gt=0, le=5)
    min_gap_m: float = spec(2.5, doc="standstill gap", unit="m", ge=0, le=20)
    sigma: float = spec(0.5, doc="driver imperfection (Krauss), 0..1", ge=0, le=1)
    speed_factor: float = spec(1.0, doc="mean multiplier on the lane speed limit", gt=0, le=3)
    speed_dev: float = spec(0.1, doc="spread of the per-vehicle speed factor", ge=0, le=1)


@dataclass(frozen=True)
class FlowConfig:
    """SUMO-driven cars entering the course at its start, in every world."""

    vtype: str = spec(doc="a [[traffic.vtypes]] id")
    vehicles_per_hour: float = spec(
        doc="mean insertion rate (Poisson, seeded)", unit="1/h", gt=0, le=3600
    )
    depart_lane: Literal["right", "left", "random", "best"] = spec("best", doc="insertion lane")
    depart_speed_mps: float = spec(5.0, doc="speed at insertion", unit="m/s", ge=0, le=60)
    begin_s: float = spec(0.0, doc="first insertion time", unit="s", ge=0)
    end_s: float = spec(
        math.inf, doc="no insertion after this time", unit="s", ge=0, allow_inf=True
    )


@dataclass(frozen=True)
class SumoCarConfig:
    """One SUMO-driven car: a dynamic obstacle (it may stop for a while)."""

    id: str = spec(doc="car id", pattern=NAME_PATTERN)
    vtype: str = spec(doc="a [[traffic.vtypes]] id")
    s_m: float = spec(doc="where it enters, arc length along the course", unit="m", ge=0)
    lane: Literal["right", "left"] = spec(doc="lane it enters")
    depart_s: float = spec(0.0, doc="when it enters", unit="s", ge=0)
    speed_mps: float = spec(0.0, doc="speed at entry", unit="m/s", ge=0, le=60)
    stop_s_m: float | None = spec(None, doc="stops here (arc length) ...", unit="m", ge=0)
    stop_duration_s: float = spec(10.0, doc="... for this long", unit="s", gt=0)


@dataclass(frozen=True)
class TrafficScatterConfig:
    """SUMO cars spread along the course at every episode start, their number drawn per
    world and episode (background traffic from none to dense)."""

    vtype: str = spec(doc="a [[traffic.vtypes]] id")
    count: tuple[int, int] = spec(
        (0, 0), doc="cars per world: drawn from low..high (both included) per episode", ge=0, le=200
    )
    min_gap_m: float = spec(
        15.0, doc="least distance between two cars of one lane", unit="m", ge=8, le=200
    )
    clear_of_start_m: float = spec(
        30.0, doc="no car from the start line to this far ahead of it", unit="m", ge=0, le=500
    )
    speed_mps: float = spec(5.0, doc="speed at entry", unit="m/s", ge=0, le=60)

    def __post_init__(self) -> None:
        lo, hi = self.count
        if hi < lo:
            raise ValueError(f"count: must be [low, high] with high >= low, got [{lo}, {hi}]")


@dataclass(frozen=True)
class TrafficConfig:
    """Background traffic driven by SUMO's own car-following models (ours, not the paper)."""

    vtypes: tuple[VehicleTypeConfig, ...] = spec((), doc="[[traffic.vtypes]]", max_len=64)
    flows: tuple[FlowConfig, ...] = spec((), doc="[[traffic.flows]]", max_len=100)
    cars: tuple[SumoCarConfig, ...] = spec(
        (), doc="[[traffic.cars]] (dynamic obstacles)", max_len=1000
    )
    scatter: TrafficScatterConfig | None = spec(
        None, doc="[traffic.scatter]: cars spread along the course at every episode start"
    )

    def __post_init__(self) -> None:
        ids = [t.id for t in self.vtypes]
        if len(set(ids)) != len(ids):
            raise ValueError(f"vtypes: duplicate type id in {ids}")
        if self.scatter is not None and self.scatter.vtype not in ids:
            known = ", ".join(ids) or "none defined"
            raise ValueError(f"scatter: uses vtype {clip(self.scatter.vtype)}; types: {known}")
        for kind, items in (("flows", self.flows), ("cars", self.cars)):
            for i, item in enumerate(items):
                if item.vtype not in ids:
                    known = ", ".join(ids) or "none defined"
                    raise ValueError(f"{kind}: [{i}] uses vtype {clip(item.vtype)}; types: {known}")
        cars = [c.id for c in self.cars]
        if len(set(cars)) != len(cars):
            raise ValueError(f"cars: duplicate car id in {cars}")
        for i, f in enumerate(self.flows):
            if f.end_s <= f.begin_s:
                raise ValueError(f"flows: [{i}] end_s must be after begin_s")


@dataclass(frozen=True)
class PopulationConfig:
    """Human participants (the paper's survey): each drives `laps_per_participant` races."""

    vehicle: str = spec(doc="the vehicle the participants drive (its driver becomes 'human')")
    pro: int = spec(5, doc="participants with the 'pro' preset (paper: 5)", ge=0, le=1000)
    intermediate: int = spec(4, doc="'intermediate' participants (paper: 4)", ge=0, le=1000)
    beginner: int = spec(2, doc="'beginner' participants (paper: 2)", ge=0, le=1000)
    seed: int = spec(0, doc="participant k's parameters are drawn from (seed, k)", ge=0)
    laps_per_participant: int = spec(
        5, doc="races per participant (paper: 5; --laps overrides)", ge=1, le=10000
    )
    behaviours: tuple[str, ...] = spec(
        (), doc="behaviours layered on every participant, e.g. ['aggressive']", max_len=16
    )

    def __post_init__(self) -> None:
        if self.pro + self.intermediate + self.beginner == 0:
            raise ValueError("pro: the population has no participant")


@dataclass(frozen=True)
class PartnerDraw:
    """One member of the partner population a seat's driver is drawn from."""

    driver: str = spec(
        doc="a registered driver name; 'seat' = the seat's own driver (the scenario's, or the "
        "policy a caller gave it); 'absent' = the seat stays empty this episode",
        pattern=r"[a-z][a-z0-9_]{0,63}",
    )
    driver_options: dict[str, Any] = spec(
        doc="options for the driver, checked by the driver", default_factory=_empty
    )
    weight: float = spec(1.0, doc="relative chance of this member", gt=0, le=1e6)


@dataclass(frozen=True)
class DrawsConfig:
    """A training distribution: what each world draws at every episode start, from the
    world batch's seeded RNG (docs/training.md). Omitted fields draw nothing."""

    vehicles: tuple[int, int] | None = spec(
        None,
        doc="how many of the scenario's vehicles race, drawn from low..high; the agents always "
        "race, the other seats are picked at random and the rest stay empty",
        ge=1,
        le=64,
    )
    partners: tuple[PartnerDraw, ...] = spec(
        (),
        doc="[[draws.partners]]: each racing non-agent seat's driver is drawn from these "
        "(by weight); none = the seats' own drivers",
        max_len=64,
    )
    v2v_loss_prob: tuple[float, float] | None = spec(
        None, doc="the V2V loss probability of a world's links, U(low, high)", ge=0, le=1
    )
    v2v_latency_steps: tuple[int, int] | None = spec(
        None, doc="the V2V latency of a world's links, drawn from low..high", ge=0, le=100
    )
    v2v_range_m: tuple[float, float] | None = spec(
        None, doc="the V2V radio range of a world's links, U(low, high)", unit="m", gt=0, le=1e5
    )

    def __post_init__(self) -> None:
        for name in ("vehicles", "v2v_loss_prob", "v2v_latency_steps", "v2v_range_m"):
            pair = getattr(self, name)
            if pair is not None and pair[1] < pair[0]:
                raise ValueError(f"{name}: must be [low, high] with high >= low, got {list(pair)}")


SumoOutput = Literal["fcd", "tripinfo", "summary", "collisions"]
SUMO_OPTIONS = frozenset(
    {  # options that change what SUMO writes or how its own cars behave, never our control
        "collision.mingap-factor", "collision.check-junctions", "default.speeddev",
        "time-to-impatience", "ignore-junction-blocker", "max-depart-delay",
        "fcd-output.acceleration", "fcd-output.max-leader-distance", "fcd-output.attributes",
        "tripinfo-output.write-unfinished", "device.emissions.probability",
        "summary-output.period",
    }
)  # fmt: skip


@dataclass(frozen=True)
class SumoConfig:
    """SUMO options that a scenario may set."""

    gui: bool = spec(False, doc="watch in sumo-gui through traci (needs a display)")
    gui_delay_ms: float = spec(
        100.0, doc="with gui: sumo-gui's delay per step (100 = real time; --delay)",
        unit="ms", ge=0.0, le=10000.0,
    )  # fmt: skip
    fcd_output: bool = spec(False, doc="write SUMO's --fcd-output of each race (= 'fcd')")
    outputs: tuple[SumoOutput, ...] = spec(
        (), doc="SUMO outputs written per race into OUT/sumo/race_NNNN.<id>.xml: "
        "'fcd', 'tripinfo', 'summary', 'collisions' (docs/sumo_bridge.md)",
    )  # fmt: skip
    options: dict[str, Any] = spec(
        doc="extra SUMO options, e.g. { 'collision.mingap-factor' = 0 }; only those in "
        "cosim.scenario.schema.SUMO_OPTIONS", default_factory=_empty,
    )  # fmt: skip

    def __post_init__(self) -> None:
        for key, value in self.options.items():
            if key not in SUMO_OPTIONS:
                raise ValueError(
                    f"options: SUMO option {key!r} is not allowed; allowed: "
                    f"{', '.join(sorted(SUMO_OPTIONS))}"
                )
            if not isinstance(value, (str, int, float, bool)):
                raise ValueError(f"options: {key!r} must be a string, number or boolean")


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
