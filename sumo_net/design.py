"""Design of the urban track: a readable list of sections that generates the plain-XML sources.

The track is an open course (start -> finish) that grows harder along its length: a straight,
a gentle S-bend, sharp 90-degree urban turns, and a final straight for obstacles. Each section
becomes one SUMO edge whose ``shape`` is the road centre line (``spreadType="center"``); the
edges meet tangent-continuously so the junctions are tiny. ``python -m sumo_net.design``
rewrites ``urban_track.{nod,edg,typ}.xml`` next to this file, deterministically.
"""

from __future__ import annotations

import argparse
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

HERE = Path(__file__).resolve().parent
NAME = "urban_track"
TYPE_ID = "urban2"
N_LANES = 2
LANE_WIDTH_M = 3.5
SPEED_MPS = 11.11
PRIORITY = 3
MAX_CHORD_M = 1.0  # arc sampling: chord length at most this [m] (moveToXY cost grows with points)
MAX_CHORD_DEG = 4.0  # ... and at most this angle per chord [deg] (sagitta <= 1.2 cm at R 18.5 m)
MIN_CLEARANCE_M = 25.0  # gap between the road edges of non-adjacent parts [m]
COORD_FMT = "{:.4f}"  # fixed float formatting of every coordinate in the sources


@dataclass(frozen=True)
class Straight:
    """A straight piece of road, ``length_m`` [m] long."""

    length_m: float


@dataclass(frozen=True)
class Arc:
    """A circular piece: ``radius_m`` [m] at the road centre, ``angle_deg`` [deg] of turn."""

    radius_m: float
    angle_deg: float
    turn: Literal["left", "right"]


Piece = Straight | Arc


@dataclass(frozen=True)
class Section:
    """One edge of the track: its id and the pieces of its centre line, in driving order."""

    edge_id: str
    pieces: tuple[Piece, ...]


#: The urban track, start to finish (starts at the origin heading east).
URBAN_TRACK: tuple[Section, ...] = (
    Section("straight", (Straight(150.0),)),
    Section("gentle", (Arc(80.0, 35.0, "left"), Arc(80.0, 35.0, "right"))),
    Section(
        "sharp",
        (
            Straight(15.0),
            Arc(20.0, 90.0, "right"),
            Straight(20.0),
            Arc(15.0, 90.0, "left"),
            Straight(20.0),
            Arc(20.0, 90.0, "left"),
            Straight(20.0),
            Arc(15.0, 90.0, "right"),
            Straight(15.0),
        ),
    ),
    Section("obstacles", (Straight(150.0),)),
)
START_XY = (0.0, 0.0)  # [m]
START_YAW = 0.0  # [rad], east


def piece_length_m(piece: Piece) -> float:
    """Centre-line length of one piece [m]."""
    if isinstance(piece, Straight):
        return piece.length_m
    return piece.radius_m * math.radians(piece.angle_deg)


def sample_pieces(
    pieces: Sequence[Piece], x: float, y: float, yaw: float
) -> tuple[np.ndarray, float, float, float]:
    """Sample pieces from pose (x, y [m], yaw [rad]): (P,2) points and the end pose.

    Straights give their two ends; arcs are cut into equal chords of at most MAX_CHORD_M and
    MAX_CHORD_DEG. The first point is the start pose; the end pose is exact (not re-summed).
    """
    pts = [(x, y)]
    for piece in pieces:
        if isinstance(piece, Straight):
            if piece.length_m <= 0:
                raise ValueError(f"straight length must be > 0, got {piece.length_m}")
            x += piece.length_m * math.cos(yaw)
            y += piece.length_m * math.sin(yaw)
            pts.append((x, y))
            continue
        if piece.radius_m <= 0 or not 0 < piece.angle_deg < 360:
            raise ValueError(f"bad arc {piece}: need radius > 0 and 0 < angle < 360")
        sign = 1.0 if piece.turn == "left" else -1.0
        cx = x - sign * piece.radius_m * math.sin(yaw)
        cy = y + sign * piece.radius_m * math.cos(yaw)
        angle = math.radians(piece.angle_deg)
        n = max(
            math.ceil(piece.radius_m * angle / MAX_CHORD_M - 1e-9),
            math.ceil(piece.angle_deg / MAX_CHORD_DEG - 1e-9),
        )
        phi0 = yaw - sign * math.pi / 2  # polar angle of the start point about the centre
        for k in range(1, n + 1):
            phi = phi0 + sign * angle * k / n
            pts.append((cx + piece.radius_m * math.cos(phi), cy + piece.radius_m * math.sin(phi)))
        yaw += sign * angle
        x, y = pts[-1]
    return np.asarray(pts, dtype=np.float64), x, y, yaw


