"""Helpers of the step-throughput benchmark: machine facts, timers, a cheap controller,
background traffic, the many-AV scenario files, and the two baselines that are not
coopdrive (bare libsumo, highway-env). `step_throughput.py` decides what is measured.
"""

from __future__ import annotations

import math
import os
import platform
import statistics
import sys
import time
import warnings
from collections.abc import Callable, Iterable
from importlib import metadata
from itertools import chain
from pathlib import Path
from typing import Any

import numpy as np

from agents.drivers.lane_keeping import G_MPS2, speed_profile
from cosim.sumo.sync import HUMAN_TYPE
from cosim.vehicle import dynamics
from cosim.world.batch import WorldBatch

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "scenarios"
URBAN_NET = REPO / "sumo_net" / "urban_track.net.xml"


# -- machine ---------------------------------------------------------------------------
def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "not installed"


def machine_info() -> dict[str, Any]:
    """CPU, Python and library versions of this machine (printed and saved with the numbers)."""
    model = platform.processor() or "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count() or 0
    libs = ("numpy", "numba", "libsumo", "gymnasium", "highway-env", "stable-baselines3", "torch")
    return {
        "cpu_model": model,
        "cpu_count": os.cpu_count(),
        "cpu_usable": usable,
        "load_avg_1min": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        **{lib: _version(lib) for lib in libs},
    }


def spread(values: Iterable[float]) -> dict[str, float]:
    """Median, min and max of repeated measurements (the machine is noisy: use the median)."""
    v = sorted(float(x) for x in values)
    if not v:
        return {"median": math.nan, "min": math.nan, "max": math.nan, "n": 0}
    return {"median": statistics.median(v), "min": v[0], "max": v[-1], "n": len(v)}


