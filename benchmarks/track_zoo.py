"""Track zoo numbers: build time, course stats, the road model's margins, lane_keeping laps.

    python benchmarks/track_zoo.py --set test            # build + geometry table
    python benchmarks/track_zoo.py --set test --laps 2   # ... and lane_keeping races
    python benchmarks/track_zoo.py --set train --limit 20

Per course: length, tightest lane-centre radius of its arcs, angular junctions (polyline
vertices on a node), the road model's least margin (lane centre to the nearer border,
minus half the lane width: < 0 means the borders pinch the lane), and with --laps both
lanes' crashes and mean lap time of the scripted lane_keeping driver (no boxes).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from agents.runs.races import run_races
from cosim.scenario.loader import load_scenario
from cosim.scene.track import Track
from sumo_net.generator import Kink, draw_course
from sumo_net.scenario_text import scenario_text
from sumo_net.zoo import build_zoo_course, zoo_courses, zoo_entries


def margin_m(track: Track) -> float:
    """Least (lane centre to nearer border) - half lane width over both lanes [m]."""
    out = np.inf
    for k in range(track.n_lanes):
        d = track.lane_offsets_m[k]
        gap = np.minimum(d - track.right_border_d_m, track.left_border_d_m - d)
        out = min(out, float(np.min(gap - track.lane_widths_m[k] / 2)))
    return out


def drive(name: str, net: Path, route: tuple[str, ...], laps: int) -> dict[str, tuple]:
    """lane_keeping in both lanes: {lane: (crashes, finished, mean lap [s])}."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "s.toml"
        path.write_text(
            scenario_text(name, str(net), route, description=name, boxes=0), encoding="utf-8"
        )
        cfg = load_scenario(path)
        results = run_races(cfg, laps, 0, record=False)
    out = {}
    for lane in ("right", "left"):
        recs = [r for res in results for r in res.records if r.lane == lane]
        laps_s = [r.lap_time_s for r in recs if r.finished and r.lap_time_s is not None]
        out[lane] = (
            sum(r.crashes for r in recs),
            sum(r.finished for r in recs),
            float(np.mean(laps_s)) if laps_s else float("nan"),
        )
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--set", choices=("train", "test"), default="test")
    p.add_argument("--limit", type=int, default=None)
    p.add_argument("--laps", type=int, default=0, help="lane_keeping races per course")
    args = p.parse_args()
    entries = zoo_entries(args.set)[: args.limit]
    t0 = time.perf_counter()
    for e in entries:
        build_zoo_course(e)
    built_s = time.perf_counter() - t0
    print(f"{len(entries)} {args.set} courses built/fetched in {built_s:.1f} s")
    courses = [c for c in zoo_courses(args.set) if c.name != "urban_track"][: len(entries)]
    if args.set == "test" and args.limit is None:
        courses += [c for c in zoo_courses(args.set) if c.name == "urban_track"]
    head = "| course | length [m] | tightest lane radius [m] | angular junctions | margin [m] |"
    if args.laps:
        head += " right: crashes, finished, lap [s] | left: crashes, finished, lap [s] |"
    print(head)
    print("|---" * (head.count("|") - 1) + "|")
    for c in courses:
        track = Track.from_net(c.net_file, c.route)
        if c.name == "urban_track":
            radius, kinks = 15.0 - 1.75, 0  # sumo_net/design.py: 15 m at the road centre
        else:
            course = draw_course(int(c.name.split("_")[1]), entries[0].params, c.attempt)
            radius = course.min_lane_radius_m
            kinks = sum(1 for a in course.atoms if isinstance(a, Kink) and a.node)
        margin = margin_m(track)
        line = f"| {c.name} | {track.length_m:.0f} | {radius:.1f} | {kinks} | {margin:+.2f} |"
        if args.laps:
            res = drive(c.name, c.net_file, c.route, args.laps)
            for lane in ("right", "left"):
                cr, fin, lap = res[lane]
                line += f" {cr}, {fin}/{args.laps}, {lap:.1f} |"
        print(line, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
