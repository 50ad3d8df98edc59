"""Where a stage-1 policy crashes: one row per crash of the trainee in the races of a
scenario (position along the course, lane, what was hit, the nearest box and its lane,
what the forward rays saw one step before). Probe tool of issue 12, not part of the
package.

    python docs/probes/pure_ppo_stage1_recipe/crash_sites.py POLICY.npz \
        [--scenario scenarios/validation/stage1_val.toml] [--laps 20] [--seed 7]
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

from agents.runs.races import run_races
from agents.training.evaluation import with_policies
from cosim.scenario.loader import load_scenario

COLUMNS = [
    "race", "kind", "s_m", "d_m", "lane", "speed_mps", "box_s_m", "box_lane", "box_ahead_m",
    "box_in_assigned_lane", "min_front_ray_m",
]  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """Race the policy and print one CSV row per crash, then a summary line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policy")
    ap.add_argument("--scenario", default="scenarios/validation/stage1_val.toml")
    ap.add_argument("--vehicle", default="blue")
    ap.add_argument("--laps", type=int, default=20)
    ap.add_argument("--seed", type=int, default=7)
    args = ap.parse_args(argv)
    cfg = with_policies(load_scenario(args.scenario), {args.vehicle: Path(args.policy)})
    v = [x.name for x in cfg.vehicles].index(args.vehicle)
    own_lane = {"right": 0, "left": 1}[cfg.vehicles[v].lane]  # the lane it is assigned
    rows: list[list[object]] = []
    prev: dict[str, object] = {}
    race = [0]

    def on_step(world) -> None:
        c = int(world.crashes[v].sum())
        if prev.get("race") != race[0]:
            prev.update(race=race[0], crashes=0)
        if c > int(prev["crashes"]) and "pose" in prev:
            kind = ["", "border", "obstacle", "vehicle"][int(np.argmax(world.crashes[v][1:])) + 1]
            x, y, speed, rays = prev["pose"]
            tr = world.track
            s, d, _ = tr.project(np.array([[x, y]]))
            lane = int(tr.lane_of(s, d)[0])
            boxes = world.obstacle_boxes[0]
            bs, bd, _ = tr.project(np.ascontiguousarray(boxes[:, :2]).reshape(-1, 2))
            best = None
            for k in range(len(boxes)):
                ahead = float(bs[k] - s[0])
                if -3.0 < ahead < 60.0 and (best is None or ahead < best[0]):
                    best = (ahead, float(bs[k]), int(tr.lane_of(bs[k : k + 1], bd[k : k + 1])[0]))
            front = float(np.min(rays[5:10]))  # the rays within +-8 deg of the heading
            rows.append([
                race[0], kind, round(float(s[0]), 1), round(float(d[0]), 2), lane,
                round(speed, 2), "" if best is None else round(best[1], 1),
                "" if best is None else best[2], "" if best is None else round(best[0], 1),
                "" if best is None else best[2] == own_lane, round(front, 1),
            ])  # fmt: skip
            prev["crashes"] = c
        st = world.state[v]
        from cosim.vehicle import dynamics

        prev["pose"] = (
            float(st[dynamics.X]), float(st[dynamics.Y]),
            float(np.hypot(st[dynamics.VX], st[dynamics.VY])), world.rays_m[v].copy(),
        )  # fmt: skip

    def on_race(res) -> None:
        race[0] += 1
        prev.pop("pose", None)

    run_races(cfg, args.laps, args.seed, record=False, on_step=on_step, on_race=on_race)
    w = csv.writer(sys.stdout)
    w.writerow(COLUMNS)
    w.writerows(rows)
    own = sum(r[9] is True for r in rows)
    print(f"# {len(rows)} crashes, {own} at a box in the car's assigned lane", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
