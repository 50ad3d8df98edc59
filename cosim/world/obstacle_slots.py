"""Where obstacle boxes may stand on a course: everywhere on its edges, never in a junction.

SUMO refuses a stopped vehicle on a junction's internal lane, so each lane's junction
crossings (the internal lanes between consecutive route edges) are blocked, widened by
half a box and a margin, on the track's arc length s. The rest of the course between the
start area and the finish is open: straights, curves, either side of every junction.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from cosim.scene.track import Track
from cosim.world.layout import Slots

MARGIN_M = 1.0  # [m] extra space kept between a box's end and a junction


def _internal_shapes(net_file: str, route: tuple[str, ...], lane: int) -> list[np.ndarray]:
    """Shapes (M, 2) of the internal lanes lane `lane` crosses between route edges."""
    import sumolib

    net: Any = sumolib.net.readNet(net_file, withInternal=True)
    out = []
    for a, b in itertools.pairwise(route):
        ea, eb = net.getEdge(a), net.getEdge(b)
        la = min(lane, ea.getLaneNumber() - 1)
        lb = min(lane, eb.getLaneNumber() - 1)
        for conn in ea.getConnections(eb):
            if conn.getFromLane().getIndex() != la or conn.getToLane().getIndex() != lb:
                continue
            via = conn.getViaLaneID()
            while via:
                vl = net.getLane(via)
                out.append(np.asarray([p[:2] for p in vl.getShape()], dtype=np.float64))
                nxt = [c for c in vl.getOutgoing() if c.getViaLaneID()]
                via = nxt[0].getViaLaneID() if nxt else ""
    return out


def junction_spans_m(track: Track, lane: int) -> list[tuple[float, float]]:
    """(start, end) arc lengths [m] of lane `lane`'s junction crossings on the track."""
    spans = []
    for shape in _internal_shapes(str(track.net_file), track.route, lane):
        if len(shape) == 0:
            continue
        s, _, _ = track.project(shape)
        spans.append((float(np.min(s)), float(np.max(s))))
    return spans


def course_slots(track: Track, lo_m: float, hi_m: float, box_length_m: float) -> Slots:
    """Open positions of box centres: [lo_m, hi_m] less each lane's widened junctions."""
    pad = box_length_m / 2 + MARGIN_M
    blocked = tuple(
        tuple((a - pad, b + pad) for a, b in junction_spans_m(track, k))
        for k in range(track.n_lanes)
    )
    return Slots(float(lo_m), float(hi_m), blocked)
