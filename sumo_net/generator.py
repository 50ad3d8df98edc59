"""Seeded procedural courses: closed two-lane loops of urban road pieces (geometry only).

A course is a list of pieces (straights, circular arcs, zero-length kinks) that starts at
the origin heading east and comes back to it tangentially. `draw_course(seed, params)`
draws features in turn -- straights, arcs either way, hairpins, chicanes, S-bends and
angular polyline corners like an OSM import's -- steering the heading round one loop, then
closes the loop with a Dubins path (arc, straight, arc) and keeps the draw only if its
length is in range and no two far-apart parts of the road come closer than
`params.min_clearance_m`. Each draw uses its own RNG stream (seed, attempt), so a seed
gives the same course on every machine. `sumo_net.course` turns a course into SUMO files.

Radii are given at the *inner lane centre* (what the car follows); the road centre line
(the lane divider, ``spreadType="center"``) runs half a lane width further out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np

from sumo_net.design import Arc, Straight

GENERATOR_VERSION = 1  # bump when a seed's course changes: invalidates cached builds
FEATURES = ("straight", "arc", "hairpin", "chicane", "sbend", "polyline")
MIN_LENGTH_M, MAX_LENGTH_M = 400.0, 1200.0  # the accepted course lengths [m]
MIN_LANE_RADIUS_M = 15.0  # tightest arc at a lane centre that may be asked for [m]
MAX_ATTEMPTS = 400


@dataclass(frozen=True)
class Kink:
    """A heading change at a point (a polyline vertex); ``node`` = an edge ends there."""

    angle_deg: float
    turn: Literal["left", "right"]
    node: bool = False


Atom = Straight | Arc | Kink


@dataclass(frozen=True)
class GeneratorParams:
    """What a generated course may contain; the defaults give the zoo's urban courses."""

    min_length_m: float = 400.0  # shortest course [m]
    max_length_m: float = 1200.0  # longest course [m]
    min_radius_m: float = 15.0  # tightest arc at the inner lane centre [m]
    max_radius_m: float = 80.0  # widest arc at the inner lane centre [m]
    lane_width_m: float = 3.5
    speed_mps: float = 11.11  # SUMO lane speed limit
    min_clearance_m: float = 10.0  # least edge-to-edge gap between far-apart parts [m]
    features: tuple[str, ...] = FEATURES  # the kinds of pieces drawn
    max_kink_deg: float = 40.0  # sharpest polyline vertex [deg] (OSM ways: 20-40)

    def __post_init__(self) -> None:
        lo, hi = self.min_length_m, self.max_length_m
        if not MIN_LENGTH_M <= lo < hi <= MAX_LENGTH_M:
            raise ValueError(
                f"length: need {MIN_LENGTH_M:g} <= min_length_m < max_length_m <= "
                f"{MAX_LENGTH_M:g} m, got {lo:g}..{hi:g}"
            )
        if not MIN_LANE_RADIUS_M <= self.min_radius_m < self.max_radius_m <= 500.0:
            raise ValueError(
                f"radius: need {MIN_LANE_RADIUS_M:g} <= min_radius_m < max_radius_m <= 500 m, "
                f"got {self.min_radius_m:g}..{self.max_radius_m:g}"
            )
        if not 2.5 <= self.lane_width_m <= 5.0:
            raise ValueError(f"lane_width_m: must be in 2.5..5 m, got {self.lane_width_m:g}")
        if not 1.0 <= self.speed_mps <= 40.0:
            raise ValueError(f"speed_mps: must be in 1..40 m/s, got {self.speed_mps:g}")
        if not 2.0 <= self.min_clearance_m <= 50.0:
            raise ValueError(f"min_clearance_m: must be in 2..50 m, got {self.min_clearance_m:g}")
        if not 5.0 <= self.max_kink_deg <= 45.0:
            raise ValueError(f"max_kink_deg: must be in 5..45 deg, got {self.max_kink_deg:g}")
        bad = [f for f in self.features if f not in FEATURES]
        if bad or not self.features:
            raise ValueError(f"features: each must be one of {', '.join(FEATURES)}, got {bad}")

    def as_dict(self) -> dict:
        """Plain dict (lists for tuples), for cache keys and scenario files."""
        d = asdict(self)
        d["features"] = list(self.features)
        return d


@dataclass(frozen=True)
class Course:
    """A drawn course: its pieces (start at the origin heading east) and what it holds."""

    seed: int
    params: GeneratorParams
    atoms: tuple[Atom, ...]
    features: tuple[str, ...]  # the features drawn, in order ("closure" last)
    attempt: int  # which RNG stream (seed, attempt) gave it

    @property
    def length_m(self) -> float:
        """Length of the road centre line [m]."""
        return float(sum(atom_length_m(a) for a in self.atoms))

    @property
    def min_lane_radius_m(self) -> float:
        """Tightest arc radius at a lane centre [m] (polyline corners have none)."""
        half = self.params.lane_width_m / 2
        radii = [a.radius_m - half for a in self.atoms if isinstance(a, Arc)]
        return float(min(radii)) if radii else math.inf