def section_shapes(
    sections: Sequence[Section] = URBAN_TRACK,
    start_xy: tuple[float, float] = START_XY,
    start_yaw: float = START_YAW,
) -> list[tuple[str, np.ndarray]]:
    """Centre-line points of each section, in order; consecutive shapes share their end point."""
    x, y = start_xy
    yaw = start_yaw
    out = []
    for sec in sections:
        pts, x, y, yaw = sample_pieces(sec.pieces, x, y, yaw)
        out.append((sec.edge_id, pts))
    return out


def min_clearance_m(
    shapes: Sequence[tuple[str, np.ndarray]],
    road_width_m: float = N_LANES * LANE_WIDTH_M,
    min_arc_gap_m: float = 60.0,
) -> float:
    """Smallest edge-to-edge gap [m] between parts of the road more than min_arc_gap_m apart.

    Uses the centre lines densified to 1 m: gap = centre distance - road width.
    """
    pts = np.concatenate([p if i == 0 else p[1:] for i, (_, p) in enumerate(shapes)])
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    grid = np.linspace(0.0, s[-1], math.ceil(s[-1]) + 1)
    dense = np.column_stack([np.interp(grid, s, pts[:, 0]), np.interp(grid, s, pts[:, 1])])
    dist = np.linalg.norm(dense[:, None, :] - dense[None, :, :], axis=2)
    far = np.abs(grid[:, None] - grid[None, :]) > min_arc_gap_m
    return float(dist[far].min() - road_width_m)


def _fmt(v: float) -> str:
    s = COORD_FMT.format(v)
    return "0.0000" if s == "-0.0000" else s


def _shape_str(pts: np.ndarray) -> str:
    return " ".join(f"{_fmt(x)},{_fmt(y)}" for x, y in pts)


MAX_EDGE_M = 25.0  # [m] sections are cut into edges at most this long (see split_sections)


def split_sections(sections: Sequence[Section], max_edge_m: float = MAX_EDGE_M) -> list[Section]:
    """Cut each section into edges of at most `max_edge_m`, named ``<section>_<k>`` (k >= 1).

    SUMO's moveToXY scans the shape of every edge near the vehicle each step; short edges
    keep that scan small (measured: 36 -> 11 us per call on this track).
    """
    out = []
    for sec in sections:
        k = 0
        for piece in sec.pieces:
            n = max(1, math.ceil(piece_length_m(piece) / max_edge_m - 1e-9))
            for _ in range(n):
                k += 1
                if isinstance(piece, Straight):
                    part: Piece = Straight(piece.length_m / n)
                else:
                    part = Arc(piece.radius_m, piece.angle_deg / n, piece.turn)
                out.append(Section(f"{sec.edge_id}_{k}", (part,)))
    return out


def route(sections: Sequence[Section] = URBAN_TRACK) -> list[str]:
    """Edge ids of the course in driving order (what scenario files put in [track].route)."""
    return [s.edge_id for s in split_sections(sections)]


def node_ids(sections: Sequence[Section]) -> list[str]:
    """Node ids: ``start``, one ``<a>_<b>`` between each pair of sections, ``finish``."""
    inner = [f"{a.edge_id}_{b.edge_id}" for a, b in itertools.pairwise(sections)]
    return ["start", *inner, "finish"]


