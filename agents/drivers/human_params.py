"""Parameters of the scripted human-driver models: presets, behaviours, participants.

A human driver is a `HumanParams` built in four layers (`human_params_from_options`):

1. a skill **preset** (``pro``, ``intermediate``, ``beginner``);
2. a **participant** draw: participant k of population seed p perturbs the preset with
   ``np.random.default_rng([p, k])`` (spreads in `PARTICIPANT_SPREAD`), so participant 7
   is the same driver in every run and every scenario;
3. **behaviours** layered on top (``aggressive``, ``lane_ignoring``, ``defensive``);
4. explicit per-field overrides from the scenario's ``driver_options``.

Every field says its unit and where its preset values come from (docs/human_drivers.md
has the table). "ours" means a value we chose; "tuned" means chosen so that the solo-lap
acceptance of tests/unit/test_human_drivers.py holds.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from agents.drivers.lane_keeping import LaneKeepingParams


@dataclass(frozen=True)
class HumanParams:
    """One human driver's skill and manners; SI units (steer/throttle as command shares).

    Each field's ``#:`` comment gives its unit and the source of its default; the presets
    (``human_presets.toml``), participant draws and behaviours replace fields.
    """

    # --- perception and timing
    #: Perception-reaction time to other road users and boxes [s] (Green 2000: ~0.7 s
    #: expected, ~1.25 s unexpected, ~1.5 s surprise; AASHTO's 2.5 s design value is a
    #: conservative upper bound).
    reaction_s: float = 1.0
    #: Visual-motor delay of the steering / pedal loop [s] (MacAdam 2003, Vehicle System
    #: Dynamics 40: driver lateral-control delays of roughly 0.1-0.3 s).
    control_delay_s: float = 0.2
    #: Share of `control_delay_s` the driver predicts its own motion ahead [-] (an internal
    #: model of the car, as in MacAdam 1981's preview controller with a transport delay;
    #: ours: 1 = a fully anticipating expert, 0 = purely reactive).
    delay_compensation: float = 0.8
    # --- preview
    #: Pure-pursuit preview per m/s of speed [s] (lane_keeping's 0.45 s/(m/s) gives a
    #: 0.7-0.8 s preview at our speeds, Land & Horwood 1995's 0.75-1 s far region; novices
    #: look closer ahead, Mourant & Rockwell 1972).
    lookahead_s: float = 0.45
    #: Pure-pursuit preview at standstill [m] (lane_keeping's value; shorter for novices).
    lookahead_min_m: float = 3.5
    #: Share of pure pursuit's outward drift in bends that the driver anticipates and
    #: steers against by aiming to the inside [-] (drivers look at the tangent point on the
    #: inside of a bend, Land & Lee 1994; the drift model is fitted to lane_keeping, see
    #: `agents.drivers.human.expected_drift_m`; ours: 1 = expert, 0 = none).
    drift_compensation: float = 0.7
    #: How far ahead a box on the road is noticed [m] (ours; Mourant & Rockwell 1972).
    hazard_preview_m: float = 50.0
    # --- speed choice
    #: Scales the whole speed plan [-] (ours, tuned to the paper's lap-time spread).
    speed_factor: float = 1.0
    #: Share of the friction limit mu*g used in curves [-] (lane_keeping: 0.75; ours).
    lateral_accel_fraction: float = 0.75
    #: Share of mu*g used to plan braking [-] (lane_keeping: 0.6; ours).
    brake_accel_fraction: float = 0.6
    #: Start of a lane change around a box, before it [m] (lane_keeping's value).
    swerve_before_m: float = 22.0
    #: Back in the lane this far after a box [m] (ours: lane_keeping's 9 m return is too
    #: abrupt for a delayed driver).
    swerve_after_m: float = 15.0
    #: Speed cap while swerving around a box [m/s] (lane_keeping's value).
    swerve_speed_mps: float = 7.0
    # --- noise (Ornstein-Uhlenbeck / AR(1), stationary std and correlation time)
    #: Std of the steering command noise [share of full lock] (ours, tuned).
    steer_noise: float = 0.02
    #: Correlation time of the steering noise [s] (ours).
    steer_noise_tau_s: float = 0.5
    #: Std of the pedal noise [share of full throttle] (ours).
    throttle_noise: float = 0.05
    #: Correlation time of the pedal noise [s] (ours).
    throttle_noise_tau_s: float = 1.0
    # --- lane discipline
    #: Constant lateral offset from the lane centre, + left [m] (participant draw).
    lane_bias_m: float = 0.0
    #: Std of the slow lateral wander of the aim point [m] (Verster & Roth 2011: SDLP of
    #: sober highway drivers ~0.18-0.2 m; scaled up for novices, ours).
    wander_m: float = 0.2
    #: Correlation time of the wander [s] (ours).
    wander_tau_s: float = 3.0
    # --- traffic: following, yielding, a vehicle beside
    #: Centre-to-centre gap kept to a vehicle ahead [m] (highway-env IDMVehicle
    #: DISTANCE_WANTED: 5 m bumper gap, + our 3.6 m car).
    follow_gap_m: float = 8.6
    #: Speed added per m of extra gap [1/s] (1 / highway-env IDMVehicle TIME_WANTED 1.5 s).
    follow_gain: float = 0.67
    #: Other-lane vehicle this far behind blocks a swerve around a box [m] (lane_keeping).
    yield_behind_m: float = 12.0
    #: ... or this far ahead [m] (lane_keeping).
    yield_ahead_m: float = 10.0
    #: A vehicle in the next lane within this along-track distance is 'beside' [m] (ours:
    #: a car length plus a margin).
    beside_range_m: float = 6.0
    #: Lateral shift away from a vehicle beside [m] (ours).
    keep_away_m: float = 0.2
    #: Speed cap while a vehicle is beside, as a share of its speed [-] (1 = no cap; ours).
    beside_speed_factor: float = 1.0
    #: Lateral shift TOWARD a vehicle beside, pushing it to its border [m] (aggressive).
    push_m: float = 0.0
    #: Move into the other lane in front of a vehicle passed by up to this [m] (0 = never).
    cut_in_ahead_m: float = 0.0
    #: Change lanes to pass a vehicle ahead in the current lane within this [m] (0 = never).
    overtake_gap_m: float = 0.0
    #: Duration of a deliberate (cosine-shaped) lane change [s] (observed lane changes last
    #: ~3-6 s, Toledo & Zohar 2007; 4 s uses ~40 % of the friction limit over a 3.5 m lane).
    lane_change_s: float = 4.0
    #: Speed cap during a deliberate lane change [m/s] (ours: lane_keeping swerves at
    #: 7 m/s; faster lane changes overshoot into the border).
    lane_change_speed_mps: float = 8.0
    #: Racing line: aim this far to the inside of a curve, measured from the road's middle,
    #: across both lanes [m] (lane_ignoring; 0 = follow the lane).
    apex_shift_m: float = 0.0


_REL = "rel"  # value * exp(sd * z)
_ABS = "abs"  # value + sd * z
_WANDER = "wander"  # value + sd * (the preset's wander_m) * z

PARTICIPANT_SPREAD: dict[str, tuple[str, float, float, float]] = {
    # field: (kind, sd, low clip, high clip); all ours. Drawn in this order from one
    # standard normal vector, so adding a field at the end keeps earlier participants' draws
    "reaction_s": (_REL, 0.20, 0.3, 2.5),
    "control_delay_s": (_REL, 0.20, 0.05, 0.5),
    "lookahead_s": (_REL, 0.10, 0.2, 0.8),
    "hazard_preview_m": (_REL, 0.15, 15.0, 100.0),
    "speed_factor": (_ABS, 0.025, 0.6, 1.1),
    "lateral_accel_fraction": (_ABS, 0.03, 0.4, 0.9),
    "steer_noise": (_REL, 0.25, 0.0, 0.3),
    "throttle_noise": (_REL, 0.25, 0.0, 0.5),
    "lane_bias_m": (_WANDER, 0.6, -0.6, 0.6),  # sloppier drivers also sit further off-centre
    "wander_m": (_REL, 0.25, 0.0, 1.2),
}

PRESETS_FILE = Path(__file__).with_name("human_presets.toml")


def _read_presets(path: Path) -> dict[str, HumanParams]:
    """The skill presets of `path` (one table of HumanParams fields each); ValueError
    naming the file and the field for an unknown field or a value that is not a number."""
    known = {f.name for f in fields(HumanParams)}
    presets = {}
    for name, table in tomllib.loads(path.read_text()).items():
        for key, value in table.items():
            if key not in known:
                raise ValueError(f"{path.name}: [{name}].{key}: not a HumanParams field")
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"{path.name}: [{name}].{key}: must be a number, got {value!r}")
        presets[name] = HumanParams(**{k: float(v) for k, v in table.items()})
    return presets


PRESETS: dict[str, HumanParams] = _read_presets(PRESETS_FILE)


# The two manners side by side: field -> (aggressive, defensive); None keeps the driver's
# value. Aggressive cuts in, closes gaps, pushes a neighbour toward its border and does not
# yield; defensive keeps longer gaps, yields and keeps away from a neighbour.
MANNERS: dict[str, tuple[float | None, float | None]] = {
    "follow_gap_m": (5.0, 13.6),  # ours: 1.4 m bumper gap | highway-env DISTANCE_WANTED + 5 m
    "follow_gain": (1.0, 0.4),  # ours: ~1 s time gap | 1 / highway-env LinearVehicle 2.5 s
    "yield_behind_m": (6.0, 18.0),  # ours: half of lane_keeping's, it squeezes in | ours
    "yield_ahead_m": (5.0, 15.0),
    "keep_away_m": (0.0, 0.6),
    "beside_speed_factor": (1.0, 0.9),
    "push_m": (0.9, 0.0),  # ours, tuned: leaves ~1 m between the cars' sides
    "cut_in_ahead_m": (12.0, 0.0),
    "overtake_gap_m": (15.0, 0.0),
    "lane_change_s": (3.0, None),  # ours: ~65 % of the friction limit
    "lane_change_speed_mps": (9.5, None),
}
MANNER_SPEED_SCALE = (1.03, 0.93)  # times the driver's speed_factor (aggressive, defensive)


def _manner(column: int) -> Callable[[HumanParams], HumanParams]:
    """The behaviour of column `column` of MANNERS (0 aggressive, 1 defensive)."""

    values: dict[str, float] = {}
    for name, pair in MANNERS.items():
        value = pair[column]
        if value is not None:
            values[name] = value
    scale = MANNER_SPEED_SCALE[column]

    def apply(p: HumanParams) -> HumanParams:
        return replace(p, speed_factor=p.speed_factor * scale, **values)

    return apply


_aggressive = _manner(0)
_defensive = _manner(1)


def _lane_ignoring(p: HumanParams) -> HumanParams:
    """Takes the shortest line through corners across both lanes."""
    return replace(p, apex_shift_m=2.2)  # ours: 3.5 m half road - 0.8 m half car - 0.5 m


BEHAVIOURS: dict[str, Callable[[HumanParams], HumanParams]] = {
    "aggressive": _aggressive,
    "lane_ignoring": _lane_ignoring,
    "defensive": _defensive,
}

OPTION_KEYS = ("preset", "behaviours", "participant", "population_seed")
PAPER_ORDER = (
    "pro", "intermediate", "beginner", "pro", "pro", "intermediate",
    "pro", "intermediate", "pro", "intermediate", "beginner",
)  # fmt: skip
"""Skill of the paper's participants 1..11 (Table A.3)."""


