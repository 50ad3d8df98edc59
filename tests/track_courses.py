"""Two-lane test courses built with netconvert from plain XML (and one from an OSM file), of
the kinds real networks have: coarse polylines with 20-40 deg vertices, left-hand curves and
hairpins down to 15 m at the lane centre, chicanes, S-bends, and an OSM extract with 20 m
segments and junction lanes. None of them is in the repository; tests build them in tmp.
"""

from __future__ import annotations

import itertools
import math
import subprocess
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from cosim.scene.track import Track
from sumo_net import build, design
from sumo_net.design import Arc, Straight

LANE_WIDTH_M = 3.5
Edge = tuple[str, np.ndarray]  # edge id, centre-line shape (P, 2) [m]


def _fmt(pts: np.ndarray) -> str:
    return " ".join(f"{x:.4f},{y:.4f}" for x, y in pts)


def write_course(
    folder: Path,
    edges: Sequence[Edge],
    name: str = "course",
    lane_widths_m: dict[str, float] | None = None,
) -> Path:
    """Build a chain of two-lane edges (consecutive shapes share end points) into folder;
    lane_widths_m overrides the lane width of some edges (by id)."""
    widths = lane_widths_m or {}
    folder.mkdir(parents=True, exist_ok=True)
    ends = [edges[0][1][0]] + [shape[-1] for _, shape in edges]
    nodes = "".join(
        f'<node id="n{i}" x="{p[0]:.4f}" y="{p[1]:.4f}" type="priority"/>\n'
        for i, p in enumerate(ends)
    )
    edg = "".join(
        f'<edge id="{eid}" from="n{i}" to="n{i + 1}" type="t" spreadType="center"'
        + (f' width="{widths[eid]}"' if eid in widths else "")
        + f' shape="{_fmt(shape)}"/>\n'
        for i, (eid, shape) in enumerate(edges)
    )
    (folder / f"{name}.nod.xml").write_text(f"<nodes>\n{nodes}</nodes>\n")
    (folder / f"{name}.edg.xml").write_text(f"<edges>\n{edg}</edges>\n")
    (folder / f"{name}.typ.xml").write_text(
        f'<types><type id="t" numLanes="2" width="{LANE_WIDTH_M}" speed="11.11"'
        ' priority="3"/></types>\n'
    )
    return build.build_network(
        folder / f"{name}.nod.xml",
        folder / f"{name}.edg.xml",
        folder / f"{name}.typ.xml",
        folder / f"{name}.net.xml",
    )


def polyline_edges(turns_deg: Sequence[float], seg_m: float, per_edge: int) -> list[Edge]:
    """A coarse polyline course: straight segments of seg_m, turning turns_deg[i] (+ left)
    at vertex i, cut into edges of per_edge segments (so some vertices are junctions)."""
    pts = [np.zeros(2)]
    yaw = 0.0
    for turn in [0.0, *turns_deg]:
        yaw += math.radians(turn)
        pts.append(pts[-1] + seg_m * np.array([math.cos(yaw), math.sin(yaw)]))
    pts_a = np.asarray(pts)
    out = []
    for k, i in enumerate(range(0, len(pts_a) - 1, per_edge)):
        out.append((f"e{k}", pts_a[i : min(i + per_edge, len(pts_a) - 1) + 1]))
    return out


def piece_edges(pieces: Sequence[design.Piece], max_edge_m: float = 25.0) -> list[Edge]:
    """Smooth pieces (straights and arcs, radius at the road centre) as a chain of edges."""
    sections = design.split_sections([design.Section("p", tuple(pieces))], max_edge_m)
    return [(eid.replace("p_", "e"), pts) for eid, pts in design.section_shapes(sections)]


def lane_centre_radius(road_radius_m: float) -> float:
    """Road-centre radius of an arc whose inner lane centre has road_radius_m [m]."""
    return road_radius_m + LANE_WIDTH_M / 2


#: A coarse polyline course: 25 m segments meeting at 20-40 deg either way (about 600 m).
COARSE_TURNS_DEG = (30, -25, -35, 20, 40, 0, -30, -30, 25, 35, -20, 0, -40, 30, 20, -25, 0, 0)
#: A left-hand course: a 40 m left curve, a 25 m hairpin, 15 m arcs at the inner lane centre.
LEFT_HAIRPIN = (
    Straight(60.0),
    Arc(40.0, 90.0, "left"),
    Straight(40.0),
    Arc(25.0, 180.0, "left"),
    Straight(40.0),
    Arc(lane_centre_radius(15.0), 90.0, "right"),
    Straight(25.0),
    Arc(lane_centre_radius(15.0), 90.0, "left"),
    Straight(60.0),
)
#: Chicanes and S-bends (15-30 m arcs either way, back to back).
CHICANE = (
    Straight(50.0),
    Arc(lane_centre_radius(15.0), 60.0, "left"),
    Arc(lane_centre_radius(15.0), 60.0, "right"),
    Straight(30.0),
    Arc(20.0, 70.0, "right"),
    Arc(20.0, 140.0, "left"),
    Arc(20.0, 70.0, "right"),
    Straight(40.0),
    Arc(30.0, 45.0, "left"),
    Arc(30.0, 45.0, "right"),
    Straight(60.0),
)


