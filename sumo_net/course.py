"""Generated courses as SUMO networks: plain XML, netconvert, a scenario, a disk cache.

``generate_course(seed, params)`` is the entry point for tests and tools: it draws the
course (`sumo_net.generator`), writes ``course.{nod,edg,typ}.xml``, builds
``course.net.xml`` with netconvert and returns a `BuiltCourse` (net path, route, stats).
The same seed and params give the same files byte for byte (netconvert's date stamp is
taken out of the header). Without ``out_dir`` the build goes to a cache folder keyed by
(seed, params, generator version), so it is built once per machine.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import re
import shutil
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from sumo_net.build import build_network
from sumo_net.design import Arc, Straight, sample_pieces
from sumo_net.generator import (
    GENERATOR_VERSION,
    Atom,
    Course,
    GeneratorParams,
    Kink,
    atom_length_m,
    draw_course,
    signed_turn_rad,
)

NAME = "course"
TYPE_ID = "urban2"
N_LANES = 2
MAX_EDGE_M = 25.0  # [m] edges at most this long (SUMO's moveToXY scans nearby shapes)
PRIORITY = 3


@dataclass(frozen=True)
class BuiltCourse:
    """A course on disk: the network, its route and numbers that describe it."""

    seed: int
    net_file: Path
    route: tuple[str, ...]
    length_m: float  # centre-line length [m]
    min_lane_radius_m: float  # tightest arc at a lane centre [m] (inf: none)
    features: tuple[str, ...]
    junction_kinks: int  # polyline vertices that sit on a node (angular junctions)
    attempt: int = 0  # the RNG stream (seed, attempt) of the course that was kept


def _fmt(v: float) -> str:
    s = f"{v:.4f}"
    return "0.0000" if s == "-0.0000" else s


def _split(atoms: Sequence[Atom]) -> list[Atom]:
    """Straights and arcs longer than MAX_EDGE_M cut into equal parts."""
    out: list[Atom] = []
    for a in atoms:
        n = max(1, math.ceil(atom_length_m(a) / MAX_EDGE_M - 1e-9))
        if isinstance(a, Straight):
            out += [Straight(a.length_m / n)] * n
        elif isinstance(a, Arc):
            out += [Arc(a.radius_m, a.angle_deg / n, a.turn)] * n
        else:
            out.append(a)
    return out


def edge_shapes(course: Course) -> list[np.ndarray]:
    """Centre-line points of each edge in driving order; the loop ends at the origin.

    A new edge starts when the next piece would make the edge longer than MAX_EDGE_M and
    at every kink marked ``node`` (an angular junction); other kinks are vertices inside
    an edge. Arcs are sampled in chords of at most 1 m and 4 degrees.
    """
    x = y = yaw = 0.0
    edges: list[list[np.ndarray]] = [[np.array([[0.0, 0.0]])]]
    length = 0.0
    for a in _split(course.atoms):
        if isinstance(a, Kink):
            yaw += signed_turn_rad(a)
            if a.node and length > 0:
                edges.append([np.array([[x, y]])])
                length = 0.0
            continue
        la = atom_length_m(a)
        if length > 0 and length + la > MAX_EDGE_M + 1e-6:
            edges.append([np.array([[x, y]])])
            length = 0.0
        pts, x, y, yaw = sample_pieces([a], x, y, yaw)
        edges[-1].append(pts[1:])
        length += la
    shapes = [np.concatenate(parts) for parts in edges]
    if np.hypot(*shapes[-1][-1]) > 1e-6:
        raise AssertionError(f"course does not close: ends at {shapes[-1][-1]}")
    shapes[-1][-1] = (0.0, 0.0)
    return shapes


def render_sources(course: Course) -> dict[str, str]:
    """Text of ``course.{nod,edg,typ}.xml`` (nodes n0.., edges e1..; e_last ends at n0)."""
    shapes = edge_shapes(course)
    p = course.params
    header = (
        f"<!-- coopdrive net generate: seed {course.seed}, attempt {course.attempt}, "
        f"generator v{GENERATOR_VERSION}, "
        f"params {json.dumps(p.as_dict(), sort_keys=True)} -->\n"
    )
    n = len(shapes)
    nod = [header, "<nodes>\n"]
    for i, pts in enumerate(shapes):
        x, y = pts[0]
        nod.append(f'    <node id="n{i}" x="{_fmt(x)}" y="{_fmt(y)}" type="priority"/>\n')
    nod.append("</nodes>\n")
    edg = [header, "<edges>\n"]
    for i, pts in enumerate(shapes):
        shape = " ".join(f"{_fmt(a)},{_fmt(b)}" for a, b in pts)
        edg.append(
            f'    <edge id="e{i + 1}" from="n{i}" to="n{(i + 1) % n}" type="{TYPE_ID}"'
            f' spreadType="center"\n          shape="{shape}"/>\n'
        )
    edg.append("</edges>\n")
    typ = (
        f"{header}<types>\n"
        f'    <type id="{TYPE_ID}" numLanes="{N_LANES}" width="{p.lane_width_m:g}"'
        f' speed="{p.speed_mps:g}" priority="{PRIORITY}"/>\n</types>\n'
    )
    return {"nod": "".join(nod), "edg": "".join(edg), "typ": typ}


def route_of(course: Course) -> tuple[str, ...]:
    """Edge ids of the loop in driving order."""
    return tuple(f"e{i + 1}" for i in range(len(edge_shapes(course))))


_STAMP = re.compile(r"<!-- generated on \S+ by ")


def _strip_stamp(net: Path) -> None:
    """Drop netconvert's date stamp so that a rebuild is byte-for-byte the same."""
    text = net.read_text(encoding="utf-8")
    net.write_text(_STAMP.sub("<!-- generated by ", text, count=1), encoding="utf-8")


