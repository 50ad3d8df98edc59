"""A small OSM extract written by the tests: a one-way two-lane road in three ways.

The road runs east in 20 m segments and turns at polyline vertices of 20-40 degrees (what
real OSM ways look like); a two-way one-lane side street joins it in the middle.
"""

from __future__ import annotations

import math
from pathlib import Path

LAT0, LON0 = 48.0, 11.0
_M_PER_DEG_LAT = 111_320.0


def _latlon(x: float, y: float) -> tuple[float, float]:
    lat = LAT0 + y / _M_PER_DEG_LAT
    lon = LON0 + x / (_M_PER_DEG_LAT * math.cos(math.radians(LAT0)))
    return lat, lon


def main_road_xy() -> list[tuple[float, float]]:
    """Vertices of the two-lane road: 20 m segments, heading changes of 20-40 degrees."""
    turns_deg = [0, 0, 0, 30, 0, 0, -40, 0, 0, 25, 0, 0, 0, -20, 0, 0, 35, 0, 0, 0, 0]
    x = y = yaw = 0.0
    pts = [(x, y)]
    for t in turns_deg:
        yaw += math.radians(t)
        x, y = x + 20.0 * math.cos(yaw), y + 20.0 * math.sin(yaw)
        pts.append((x, y))
    return pts


def write_osm(path: Path, *, two_lane: bool = True, both_ways: bool = False) -> Path:
    """Write the extract; two_lane=False gives the same roads with one lane each way,
    both_ways=True a two-way road with two lanes each way (OSM lanes=4)."""
    pts = main_road_xy()
    nodes = [(i + 1, *_latlon(x, y)) for i, (x, y) in enumerate(pts)]
    side = [(100, *_latlon(pts[10][0] + 5.0, pts[10][1] - 60.0))]
    thirds = [range(0, 8), range(7, 15), range(14, len(pts))]
    lanes = (
        '<tag k="oneway" v="yes"/><tag k="lanes" v="2"/>'
        if two_lane
        else ('<tag k="lanes" v="2"/>')
    )
    if both_ways:
        lanes = '<tag k="lanes" v="4"/>'
    lines = ['<?xml version="1.0" encoding="UTF-8"?>', '<osm version="0.6" generator="test">']
    lat = [n[1] for n in nodes + side]
    lon = [n[2] for n in nodes + side]
    lines.append(
        f'<bounds minlat="{min(lat) - 1e-3}" minlon="{min(lon) - 1e-3}" '
        f'maxlat="{max(lat) + 1e-3}" maxlon="{max(lon) + 1e-3}"/>'
    )
    for nid, la, lo in nodes + side:
        lines.append(f'<node id="{nid}" version="1" lat="{la:.8f}" lon="{lo:.8f}"/>')
    for k, rng in enumerate(thirds):
        refs = "".join(f'<nd ref="{i + 1}"/>' for i in rng)
        lines.append(
            f'<way id="{10 + k}" version="1">{refs}<tag k="highway" v="primary"/>{lanes}</way>'
        )
    lines.append(
        '<way id="20" version="1"><nd ref="100"/><nd ref="11"/>'
        '<tag k="highway" v="residential"/><tag k="lanes" v="1"/></way>'
    )
    lines.append("</osm>")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path
