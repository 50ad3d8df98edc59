"""Background traffic of a world batch: SUMO-driven cars from the scenario's [traffic].

Flows insert cars at the course start as a seeded Poisson process (one Bernoulli draw
per flow, world and step: rate * dt); single cars enter at a place and time and may stop
for a while (dynamic obstacles). Each world gets its own cars on its own network copy;
SUMO's car-following models drive them, and they react to the AVs (which are in SUMO).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from cosim.scenario.schema import LANE_INDEX
from cosim.scenario.traffic_tables import TrafficConfig, TrafficScatterConfig
from cosim.scene.track import Track
from cosim.sumo.sync import SumoSync


class TrafficManager:
    """Inserts and clears the SUMO cars of every world."""

    def __init__(self, cfg: TrafficConfig, sumo: SumoSync, track: Track, dt_s: float):
        self.cfg = cfg
        self.sumo = sumo
        self.track = track
        self.dt_s = dt_s
        self.n_worlds = sumo.n_worlds
        self._rate = np.array([f.vehicles_per_hour / 3600.0 * dt_s for f in cfg.flows])
        self._pending: list[list[int]] = [[] for _ in range(self.n_worlds)]
        self._ids: list[set[str]] = [set() for _ in range(self.n_worlds)]
        self._serial = 0

    @property
    def active(self) -> bool:
        """True if the scenario has any background traffic."""
        return bool(self.cfg.flows or self.cfg.cars or self.cfg.scatter)

    def declare_types(self) -> None:
        """Define the scenario's vehicle types in SUMO (after each SUMO start)."""
        for t in self.cfg.vtypes:
            self.sumo.add_vehicle_type(
                f"traffic_{t.id}",
                length_m=t.length_m,
                width_m=t.width_m,
                max_speed_mps=t.max_speed_mps,
                color=(230, 160, 0),
                car_follow_model=t.car_follow_model,
                params={
                    "accel": t.accel_mps2,
                    "decel": t.decel_mps2,
                    "tau": t.tau_s,
                    "minGap": t.min_gap_m,
                    "sigma": t.sigma,
                    "speedFactor": t.speed_factor,
                    "speedDev": t.speed_dev,
                },
            )
        self._ids = [set() for _ in range(self.n_worlds)]
        self._serial = 0  # a fresh SUMO: ids start again, so a seeded run repeats exactly

    def reset_world(self, w: int, present: set[str]) -> None:
        """Remove world w's cars (those still in SUMO: `present`) and re-arm its cars."""
        for vid in self._ids[w] & present:
            self.sumo.remove_vehicle(vid)
        self._ids[w] = set()
        self._pending[w] = list(range(len(self.cfg.cars)))

    def scatter_world(
        self, w: int, rng: np.random.Generator, boxes: Sequence[tuple[int, float]] = ()
    ) -> int:
        """Spread world w's [traffic.scatter] cars (drawn from `rng`), none within
        `BOX_CLEARANCE_M` of a box (lane, s) of its lane; the number spread."""
        if self.cfg.scatter is None:
            return 0
        spots = scatter_spots(self.cfg.scatter, self.track, rng, boxes)
        for k, (lane, s_m) in enumerate(spots):
            self._insert_at(w, f"scatter{k}_", self.cfg.scatter.vtype, lane, s_m,
                            self.cfg.scatter.speed_mps)  # fmt: skip
        return len(spots)

    def step(self, time_s: np.ndarray, rng: np.random.Generator) -> None:
        """Insert this step's cars; `time_s` (B,) is each world's episode time [s]."""
        if self.cfg.flows:
            draws = rng.random((self.n_worlds, len(self.cfg.flows)))
            for w, f in zip(*np.nonzero(draws < self._rate[None, :]), strict=True):
                flow = self.cfg.flows[f]
                if flow.begin_s <= time_s[w] < flow.end_s:
                    self._insert_flow_car(int(w), int(f), rng)
        for w in range(self.n_worlds):
            due = [c for c in self._pending[w] if self.cfg.cars[c].depart_s <= time_s[w] + 1e-9]
            for c in due:
                self._insert_car(w, c)
                self._pending[w].remove(c)

    def _new_id(self, w: int, tag: str) -> str:
        self._serial += 1
        vid = self.sumo.traffic_id(w, f"{tag}{self._serial}")
        self._ids[w].add(vid)
        return vid

    def _insert_flow_car(self, w: int, f: int, rng: np.random.Generator) -> None:
        flow = self.cfg.flows[f]
        lane: int | str = flow.depart_lane
        if lane in LANE_INDEX:
            lane = LANE_INDEX[str(lane)]
        elif lane == "random":
            lane = int(rng.integers(0, 2))
        self.sumo.add_traffic_car(
            self._new_id(w, f"flow{f}_"),
            route_id=self.sumo.route_id(w),
            type_id=f"traffic_{flow.vtype}",
            depart_pos_m=0.0,
            depart_lane=lane,
            depart_speed=flow.depart_speed_mps,
        )

    def _road(self, w: int, lane: int, s_m: float) -> tuple[str, float, int]:
        """SUMO (edge, pos, lane) at arc length s_m of a lane; a spot in a (tiny) junction
        moves up to 2 m along the lane onto an edge."""
        for ds in (0.0, 1.0, -1.0, 2.0, -2.0):
            x, y, _ = self.track.pose_on_lane(lane, s_m + ds)
            road = self.sumo.road_position(w, float(x), float(y))
            if not road[0].startswith(":"):
                return road
        return road

    def _insert_at(
        self, w: int, tag: str, vtype: str, lane: int, s_m: float, speed_mps: float
    ) -> tuple[str, list[str], str] | None:
        """A car of `vtype` entering lane `lane` at arc length `s_m` of world w's course:
        (its id, its route, its edge), or None if the spot is not on a route edge."""
        edge, pos, lane_idx = self._road(w, lane, s_m)
        route = [self.sumo.edge_id(w, e) for e in self.track.route]
        if edge not in route:
            return None
        route_id = self.sumo.add_route_from(w, edge, route[route.index(edge) :])
        vid = self._new_id(w, tag)
        self.sumo.add_traffic_car(
            vid,
            route_id=route_id,
            type_id=f"traffic_{vtype}",
            depart_pos_m=pos,
            depart_lane=lane_idx,
            depart_speed=speed_mps,
        )
        return vid, route[route.index(edge) :], edge

    def _insert_car(self, w: int, c: int) -> None:
        car = self.cfg.cars[c]
        lane = LANE_INDEX[car.lane]
        placed = self._insert_at(w, f"car_{car.id}_", car.vtype, lane, car.s_m, car.speed_mps)
        if placed is None:
            raise ValueError(f"[traffic.cars] {car.id!r}: s_m = {car.s_m:g} is not on the course")
        vid, route, _ = placed
        if car.stop_s_m is not None:
            s_edge, s_pos, s_lane = self._road(w, lane, car.stop_s_m)
            if s_edge in route and math.isfinite(car.stop_duration_s):
                self.sumo.add_stop(vid, s_edge, s_pos, s_lane, car.stop_duration_s)