def write_course(course: Course, out_dir: str | os.PathLike[str]) -> BuiltCourse:
    """Write the sources and build ``course.net.xml`` into out_dir (created)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    for suffix, text in render_sources(course).items():
        paths[suffix] = out / f"{NAME}.{suffix}.xml"
        paths[suffix].write_text(text, encoding="utf-8")
    net = build_network(paths["nod"], paths["edg"], paths["typ"], out / f"{NAME}.net.xml")
    _strip_stamp(net)
    return _built(course, net)


def _built(course: Course, net: Path) -> BuiltCourse:
    return BuiltCourse(
        seed=course.seed,
        net_file=net,
        route=route_of(course),
        length_m=course.length_m,
        min_lane_radius_m=course.min_lane_radius_m,
        features=course.features,
        junction_kinks=sum(1 for a in course.atoms if isinstance(a, Kink) and a.node),
        attempt=course.attempt,
    )


def drivability_problem(built: BuiltCourse) -> str | None:
    """Why `coopdrive check` would refuse the built course for the default car (the
    scenario `sumo_net.scenario_text` writes), or None if it is drivable."""
    from cosim.errors import NetworkError
    from cosim.scenario.schema import PhysicsConfig
    from cosim.scene.track import Track
    from cosim.scene.track_report import drivability_problem as problem
    from cosim.vehicle.params import vehicle_params

    try:
        track = Track.from_net(built.net_file, built.route, start_s_m=5.0, finish_from_end_m=10.0)
    except (NetworkError, ValueError) as err:
        return str(err)
    return problem(track, vehicle_params(PhysicsConfig()))


def write_drivable_course(
    seed: int, params: GeneratorParams, out_dir: str | os.PathLike[str]
) -> BuiltCourse:
    """Draw, build and check the course of `seed` into out_dir; a build that `check` would
    refuse is redrawn from the seed's next RNG stream (deterministic: netconvert and the
    check are). ValueError if the streams run out."""
    attempt = 0
    while True:
        built = write_course(draw_course(seed, params, attempt), out_dir)
        if drivability_problem(built) is None:
            return built
        attempt = built.attempt + 1


_ATTEMPT = re.compile(r"attempt (\d+),")


def _cached_attempt(final: Path) -> int:
    """The kept attempt recorded in a cached course's node file header."""
    head = (final / f"{NAME}.nod.xml").read_text(encoding="utf-8")[:400]
    m = _ATTEMPT.search(head)
    return int(m.group(1)) if m else 0


# the modules whose verdict decides which draw of a seed is kept (`drivability_problem`)
_CHECK_SOURCES = (
    "scene/track.py",
    "scene/net_reader.py",
    "scene/lane_lines.py",
    "scene/lane_plan.py",
    "scene/track_report.py",
    "scene/polyline.py",
    "scene/projection.py",
)


@lru_cache(maxsize=1)
def road_model_digest() -> str:
    """Hash of the road model's sources: a changed model may keep another draw of a seed,
    so it is part of the cache key (a cached course is never one the model now refuses)."""
    root = Path(__file__).resolve().parent.parent / "cosim"
    h = hashlib.sha256()
    for name in _CHECK_SOURCES:
        h.update((root / name).read_bytes())
    return h.hexdigest()[:12]


def cache_key(seed: int, params: GeneratorParams) -> str:
    """Folder name of a course in the cache: a hash of (version, seed, params, road model)."""
    blob = json.dumps(
        [GENERATOR_VERSION, seed, params.as_dict(), road_model_digest()], sort_keys=True
    )
    return f"seed{seed}_{hashlib.sha256(blob.encode()).hexdigest()[:12]}"


def default_cache_dir() -> Path:
    """`$COOPDRIVE_CACHE/courses` if COOPDRIVE_CACHE is set, else ~/.cache/coopdrive/courses."""
    root = os.environ.get("COOPDRIVE_CACHE")
    return (Path(root) if root else Path.home() / ".cache" / "coopdrive") / "courses"


def generate_course(
    seed: int,
    params: GeneratorParams | None = None,
    out_dir: str | os.PathLike[str] | None = None,
    *,
    cache_dir: str | os.PathLike[str] | None = None,
) -> BuiltCourse:
    """Draw and build the course of `seed`: into out_dir, or (None) once into the cache.
    Only a course that `coopdrive check` accepts is kept (`write_drivable_course`).

    Returns net path, route and stats. ValueError for bad seed/params, NetworkError if
    netconvert fails. Cache entries are written to a temporary folder and renamed, so
    parallel callers never see half a course.
    """
    p = params or GeneratorParams()
    if out_dir is not None:
        return write_drivable_course(seed, p, out_dir)
    folder = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    final = folder / cache_key(seed, p)
    net = final / f"{NAME}.net.xml"
    if not net.is_file():
        folder.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".build_", dir=folder))
        try:
            write_drivable_course(seed, p, tmp)
            with contextlib.suppress(OSError):  # another process got there first
                tmp.rename(final)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    return _built(draw_course(seed, p, _cached_attempt(final)), net)
