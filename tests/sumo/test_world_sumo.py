"""The world and SUMO agree: SUMO's cars and obstacles are where the rays see them, SUMO
sees the AVs where the world put them, and SUMO's car-following reacts to the AVs."""

from __future__ import annotations

import math

import libsumo  # read SUMO's raw values back, independently of cosim's conversions
import numpy as np
import pytest
from conftest import NO_JITTER, STAGE1, LaneKeepingPilot, write_scenario

from cosim.rewards import CRASH_NONE
from cosim.scenario.loader import load_scenario
from cosim.sumo.sync import HUMAN_TYPE
from cosim.vehicle import dynamics
from cosim.world.batch import WorldBatch

AHEAD = 7  # index of the straight-ahead ray in the default layout


def _raw_centre(veh_id: str, offset: np.ndarray) -> tuple[float, float, float, float]:
    """Centre x, y [m], yaw [rad] and length [m] from SUMO's raw front-bumper report."""
    xf, yf = libsumo.vehicle.getPosition(veh_id)
    yaw = math.radians(90.0 - libsumo.vehicle.getAngle(veh_id))
    length = libsumo.vehicle.getLength(veh_id)
    cx = xf - 0.5 * length * math.cos(yaw) - offset[0]
    cy = yf - 0.5 * length * math.sin(yaw) - offset[1]
    return cx, cy, yaw, length


def _ray_to_rear(origin, ray_yaw: float, centre, yaw: float, length: float) -> float:
    """Distance [m] along a ray to the rear face of a rectangle (centre, yaw, length)."""
    u = np.array([math.cos(ray_yaw), math.sin(ray_yaw)])
    h = np.array([math.cos(yaw), math.sin(yaw)])
    rear = np.asarray(centre) - 0.5 * length * h
    return float(np.dot(rear - np.asarray(origin), h) / np.dot(u, h))


@pytest.fixture
def open_road(tmp_path):
    """A stage-1-like scenario without obstacles and with an exact start."""
    return load_scenario(write_scenario(tmp_path, STAGE1, NO_JITTER + "[obstacles]\nmode='none'\n"))


@pytest.mark.parametrize("n_worlds", [1, 2])
def test_ray_reads_sumo_car_ahead(open_road, n_worlds, closer) -> None:
    """A SUMO car 40 m ahead in the AV's lane (in the last world): the straight-ahead ray
    reads the distance to its rear bumper within 5 cm, while both drive; other worlds'
    rays do not see it."""
    world = closer(WorldBatch(open_road, n_worlds, agents=("blue",)))
    world.reset(0)
    w = n_worlds - 1
    bridge = world.sumo.bridge
    s_av = float(world.vehicles.s[w])
    car = f"w{w}_car1"  # SUMO traffic of world w carries the prefix w{w}_
    bridge.vehicles.add_traffic_vehicle(
        car, route_id=world.sumo.route_id(w), type_id=HUMAN_TYPE,
        depart_pos_m=s_av + 40.0 + world.params.length_m / 2, depart_lane=0, depart_speed=0.0,
    )  # fmt: skip
    pilot = LaneKeepingPilot(world, 0)
    pilot.reset()
    offset = world.sumo.offsets[w]
    checked = 0
    for k in range(60):
        res = world.step(pilot.actions().reshape(n_worlds, 1, 2))
        assert np.all(res.crash == CRASH_NONE)
        cx, cy, yaw, length = _raw_centre(car, offset)
        st = world.vehicles.state[w * world.V]
        expect = _ray_to_rear(st[:2], st[dynamics.YAW], (cx, cy), yaw, length)
        assert 0.0 < expect < world.range_m
        assert world.rays_m[w * world.V, AHEAD] == pytest.approx(expect, abs=0.05), k
        checked += 1
        if n_worlds == 2:  # world 0 has an empty road ahead on the straight
            assert world.rays_m[0, AHEAD] == world.range_m
    assert checked == 60
    assert world.vehicles.state[w * world.V, dynamics.VX] > 2.0  # the AV drove


def test_sumo_car_of_world_1_is_seen_whatever_its_id(open_road, closer) -> None:
    world = closer(WorldBatch(open_road, 2, agents=("blue",)))
    world.reset(0)
    world.sumo.bridge.vehicles.add_traffic_vehicle(
        "car1", route_id=world.sumo.route_id(1), type_id=HUMAN_TYPE,
        depart_pos_m=float(world.vehicles.s[1]) + 40.0, depart_lane=0, depart_speed=0.0,
    )  # fmt: skip
    world.step(np.zeros((2, 1, 2)))
    assert world.rays_m[1 * world.V, AHEAD] < world.range_m


def test_sumo_reports_the_av_where_the_world_put_it(open_road, closer) -> None:
    """Driving 400 steps (40 s): SUMO's pose of the AV (front bumper + heading) is the
    world's pose within 1 cm, through the bridge and in SUMO's raw values."""
    world = closer(WorldBatch(open_road, 1, agents=("blue",)))
    world.reset(0)
    pilot = LaneKeepingPilot(world, 0)
    pilot.reset()
    length = world.params.length_m
    worst = 0.0
    for _ in range(400):
        world.step(pilot.actions().reshape(1, 1, 2))
        x, y, yaw = world.vehicles.state[0, :3]
        bx, by, byaw = world.sumo.bridge.vehicles.vehicle_pose("w0_blue")
        worst = max(worst, math.hypot(bx - x, by - y))
        assert math.hypot(bx - x, by - y) < 0.01
        assert abs(math.remainder(byaw - yaw, 2 * math.pi)) < 1e-3
        xf, yf = libsumo.vehicle.getPosition("w0_blue")
        assert (
            math.hypot(
                xf - (x + 0.5 * length * math.cos(yaw)), yf - (y + 0.5 * length * math.sin(yaw))
            )
            < 0.01
        )
        nav = libsumo.vehicle.getAngle("w0_blue")
        assert abs(math.remainder(math.radians(90.0 - nav) - yaw, 2 * math.pi)) < 1e-3
    assert world.vehicles.s[0] > 200.0  # through the first curves


