"""The lanes of a route read from a SUMO `.net.xml` (sumolib): the route's edges and the
junction lanes between them, each lane's pieces chained into one line, edge start
positions. `cosim.scene.track.Track.from_net` builds the track from them."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from cosim.errors import NetworkError
from cosim.scene import polyline as geo
from cosim.scene import projection as proj

_JOIN_TOL_M = 1e-3  # points closer than this are merged when lane pieces are chained [m]
_SPUR_M = 2.0  # a back-step shorter than this is a piece overlap, not road [m]
Piece = tuple[np.ndarray, float]  # (M, 2) lane shape [m] and its width [m]


def lane_shape(lane: Any) -> np.ndarray:
    """A sumolib lane's shape as an (M, 2) array [m]; NetworkError if not finite."""
    shape = np.asarray([p[:2] for p in lane.getShape()], dtype=np.float64)
    if not np.isfinite(shape).all():
        raise NetworkError(f"lane {lane.getID()!r} has a shape with NaN or inf coordinates")
    return shape


def read_net(net_file: Path) -> Any:
    """sumolib network with internal (junction) lanes; NetworkError if missing or unreadable."""
    if not net_file.is_file():
        raise NetworkError(f"network file not found: {net_file}")
    import sumolib

    try:
        return sumolib.net.readNet(str(net_file), withInternal=True)
    except Exception as exc:  # sumolib raises bare SAX / value errors on bad files
        raise NetworkError(f"{net_file}: not a readable SUMO network: {exc}") from exc


def route_edges(net: Any, net_file: Path, route: tuple[str, ...]) -> list[Any]:
    """The route's sumolib edges, checked: known, not internal, consecutive ones connected."""
    if not route:
        raise NetworkError(f"{net_file}: route is empty")
    edges = []
    for eid in route:
        if not net.hasEdge(eid):
            raise NetworkError(f"{net_file}: route edge {eid!r} is not in the network")
        edge = net.getEdge(eid)
        if edge.getFunction() == "internal":
            raise NetworkError(f"{net_file}: route edge {eid!r} is an internal junction edge")
        if edge.getLaneNumber() < 1:
            raise NetworkError(f"{net_file}: route edge {eid!r} has no lanes")
        edges.append(edge)
    for a, b in itertools.pairwise(edges):
        if not a.getConnections(b):
            raise NetworkError(
                f"{net_file}: route edges {a.getID()!r} -> {b.getID()!r} are not connected"
            )
    return edges


def via_lanes(net: Any, edge: Any, lane_idx: int, nxt: Any, nxt_idx: int) -> list[Any]:
    """Internal lanes from edge's lane_idx to nxt's nxt_idx, in order (empty if none)."""
    for conn in edge.getConnections(nxt):
        if conn.getFromLane().getIndex() != lane_idx or conn.getToLane().getIndex() != nxt_idx:
            continue
        chain: list[Any] = []
        via = conn.getViaLaneID()
        while via and len(chain) < 16:
            lane = net.getLane(via)
            chain.append(lane)
            via = ""
            for out in lane.getOutgoing():
                if out.getToLane().getEdge() is nxt and out.getViaLaneID():
                    via = out.getViaLaneID()
        return chain
    return []


def lane_pieces(net: Any, edges: list[Any], pick: Callable[[Any], int]) -> list[Piece]:
    """Shapes and widths of lane pick(edge) of each edge, with junction lanes in between."""
    pieces: list[Piece] = []
    for i, edge in enumerate(edges):
        lane = edge.getLanes()[pick(edge)]
        pieces.append((lane_shape(lane), float(lane.getWidth())))
        if i + 1 < len(edges):
            nxt = edges[i + 1]
            for via in via_lanes(net, edge, pick(edge), nxt, pick(nxt)):
                pieces.append((lane_shape(via), float(via.getWidth())))
    return pieces


def chain_pieces(pieces: list[Piece]) -> tuple[np.ndarray, np.ndarray]:
    """Join pieces into one polyline with SUMO's own vertices and the width of each segment.

    Consecutive pieces share their end points (SUMO joins lanes exactly); a gap between two
    pieces becomes a straight segment.
    """
    pts: list[np.ndarray] = []
    wid: list[np.ndarray] = []
    for shape, width in pieces:
        if shape.shape[0] < 2 or geo.arc_length(shape)[-1] <= _JOIN_TOL_M:
            continue
        poly = geo.dedupe(shape, _JOIN_TOL_M)
        pts.append(poly)
        wid.append(np.full(poly.shape[0], width))
    if not pts:
        raise NetworkError("route lanes have zero length")
    allp, allw = np.concatenate(pts), np.concatenate(wid)
    keep = np.concatenate([[True], np.hypot(*np.diff(allp, axis=0).T) > _JOIN_TOL_M])
    allp, allw = drop_reversals(allp[keep], allw[keep])
    return allp, allw[:-1]


def edge_starts(ref: np.ndarray, s: np.ndarray, nrm: np.ndarray, edges: list[Any]) -> np.ndarray:
    """s [m] of the first point of each route edge's lane 0 (where on the course it starts)."""
    firsts = np.array([lane_shape(e.getLanes()[0])[0] for e in edges])
    ps, _, _ = proj.project_points(ref, s, firsts, normals=nrm)
    return np.maximum.accumulate(np.clip(ps, 0.0, s[-1]))


def drop_reversals(pts: np.ndarray, wid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Remove the short back-steps SUMO leaves where a lane overlaps the next piece (a lane
    end past the junction lane's start on the inside of a curve): vertices where the line
    turns back by more than 100 deg next to a segment shorter than _SPUR_M."""
    cos_lim = math.cos(math.radians(100.0))
    while len(pts) > 2:
        seg = np.diff(pts, axis=0)
        length = np.hypot(seg[:, 0], seg[:, 1])
        u = seg / length[:, None]
        dots = np.einsum("ij,ij->i", u[:-1], u[1:])
        short = np.minimum(length[:-1], length[1:]) < _SPUR_M
        bad = np.flatnonzero((dots < cos_lim) & short)
        if bad.size == 0:
            break
        i = int(bad[0]) + 1  # the vertex where it turns back
        pts, wid = np.delete(pts, i, axis=0), np.delete(wid, i)
    return pts, wid
