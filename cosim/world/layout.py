"""Obstacle layouts and start positions drawn from a seed: test, validation, training sets.

A layout is the list of boxes (lane, arc length of the centre). Positions are drawn on
a 1 m grid so that layouts can be compared exactly. Three disjoint sets, by construction:

- held-out (test): a fixed list drawn from `HELDOUT_SEED`, used by the paper's test
  scenarios;
- validation: a fixed list drawn from its own seed stream, `VALIDATION_SEED`, skipping
  every held-out layout; model selection during training races on these;
- training: drawn from the episode's seed, drawn again whenever it lands on a held-out
  or a validation layout, so training never sees either.

With ``placement = "course"`` the positions come from `Slots` (the course between the
start area and the finish, less the junctions of each lane; see `cosim.world.obstacle_slots`),
so every drawn box can be put on a SUMO edge.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from cosim.errors import ConfigError
from cosim.scenario.placement_tables import ObstacleConfig, StartConfig
from cosim.scenario.schema import LANE_INDEX

HELDOUT_SEED = 20_240_613  # fixed: the held-out layouts are the same for every user
VALIDATION_SEED = 20_251_217  # fixed, a separate stream: the validation layouts
_GRID_M = 1.0  # [m] obstacle positions are multiples of this
_MAX_TRIES = 2000
_HELDOUT_BUDGET = 20_000  # draws in all for a held-out set (a second at most)


@dataclass(frozen=True)
class ObstacleBox:
    """A static box centred on a lane centre line."""

    lane: int  # lane index, 0 = right
    s_m: float  # arc length of the box centre [m]
    length_m: float
    width_m: float


Layout = tuple[ObstacleBox, ...]


@dataclass(frozen=True)
class Slots:
    """Where boxes may go on a course: s in [lo_m, hi_m] minus each lane's blocked spans."""

    lo_m: float
    hi_m: float
    blocked_m: tuple[tuple[tuple[float, float], ...], ...]  # per lane: (start, end) spans [m]

    def lane_slots(self, lane: int) -> np.ndarray:
        """The 1 m grid positions open on `lane`."""
        grid = _grid_m(self.lo_m, self.hi_m)
        ok = np.ones(len(grid), dtype=bool)
        for a, b in self.blocked_m[lane]:
            ok &= ~((grid >= a) & (grid <= b))
        return grid[ok]


def layout_key(layout: Layout) -> tuple[tuple[int, int], ...]:
    """A layout as comparable data: sorted (lane, grid position) of its boxes."""
    return _key(layout)


def _key(layout: Layout) -> tuple[tuple[int, int], ...]:
    return tuple(sorted((b.lane, round(b.s_m / _GRID_M)) for b in layout))


def _lanes(cfg: ObstacleConfig) -> tuple[int, ...]:
    """The lane indices boxes may be drawn on."""
    return (0, 1) if cfg.lanes == "any" else (LANE_INDEX[cfg.lanes],)


def _grid_m(lo_m: float, hi_m: float) -> np.ndarray:
    """The 1 m grid positions in [lo_m, hi_m] that boxes are drawn from."""
    return np.arange(np.ceil(lo_m / _GRID_M), np.floor(hi_m / _GRID_M) + 1) * _GRID_M


def _boxes(cfg: ObstacleConfig, lanes: np.ndarray, s_m: np.ndarray) -> Layout:
    """Boxes of `cfg`'s size on these lanes and arc lengths."""
    return tuple(
        ObstacleBox(int(ln), float(si), cfg.length_m, cfg.width_m)
        for ln, si in zip(lanes, s_m, strict=True)
    )