def preset(name: str) -> HumanParams:
    """The preset called `name`; ValueError listing the known presets otherwise."""
    if not isinstance(name, str) or name not in PRESETS:
        raise ValueError(f"unknown human preset {name!r}; known: {', '.join(PRESETS)}")
    return PRESETS[name]


def with_behaviours(p: HumanParams, behaviours: tuple[str, ...] | list[str]) -> HumanParams:
    """`p` with the named behaviours applied in order; ValueError for unknown names."""
    for b in behaviours:
        if not isinstance(b, str) or b not in BEHAVIOURS:
            raise ValueError(f"unknown human behaviour {b!r}; known: {', '.join(BEHAVIOURS)}")
    if "aggressive" in behaviours and "defensive" in behaviours:
        raise ValueError("human behaviours 'aggressive' and 'defensive' exclude each other")
    if len(set(behaviours)) != len(behaviours):
        raise ValueError(f"human behaviours repeat a name: {list(behaviours)}")
    for b in behaviours:
        p = BEHAVIOURS[b](p)
    return p


def participant_params(
    base: HumanParams, participant: int, population_seed: int = 0
) -> HumanParams:
    """`base` perturbed for participant `participant` (>= 1) of population `population_seed`."""
    _check_int("participant", participant, 1)
    _check_int("population_seed", population_seed, 0)
    z = np.random.default_rng([population_seed, participant]).standard_normal(
        len(PARTICIPANT_SPREAD)
    )
    values = {}
    for zi, (name, (kind, sd, lo, hi)) in zip(z, PARTICIPANT_SPREAD.items(), strict=True):
        v = getattr(base, name)
        if kind == _REL:
            v = v * math.exp(sd * zi)
        else:
            v = v + sd * zi * (base.wander_m if kind == _WANDER else 1.0)
        values[name] = float(min(max(v, lo), hi))
    return replace(base, **values)


