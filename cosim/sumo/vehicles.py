"""Vehicle commands of the SUMO bridge: controlled vehicles, obstacles, traffic, reading.

`VehicleCommands` is a part `cosim.sumo.bridge.SumoBridge` composes (``bridge.vehicles``):
it owns the registry of the vehicles this process put into SUMO (controlled vehicles,
obstacles, each vehicle's type and the types' sizes) and reaches SUMO through the
bridge's live libsumo / traci module; nothing here imports libsumo, so the bridge stays
the only module that does. Poses cross to SUMO only through `cosim.sumo.coords`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from cosim.errors import SimulationError
from cosim.sumo.bulk_read import INVALID_POSITION, ReadCache, read_all
from cosim.sumo.coords import (
    centre_to_front_bumper,
    front_bumper_to_centre,
    pose_to_sumo,
    sumo_angle_deg_to_yaw,
    yaw_to_sumo_angle_deg,
)
from cosim.sumo.obstacle_place import obstacle_stop, stopped_pose
from cosim.sumo.types import ControlledRecord, SumoVehicles

if TYPE_CHECKING:
    from cosim.sumo.bridge import SumoBridge

SPEED_MODE_CONTROLLED = 32  # all of SUMO's speed checks off: our dynamics decide the speed
LANE_CHANGE_MODE_CONTROLLED = 0  # SUMO never changes a controlled vehicle's lane
# SUMO reports a moved vehicle's speed (from its displacement) capped at speed limit *
# speed factor, so a controlled vehicle's factor lifts that cap above its type's max speed
# on every lane of the network (`controlled_speed_factor`), this much above
SPEED_CAP_MARGIN = 1.1
KEEP_ROUTE_FREE = 2  # moveToXY: exact pose, any lane or off-road, route adapted
# moveToXY looks for lanes within this radius [m] to map the pose onto; the default (100 m)
# makes SUMO scan every long edge nearby (measured 41 us -> 24 us per call on the urban
# track); a controlled vehicle is always within a few metres of a lane or off the road
MATCH_THRESHOLD_M = 10.0
OBSTACLE_STOP_S = 1e6  # [s] how long an obstacle's stop lasts (for ever, in practice)

_FEW = 8  # up to this many moved vehicles, convert poses with math instead of numpy


def controlled_speed_factor(type_max_speed_mps: float, min_lane_speed_mps: float) -> float:
    """The speed factor of a controlled vehicle: just enough that lane limit x factor stays
    above the type's max speed on the slowest lane, so only the type's max speed caps the
    speed SUMO reports. Not larger: SUMO widens every car's leader and follower search by
    the largest speed factor in the network, and a factor of 10 doubled the cost of
    `simulationStep` with 100 SUMO cars (benchmarks/README.md); the results stay the same."""
    return max(1.0, SPEED_CAP_MARGIN * type_max_speed_mps / max(min_lane_speed_mps, 0.1))


def slowest_lane_mps(api: Any) -> float:
    """The lowest lane speed limit [m/s] of the loaded network (1 if it has no lanes)."""
    return min((float(api.lane.getMaxSpeed(ln)) for ln in api.lane.getIDList()), default=1.0)


def _bad_shapes(n: int, x: ArrayLike, y: ArrayLike, yaw: ArrayLike) -> ValueError:
    return ValueError(
        f"move_controlled: x, y, yaw need shape ({n},), got "
        f"{np.shape(x)}, {np.shape(y)}, {np.shape(yaw)}"
    )


def _non_finite(vid: str) -> ValueError:
    return ValueError(f"move_controlled: non-finite pose for vehicle {vid!r}")


class VehicleCommands:
    """Vehicle-level SUMO commands of one bridge (see the module docstring)."""

    def __init__(self, bridge: SumoBridge):
        self._bridge = bridge
        self.clear({})

    def clear(self, type_dims: dict[str, tuple[float, float]]) -> None:
        """Forget every vehicle (SUMO was started or reloaded); `type_dims`: the sizes
        (length, width [m]) of the types the bridge defines."""
        self._controlled: dict[str, ControlledRecord] = {}
        self._obstacles: dict[str, tuple[float, float, float]] = {}
        self._veh_type: dict[str, str] = {}  # vehicle id -> type id (cache)
        self._type_dims: dict[str, tuple[float, float]] = dict(type_dims)
        self.readded_count = 0  # controlled vehicles re-added after SUMO dropped them
        self._min_lane_speed_mps: float | None = None  # of the loaded network (lazily)
        self._read_cache = ReadCache()  # forgotten whenever a vehicle's type may change

    @property
    def _api(self) -> Any:
        return self._bridge._api

    @property
    def _errors(self) -> tuple[type[BaseException], ...]:
        return self._bridge._errors

    def _require_live(self) -> Any:
        return self._bridge._require_live()

    def set_type_dims(self, type_id: str, length_m: float, width_m: float) -> None:
        """The size of a type the bridge (re)defined."""
        self._type_dims[type_id] = (length_m, width_m)
        self._read_cache.forget()

    def forget_arrived(self, ids: Iterable[str]) -> None:
        """Drop the cached types of SUMO-driven cars that left the network."""
        for vid in ids:
            if vid not in self._controlled and self._veh_type.pop(vid, None) is not None:
                self._read_cache.forget()

    @property
    def controlled_ids(self) -> tuple[str, ...]:
        """Ids of the vehicles we move with move_controlled, in the order added."""
        return tuple(self._controlled)

    @property
    def obstacle_ids(self) -> frozenset[str]:
        """Ids of the obstacles (stopped SUMO vehicles; read_vehicles includes them)."""
        return frozenset(self._obstacles)

    def type_dims(self, type_id: str) -> tuple[float, float]:
        """(length, width) [m] of a vehicle type (asked of SUMO once, then cached)."""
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
        veh.setSpeedFactor(veh_id, self._speed_factor(rec.type_id))

    def _speed_factor(self, type_id: str) -> float:
        """`controlled_speed_factor` of a type on the loaded network (its lanes read once)."""
        api = self._api
        if self._min_lane_speed_mps is None:
            self._min_lane_speed_mps = slowest_lane_mps(api)
        vmax = float(api.vehicletype.getMaxSpeed(type_id))
        return controlled_speed_factor(vmax, self._min_lane_speed_mps)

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
        length_m, _ = self.type_dims(type_id)
        rec = ControlledRecord(route_id=route_id, type_id=type_id, length_m=length_m)
        try:
            self._insert_controlled(veh_id, rec)
        except self._errors as exc:
            raise SimulationError(f"cannot add controlled vehicle {veh_id!r}: {exc}") from exc
        self._controlled[veh_id] = rec
        self._veh_type[veh_id] = type_id
        self._read_cache.forget()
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
        navs = np.asarray(yaw_to_sumo_angle_deg(yawa)).tolist()
        xl, yl = np.asarray(xs).tolist(), np.asarray(ys).tolist()
        self._send_moves(api, ids, zip(xl, yl, navs, strict=True))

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
        self, api: Any, ids: Sequence[str], front_poses: Iterable[Sequence[float]]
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
        self._read_cache.forget()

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
        edge, lane, front = obstacle_stop(api, obs_id, x, y, yaw, length)
        type_id = f"__obstacle_{length:.3f}x{width:.3f}"
        if type_id not in self._bridge.vehicle_types:
            self._bridge.add_vehicle_type(
                type_id, length_m=length, width_m=width, max_speed_mps=1.0,
                color=(200, 40, 40), params={"speedDev": 0.0},
            )  # fmt: skip
        route_id = f"__edge_{edge}"
        self._bridge.add_route(route_id, [edge])
        try:
            self._insert(obs_id, route_id, type_id, departLane=str(int(lane)),
                         departPos=repr(front), departSpeed="0")  # fmt: skip
            api.vehicle.setStop(obs_id, edge, front, int(lane), OBSTACLE_STOP_S, 0)
            api.vehicle.setLaneChangeMode(obs_id, 0)
        except self._errors as exc:
            raise SimulationError(f"cannot add obstacle {obs_id!r}: {exc}") from exc
        pose = stopped_pose(api, edge, front, lane, length)
        self._obstacles[obs_id] = pose
        self._veh_type[obs_id] = type_id
        self._read_cache.forget()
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
        self.type_dims(type_id)
        lane = str(int(depart_lane)) if isinstance(depart_lane, int | np.integer) else depart_lane
        speed = depart_speed if isinstance(depart_speed, str) else repr(float(depart_speed))
        try:
            self._insert(veh_id, route_id, type_id, departLane=str(lane),
                         departPos=repr(float(depart_pos_m)), departSpeed=speed)  # fmt: skip
        except self._errors as exc:
            raise SimulationError(f"cannot add traffic vehicle {veh_id!r}: {exc}") from exc
        self._veh_type[veh_id] = type_id
        self._read_cache.forget()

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

    def vehicle_ids(self) -> tuple[str, ...]:
        """Ids of every vehicle in the network now."""
        return tuple(self._require_live().vehicle.getIDList())

    def pending_ids(self) -> tuple[str, ...]:
        """Ids of the vehicles added but not yet in (their spot was taken, e.g. an obstacle
        put where a car still stands: SUMO inserts it once the spot is free)."""
        return tuple(self._require_live().simulation.getPendingVehicles())

    def read_vehicles(
        self, exclude: frozenset[str] = frozenset(), ids: Sequence[str] | None = None
    ) -> SumoVehicles:
        """Every vehicle in the network not in `exclude` (pass the controlled ids), as
        centre poses in our convention (vehicles not yet inserted are left out); in bulk
        (`cosim.sumo.bulk_read`). `ids`: `vehicle_ids()` if just read this step."""
        return read_all(self._require_live(), exclude, self._veh_type, self._type_of,
                        self._type_dims, self.type_dims, ids, self._read_cache)  # fmt: skip

    def _on_lane(self, veh_id: str) -> tuple[float, float, float] | None:
        """SUMO's front-bumper x, y and angle, or None while the vehicle waits to enter."""
        api = self._require_live()
        try:
            xf, yf = api.vehicle.getPosition(veh_id)
            nav = api.vehicle.getAngle(veh_id)
        except self._errors as exc:
            raise SimulationError(f"vehicle {veh_id!r} is not in SUMO: {exc}") from exc
        return None if xf < INVALID_POSITION or yf < INVALID_POSITION else (xf, yf, nav)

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
        length, _ = self.type_dims(self._type_of(veh_id))
        cx, cy = front_bumper_to_centre(xf, yf, yaw, length)
        return float(cx), float(cy), yaw

    def vehicle_speed(self, veh_id: str) -> float:
        """Speed [m/s] SUMO reports for one vehicle."""
        if self._on_lane(veh_id) is None:
            raise SimulationError(f"vehicle {veh_id!r} is not in the network (not inserted yet)")
        return float(self._api.vehicle.getSpeed(veh_id))