def _try_on_slots(
    cfg: ObstacleConfig, rng: np.random.Generator, max_tries: int, slots: Slots
) -> tuple[Layout | None, int]:
    """A layout on `slots` (count..max_count boxes, lanes first, then open positions) in at
    most `max_tries` tries (None if none fit), and the tries used."""
    lanes = _lanes(cfg)
    open_s = {ln: slots.lane_slots(ln) for ln in lanes}
    top = cfg.count if cfg.max_count is None else cfg.max_count
    for tries in range(1, max_tries + 1):
        n = int(rng.integers(cfg.count, top + 1))
        if n == 0:
            return (), tries
        lane = rng.choice(lanes, size=n)
        if any(len(open_s[int(ln)]) == 0 for ln in lane):
            continue
        s = np.array([rng.choice(open_s[int(ln)]) for ln in lane])
        order = np.argsort(s, kind="stable")
        s, lane = s[order], lane[order]
        if n == 1 or np.min(np.diff(s)) >= cfg.min_gap_m:
            return _boxes(cfg, lane, s), tries
    return None, max_tries


def _try_in_range(
    cfg: ObstacleConfig, rng: np.random.Generator, max_tries: int
) -> tuple[Layout | None, int]:
    """A layout within `s_range_m` in at most `max_tries` tries (None if none fit), and the
    tries used."""
    lo, hi = cfg.s_range_m
    lanes = _lanes(cfg)
    grid = _grid_m(lo, hi)
    if cfg.count == 0:
        return (), 1
    for tries in range(1, max_tries + 1):
        s = np.sort(rng.choice(grid, size=cfg.count, replace=len(grid) < cfg.count))
        lane = rng.choice(lanes, size=cfg.count)
        if cfg.count == 1 or np.min(np.diff(s)) >= cfg.min_gap_m:
            return _boxes(cfg, lane, s), tries
    return None, max_tries


def _try_draw(
    cfg: ObstacleConfig, rng: np.random.Generator, max_tries: int, slots: Slots | None = None
) -> tuple[Layout | None, int]:
    """A layout drawn in at most `max_tries` tries (None if none fit), and the tries used."""
    if cfg.placement == "course":
        if slots is None:
            raise ValueError("placement = 'course' needs the course's Slots")
        return _try_on_slots(cfg, rng, max_tries, slots)
    return _try_in_range(cfg, rng, max_tries)


def _draw(
    cfg: ObstacleConfig, rng: np.random.Generator, file: str, slots: Slots | None = None
) -> Layout:
    layout, _ = _try_draw(cfg, rng, _MAX_TRIES, slots)
    if layout is not None:
        return layout
    if cfg.placement == "course" and slots is not None:
        top = cfg.count if cfg.max_count is None else cfg.max_count
        where = f"on the course ({slots.lo_m:.0f}..{slots.hi_m:.0f} m, junctions excluded)"
    else:
        top, (lo, hi) = cfg.count, cfg.s_range_m
        where = f"within s_range_m {lo:g}..{hi:g}"
    raise ConfigError(
        file, "[obstacles].min_gap_m", f"cannot place {top} boxes {cfg.min_gap_m:g} m apart {where}"
    )


@lru_cache(maxsize=32)
def heldout_layouts(
    cfg: ObstacleConfig, file: str = "", slots: Slots | None = None
) -> tuple[Layout, ...]:
    """The fixed held-out layouts of this obstacle configuration (on these slots).

    Drawing stops after `_HELDOUT_BUDGET` tries in all, so that no setting can keep a
    run busy for long: then the set is what was found (an error if nothing fits)."""
    rng = np.random.default_rng(HELDOUT_SEED)
    out: list[Layout] = []
    seen: set = set()
    budget = _HELDOUT_BUDGET
    for _ in range(cfg.heldout_layouts * 20):
        if budget <= 0:
            break
        if not out:
            layout = _draw(cfg, rng, file, slots)
        else:
            found, used = _try_draw(cfg, rng, min(_MAX_TRIES, budget), slots)
            budget -= used
            if found is None:
                break
            layout = found
        if _key(layout) not in seen:
            seen.add(_key(layout))
            out.append(layout)
        if len(out) == cfg.heldout_layouts:
            break
    return tuple(out)