def population(counts: Mapping[str, int] | None = None) -> list[tuple[int, str]]:
    """(participant index from 1, preset) of a survey population; the paper's by default.

    The default counts (5 pro, 4 intermediate, 2 beginner) give the paper's order of
    Table A.3; other counts interleave the presets round-robin (pro, intermediate,
    beginner, then the others in the order given) until each count is used up.
    """
    if counts is None:
        counts = {"pro": 5, "intermediate": 4, "beginner": 2}
    for name, n in counts.items():
        preset(name)
        if isinstance(n, bool) or not isinstance(n, int) or n < 0:
            raise ValueError(f"population count of {name!r} must be an int >= 0, got {n!r}")
    if dict(counts) == {"pro": 5, "intermediate": 4, "beginner": 2}:
        return [(i + 1, s) for i, s in enumerate(PAPER_ORDER)]
    order = [s for s in PRESETS if s in counts] + [s for s in counts if s not in PRESETS]
    left = {s: counts[s] for s in order}
    out: list[tuple[int, str]] = []
    while any(left.values()):
        for s in order:
            if left[s]:
                out.append((len(out) + 1, s))
                left[s] -= 1
    return out


def lane_keeping_params(p: HumanParams) -> LaneKeepingParams:
    """The lane-keeping driver's tuning that this human's speed plan and pursuit use."""
    names = {f.name for f in fields(LaneKeepingParams)}
    return LaneKeepingParams(**{k: v for k, v in asdict(p).items() if k in names})