def atom_length_m(atom: Atom) -> float:
    """Centre-line length of one piece [m] (0 for a kink)."""
    if isinstance(atom, Straight):
        return atom.length_m
    if isinstance(atom, Arc):
        return atom.radius_m * math.radians(atom.angle_deg)
    return 0.0


def signed_turn_rad(atom: Atom) -> float:
    """Heading change of one piece [rad], + = left."""
    if isinstance(atom, Straight):
        return 0.0
    sign = 1.0 if atom.turn == "left" else -1.0
    return sign * math.radians(atom.angle_deg)


def _turn(sign: float) -> Literal["left", "right"]:
    return "left" if sign > 0 else "right"


class _Drawer:
    """Draws one feature at a time from an RNG, radii at the lane centre -> road centre."""

    def __init__(self, p: GeneratorParams, rng: np.random.Generator):
        self.p, self.rng = p, rng
        self.half = p.lane_width_m / 2

    def radius(self, lo: float, hi: float) -> float:
        """Road-centre radius whose inner lane centre radius is U(lo, hi) clipped to params."""
        lo = max(lo, self.p.min_radius_m)
        hi = max(min(hi, self.p.max_radius_m), lo + 1e-6)
        return round(float(self.rng.uniform(lo, hi)), 2) + self.half

    def u(self, lo: float, hi: float) -> float:
        return round(float(self.rng.uniform(lo, hi)), 2)

    def feature(self, kind: str, sign: float) -> list[Atom]:
        """Pieces of one feature turning towards `sign` (+1 left, -1 right)."""
        t, o = _turn(sign), _turn(-sign)
        if kind == "straight":
            return [Straight(self.u(20.0, 80.0))]
        if kind == "arc":
            return [Arc(self.radius(15.0, 80.0), self.u(30.0, 120.0), t)]
        if kind == "hairpin":
            r = self.radius(15.0, 25.0)
            return [Straight(self.u(15.0, 30.0)), Arc(r, self.u(150.0, 180.0), t),
                    Straight(self.u(15.0, 30.0))]  # fmt: skip
        if kind == "chicane":
            r, a = self.radius(15.0, 30.0), self.u(20.0, 40.0)
            gap = Straight(self.u(2.0, 10.0))
            return [Arc(r, a, t), gap, Arc(r, 2 * a, o), gap, Arc(r, a, t)]
        if kind == "sbend":
            r, a = self.radius(30.0, 80.0), self.u(30.0, 60.0)
            return [Arc(r, a, t), Arc(r, a, o)]
        # polyline: 2..4 vertices of 20..max_kink_deg joined by 15..25 m segments, the
        # vertices alternately inside an edge and at a node (a junction), like OSM ways
        out: list[Atom] = []
        for k in range(int(self.rng.integers(2, 5))):
            out.append(Straight(self.u(15.0, 25.0)))
            out.append(Kink(self.u(20.0, self.p.max_kink_deg), t, node=k % 2 == 0))
        out.append(Straight(self.u(15.0, 25.0)))
        return out


def _advance(atoms: Sequence[Atom], x: float, y: float, yaw: float) -> tuple[float, float, float]:
    """End pose of `atoms` from (x, y, yaw), exact for arcs."""
    for a in atoms:
        if isinstance(a, Straight):
            x, y = x + a.length_m * math.cos(yaw), y + a.length_m * math.sin(yaw)
        elif isinstance(a, Arc):
            d = signed_turn_rad(a)
            sign = math.copysign(1.0, d)
            cx, cy = x - sign * a.radius_m * math.sin(yaw), y + sign * a.radius_m * math.cos(yaw)
            yaw += d
            x, y = cx + sign * a.radius_m * math.sin(yaw), cy - sign * a.radius_m * math.cos(yaw)
        else:
            yaw += signed_turn_rad(a)
    return x, y, yaw


def dubins_csc(
    start: tuple[float, float, float], goal: tuple[float, float, float], radius_m: float
) -> list[Atom] | None:
    """Shortest arc-straight-arc path from start to goal pose (x, y, yaw) at one radius.

    Tries the four CSC words (LSL, RSR, LSR, RSL); None if none exists. Arcs of less
    than 0.01 deg and straights under 1 cm are dropped.
    """
    x0, y0, h0 = start
    x1, y1, h1 = goal
    best: tuple[float, list[Atom]] | None = None
    for s0, s1 in ((1, 1), (-1, -1), (1, -1), (-1, 1)):
        c0 = (x0 - s0 * radius_m * math.sin(h0), y0 + s0 * radius_m * math.cos(h0))
        c1 = (x1 - s1 * radius_m * math.sin(h1), y1 + s1 * radius_m * math.cos(h1))
        dx, dy = c1[0] - c0[0], c1[1] - c0[1]
        dist = math.hypot(dx, dy)
        if s0 == s1:
            theta = math.atan2(dy, dx)  # outer tangent: parallel to the centre line
            length = dist
        else:
            if dist < 2 * radius_m:
                continue
            length = math.sqrt(dist**2 - 4 * radius_m**2)
            theta = math.atan2(dy, dx) + s0 * math.atan2(2 * radius_m, length)
        a0 = (s0 * (theta - h0)) % (2 * math.pi)
        a1 = (s1 * (h1 - theta)) % (2 * math.pi)
        total = radius_m * (a0 + a1) + length
        if best is None or total < best[0]:
            path: list[Atom] = []
            if math.degrees(a0) > 0.01:
                path.append(Arc(radius_m, math.degrees(a0), _turn(s0)))
            if length > 0.01:
                path.append(Straight(length))
            if math.degrees(a1) > 0.01:
                path.append(Arc(radius_m, math.degrees(a1), _turn(s1)))
            best = (total, path)
    return best[1] if best else None