@lru_cache(maxsize=32)
def validation_layouts(
    cfg: ObstacleConfig, file: str = "", slots: Slots | None = None
) -> tuple[Layout, ...]:
    """The fixed validation layouts of this obstacle configuration (none is held out);
    drawn within the same try budget as the held-out set."""
    rng = np.random.default_rng(VALIDATION_SEED)
    seen = {_key(layout) for layout in heldout_layouts(cfg, file, slots)}
    out: list[Layout] = []
    budget = _HELDOUT_BUDGET
    for _ in range(cfg.validation_layouts * 20):
        if budget <= 0:
            break
        layout, used = _try_draw(cfg, rng, min(_MAX_TRIES, budget), slots)
        budget -= used
        if layout is None:
            break
        if _key(layout) not in seen:
            seen.add(_key(layout))
            out.append(layout)
        if len(out) == cfg.validation_layouts:
            break
    if not out:
        raise ConfigError(
            file, "[obstacles].layout_set", "no validation layout outside the test set"
        )
    return tuple(out)


def draw_layout(
    cfg: ObstacleConfig, rng: np.random.Generator, file: str = "", slots: Slots | None = None
) -> Layout:
    """One obstacle layout for an episode, honouring `mode`, `placement` and `layout_set`."""
    if cfg.mode == "none":
        return ()
    if cfg.mode == "fixed":
        return tuple(
            ObstacleBox(LANE_INDEX[p.lane], p.s_m, cfg.length_m, cfg.width_m)
            for p in cfg.placements
        )
    if cfg.layout_set in ("heldout", "validation"):
        fixed = heldout_layouts if cfg.layout_set == "heldout" else validation_layouts
        sets = fixed(cfg, file, slots)
        return sets[int(rng.integers(len(sets)))]
    if cfg.layout_set == "any":
        return _draw(cfg, rng, file, slots)
    banned = {_key(layout) for layout in heldout_layouts(cfg, file, slots)}
    banned |= {_key(layout) for layout in validation_layouts(cfg, file, slots)}
    for _ in range(_MAX_TRIES):
        layout = _draw(cfg, rng, file, slots)
        if _key(layout) not in banned:
            return layout
    raise ConfigError(
        file, "[obstacles].layout_set", "no training layout outside the test and validation sets"
    )


@dataclass(frozen=True)
class StartPose:
    """Offsets of a vehicle's start from its lane centre at the start line."""

    ds_m: float  # forward [m]
    dd_m: float  # lateral, + left [m]
    dyaw_rad: float  # heading offset [rad]


def draw_start(cfg: StartConfig, rng: np.random.Generator) -> StartPose:
    """A start pose offset drawn from the seed (all zero when no jitter is set)."""
    ds = rng.uniform(0.0, cfg.s_jitter_m) if cfg.s_jitter_m > 0 else 0.0
    dd = (
        rng.uniform(-cfg.lateral_jitter_m, cfg.lateral_jitter_m)
        if cfg.lateral_jitter_m > 0
        else 0.0
    )
    dyaw = (
        np.radians(rng.uniform(-cfg.yaw_jitter_deg, cfg.yaw_jitter_deg))
        if cfg.yaw_jitter_deg > 0
        else 0.0
    )
    return StartPose(float(ds), float(dd), float(dyaw))


LEAD_LANES = {"right": (0,), "left": (1,), "either": (0, 1)}


def draw_stagger(cfg: StartConfig, rng: np.random.Generator) -> tuple[int, float]:
    """(lane index whose cars start ahead, gap [m]) of one world's start; gap 0 = abreast.

    Draws nothing when starts are not staggered, so older scenarios keep their seeds."""
    if not cfg.staggered:
        return 0, 0.0
    lead = int(rng.choice(LEAD_LANES[cfg.stagger_lead]))
    if rng.random() < cfg.abreast_prob:
        return lead, 0.0
    lo, hi = cfg.stagger_m
    return lead, float(rng.uniform(lo, hi))