def plain_sources(
    header: str,
    nodes: Sequence[tuple[str, float, float]],
    edges: Sequence[tuple[str, str, str, np.ndarray]],
    width: str,
    speed: str,
) -> dict[str, str]:
    """Text of the three plain-XML files of a one-type network (``nod``, ``edg``, ``typ``):
    `nodes` as (id, x, y), `edges` as (id, from, to, shape points), the lane width and
    speed as they are to be written; the design track and the seeded courses share it."""
    nod = [header, "<nodes>\n"]
    for nid, x, y in nodes:
        nod.append(f'    <node id="{nid}" x="{_fmt(x)}" y="{_fmt(y)}" type="priority"/>\n')
    nod.append("</nodes>\n")
    edg = [header, "<edges>\n"]
    for eid, a, b, pts in edges:
        edg.append(
            f'    <edge id="{eid}" from="{a}" to="{b}" type="{TYPE_ID}"'
            f' spreadType="center"\n          shape="{_shape_str(pts)}"/>\n'
        )
    edg.append("</edges>\n")
    typ = (
        f"{header}<types>\n"
        f'    <type id="{TYPE_ID}" numLanes="{N_LANES}" width="{width}"'
        f' speed="{speed}" priority="{PRIORITY}"/>\n</types>\n'
    )
    return {"nod": "".join(nod), "edg": "".join(edg), "typ": typ}


def render_sources(sections: Sequence[Section] = URBAN_TRACK) -> dict[str, str]:
    """Text of the three plain-XML files, keyed by suffix ``nod``, ``edg``, ``typ``."""
    sections = split_sections(sections)
    shapes = section_shapes(sections)
    ids = node_ids(sections)
    ends = [shapes[0][1][0]] + [pts[-1] for _, pts in shapes]
    header = "<!-- generated by python -m sumo_net.design; do not edit by hand -->\n"
    nodes = [(nid, x, y) for nid, (x, y) in zip(ids, ends, strict=True)]
    edges = [(eid, ids[i], ids[i + 1], pts) for i, (eid, pts) in enumerate(shapes)]
    return plain_sources(header, nodes, edges, f"{LANE_WIDTH_M}", f"{SPEED_MPS}")


def write_sources(out_dir: Path = HERE, sections: Sequence[Section] = URBAN_TRACK) -> list[Path]:
    """Write ``urban_track.{nod,edg,typ}.xml`` into out_dir; returns the paths written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for suffix, text in render_sources(sections).items():
        path = out_dir / f"{NAME}.{suffix}.xml"
        path.write_text(text, encoding="utf-8")
        paths.append(path)
    return paths


def summary(sections: Sequence[Section] = URBAN_TRACK) -> str:
    """Readable summary: each section's pieces and length, the total, min radius, clearance."""
    lines = []
    total = 0.0
    for sec in sections:
        length = sum(piece_length_m(p) for p in sec.pieces)
        total += length
        lines.append(f"{sec.edge_id:>10}: {length:7.2f} m  {sec.pieces}")
    radii = [p.radius_m for s in sections for p in s.pieces if isinstance(p, Arc)]
    lines.append(f"total {total:.2f} m, min radius {min(radii):.1f} m")
    lines.append(f"min clearance {min_clearance_m(section_shapes(sections)):.1f} m")
    edges = route(sections)
    lines.append(f"{len(edges)} edges (at most {MAX_EDGE_M:g} m): {edges}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: rewrite the plain-XML sources (default: next to this file) and print a summary."""
    parser = argparse.ArgumentParser(prog="python -m sumo_net.design", description=__doc__)
    parser.add_argument("--out", type=Path, default=HERE, help="output folder")
    args = parser.parse_args(argv)
    for path in write_sources(args.out):
        print(f"wrote {path}")
    print(summary())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