def human_params_from_options(options: Mapping[str, Any]) -> tuple[HumanParams, tuple[str, ...]]:
    """(parameters, behaviours) from a scenario's ``driver_options``; ValueError if bad.

    Keys: ``preset`` (str, default "intermediate"), ``behaviours`` (list of str),
    ``participant`` (int >= 1; absent = the preset itself), ``population_seed``
    (int >= 0, default 0), and any `HumanParams` field as a number overriding the result.
    """
    known_fields = {f.name for f in fields(HumanParams)}
    unknown = sorted(set(options) - known_fields - set(OPTION_KEYS))
    if unknown:
        raise ValueError(
            f"unknown human option(s) {unknown}; known: {list(OPTION_KEYS)} "
            f"and the HumanParams fields {sorted(known_fields)}"
        )
    name = options.get("preset", "intermediate")
    if not isinstance(name, str):
        raise ValueError(f"human option 'preset' must be a string, got {name!r}")
    p = preset(name)
    behaviours = options.get("behaviours", [])
    if not isinstance(behaviours, (list, tuple)) or not all(isinstance(b, str) for b in behaviours):
        raise ValueError(f"human option 'behaviours' must be a list of strings, got {behaviours!r}")
    seed = options.get("population_seed", 0)
    _check_int("population_seed", seed, 0)
    if "participant" in options:
        p = participant_params(p, options["participant"], seed)
    p = with_behaviours(p, tuple(behaviours))
    overrides = {}
    for k in sorted(known_fields & set(options)):
        v = options[k]
        ok = not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
        if not ok or (v < 0 and k != "lane_bias_m"):
            kind = "a finite number" if k == "lane_bias_m" else "a non-negative number"
            raise ValueError(f"human option {k!r} must be {kind}, got {v!r}")
        overrides[k] = float(v)
    return replace(p, **overrides), tuple(behaviours)


def _check_int(name: str, value: Any, low: int) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"human option {name!r} must be an int >= {low}, got {value!r}")