def centre_points(atoms: Sequence[Atom], step_m: float = 1.0) -> np.ndarray:
    """The road centre line sampled about every step_m [m], (P, 2), from the origin east."""
    x, y, yaw = 0.0, 0.0, 0.0
    pts = [(x, y)]
    for a in atoms:
        n = max(1, math.ceil(atom_length_m(a) / step_m)) if not isinstance(a, Kink) else 0
        for k in range(1, n + 1):
            part = Straight(a.length_m * k / n) if isinstance(a, Straight) else None
            if isinstance(a, Arc):
                part = Arc(a.radius_m, a.angle_deg * k / n, a.turn)
            px, py, _ = _advance([part], x, y, yaw)
            pts.append((px, py))
        x, y, yaw = _advance([a], x, y, yaw)
    return np.asarray(pts)


def min_clearance_m(atoms: Sequence[Atom], road_width_m: float, local_m: float = 60.0) -> float:
    """Least edge-to-edge gap [m] between parts of the closed course more than local_m apart.

    Measured on the centre line sampled every metre: gap = distance - road width.
    """
    pts = centre_points(atoms)[:-1]  # the last point is the first again
    seg = np.hypot(*np.diff(np.vstack([pts, pts[:1]]), axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)[:-1]])
    total = float(seg.sum())
    ds = np.abs(s[:, None] - s[None, :])
    far = np.minimum(ds, total - ds) > local_m
    if not far.any():
        return math.inf
    dist = np.hypot(pts[:, None, 0] - pts[None, :, 0], pts[:, None, 1] - pts[None, :, 1])
    return float(dist[far].min() - road_width_m)


def _attempt(seed: int, attempt: int, p: GeneratorParams) -> Course | None:
    """One draw from the RNG stream (seed, attempt); None if it breaks a rule."""
    rng = np.random.default_rng([seed, attempt])
    dr = _Drawer(p, rng)
    orient = 1.0 if rng.random() < 0.5 else -1.0  # counter-clockwise or clockwise loop
    target = float(rng.uniform(p.min_length_m, p.max_length_m))
    open_len = target * float(rng.uniform(0.65, 0.8))
    atoms: list[Atom] = [Straight(dr.u(30.0, 50.0))]  # the start straight
    kinds: list[str] = ["straight"]
    x, y, yaw = _advance(atoms, 0.0, 0.0, 0.0)
    s = atoms[0].length_m
    while s < open_len:
        kind = str(rng.choice(p.features))
        err = yaw - orient * 2 * math.pi * s / target  # heading ahead of a circle of `target`
        if abs(err) > math.radians(35.0):
            sign = -math.copysign(1.0, err)
        else:
            sign = orient if rng.random() < 0.65 else -orient
        feat = dr.feature(kind, sign)
        if rng.random() < 0.6:
            feat.append(Straight(dr.u(5.0, 25.0)))
        atoms += feat
        kinds.append(kind)
        x, y, yaw = _advance(feat, x, y, yaw)
        s += sum(atom_length_m(a) for a in feat)
    r_close = dr.radius(20.0, 50.0)
    closing = dubins_csc((x, y, yaw), (0.0, 0.0, orient * 2 * math.pi), r_close)
    if closing is None or any(isinstance(a, Arc) and a.angle_deg > 200.0 for a in closing):
        return None
    atoms += closing
    kinds.append("closure")
    course = Course(seed, p, tuple(atoms), tuple(kinds), attempt)
    if not p.min_length_m <= course.length_m <= p.max_length_m:
        return None
    if min_clearance_m(atoms, 2 * p.lane_width_m) < p.min_clearance_m:
        return None
    return course


def draw_course(seed: int, params: GeneratorParams | None = None) -> Course:
    """The course of `seed`: the first of its RNG streams that gives a valid loop.

    Raises ValueError if none of MAX_ATTEMPTS streams does (only with odd params).
    """
    if not 0 <= seed < 2**31:
        raise ValueError(f"seed: must be in 0..2^31-1, got {seed}")
    p = params or GeneratorParams()
    for attempt in range(MAX_ATTEMPTS):
        course = _attempt(seed, attempt, p)
        if course is not None:
            return course
    raise ValueError(
        f"no valid course for seed {seed} in {MAX_ATTEMPTS} tries: the lengths "
        f"{p.min_length_m:g}..{p.max_length_m:g} m and features {list(p.features)} do not fit"
    )