# -- timers ----------------------------------------------------------------------------
class Profiler:
    """Exclusive wall-clock time [s] per label: time in a nested timed call is charged to
    the inner label only, so the labels add up to at most the total."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self._child: list[float] = []  # per open call: time already charged to children

    def wrap(self, label: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        """`fn` with its exclusive time added to `label`."""
        seconds, child, now = self.seconds, self._child, time.perf_counter
        seconds.setdefault(label, 0.0)

        def timed(*args: Any, **kwargs: Any) -> Any:
            child.append(0.0)
            t0 = now()
            try:
                return fn(*args, **kwargs)
            finally:
                dt = now() - t0
                inner = child.pop()
                seconds[label] += dt - inner
                if child:
                    child[-1] += dt

        return timed

    def reset(self) -> None:
        """Zero every label."""
        for k in self.seconds:
            self.seconds[k] = 0.0


# -- a cheap controller ----------------------------------------------------------------
class CheapController:
    """Vectorised pure pursuit on each agent's lane with a curvature speed plan, a swerve
    around boxes in its lane and a brake for what the front rays see. It keeps the agents
    on the road at a few tens of microseconds per call and is never timed."""

    LOOKAHEAD_S = 0.45  # [s] pursuit distance per m/s
    LOOKAHEAD_MIN_M = 3.5
    SWERVE_BEFORE_M = 25.0  # change lane this far before a box in the own lane
    SWERVE_AFTER_M = 8.0  # ... and back this far after it
    SWERVE_SPEED_MPS = 7.0
    GAP_M = 7.0  # front-ray distance [m] at which the controller wants to stand still
    SPEED_GAIN = 0.6  # throttle per m/s of speed error

    def __init__(self, world: WorldBatch, speed_factor: float = 0.9):
        t, p = world.track, world.params
        self.world = world
        mu = p.tyre.mu_peak
        self.plan = np.stack(
            [
                speed_profile(
                    t.lane_curvature[k],
                    t.ds_m,
                    speed_factor * p.top_speed_mps,
                    0.7 * mu * G_MPS2,
                    0.5 * mu * G_MPS2,
                )
                for k in range(t.n_lanes)
            ]
        )
        self.g = (np.arange(world.B)[:, None] * world.V + world.agent_slots[None, :]).reshape(-1)
        self.world_of = world.vehicles.world_of[self.g]
        self.lane = world.vehicles.lane[self.g]
        self.front = np.flatnonzero(np.abs(np.degrees(world.ray_angles_rad)) <= 4.5)
        self.shape = (world.B, len(world.agent_slots), 2)

    def _boxes(self) -> np.ndarray:
        """(B, M, 2) obstacle s, d of every world, padded with s = -inf."""
        sd = self.world.obstacle_sd
        m = max((len(b) for b in sd), default=0)
        out = np.full((len(sd), max(m, 1), 2), -np.inf)
        for w, b in enumerate(sd):
            out[w, : len(b)] = b
        return out

    def actions(self) -> np.ndarray:
        """(B, A, 2) steer, throttle in [-1, 1] for the world's agents."""
        w, t, p, g = self.world, self.world.track, self.world.params, self.g
        st = w.vehicles.state[g]
        v = np.hypot(st[:, dynamics.VX], st[:, dynamics.VY])
        s = w.vehicles.s[g]
        s_t = s + self.LOOKAHEAD_MIN_M + self.LOOKAHEAD_S * v
        off = np.stack([np.interp(s_t, t.s, t.lane_offsets_m[k]) for k in range(2)])
        own = np.where(self.lane == 0, off[0], off[1])
        other = np.where(self.lane == 0, off[1], off[0])
        boxes = self._boxes()[self.world_of]  # (A, M, 2)
        box_lane = (boxes[..., 1] > 0.0).astype(np.int64)  # d > 0: left of the divider
        ahead = boxes[..., 0] - s[:, None]
        swerve = (
            (box_lane == self.lane[:, None])
            & (ahead < self.SWERVE_BEFORE_M)
            & (ahead > -self.SWERVE_AFTER_M)
        ).any(axis=1)
        d_t = np.where(swerve, other, own)
        tx, ty = t.point_at(s_t, d_t)
        dx, dy = tx - st[:, dynamics.X], ty - st[:, dynamics.Y]
        c, sn = np.cos(st[:, dynamics.YAW]), np.sin(st[:, dynamics.YAW])
        lx, ly = c * dx + sn * dy, -sn * dx + c * dy
        alpha = np.arctan2(ly, lx)
        delta = np.arctan2(2.0 * p.wheelbase_m * np.sin(alpha), np.maximum(np.hypot(lx, ly), 1e-3))
        steer = np.clip(delta / p.max_steer_rad, -1.0, 1.0)
        i0 = np.clip(np.rint(s / t.ds_m).astype(np.int64), 0, self.plan.shape[1] - 1)
        i1 = np.clip(np.rint((s + np.maximum(v, 2.0)) / t.ds_m).astype(np.int64), 0, len(t.s) - 1)
        v_t = np.minimum(self.plan[self.lane, i0], self.plan[self.lane, i1])
        v_t = np.where(swerve, np.minimum(v_t, self.SWERVE_SPEED_MPS), v_t)
        rays, hit = w.rays_m[g][:, self.front], w.ray_hit[g][:, self.front]
        gap = np.where(hit >= 0, rays, np.inf).min(axis=1)
        v_t = np.where(swerve, v_t, np.minimum(v_t, np.maximum(0.0, 0.8 * (gap - self.GAP_M))))
        throttle = np.clip(self.SPEED_GAIN * (v_t - v), -1.0, 1.0)
        return np.stack([steer, throttle], axis=1).reshape(self.shape)


class RandomActions:
    """Seeded random actions: steer in +-0.3, throttle in 0..1 (the brief's fallback)."""

    def __init__(self, shape: tuple[int, ...], seed: int = 0):
        self.rng = np.random.default_rng(seed)
        self.shape = shape

    def actions(self) -> np.ndarray:
        """A (B, A, 2) draw."""
        a = self.rng.uniform(0.0, 1.0, size=self.shape)
        a[..., 0] = 0.6 * a[..., 0] - 0.3
        return a


