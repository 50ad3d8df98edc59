"""Vehicle commands of the SUMO bridge: controlled vehicles, obstacles, traffic, reading.

A mixin of `cosim.sumo.bridge.SumoBridge` (which owns the libsumo / traci module as
``self._api``); nothing here imports libsumo, so the bridge stays the only module that
does. Poses cross to SUMO only through `cosim.sumo.coords`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from itertools import chain, filterfalse
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from cosim.errors import SimulationError
from cosim.sumo.coords import (
    centre_to_front_bumper,
    front_bumper_to_centre,
    pose_to_sumo,
    sumo_angle_deg_to_yaw,
    sumo_poses_to_centres,
    yaw_to_sumo_angle_deg,
)
from cosim.sumo.types import ControlledRecord, SumoVehicles

SPEED_MODE_CONTROLLED = 32  # all of SUMO's speed checks off: our dynamics decide the speed
LANE_CHANGE_MODE_CONTROLLED = 0  # SUMO never changes a controlled vehicle's lane
# SUMO reports a moved vehicle's speed (from its displacement) capped at speed limit *
# speed factor: a large factor leaves only the type's max speed as the cap
CONTROLLED_SPEED_FACTOR = 10.0
KEEP_ROUTE_FREE = 2  # moveToXY: exact pose, any lane or off-road, route adapted
# moveToXY looks for lanes within this radius [m] to map the pose onto; the default (100 m)
# makes SUMO scan every long edge nearby (measured 41 us -> 24 us per call on the urban
# track); a controlled vehicle is always within a few metres of a lane or off the road
MATCH_THRESHOLD_M = 10.0
OBSTACLE_STOP_S = 1e6  # [s] how long an obstacle's stop lasts (for ever, in practice)
_INVALID = -1e9  # SUMO reports -1073741824 for the position of a vehicle not on a lane

_FEW = 8  # up to this many moved vehicles, convert poses with math instead of numpy


def _bad_shapes(n: int, x: ArrayLike, y: ArrayLike, yaw: ArrayLike) -> ValueError:
    return ValueError(
        f"move_controlled: x, y, yaw need shape ({n},), got "
        f"{np.shape(x)}, {np.shape(y)}, {np.shape(yaw)}"
    )


def _non_finite(vid: str) -> ValueError:
    return ValueError(f"move_controlled: non-finite pose for vehicle {vid!r}")


_EMPTY = SumoVehicles(
    (), *(np.zeros(0, dtype=np.float64) for _ in range(6)), type_ids=()
)  # fmt: skip


class VehicleCommands:
    """Vehicle-level SUMO commands (see the module docstring)."""

    _api: Any
    _errors: tuple[type[BaseException], ...]

    def _dims_of_type(self, type_id: str) -> tuple[float, float]:
        dims = self._type_dims.get(type_id)
        if dims is None:
            vt = self._api.vehicletype
            try:
                dims = (float(vt.getLength(type_id)), float(vt.getWidth(type_id)))
            except self._errors as exc:
                raise SimulationError(f"unknown vehicle type {type_id!r}") from exc
            self._type_dims[type_id] = dims
        return dims

    # ------------------------------------------------------------------ vehicles
    def _insert(self, veh_id: str, route_id: str, type_id: str, **depart: str) -> None:
        self._api.vehicle.add(veh_id, route_id, typeID=type_id, depart="now", **depart)

    def _insert_controlled(self, veh_id: str, rec: ControlledRecord) -> None:
        veh = self._api.vehicle
        self._insert(veh_id, rec.route_id, rec.type_id, departSpeed="0")
        veh.setSpeedMode(veh_id, SPEED_MODE_CONTROLLED)
        veh.setLaneChangeMode(veh_id, LANE_CHANGE_MODE_CONTROLLED)
        veh.setSpeedFactor(veh_id, CONTROLLED_SPEED_FACTOR)

    def _check_new_id(self, veh_id: str) -> None:
        if not isinstance(veh_id, str) or not veh_id:
            raise ValueError(f"vehicle id must be a non-empty string, got {veh_id!r}")
        if veh_id in self._controlled or veh_id in self._obstacles or veh_id in self._veh_type:
            raise SimulationError(f"vehicle {veh_id!r} already exists")

    def add_controlled(
        self, veh_id: str, *, route_id: str, type_id: str, x: float, y: float, yaw: float
    ) -> None:
        """Add a vehicle we drive, at centre pose (x, y [m], yaw [rad]); SUMO sees it after
        the next step(). Call move_controlled for it every step from then on."""
        self._require_live()
        self._check_new_id(veh_id)
        length_m, _ = self._dims_of_type(type_id)
        rec = ControlledRecord(route_id=route_id, type_id=type_id, length_m=length_m)
        try:
            self._insert_controlled(veh_id, rec)
        except self._errors as exc:
            raise SimulationError(f"cannot add controlled vehicle {veh_id!r}: {exc}") from exc
        self._controlled[veh_id] = rec
        self._veh_type[veh_id] = type_id
        self.move_controlled([veh_id], [x], [y], [yaw])

    def move_controlled(
        self, ids: Sequence[str], x: ArrayLike, y: ArrayLike, yaw: ArrayLike
    ) -> None:
        """Put controlled vehicles at centre poses x, y [m], yaw [rad] (each shape (N,));
        applied at the next step(). A vehicle SUMO dropped is re-added (readded_count)."""
        api = self._require_live()
        n = len(ids)
        if n <= _FEW:
            self._move_few(api, ids, x, y, yaw)
            return
        xa, ya, yawa = (np.asarray(v, dtype=np.float64).reshape(-1) for v in (x, y, yaw))
        if not xa.shape == ya.shape == yawa.shape == (n,):
            raise _bad_shapes(n, x, y, yaw)
        if not np.isfinite(xa.sum() + ya.sum() + yawa.sum()):  # one check on the fast path
            finite = np.isfinite(xa) & np.isfinite(ya) & np.isfinite(yawa)
            raise _non_finite(ids[int(np.argmin(finite))])
        xs, ys = centre_to_front_bumper(xa, ya, yawa, np.array(self._lengths_of(ids)))
        navs = yaw_to_sumo_angle_deg(yawa).tolist()
        self._send_moves(api, ids, zip(xs.tolist(), ys.tolist(), navs, strict=True))

    def move_front_poses(self, ids: Sequence[str], front_poses: Iterable[Sequence[float]]) -> None:
        """moveToXY controlled vehicles to poses already in SUMO's terms: front-bumper
        x, y [m] and SUMO angle [deg] (`cosim.sumo.coords.front_poses_into`), finite."""
        self._send_moves(self._require_live(), ids, front_poses)

    def _move_few(
        self, api: Any, ids: Sequence[str], x: ArrayLike, y: ArrayLike, yaw: ArrayLike
    ) -> None:
        """move_controlled for a few vehicles: Python floats beat numpy's per-call cost."""
        xl, yl, yawl = (np.asarray(v, dtype=np.float64).reshape(-1).tolist() for v in (x, y, yaw))
        n = len(ids)
        if not len(xl) == len(yl) == len(yawl) == n:
            raise _bad_shapes(n, x, y, yaw)
        if not math.isfinite(sum(xl) + sum(yl) + sum(yawl)):
            bad = [i for i in range(n) if not math.isfinite(xl[i] + yl[i] + yawl[i])]
            raise _non_finite(ids[bad[0]])
        lengths = self._lengths_of(ids)
        poses = zip(xl, yl, yawl, lengths, strict=True)
        self._send_moves(api, ids, (pose_to_sumo(*pose) for pose in poses))

    def _send_moves(
        self, api: Any, ids: Sequence[str], front_poses: Iterable[tuple[float, float, float]]
    ) -> None:
        """moveToXY each vehicle to its (front-bumper x, y [m], SUMO angle [deg]); one SUMO
        dropped is re-added there."""
        raw = getattr(api, "_libsumo", None)  # the compiled function: no wrapper per call
        move = getattr(raw, "vehicle_moveToXY", None) or api.vehicle.moveToXY
        for vid, (xf, yf, nav) in zip(ids, front_poses, strict=True):
            try:
                move(vid, "", -1, xf, yf, nav, KEEP_ROUTE_FREE, MATCH_THRESHOLD_M)
            except self._errors as exc:
                self._readd(str(vid), xf, yf, nav, exc)

    def _lengths_of(self, ids: Sequence[str]) -> list[float]:
        """Lengths [m] of controlled vehicles (SimulationError for one not controlled)."""
        try:
            return [self._controlled[v].length_m for v in ids]
        except KeyError as exc:
            raise SimulationError(
                f"vehicle {exc.args[0]!r} is not controlled (add_controlled it first)"
            ) from None

    def _readd(self, veh_id: str, xf: float, yf: float, nav: float, why: BaseException) -> None:
        try:
            self._insert_controlled(veh_id, self._controlled[veh_id])
            self._api.vehicle.moveToXY(
                veh_id, "", -1, xf, yf, nav, KEEP_ROUTE_FREE, MATCH_THRESHOLD_M
            )
        except self._errors as exc:
            raise SimulationError(
                f"controlled vehicle {veh_id!r} cannot be moved ({why}) or re-added ({exc})"
            ) from exc
        self.readded_count += 1

    def remove(self, veh_id: str) -> None:
        """Take a vehicle (controlled, obstacle or traffic) out of SUMO now."""
        self._require_live()
        ours = veh_id in self._controlled or veh_id in self._obstacles
        try:
            self._api.vehicle.remove(veh_id)
        except self._errors as exc:
            if not ours:  # ours but already gone (arrived): just forget it
                raise SimulationError(f"cannot remove vehicle {veh_id!r}: {exc}") from exc
        self._controlled.pop(veh_id, None)
        self._obstacles.pop(veh_id, None)
        self._veh_type.pop(veh_id, None)

    def add_obstacle(
        self, obs_id: str, *, x: float, y: float, yaw: float, length_m: float, width_m: float
    ) -> tuple[float, float, float]:
        """Put a static obstacle (a SUMO vehicle stopped on its lane for ever, so SUMO
        traffic brakes or changes lane for it) on the lane nearest to centre (x, y) [m].

        It is aligned with that lane (`yaw` is only the caller's guess); returns the centre
        pose (x, y [m], yaw [rad]) SUMO will report once it is in (after the next step).
        """
        api = self._require_live()
        self._check_new_id(obs_id)
        length, width = float(length_m), float(width_m)
        if not (math.isfinite(length) and length > 0 and math.isfinite(width) and width > 0):
            raise ValueError(f"obstacle {obs_id!r}: length_m and width_m must be > 0")
        if not all(math.isfinite(float(v)) for v in (x, y, yaw)):
            raise ValueError(f"obstacle {obs_id!r}: non-finite pose ({x}, {y}, {yaw})")
        sim = api.simulation
        # a stop must be on an edge: a centre inside a (tiny) junction moves along the box
        # axis onto the next or previous edge (the returned pose says where it went)
        step = 0.5 * length + 0.5
        for shift in (0.0, step, -step):
            px = float(x) + shift * math.cos(float(yaw))
            py = float(y) + shift * math.sin(float(yaw))
            edge, pos, lane = sim.convertRoad(px, py, False, "passenger")
            if not edge.startswith(":"):
                break
        else:
            raise SimulationError(
                f"obstacle {obs_id!r} at ({x}, {y}) is inside junction {edge!r}; put it on an edge"
            )
        lane_len = float(api.lane.getLength(f"{edge}_{lane}"))
        front = min(max(float(pos) + 0.5 * length, length), lane_len)
        type_id = f"__obstacle_{length:.3f}x{width:.3f}"
        if type_id not in self._vtypes:
            self.add_vehicle_type(
                type_id, length_m=length, width_m=width, max_speed_mps=1.0,
                color=(200, 40, 40), params={"speedDev": 0.0},
            )  # fmt: skip
        route_id = f"__edge_{edge}"
        self.add_route(route_id, [edge])
        try:
            self._insert(obs_id, route_id, type_id, departLane=str(int(lane)),
                         departPos=repr(front), departSpeed="0")  # fmt: skip
            api.vehicle.setStop(obs_id, edge, front, int(lane), OBSTACLE_STOP_S, 0)
            api.vehicle.setLaneChangeMode(obs_id, 0)
        except self._errors as exc:
            raise SimulationError(f"cannot add obstacle {obs_id!r}: {exc}") from exc
        fx, fy = sim.convert2D(edge, front, int(lane))
        bx, by = sim.convert2D(edge, max(front - length, 0.0), int(lane))
        yaw_lane = math.atan2(fy - by, fx - bx)
        cx, cy = front_bumper_to_centre(fx, fy, yaw_lane, length)
        pose = (float(cx), float(cy), yaw_lane)
        self._obstacles[obs_id] = pose
        self._veh_type[obs_id] = type_id
        return pose

    def add_traffic_vehicle(
        self,
        veh_id: str,
        *,
        route_id: str,
        type_id: str,
        depart_pos_m: float = 0.0,
        depart_lane: int | str = "best",
        depart_speed: float | str = "max",
    ) -> None:
        """Add a SUMO-driven car at `depart_pos_m` [m] along its route's first edge (front
        bumper); `depart_lane` is a lane index or SUMO's word ("best", "free", "random"),
        `depart_speed` [m/s] or SUMO's word ("max", "desired", "random")."""
        self._require_live()
        self._check_new_id(veh_id)
        self._dims_of_type(type_id)
        lane = str(int(depart_lane)) if isinstance(depart_lane, int | np.integer) else depart_lane
        speed = depart_speed if isinstance(depart_speed, str) else repr(float(depart_speed))
        try:
            self._insert(veh_id, route_id, type_id, departLane=str(lane),
                         departPos=repr(float(depart_pos_m)), departSpeed=speed)  # fmt: skip
        except self._errors as exc:
            raise SimulationError(f"cannot add traffic vehicle {veh_id!r}: {exc}") from exc
        self._veh_type[veh_id] = type_id

    def road_position(self, x: float, y: float) -> tuple[str, float, int]:
        """(edge id, position along it [m], lane index) of the lane nearest to (x, y) [m]."""
        api = self._require_live()
        edge, pos, lane = api.simulation.convertRoad(float(x), float(y), False, "passenger")
        return str(edge), float(pos), int(lane)

    def add_stop(self, veh_id: str, edge: str, pos_m: float, lane: int, duration_s: float) -> None:
        """Make a SUMO-driven car stop at `pos_m` on `edge`/`lane` for `duration_s` [s]."""
        api = self._require_live()
        try:
            api.vehicle.setStop(
                str(veh_id), str(edge), float(pos_m), int(lane), float(duration_s), 0
            )
        except self._errors as exc:
            raise SimulationError(f"cannot make {veh_id!r} stop on {edge!r}: {exc}") from exc

    def _type_of(self, veh_id: str) -> str:
        tid = self._veh_type.get(veh_id)
        if tid is None:
            tid = self._veh_type[veh_id] = self._api.vehicle.getTypeID(veh_id)
        return tid

    def vehicle_count(self) -> int:
        """How many vehicles are in the network now (one cheap call)."""
        return int(self._require_live().vehicle.getIDCount())

    def vehicle_ids(self) -> tuple[str, ...]:
        """Ids of every vehicle in the network now."""
        return tuple(self._require_live().vehicle.getIDList())

    def pending_ids(self) -> tuple[str, ...]:
        """Ids of the vehicles added but not yet in (their spot was taken, e.g. an obstacle
        put where a car still stands: SUMO inserts it once the spot is free)."""
        return tuple(self._require_live().simulation.getPendingVehicles())

    def read_vehicles(self, exclude: frozenset[str] = frozenset()) -> SumoVehicles:
        """Every vehicle in the network not in `exclude` (pass the controlled ids), as
        centre poses in our convention (vehicles not yet inserted are left out).

        Direct getters mapped over the ids at C level (no Python per car): cheaper than
        subscriptions in libsumo (docs/sumo_bridge.md); poses are converted in numpy.
        """
        api = self._require_live()
        ids = api.vehicle.getIDList()
        if exclude:
            ids = list(filterfalse(exclude.__contains__, ids))
        n = len(ids)
        if not n:
            return _EMPTY
        gp, ga, gs = self._getters(api)
        xy = np.fromiter(chain.from_iterable(map(gp, ids)), np.float64, 2 * n).reshape(n, 2)
        angle = np.fromiter(map(ga, ids), np.float64, n)
        speed = np.fromiter(map(gs, ids), np.float64, n)
        on_net = xy[:, 0] > _INVALID  # added and moved, but not inserted until the next step
        if not on_net.all():
            keep = np.flatnonzero(on_net)
            ids = [ids[i] for i in keep.tolist()]
            if not ids:
                return _EMPTY
            xy, angle, speed = xy[keep], angle[keep], speed[keep]
            n = len(ids)
        types = list(map(self._veh_type.get, ids))
        if None in types:
            types = [t or self._type_of(v) for v, t in zip(ids, types, strict=True)]
        dims = map(self._type_dims.__getitem__, types)
        try:
            lw = np.fromiter(chain.from_iterable(dims), np.float64, 2 * n)
        except KeyError:
            lw = np.array([self._dims_of_type(t) for t in types], dtype=np.float64)
        cx, cy, yaw, length_m, width_m = sumo_poses_to_centres(xy, angle, lw.reshape(n, 2))
        return SumoVehicles(
            ids=tuple(ids), x=cx, y=cy, yaw=yaw, speed_mps=speed, length_m=length_m,
            width_m=width_m, type_ids=tuple(types),
        )  # fmt: skip

    def _getters(self, api: Any) -> tuple[Any, Any, Any]:
        """SUMO's position, angle and speed getters of one vehicle id, the cheapest there
        are: libsumo's compiled functions themselves (no Python wrapper per call)."""
        raw = getattr(api, "_libsumo", None)
        if raw is not None and hasattr(raw, "vehicle_getAngle"):
            return raw.vehicle_getPosition, raw.vehicle_getAngle, raw.vehicle_getSpeed
        veh = api.vehicle
        return veh.getPosition, veh.getAngle, veh.getSpeed

    def _on_lane(self, veh_id: str) -> tuple[float, float, float] | None:
        """SUMO's front-bumper x, y and angle, or None while the vehicle waits to enter."""
        api = self._require_live()
        try:
            xf, yf = api.vehicle.getPosition(veh_id)
            nav = api.vehicle.getAngle(veh_id)
        except self._errors as exc:
            raise SimulationError(f"vehicle {veh_id!r} is not in SUMO: {exc}") from exc
        return None if xf < _INVALID or yf < _INVALID else (xf, yf, nav)

    def vehicle_pose(self, veh_id: str) -> tuple[float, float, float]:
        """Centre pose (x, y [m], yaw [rad]) SUMO reports for one vehicle (for an obstacle
        still waiting to enter: the pose add_obstacle predicted)."""
        raw = self._on_lane(veh_id)
        if raw is None:
            if veh_id in self._obstacles:
                return self._obstacles[veh_id]
            raise SimulationError(f"vehicle {veh_id!r} is not in the network (not inserted yet)")
        xf, yf, nav = raw
        yaw = float(sumo_angle_deg_to_yaw(nav))
        length, _ = self._dims_of_type(self._type_of(veh_id))
        cx, cy = front_bumper_to_centre(xf, yf, yaw, length)
        return float(cx), float(cy), yaw

    def vehicle_speed(self, veh_id: str) -> float:
        """Speed [m/s] SUMO reports for one vehicle."""
        if self._on_lane(veh_id) is None:
            raise SimulationError(f"vehicle {veh_id!r} is not in the network (not inserted yet)")
        return float(self._api.vehicle.getSpeed(veh_id))
