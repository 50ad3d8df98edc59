"""The scenario tables of where things stand on the track: ``[start]`` (start poses and
their random jitter, staggered starts) and ``[obstacles]`` (static boxes, fixed or drawn).

Part of the scenario file format (`cosim.scenario.schema` composes them into
`ScenarioConfig`); docs/scenario_format.md is generated from these modules.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from cosim.scenario.validate import FieldError, spec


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