# -- background traffic ----------------------------------------------------------------
class BackgroundTraffic:
    """About `target` SUMO-driven cars on world 0's course: spread along the route after a
    reset (away from the AVs' start block and the boxes), topped up at the route's start
    as cars leave at its end. Cars that SUMO could not insert are removed, so no pending
    insertion is retried every step. `BareTraffic` does the same on a bare libsumo."""

    SPACING_MIN_M = 7.5  # car 3.6 m + SUMO's 2.5 m min gap + a little

    def __init__(self, world: WorldBatch | None, target: int, net_file: Any = None,
                 route: Any = None):  # fmt: skip
        import sumolib  # only here: edge and lane lengths of the net

        self.world, self.target = world, int(target)
        if world is not None:
            net_file, route = world.cfg.track.net, world.cfg.track.route
        net = sumolib.net.readNet(str(net_file))
        self.route = list(route)
        self.lane_len = [[ln.getLength() for ln in net.getEdge(e).getLanes()] for e in self.route]
        self.edge_s0 = np.concatenate([[0.0], np.cumsum([max(x) for x in self.lane_len])])[:-1]
        self.bridge: Any = None
        self.serial = 0
        self.pending: set[str] = set()
        self.alive: set[str] = set()
        self.present_sum = 0
        self.present_n = 0

    def _route(self, k: int) -> str:
        return f"bench_bg_r{k}"

    # what the traffic asks of the simulation (the world's bridge here, libsumo in BareTraffic)
    def _sim_add_route(self, route_id: str, k: int) -> None:
        w = self.world
        self.bridge.add_route(route_id, [w.sumo.edge_id(0, e) for e in self.route[k:]])

    def _sim_add(self, vid: str, route_id: str, pos_m: float, lane: int, speed: Any) -> None:
        self.bridge.vehicles.add_traffic_vehicle(
            vid, route_id=route_id, type_id=HUMAN_TYPE, depart_pos_m=pos_m,
            depart_lane=lane, depart_speed=speed,
        )  # fmt: skip

    def _sim_remove(self, vid: str) -> None:
        self.bridge.vehicles.remove(vid)

    def _present(self) -> set[str]:
        return set(self.world.geometry.sumo_cars.ids)

    def _add(self, k: int, pos_m: float, lane: int, speed: float | str) -> None:
        self.serial += 1
        vid = f"w0_bg{self.serial}"
        self._sim_add(vid, self._route(k), pos_m, lane, speed)
        self.pending.add(vid)

    def populate(self) -> None:
        """Spread `target` cars over both lanes of the course, after world.reset()."""
        w = self.world
        self.bridge = w.sumo.bridge
        boxes = w.obstacle_sd[0][:, 0] if len(w.obstacle_sd[0]) else np.zeros(0)
        self.spread(float(w.vehicles.s.max()) + 12.0, boxes)

    def spread(self, block_end_s: float, boxes_s: np.ndarray) -> None:
        """Spread `target` cars over both lanes from `block_end_s` [m] on, away from the
        boxes at `boxes_s` [m] along the course."""
        self.pending.clear()
        self.alive.clear()
        if self.target <= 0:
            return
        for k in range(len(self.route)):  # a no-op for routes the bridge already has
            self._sim_add_route(self._route(k), k)
        boxes = np.asarray(boxes_s, dtype=np.float64)
        free: list[tuple[int, float, int]] = []
        for k, lens in enumerate(self.lane_len):
            for lane, length in enumerate(lens[:2]):
                for pos in np.arange(self.SPACING_MIN_M, length - 2.0, 1.0):
                    s = self.edge_s0[k] + pos
                    if s < block_end_s or (len(boxes) and np.abs(boxes - s).min() < 8.0):
                        continue
                    free.append((k, float(pos), lane))
        # free holds candidate spots 1 m apart: spread the target evenly over them
        spacing = max(self.SPACING_MIN_M, len(free) / self.target)
        spots: list[tuple[int, float, int]] = []
        last: dict[tuple[int, int], float] = {}
        for k, pos, lane in free:
            if pos - last.get((k, lane), -1e9) >= spacing:
                spots.append((k, pos, lane))
                last[(k, lane)] = pos
        for k, pos, lane in spots[: self.target]:
            self._add(k, pos, lane, 0.0)

    def after_step(self) -> None:
        """Book-keeping after world.step(): drop failed insertions, top up at the start."""
        if self.target <= 0:
            return
        now = self._present()
        entered = self.pending & now
        self.alive |= entered
        stuck = self.pending - entered
        for vid in stuck:  # SUMO could not insert it at once: take it out, try later
            self._sim_remove(vid)
        self.pending.clear()
        self.alive &= now
        self.present_sum += len(self.alive)
        self.present_n += 1
        if len(self.alive) < self.target:
            for lane in (0, 1):
                self._add(0, 0.0, lane, "max")

    def mean_present(self) -> float:
        """Mean number of background cars in the network per step since the last call."""
        m = self.present_sum / self.present_n if self.present_n else 0.0
        self.present_sum = self.present_n = 0
        return m