def osm_course(folder: Path, seg_m: float = 20.0, turns_deg: Sequence[float] = ()) -> Path:
    """A small OSM extract: a one-way two-lane road in three ways of 20 m segments, built with
    ``netconvert --osm-files`` (junction internal lanes where the ways meet)."""
    turns = list(turns_deg) or [0, 25, -30, 0, 35, 20, 0, -25, -30, 0, 30, 0, -20, 25, 0, 0]
    lat0, lon0 = 48.0, 11.0
    m_lat = 111_320.0
    m_lon = m_lat * math.cos(math.radians(lat0))
    xy = [np.zeros(2)]
    yaw = 0.0
    for turn in [0.0, *turns]:
        yaw += math.radians(turn)
        xy.append(xy[-1] + seg_m * np.array([math.cos(yaw), math.sin(yaw)]))
    nodes = "".join(
        f'<node id="{100 + i}" lat="{lat0 + p[1] / m_lat:.8f}" lon="{lon0 + p[0] / m_lon:.8f}"'
        ' version="1"/>\n'
        for i, p in enumerate(xy)
    )
    n = len(xy)
    cuts = [0, n // 3, 2 * n // 3, n - 1]
    ways = ""
    for w, (a, b) in enumerate(itertools.pairwise(cuts)):
        refs = "".join(f'<nd ref="{100 + i}"/>' for i in range(a, b + 1))
        ways += (
            f'<way id="{10 + w}" version="1">{refs}<tag k="highway" v="secondary"/>'
            '<tag k="oneway" v="yes"/><tag k="lanes" v="2"/></way>\n'
        )
    folder.mkdir(parents=True, exist_ok=True)
    osm = folder / "extract.osm"
    osm.write_text(f'<?xml version="1.0"?>\n<osm version="0.6">\n{nodes}{ways}</osm>\n')
    out = folder / "extract.net.xml"
    cmd = [
        str(build.netconvert_binary()), "--osm-files", osm.name, "--output-file", out.name,
        "--no-turnarounds", "true", "--precision", "4", "--no-warnings", "true",
        "--xml-validation", "never", "--default.lanewidth", str(LANE_WIDTH_M),
    ]  # fmt: skip
    proc = subprocess.run(cmd, cwd=folder, capture_output=True, text=True, timeout=120)
    if proc.returncode != 0:
        raise RuntimeError(proc.stderr)
    return out


def chain_route(net_file: Path) -> list[str]:
    """The edge ids of a network's single non-internal edge chain, in driving order."""
    import sumolib

    net = sumolib.net.readNet(str(net_file))
    edges = [e for e in net.getEdges() if e.getFunction() != "internal"]
    heads = [e for e in edges if not e.getIncoming()]
    assert len(heads) == 1, [e.getID() for e in heads]
    route = [heads[0]]
    while route[-1].getOutgoing():
        route.append(next(iter(route[-1].getOutgoing())))
    return [e.getID() for e in route]


def box_placements(track: Track, count: int = 3, gap_m: float = 40.0) -> list[tuple[str, float]]:
    """Boxes (lane, s [m]) in the middle of route edges (never in a junction: SUMO's stops
    need an edge), alternating lanes, in the course's middle part, at least gap_m apart."""
    starts = [*track.edge_start_s_m, track.length_m]
    mids = [0.5 * (a + b) for a, b in itertools.pairwise(starts) if b - a > 12.0]
    lo, hi = 0.3 * track.length_m, 0.85 * track.length_m
    out: list[tuple[str, float]] = []
    for s in mids:
        if lo <= s <= hi and (not out or s - out[-1][1] >= gap_m) and len(out) < count:
            out.append(("right" if len(out) % 2 == 0 else "left", round(float(s), 1)))
    return out


def scenario_text(
    net_file: Path,
    route: Sequence[str],
    length_m: float,
    lane: str = "right",
    boxes: bool | list[tuple[str, float]] = True,
) -> str:
    """A one-vehicle lane_keeping scenario on a course: boxes drawn in its middle part
    (True), at fixed places [(lane, s)], or none (False).

    The start stays on the start line (lateral and yaw jitter as in the base), so that lap
    times compare with the planner's ideal from the start line."""
    lo, hi = 0.35 * length_m, 0.9 * length_m - 20.0
    if boxes is True:
        obstacles = f'[obstacles]\ns_range_m = [{lo:.0f}.0, {hi:.0f}.0]\nlayout_set = "any"\n'
    elif boxes:
        obstacles = '[obstacles]\nmode = "fixed"\n' + "".join(
            f'[[obstacles.placements]]\nlane = "{ln}"\ns_m = {s_m}\n' for ln, s_m in boxes
        )
    else:
        obstacles = '[obstacles]\nmode = "none"\n'
    base = (build.HERE.parent / "scenarios" / "base_urban_track.toml").resolve()
    return (
        f'extends = "{base}"\nname = "course"\nlaps = 1\n'
        f'[track]\nnet = "{net_file.resolve()}"\nroute = {list(route)!r}\n'
        f"[start]\ns_jitter_m = 0.0\n"
        f'[[vehicles]]\nname = "blue"\nlane = "{lane}"\ndriver = "lane_keeping"\n'
        f"{obstacles}"
    )
