"""The scenario tables of who else is on the road and how SUMO runs: ``[traffic]`` (vehicle
types, flows, single cars), ``[population]`` (human participants) and ``[sumo]``.

Part of the scenario file format (`cosim.scenario.schema` composes them into
`ScenarioConfig`); docs/scenario_format.md is generated from both modules.
"""

from __future__ import annotations

import math
import types
from dataclasses import dataclass
from typing import Any, Literal

from cosim.errors import clip
from cosim.scenario.validate import spec

NAME_PATTERN = r"[a-z][a-z0-9_]{0,31}"
"""Vehicle, type and car ids: lowercase, digits, underscores (also `cosim.scenario.schema`)."""


def empty_mapping() -> types.MappingProxyType:
    """A fresh read-only empty mapping (the default of table-valued fields)."""
    return types.MappingProxyType({})


#: car-following models a traffic type can name: SUMO's models that TraCI can give a type
#: (the bridge loads a template vType of each, because TraCI cannot change a type's model).
CAR_FOLLOW_MODELS: tuple[str, ...] = (
    "Krauss", "KraussOrig1", "KraussPS", "KraussX", "SmartSK", "Daniel1", "IDM", "IDMM",
    "EIDM", "PWagner2009", "BKerner", "Wiedemann", "W99", "ACC", "CACC",
)  # fmt: skip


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
        "cosim.scenario.traffic_tables.SUMO_OPTIONS", default_factory=empty_mapping,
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