class BareTraffic(BackgroundTraffic):
    """`BackgroundTraffic` on a bare libsumo (`api`), for the traffic floor: the same
    spread, ids, top-up and removal, the type a copy of SUMO's default with our size."""

    def __init__(self, api: Any, target: int, net_file: Any, route: Any) -> None:
        super().__init__(None, target, net_file, route)
        self.api = api
        self.ids: tuple[str, ...] = ()

    def _sim_add_route(self, route_id: str, k: int) -> None:
        if route_id not in self.api.route.getIDList():
            self.api.route.add(route_id, self.route[k:])

    def _sim_add(self, vid: str, route_id: str, pos_m: float, lane: int, speed: Any) -> None:
        self.api.vehicle.add(vid, route_id, typeID="human", depart="now", departLane=str(lane),
                             departPos=repr(float(pos_m)), departSpeed=str(speed))  # fmt: skip

    def _sim_remove(self, vid: str) -> None:
        self.api.vehicle.remove(vid)

    def _present(self) -> set[str]:
        return set(self.ids)


# -- many-AV scenarios -----------------------------------------------------------------
def write_many_av_scenario(folder: Path, n_avs: int) -> Path:
    """A scenario extending stage1_blue_solo.toml with `n_avs` agent AVs, alternately in the
    right and left lane, 8 m apart along the course (so none overlap)."""
    if n_avs < 1:
        raise ValueError(f"n_avs must be >= 1, got {n_avs}")
    base = (SCENARIOS / "stage1_blue_solo.toml").as_posix()
    lines = [f'extends = "{base}"', f'name = "bench_{n_avs}_avs"', ""]
    for i in range(n_avs):
        lines += [
            "[[vehicles]]",
            f'name = "av{i:02d}"',
            f'lane = "{"right" if i % 2 == 0 else "left"}"',
            'driver = "agent"',
            f"start_offset_m = {8.0 * i:.1f}",
            "",
        ]
    path = Path(folder) / f"bench_{n_avs}_avs.toml"
    path.write_text("\n".join(lines))
    return path


# -- the two baselines: bare libsumo and highway-env ------------------------------------
LAP_AV_IDS = ["w0_blue", "w0_red"]