BOX_CLEARANCE_M = 15.0  # [m] no scattered car this close to a box of its lane (SUMO
# would insert it into the stopped box vehicle and remove both)


def scatter_spots(
    cfg: TrafficScatterConfig,
    track: Track,
    rng: np.random.Generator,
    boxes: Sequence[tuple[int, float]] = (),
) -> list[tuple[int, float]]:
    """(lane, arc length [m]) of one world's scattered cars: a count drawn from
    cfg.count, each on its own slot of a min_gap_m grid per lane (so no two cars of a lane
    are closer), from clear_of_start_m past the start line to 5 m before the route end,
    none within BOX_CLEARANCE_M of a box (lane, s) of its lane."""
    lo, hi = cfg.count
    n = int(rng.integers(lo, hi + 1))
    first = track.start_s_m + cfg.clear_of_start_m
    grid = np.arange(first, track.length_m - 5.0, cfg.min_gap_m)
    slots = [
        (lane, float(s))
        for lane in (0, 1)
        for s in grid
        if all(bl != lane or abs(bs - s) > BOX_CLEARANCE_M for bl, bs in boxes)
    ]
    if n == 0 or not slots:
        return []
    pick = rng.choice(len(slots), size=min(n, len(slots)), replace=False)
    return sorted(slots[int(i)] for i in pick)
