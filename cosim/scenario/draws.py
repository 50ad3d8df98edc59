"""The [draws] table: a training distribution drawn per world and episode (issue 12).

What each world draws at every episode start from the world batch's seeded RNG: how many
vehicles race, the partners' drivers from a population, the V2V impairments, whether the
vehicles swap lanes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from cosim.scenario.traffic_tables import empty_mapping
from cosim.scenario.validate import spec


@dataclass(frozen=True)
class PartnerDraw:
    """One member of the partner population a seat's driver is drawn from."""

    driver: str = spec(
        doc="a registered driver name; 'seat' = the seat's own driver (the scenario's, or the "
        "policy a caller gave it); 'absent' = the seat stays empty this episode",
        pattern=r"[a-z][a-z0-9_]{0,63}",
    )
    driver_options: dict[str, Any] = spec(
        doc="options for the driver, checked by the driver", default_factory=empty_mapping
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
    partner_seats: tuple[str, ...] = spec(
        (),
        doc="the seats drawn (by `vehicles` and [[draws.partners]]; default: every non-agent "
        "seat); the others always race with their own drivers, e.g. the policy a validation "
        "evaluates (an evaluation has no agent)",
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
    lane_swap_prob: float | None = spec(
        None,
        doc="the chance that a world's episode swaps every vehicle's assigned lane (right <-> "
        "left): its start lane, lane flag and paying gates follow (a policy for both lanes)",
        ge=0,
        le=1,
    )

    def __post_init__(self) -> None:
        for name in ("vehicles", "v2v_loss_prob", "v2v_latency_steps", "v2v_range_m"):
            pair = getattr(self, name)
            if pair is not None and pair[1] < pair[0]:
                raise ValueError(f"{name}: must be [low, high] with high >= low, got {list(pair)}")