def lap_poses() -> list[list[tuple[float, float, float]]]:
    """A lap at 8 m/s on each lane's centre line (blue right, red left) of the urban
    track, as SUMO front-bumper poses (x, y [m], angle [deg]) per control step."""
    from cosim.scenario.loader import load_scenario
    from cosim.scene.track import load_track
    from cosim.sumo.coords import centre_to_front_bumper, yaw_to_sumo_angle_deg
    from cosim.vehicle.params import vehicle_params

    cfg = load_scenario(SCENARIOS / "stage4_bidirectional.toml")
    p, t = vehicle_params(cfg.physics), cfg.track
    track = load_track(t.net, t.route, start_s_m=t.start_s_m,
                       finish_from_end_m=t.finish_from_end_m)  # fmt: skip
    s = np.arange(track.start_s_m, track.finish_s_m - 2.0, 8.0 * cfg.physics.control_dt_s)
    poses = []
    for lane in range(len(LAP_AV_IDS)):
        x, y, yaw = track.pose_on_lane(lane, s)
        xf, yf = centre_to_front_bumper(x, y, yaw, p.length_m)
        nav = yaw_to_sumo_angle_deg(yaw)
        poses.append(list(zip(xf.tolist(), yf.tolist(), np.asarray(nav).tolist(), strict=True)))
    return poses


def add_lap_avs(api: Any, route_id: str) -> None:
    """The two AVs of `lap_poses` into a bare libsumo, as the bridge adds controlled cars."""
    from cosim.scenario.loader import load_scenario
    from cosim.sumo.bridge import (
        LANE_CHANGE_MODE_CONTROLLED,
        SPEED_MODE_CONTROLLED,
        controlled_speed_factor,
        slowest_lane_mps,
    )
    from cosim.vehicle.params import vehicle_params

    p = vehicle_params(load_scenario(SCENARIOS / "stage4_bidirectional.toml").physics)
    api.vehicletype.copy("DEFAULT_VEHTYPE", "av")
    api.vehicletype.setLength("av", p.length_m)
    api.vehicletype.setWidth("av", p.width_m)
    api.vehicletype.setMaxSpeed("av", p.top_speed_mps)
    factor = controlled_speed_factor(p.top_speed_mps, slowest_lane_mps(api))
    for vid in LAP_AV_IDS:
        api.vehicle.add(vid, route_id, typeID="av", depart="now", departSpeed="0")
        api.vehicle.setSpeedMode(vid, SPEED_MODE_CONTROLLED)
        api.vehicle.setLaneChangeMode(vid, LANE_CHANGE_MODE_CONTROLLED)
        api.vehicle.setSpeedFactor(vid, factor)


def add_floor_boxes(api: Any, edge: str, stop_s: float, *, keep_lane: bool) -> None:
    """The two 2 m boxes of `FloorCase.FLOOR_BOXES` as stopped vehicles on `edge`, added
    the way the bridge adds obstacles (`keep_lane`: lane changes off, as the bridge sets)."""
    api.vehicletype.copy("DEFAULT_VEHTYPE", "box")
    api.vehicletype.setLength("box", 2.0)
    api.vehicletype.setWidth("box", 2.0)
    for i, (lane, pos) in enumerate(FloorCase.FLOOR_BOXES):
        box = f"w0_obs{i + 1}"
        api.route.add(f"r_{box}", [edge])
        api.vehicle.add(
            box,
            f"r_{box}",
            typeID="box",
            depart="now",
            departLane=str(lane),
            departPos=str(pos),
            departSpeed="0",
        )
        api.vehicle.setStop(box, edge, pos, lane, stop_s, 0)
        if keep_lane:
            api.vehicle.setLaneChangeMode(box, 0)


