"""Keeps SUMO in step with a batch of worlds: ids, world offsets, obstacles, SUMO's cars.

Each world of a batch lives on its own disjoint copy of the network (world `w`'s local
coordinates + `offsets[w]` = SUMO coordinates, ids prefixed ``w{w}_``), so B worlds
share one SUMO simulation (libsumo allows one per process). This module translates
between the worlds' local frame and SUMO's, through `cosim.sumo.bridge` only.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cosim.errors import SimulationError
from cosim.scene.others import SumoCars
from cosim.sumo.bridge import SumoBridge
from cosim.sumo.netcopy import replicate_network

_CHECK_EVERY = 64  # steps between full checks that SUMO still holds our obstacles
AV_TYPE = "coop_av"
OBSTACLE_TYPE = "coop_obstacle"
HUMAN_TYPE = "coop_human"


class SumoSync:
    """The batch's view of SUMO: one bridge, B network copies, per-world ids."""

    def __init__(
        self,
        net_file: Path,
        route: tuple[str, ...],
        n_worlds: int,
        *,
        step_length_s: float,
        vehicle_length_m: float,
        vehicle_width_m: float,
        top_speed_mps: float,
        gui: bool = False,
        fcd_output: Path | None = None,
        extra_args: tuple[str, ...] = (),
    ):
        self.n_worlds = n_worlds
        if n_worlds == 1:
            self.net_file = Path(net_file)
            self.offsets = np.zeros((1, 2))
            self._prefixes = [""]
        else:
            rep = replicate_network(net_file, n_worlds)
            self.net_file = rep.net_file
            self.offsets = np.asarray(rep.offsets, dtype=np.float64)
            self._prefixes = [rep.prefix(w) for w in range(n_worlds)]
        self.route = route
        self._local_min_x = _min_x(Path(net_file)) if n_worlds > 1 else 0.0
        self.step_length_s = step_length_s
        self._dims = (vehicle_length_m, vehicle_width_m, top_speed_mps)
        self.gui = gui
        self.fcd_output = fcd_output
        self.base_args = tuple(extra_args)  # the scenario's SUMO options (every start)
        self.extra_args = tuple(extra_args)  # these plus per-race outputs (set by the caller)
        self.bridge: SumoBridge | None = None
        self._controlled: set[str] = set()
        self._obstacles: dict[int, list[str]] = {w: [] for w in range(n_worlds)}
        self._exclude: frozenset[str] = frozenset()
        self._world_of: dict[str, int] = {}
        self._obstacle_serial = 0
        self._steps = 0

    # -- lifecycle -------------------------------------------------------------------
    def start(self, seed: int) -> None:
        """Start SUMO (or reload it with a new seed) and declare types and routes."""
        if self.bridge is None:
            bridge = SumoBridge(
                self.net_file,
                seed=seed,
                step_length_s=self.step_length_s,
                gui=self.gui,
                fcd_output=self.fcd_output,
                extra_args=self.extra_args,
            )
            bridge.start()  # on failure nothing is kept: a later start() tries again
            self.bridge = bridge
        else:
            self.bridge.fcd_output = self.fcd_output  # may change between races
            self.bridge.extra_args = tuple(self.extra_args)
            self.bridge.reset(seed)
        self._controlled.clear()
        self._obstacles = {w: [] for w in range(self.n_worlds)}
        self._exclude = frozenset()
        length, width, vmax = self._dims
        b = self.bridge
        b.add_vehicle_type(
            AV_TYPE, length_m=length, width_m=width, max_speed_mps=vmax, color=(0, 90, 255)
        )
        b.add_vehicle_type(
            HUMAN_TYPE, length_m=length, width_m=width, max_speed_mps=vmax, color=(0, 160, 60)
        )
        b.add_vehicle_type(
            OBSTACLE_TYPE, length_m=2.0, width_m=2.0, max_speed_mps=1.0, color=(120, 120, 120)
        )
        for w in range(self.n_worlds):
            b.add_route(self.route_id(w), [self.edge_id(w, e) for e in self.route])

    def close(self) -> None:
        """Close SUMO (safe twice)."""
        if self.bridge is not None:
            self.bridge.close()
            self.bridge = None

    # -- ids and frames --------------------------------------------------------------
    def edge_id(self, world: int, edge: str) -> str:
        """SUMO id of `edge` in world `world`'s network copy."""
        return f"{self._prefixes[world]}{edge}"

    def route_id(self, world: int) -> str:
        """SUMO id of world `world`'s course route."""
        return f"w{world}_course"

    def vehicle_id(self, world: int, name: str) -> str:
        """SUMO id of controlled vehicle `name` in world `world`."""
        return f"w{world}_{name}"

    def to_sumo(
        self, world: np.ndarray, x: np.ndarray, y: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Local -> SUMO coordinates."""
        off = self.offsets[world]
        return x + off[:, 0], y + off[:, 1]

    # -- background traffic (cosim.sumo.traffic asks; the ids are composed here) --------
    def traffic_id(self, world: int, tag: str) -> str:
        """SUMO id of a traffic car of world `world`: ``w{world}_{tag}``."""
        return f"w{world}_{tag}"

    def add_vehicle_type(self, type_id: str, **kwargs: Any) -> None:
        """Define a vehicle type in SUMO (`SumoBridge.add_vehicle_type`'s arguments)."""
        assert self.bridge is not None
        self.bridge.add_vehicle_type(type_id, **kwargs)

    def remove_vehicle(self, vid: str) -> None:
        """Remove a (traffic) vehicle from SUMO."""
        assert self.bridge is not None
        self.bridge.vehicles.remove(vid)

    def add_traffic_car(self, vid: str, **kwargs: Any) -> None:
        """Insert a SUMO-driven car (`SumoBridge.add_traffic_vehicle`'s arguments)."""
        assert self.bridge is not None
        self.bridge.vehicles.add_traffic_vehicle(vid, **kwargs)

    def road_position(self, world: int, x_m: float, y_m: float) -> tuple[str, float, int]:
        """SUMO's (edge, pos [m], lane) nearest to world `world`'s local point (x, y) [m]."""
        assert self.bridge is not None
        sx, sy = self.to_sumo(np.array([world]), np.array([x_m]), np.array([y_m]))
        return self.bridge.vehicles.road_position(float(sx[0]), float(sy[0]))

    def add_route_from(self, world: int, edge: str, edges: list[str]) -> str:
        """Add the route `edges` (SUMO ids) of world `world` that starts at `edge`; its id."""
        assert self.bridge is not None
        route_id = f"w{world}_from_{edge}"
        self.bridge.add_route(route_id, edges)
        return route_id

    def add_stop(self, vid: str, edge: str, pos_m: float, lane: int, duration_s: float) -> None:
        """A stop of a traffic car at (edge, pos, lane) for `duration_s` [s]."""
        assert self.bridge is not None
        self.bridge.vehicles.add_stop(vid, edge, pos_m, lane, duration_s)

    # -- controlled vehicles ---------------------------------------------------------
    def add_controlled(
        self, world: int, name: str, kind: str, x: float, y: float, yaw: float
    ) -> None:
        """Put a controlled vehicle into SUMO at a local pose."""
        assert self.bridge is not None
        vid = self.vehicle_id(world, name)
        if vid in self._controlled:
            return
        sx, sy = self.to_sumo(np.array([world]), np.array([x]), np.array([y]))
        self.bridge.vehicles.add_controlled(
            vid,
            route_id=self.route_id(world),
            type_id=HUMAN_TYPE if kind == "human" else AV_TYPE,
            x=float(sx[0]),
            y=float(sy[0]),
            yaw=float(yaw),
        )
        self._controlled.add(vid)
        self._world_of[vid] = world
        self._refresh_exclude()

    def remove_controlled(self, world: int, name: str) -> None:
        """Take a controlled vehicle out of SUMO (finished or waiting to respawn)."""
        assert self.bridge is not None
        vid = self.vehicle_id(world, name)
        if vid in self._controlled:
            self.bridge.vehicles.remove(vid)
            self._controlled.discard(vid)
            self._refresh_exclude()

    def move(
        self, ids: list[str], world: np.ndarray, x: np.ndarray, y: np.ndarray, yaw: np.ndarray
    ) -> None:
        """Push local poses of controlled vehicles to SUMO (applied at the next step)."""
        assert self.bridge is not None
        if not ids:
            return
        try:
            if self.n_worlds == 1:  # one world: its copy is the network itself (offset 0)
                self.bridge.vehicles.move_controlled(ids, x, y, yaw)
                return
            sx, sy = self.to_sumo(world, x, y)
            self.bridge.vehicles.move_controlled(ids, sx, sy, yaw)
        except SimulationError as err:
            raise self._explained(err) from None

    def move_front(self, ids: list[str], front_poses: Sequence[Sequence[float]]) -> None:
        """`move` for poses already converted to SUMO's frame and terms (front-bumper x, y
        [m], SUMO angle [deg]), as the world step's fused kernel writes them."""
        assert self.bridge is not None
        try:
            self.bridge.vehicles.move_front_poses(ids, front_poses)
        except SimulationError as err:
            raise self._explained(err) from None

    def controlled_length_m(self, kind: str) -> float:
        """Length [m] SUMO holds for a controlled vehicle of `kind` (its type's)."""
        assert self.bridge is not None
        return self.bridge.vehicles.type_dims(HUMAN_TYPE if kind == "human" else AV_TYPE)[0]

    # -- obstacles -------------------------------------------------------------------
    def set_obstacles(self, world: int, boxes: np.ndarray) -> list[str]:
        """Replace world `world`'s obstacles by boxes (M, 5): x, y, yaw, length, width."""
        assert self.bridge is not None
        for oid in self._obstacles[world]:
            self.bridge.vehicles.remove(oid)
        ids = []
        for x, y, yaw, length, width in boxes:
            self._obstacle_serial += 1
            oid = f"w{world}_obs{self._obstacle_serial}"
            sx, sy = self.to_sumo(np.array([world]), np.array([x]), np.array([y]))
            self.bridge.vehicles.add_obstacle(
                oid,
                x=float(sx[0]),
                y=float(sy[0]),
                yaw=float(yaw),
                length_m=float(length),
                width_m=float(width),
            )
            ids.append(oid)
        self._obstacles[world] = ids
        self._refresh_exclude()
        return ids

    def obstacle_poses(self, world: int) -> np.ndarray:
        """Local centre poses (M, 3) of world `world`'s obstacles as SUMO reports them."""
        assert self.bridge is not None
        out = np.zeros((len(self._obstacles[world]), 3))
        for i, oid in enumerate(self._obstacles[world]):
            x, y, yaw = self.bridge.vehicles.vehicle_pose(oid)
            out[i] = (x - self.offsets[world, 0], y - self.offsets[world, 1], yaw)
        return out

    def _refresh_exclude(self) -> None:
        obstacles = [o for ids in self._obstacles.values() for o in ids]
        self._exclude = frozenset(self._controlled) | frozenset(obstacles)

    # -- stepping --------------------------------------------------------------------
    def step(self) -> None:
        """Advance SUMO by one control step."""
        assert self.bridge is not None
        try:
            self.bridge.step()
        except SimulationError as err:
            raise self._explained(err) from None

    def _explained(self, err: SimulationError) -> SimulationError:
        """`err`, or a clearer one when SUMO itself is gone (closed or crashed mid-run)."""
        if self.bridge is not None and self.bridge.sumo_loaded():
            return err
        return SimulationError(
            "SUMO is no longer running (closed or crashed during the race; the world cannot "
            f"go on): {err}"
        )

    def check_obstacles(self) -> None:
        """SimulationError naming the obstacles SUMO no longer holds (removed behind our
        back: SUMO's cars would drive through boxes that the AVs still see and hit). A box
        still waiting to enter (its spot held by a car that crashed there a step ago and is
        moved away at this step) is not lost."""
        assert self.bridge is not None
        present = set(self.bridge.vehicles.vehicle_ids()) | set(self.bridge.vehicles.pending_ids())
        for w, ids in self._obstacles.items():
            lost = [o for o in ids if o not in present]
            if lost:
                raise SimulationError(
                    f"SUMO lost obstacle(s) {lost} of world {w}: the world has {len(ids)} "
                    f"boxes, SUMO {len(ids) - len(lost)} (removed by another TraCI client?)"
                )

    def read_cars(self) -> SumoCars:
        """SUMO's own vehicles (not controlled, not obstacles) in local coordinates.

        Also checks, cheaply, that SUMO still holds our obstacles: fewer vehicles than ours
        in the count SUMO returns, or every `_CHECK_EVERY` steps, a full look."""
        assert self.bridge is not None
        ids = self.bridge.vehicles.vehicle_ids()
        count = len(ids)
        self._steps += 1
        if count < len(self._exclude) or (
            self._steps % _CHECK_EVERY == 0 and any(self._obstacles.values())
        ):
            self.check_obstacles()
        if count == len(self._exclude):
            return SumoCars.empty()  # only ours are in the network: nothing to read
        v = self.bridge.vehicles.read_vehicles(self._exclude, ids)
        if not v.ids:
            return SumoCars.empty()
        if self.n_worlds == 1:  # one world: every car is in it, at offset 0
            world = np.zeros(len(v.ids), dtype=np.int64)
            return SumoCars(world, v.x, v.y, v.yaw, v.speed_mps, v.length_m, v.width_m, v.ids)
        world = self._worlds_of(v.ids, v.x)
        off = self.offsets[world]
        return SumoCars(
            world,
            v.x - off[:, 0],
            v.y - off[:, 1],
            v.yaw,
            v.speed_mps,
            v.length_m,
            v.width_m,
            v.ids,
        )

    def _worlds_of(self, ids: tuple[str, ...], x_sumo: np.ndarray) -> np.ndarray:
        """World of each SUMO vehicle (K,): cached ids at C level, the rest one by one."""
        worlds = list(map(self._world_of.get, ids))
        if None in worlds:
            xs = x_sumo.tolist()
            worlds = [
                self._world_from_id(vid, xs[i]) if w is None else w
                for i, (vid, w) in enumerate(zip(ids, worlds, strict=True))
            ]
        return np.array(worlds, dtype=np.int64)

    def _world_from_id(self, vid: str, x_sumo: float) -> int:
        """World of a SUMO vehicle: from its ``w{k}_`` id prefix, else from where it is."""
        w = self._world_of.get(vid)
        if w is None:
            head = vid.split("_", 1)[0]
            if head.startswith("w") and head[1:].isdigit() and int(head[1:]) < self.n_worlds:
                w = int(head[1:])
            elif self.n_worlds > 1:  # added without our prefix: the network copy it is on
                k = np.searchsorted(self.offsets[:, 0] + self._local_min_x, x_sumo, side="right")
                return int(np.clip(k - 1, 0, self.n_worlds - 1))  # not cached: it moves
            else:
                w = 0
            self._world_of[vid] = w
        return w


def _min_x(net_file: Path) -> float:
    """Smallest x [m] of a network's nodes and shapes (the left edge of a world's copy)."""
    import sumolib

    (xmin, _), _ = sumolib.net.readNet(str(net_file)).getBBoxXY()
    return float(xmin) - 50.0