def test_sumo_car_brakes_behind_a_slow_av(tmp_path, closer) -> None:
    """The AV crawls at ~2 m/s 60 m ahead; a SUMO car behind it at full speed brakes down
    to the AV's speed and keeps a positive gap (SUMO's car-following sees the AV)."""
    body = NO_JITTER + "[obstacles]\nmode='none'\n"
    body += '[[vehicles]]\nname = "blue"\nlane = "right"\nstart_offset_m = 60.0\n'
    world = closer(WorldBatch(load_scenario(write_scenario(tmp_path, STAGE1, body)), 1,
                              agents=("blue",)))  # fmt: skip
    world.reset(0)
    bridge = world.sumo.bridge
    bridge.vehicles.add_traffic_vehicle(
        "car1", route_id=world.sumo.route_id(0), type_id=HUMAN_TYPE,
        depart_pos_m=10.0, depart_lane=0, depart_speed="max",
    )  # fmt: skip
    libsumo.vehicle.setLaneChangeMode("car1", 0)  # stay behind: no overtaking in lane 1
    speeds, gaps = [], []
    for _ in range(250):
        v_av = float(world.vehicles.state[0, dynamics.VX])
        res = world.step(np.array([[[0.0, np.clip(0.5 * (2.0 - v_av), -1, 1)]]]))
        assert res.crash[0, 0] == CRASH_NONE
        cx, _cy, _yaw, length = _raw_centre("car1", np.zeros(2))
        front = cx + 0.5 * length
        av_rear = world.vehicles.state[0, dynamics.X] - 0.5 * world.params.length_m
        speeds.append(bridge.vehicles.vehicle_speed("car1"))
        gaps.append(av_rear - front)
    assert max(speeds[:20]) > 8.0  # it came in fast
    assert min(gaps) > 0.5
    assert speeds[-1] == pytest.approx(world.vehicles.state[0, dynamics.VX], abs=0.7)
    assert speeds[-1] < 3.0


def test_obstacles_rays_and_sumo_agree(tmp_path, closer) -> None:
    """Fixed boxes on straight and curved lanes: the rectangles the rays use equal what
    SUMO reports within 5 cm, and the ray ahead reads the first box's rear face."""
    body = NO_JITTER + "[obstacles]\nmode = 'fixed'\n"
    for lane, s in (("right", 40.0), ("left", 300.0), ("right", 200.0), ("left", 420.0)):
        body += f"[[obstacles.placements]]\nlane = '{lane}'\ns_m = {s}\n"
    cfg = load_scenario(write_scenario(tmp_path, STAGE1, body))
    world = closer(WorldBatch(cfg, 2, agents=("blue",)))
    world.reset(0)
    planned = [b.copy() for b in world.obstacle_boxes]
    world.step(np.zeros((2, 1, 2)))
    ids = sorted(world.sumo.bridge.vehicles.obstacle_ids, key=lambda i: int(i.split("obs")[1]))
    assert len(ids) == 8
    for w in range(2):
        boxes = world.obstacle_boxes[w]
        assert boxes.shape == (4, 5)
        assert np.allclose(boxes[:, 3:], 2.0)
        for i, oid in enumerate(ids[4 * w : 4 * w + 4]):
            assert oid.startswith(f"w{w}_")
            cx, cy, yaw, length = _raw_centre(oid, world.sumo.offsets[w])
            assert length == pytest.approx(2.0)
            assert math.hypot(boxes[i, 0] - cx, boxes[i, 1] - cy) < 0.05
            assert abs(math.remainder(boxes[i, 2] - yaw, 2 * math.pi)) < 0.01
            # the plan (the track's lane centre) and SUMO agree across the lane within 5 cm;
            # along it a box that would straddle two edges is moved onto one (<= 1.5 m)
            along = math.cos(yaw) * (planned[w][i, 0] - cx) + math.sin(yaw) * (
                planned[w][i, 1] - cy
            )
            across = -math.sin(yaw) * (planned[w][i, 0] - cx) + math.cos(yaw) * (
                planned[w][i, 1] - cy
            )
            assert abs(across) < 0.05 and abs(along) <= 1.5
        # blue at s = 5 m faces the box at s = 40 m: centre to rear face 40 - 1 - 5 m
        cx, cy, yaw, length = _raw_centre(ids[4 * w], world.sumo.offsets[w])
        st = world.vehicles.state[w * world.V]
        expect = _ray_to_rear(st[:2], st[dynamics.YAW], (cx, cy), yaw, length)
        assert expect == pytest.approx(34.0, abs=0.05)
        assert world.rays_m[w * world.V, AHEAD] == pytest.approx(expect, abs=0.05)