class FloorCase:
    """(a) bare libsumo: what coopdrive's stage-4 step asks of SUMO, and nothing else;
    with `obstacles`, also the stage-4 boxes as stopped SUMO vehicles (as the bridge adds
    them: a non-parking stop on the lane, for ever)."""

    FLOOR_BOXES = ((0, 10.0), (1, 20.0))  # (lane, front position [m] on the last edge, 25 m)

    def __init__(self, obstacles: bool = False) -> None:
        import libsumo

        from cosim.scenario.loader import load_scenario
        from cosim.sumo.bridge import (
            KEEP_ROUTE_FREE,
            MATCH_THRESHOLD_M,
            OBSTACLE_STOP_S,
        )

        cfg = load_scenario(SCENARIOS / "stage4_bidirectional.toml")
        t = cfg.track
        self.api = api = libsumo
        api.start([
            "sumo", "-n", str(URBAN_NET), "--seed", "1", "--step-length", "0.1",
            "--time-to-teleport", "-1", "--collision.action", "warn",
            "--no-step-log", "true", "--no-warnings", "true", "--begin", "0",
        ])  # fmt: skip
        api.route.add("course", list(t.route))
        self.ids, self.poses = LAP_AV_IDS, lap_poses()
        add_lap_avs(api, "course")
        if obstacles:
            add_floor_boxes(api, t.route[-1], OBSTACLE_STOP_S, keep_lane=True)
        self.move_args = (KEEP_ROUTE_FREE, MATCH_THRESHOLD_M)  # as the bridge: 2, 10 m
        self.k = 0
        self.n_agents = 2

    def run(self, n: int, seed: int = 0) -> dict[str, Any]:
        """n steps (continuing the endless lap; `seed` unused): move both cars, step, the
        bridge's id-list reads, pose reads."""
        api = self.api
        move, step = api._libsumo.vehicle_moveToXY, api.simulationStep  # as the bridge
        id_list, arrived = api.vehicle.getIDList, api.simulation.getArrivedIDList
        gp, ga = api.vehicle.getPosition, api.vehicle.getAngle
        ids, poses, lap = self.ids, self.poses, len(self.poses[0])
        keep_route, match_m = self.move_args
        now = time.perf_counter
        t0 = now()
        for i in range(self.k, self.k + n):
            j = i % lap
            for vid, pose in zip(ids, poses, strict=True):
                xf, yf, nav = pose[j]
                move(vid, "", -1, xf, yf, nav, keep_route, match_m)
            step()
            arrived()
            id_list()
            for vid in ids:
                gp(vid)
                ga(vid)
        elapsed = now() - t0
        self.k += n
        return {"elapsed_s": elapsed, "steps": n, "agent_steps": 2 * n}

    def close(self) -> None:
        """Close the simulation."""
        self.api.close()


class TrafficFloorCase:
    """Bare libsumo with about `n_cars` SUMO-driven cars (the same spread, ids, top-up and
    removals as the world's `BackgroundTraffic`, the 2 stage-4 boxes as stopped cars):
    each step is `simulationStep` plus every car's position, angle and speed read the
    cheapest way libsumo allows (the id list, then its compiled getters mapped over it)."""

    def __init__(self, n_cars: int = 100, avs: bool = False) -> None:
        import libsumo

        from cosim.scenario.loader import load_scenario
        from cosim.sumo.bridge import KEEP_ROUTE_FREE, MATCH_THRESHOLD_M, OBSTACLE_STOP_S
        from cosim.vehicle.params import vehicle_params

        cfg = load_scenario(SCENARIOS / "stage1_blue_solo.toml")
        self.p, t = vehicle_params(cfg.physics), cfg.track
        self.api = libsumo
        self.args = [
            "-n", str(URBAN_NET), "--step-length", "0.1", "--time-to-teleport", "-1",
            "--collision.action", "warn", "--no-step-log", "true", "--no-warnings", "true",
            "--begin", "0",
        ]  # fmt: skip
        self.route = list(t.route)
        self.stop_s = OBSTACLE_STOP_S
        self.traffic = BareTraffic(libsumo, n_cars, URBAN_NET, self.route)
        # the world's start block: start line + half the start jitter + a second AV + 12 m
        self.block_end_s = t.start_s_m + 0.5 * cfg.start.s_jitter_m + 8.0 + 12.0
        last0 = self.traffic.edge_s0[-1]
        self.boxes_s = np.array([last0 + pos - 1.0 for _, pos in FloorCase.FLOOR_BOXES])
        libsumo.start(["sumo", *self.args, "--seed", "1"])
        self.n_agents = 0
        self.poses = lap_poses() if avs else []
        self.move_args = (KEEP_ROUTE_FREE, MATCH_THRESHOLD_M)

    def _restart(self, seed: int) -> None:
        """Reload SUMO (as a world reset does) with the type, the boxes and the cars."""
        api, p = self.api, self.p
        api.load([*self.args, "--seed", str(1 + seed)])
        api.vehicletype.copy("DEFAULT_VEHTYPE", "human")
        api.vehicletype.setLength("human", p.length_m)
        api.vehicletype.setWidth("human", p.width_m)
        api.vehicletype.setMaxSpeed("human", p.top_speed_mps)
        add_floor_boxes(api, self.route[-1], self.stop_s, keep_lane=False)
        self.traffic.spread(self.block_end_s, self.boxes_s)
        if self.poses:
            add_lap_avs(api, self.traffic._route(0))

    def run(self, n: int, seed: int = 0) -> dict[str, Any]:
        """Reload with `seed`, then n steps: step + read (timed), traffic top-up (untimed)."""
        from libsumo import _libsumo as raw  # the compiled getters (no Python per call)

        self._restart(seed)
        step, id_list = self.api.simulationStep, raw.vehicle_getIDList
        gp, ga, gs = raw.vehicle_getPosition, raw.vehicle_getAngle, raw.vehicle_getSpeed
        fromiter, flat, f64 = np.fromiter, chain.from_iterable, np.float64
        tr, now, elapsed = self.traffic, time.perf_counter, 0.0
        move, poses, ours = raw.vehicle_moveToXY, self.poses, frozenset(LAP_AV_IDS)
        keep_route, match_m = self.move_args
        for i in range(n):
            t0 = now()
            for vid, lap in zip(LAP_AV_IDS, poses, strict=False):
                xf, yf, nav = lap[i % len(lap)]
                move(vid, "", -1, xf, yf, nav, keep_route, match_m)
            step()
            ids = id_list()
            k = len(ids)
            xy = fromiter(flat(map(gp, ids)), f64, 2 * k)
            angle = fromiter(map(ga, ids), f64, k)
            speed = fromiter(map(gs, ids), f64, k)
            elapsed += now() - t0
            tr.ids = [v for v in ids if v not in ours] if poses else ids
            tr.after_step()
        del xy, angle, speed
        return {"elapsed_s": elapsed, "steps": n, "agent_steps": n,
                "background_cars": tr.mean_present()}  # fmt: skip

    def close(self) -> None:
        """Close the simulation."""
        self.api.close()


class HighwayCase:
    """(d) highway-env racetrack-v0 with random actions; env.step() is timed."""

    def __init__(self) -> None:
        import gymnasium
        import highway_env  # noqa: F401  (registers the envs)

        warnings.filterwarnings("ignore")  # after the imports: gymnasium sets its own filter

        self.env = gymnasium.make("racetrack-v0")
        self.env.action_space.seed(0)
        self.n_agents = 1

    def run(self, n: int, seed: int = 0) -> dict[str, Any]:
        """Reset with `seed`, then n env steps; episode resets are untimed."""
        env, now, elapsed = self.env, time.perf_counter, 0.0
        env.reset(seed=seed)
        for _ in range(n):
            a = env.action_space.sample()
            t0 = now()
            _, _, term, trunc, _ = env.step(a)
            elapsed += now() - t0
            if term or trunc:
                env.reset()
        return {"elapsed_s": elapsed, "steps": n, "agent_steps": n}

    def close(self) -> None:
        """Close the env."""
        self.env.close()
