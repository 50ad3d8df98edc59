"""Short real SUMO runs of cosim.sumo.bridge on a small network built in the fixture."""

from __future__ import annotations

import math
import subprocess
from collections.abc import Iterator
from pathlib import Path

import libsumo  # only to read SUMO's raw values back; cosim itself uses the bridge
import numpy as np
import pytest

from cosim.errors import NetworkError, SimulationError
from cosim.sumo.bridge import (
    SumoBridge,
    controlled_speed_factor,
    sumo_binary,
    validate_network,
)

LANE_W = 3.5  # [m]
R_CURVE = 50.0  # [m] radius of the left curve e1 (centre line), centre at (300, 50)
LANE0_Y = -LANE_W / 2  # [m] lane 0 centre on the straight e0
AV_LEN, AV_WID = 4.5, 1.9  # [m]
CAR_LEN = 4.0  # [m]


def _curve_point(theta: float, radius: float) -> tuple[float, float, float]:
    """Point at angle theta [rad] (0 = curve start) on a circle of `radius` around
    (300, 50), and the heading there (left turn from east to north)."""
    return 300.0 + radius * math.sin(theta), 50.0 - radius * math.cos(theta), theta


@pytest.fixture(scope="module")
def net_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 300 m straight 2-lane edge e0 (east) and a 90-degree left curve e1 (to north)."""
    d = tmp_path_factory.mktemp("net")
    (d / "t.nod.xml").write_text(
        '<nodes><node id="A" x="0" y="0"/><node id="B" x="300" y="0"/>'
        '<node id="C" x="350" y="50"/></nodes>'
    )
    arc = " ".join(
        "{:.3f},{:.3f}".format(*_curve_point(i * math.pi / 64, R_CURVE)[:2]) for i in range(33)
    )
    (d / "t.edg.xml").write_text(
        '<edges><edge id="e0" from="A" to="B" type="t2" shape="0,0 300,0" spreadType="center"/>'
        f'<edge id="e1" from="B" to="C" type="t2" shape="{arc}" spreadType="center"/></edges>'
    )
    (d / "t.typ.xml").write_text(
        f'<types><type id="t2" numLanes="2" width="{LANE_W}" speed="13.89"/></types>'
    )
    out = d / "t.net.xml"
    subprocess.run(
        [str(sumo_binary("netconvert")), "-n", str(d / "t.nod.xml"), "-e", str(d / "t.edg.xml"),
         "-t", str(d / "t.typ.xml"), "--offset.disable-normalization", "true", "-o", str(out)],
        check=True, capture_output=True, timeout=60,
    )  # fmt: skip
    return out


@pytest.fixture
def bridge(net_file: Path) -> Iterator[SumoBridge]:
    """A started bridge with an AV type, a car type (sigma 0) and the route e0 -> e1."""
    b = SumoBridge(net_file, seed=1)
    b.start()
    b.add_vehicle_type("av", length_m=AV_LEN, width_m=AV_WID, max_speed_mps=30.0)
    b.add_vehicle_type(
        "car", length_m=CAR_LEN, width_m=1.8, max_speed_mps=13.0,
        params={"sigma": 0.0, "speedDev": 0.0},
    )  # fmt: skip
    b.add_route("r", ["e0", "e1"])
    yield b
    b.close()
    b.close()  # safe twice


def test_controlled_vehicle_is_where_we_put_it(bridge: SumoBridge) -> None:
    # centre poses along lane 0: straight, then on the curve (lane 0 is the outer lane)
    poses = [(20.0 + 1.2 * k, LANE0_Y + 0.02 * k, 0.01 * k) for k in range(25)]
    poses += [_curve_point(0.05 * k, R_CURVE + LANE_W / 2) for k in range(1, 26)]
    bridge.vehicles.add_controlled("av0", route_id="r", type_id="av", x=poses[0][0], y=poses[0][1],
                          yaw=poses[0][2])  # fmt: skip
    for x, y, yaw in poses:
        bridge.vehicles.move_controlled(["av0"], [x], [y], [yaw])
        bridge.step()
        xf, yf = libsumo.vehicle.getPosition("av0")  # SUMO's front-bumper centre
        assert xf == pytest.approx(x + AV_LEN / 2 * math.cos(yaw), abs=0.01)
        assert yf == pytest.approx(y + AV_LEN / 2 * math.sin(yaw), abs=0.01)
        nav = libsumo.vehicle.getAngle("av0")
        assert abs((nav - (90.0 - math.degrees(yaw)) + 180.0) % 360.0 - 180.0) < 0.1
        assert bridge.vehicles.vehicle_pose("av0") == pytest.approx((x, y, yaw), abs=1e-3)
    assert (
        bridge.vehicles.read_vehicles(exclude=frozenset(bridge.vehicles.controlled_ids)).ids == ()
    )
    seen = bridge.vehicles.read_vehicles()
    assert seen.ids == ("av0",)
    assert (seen.x[0], seen.y[0], seen.yaw[0]) == pytest.approx(poses[-1], abs=1e-3)
    assert (seen.length_m[0], seen.width_m[0]) == (AV_LEN, AV_WID)
    assert bridge.vehicles.readded_count == 0


def test_controlled_vehicle_enters_only_after_next_step(bridge: SumoBridge) -> None:
    bridge.vehicles.add_controlled("av0", route_id="r", type_id="av", x=50.0, y=LANE0_Y, yaw=0.0)
    assert bridge.vehicles.read_vehicles().ids == ()
    bridge.step()
    assert bridge.vehicles.read_vehicles().ids == ("av0",)
    # one-step lag: a move shows up only after the following step
    bridge.vehicles.move_controlled(["av0"], [52.0], [LANE0_Y], [0.0])
    assert bridge.vehicles.vehicle_pose("av0")[0] == pytest.approx(50.0)
    bridge.step()
    assert bridge.vehicles.vehicle_pose("av0")[0] == pytest.approx(52.0)
    # SUMO derives the speed from the displacement: 2 m in 0.1 s, above the 13.89 m/s limit
    assert bridge.vehicles.vehicle_speed("av0") == pytest.approx(20.0)
    bridge.vehicles.move_controlled(["av0"], [57.0], [LANE0_Y], [0.0])
    bridge.step()
    assert bridge.vehicles.vehicle_speed("av0") == pytest.approx(
        30.0
    )  # capped at the type's max speed


def test_controlled_speed_factor_is_just_enough(bridge: SumoBridge) -> None:
    # factor 10 (before) doubled simulationStep with 100 SUMO cars: SUMO widens every car's
    # search by the network's largest speed factor; the cap above needs only 30 / 13.89
    bridge.vehicles.add_controlled("av0", route_id="r", type_id="av", x=50.0, y=LANE0_Y, yaw=0.0)
    bridge.step()
    factor = libsumo.vehicle.getSpeedFactor("av0")
    assert factor == pytest.approx(controlled_speed_factor(30.0, 13.89))
    assert 30.0 / 13.89 < factor < 3.0
    assert controlled_speed_factor(8.0, 13.89) == 1.0  # never below SUMO's own 1
    assert controlled_speed_factor(11.11, 0.0) == pytest.approx(1.1 * 11.11 / 0.1)


def test_traffic_brakes_behind_slow_controlled_vehicles(bridge: SumoBridge) -> None:
    # two AVs side by side at 2 m/s block both lanes; the SUMO car starts 60 m behind
    ids = ["avR", "avL"]
    ys = [LANE0_Y, -LANE0_Y]
    for vid, y in zip(ids, ys, strict=True):
        bridge.vehicles.add_controlled(vid, route_id="r", type_id="av", x=80.0, y=y, yaw=0.0)
    bridge.vehicles.add_traffic_vehicle("car", route_id="r", type_id="car", depart_pos_m=20.0,
                               depart_lane=0, depart_speed=13.0)  # fmt: skip
    speeds = []
    for k in range(250):
        x_av = 80.0 + 0.2 * k
        bridge.vehicles.move_controlled(ids, [x_av, x_av], ys, [0.0, 0.0])
        bridge.step()
        assert libsumo.simulation.getCollidingVehiclesIDList() == ()
        car = bridge.vehicles.read_vehicles(exclude=frozenset(ids))
        assert car.ids == ("car",)
        gap = (x_av - AV_LEN / 2) - (car.x[0] + CAR_LEN / 2)  # AV rear - car front
        assert gap > 0.5
        speeds.append(car.speed_mps[0])
    assert max(speeds[:5]) > 12.0  # it was driving freely
    assert speeds[-1] == pytest.approx(2.0, abs=0.5)  # and now follows the AVs at 2 m/s


@pytest.mark.parametrize("both_lanes", [False, True])
def test_obstacle_stops_or_diverts_traffic(bridge: SumoBridge, both_lanes: bool) -> None:
    ox, oy, oyaw = bridge.vehicles.add_obstacle("obs", x=150.0, y=-1.0, yaw=0.3, length_m=4.0,
                                       width_m=2.0)  # fmt: skip
    assert (ox, oy, oyaw) == pytest.approx((150.0, LANE0_Y, 0.0), abs=0.02)
    if both_lanes:  # a second one on lane 1 leaves no way past
        assert bridge.vehicles.add_obstacle("obs1", x=150.0, y=2.0, yaw=0.0, length_m=4.0,
                                   width_m=2.0)[1] == pytest.approx(-LANE0_Y)  # fmt: skip
    bridge.vehicles.add_traffic_vehicle("car", route_id="r", type_id="car", depart_pos_m=30.0,
                               depart_lane=0, depart_speed=10.0)  # fmt: skip
    bridge.step()
    assert bridge.vehicles.vehicle_pose("obs") == pytest.approx((ox, oy, oyaw), abs=0.02)
    lanes_when_level, speed_behind = set(), []
    for _ in range(250):
        bridge.step()
        v = bridge.vehicles.read_vehicles()
        assert bridge.vehicles.vehicle_pose("obs") == pytest.approx((ox, oy, oyaw), abs=1e-6)
        if "car" not in v.ids:
            break
        i = v.ids.index("car")
        front, rear = v.x[i] + CAR_LEN / 2, v.x[i] - CAR_LEN / 2
        if front > ox - 2.0 and rear < ox + 2.0:  # longitudinally level with it
            lanes_when_level.add(0 if v.y[i] < 0.0 else 1)
        elif front <= ox - 2.0:
            speed_behind.append(v.speed_mps[i])
    assert libsumo.simulation.getCollidingVehiclesIDList() == ()
    if both_lanes:  # stopped behind, at SUMO's standstill gap (minGap 2.5 m)
        assert not lanes_when_level and speed_behind[-1] < 0.01
        assert front == pytest.approx(ox - 2.0 - 2.5, abs=0.2)
    else:  # went past on lane 1 (the left lane), never level with it on lane 0
        assert lanes_when_level == {1}
        assert front > ox + 50.0 or "car" not in v.ids


def test_obstacle_on_curve_pose_matches_sumo(bridge: SumoBridge) -> None:
    asked = [_curve_point(th, R_CURVE + LANE_W / 2) for th in (0.3, 0.7, 1.1)]
    got = {}
    for j, (x, y, yaw) in enumerate(asked):
        got[f"o{j}"] = bridge.vehicles.add_obstacle(
            f"o{j}", x=x, y=y, yaw=yaw, length_m=5.0, width_m=2.0
        )
        # snapped onto lane 0; the centre is the chord midpoint, L^2 / 8R = 6 cm inside
        assert got[f"o{j}"] == pytest.approx((x, y, yaw), abs=0.2)
    bridge.step()
    assert bridge.vehicles.obstacle_ids == frozenset(got)
    for oid, pose in got.items():
        sx, sy, syaw = bridge.vehicles.vehicle_pose(oid)
        assert math.hypot(sx - pose[0], sy - pose[1]) < 0.03
        assert abs(syaw - pose[2]) < math.radians(0.1)


def test_obstacle_waiting_to_enter(bridge: SumoBridge) -> None:
    # a controlled car sits on the obstacle's spot, so SUMO cannot insert it yet
    bridge.vehicles.add_controlled("av0", route_id="r", type_id="av", x=120.0, y=LANE0_Y, yaw=0.0)
    bridge.step()
    pose = bridge.vehicles.add_obstacle(
        "obs", x=120.0, y=LANE0_Y, yaw=0.0, length_m=4.0, width_m=2.0
    )
    bridge.vehicles.move_controlled(["av0"], [120.0], [LANE0_Y], [0.0])
    bridge.step()
    assert "obs" not in bridge.vehicles.read_vehicles().ids
    assert bridge.vehicles.vehicle_pose("obs") == pose  # the prediction while it waits
    bridge.vehicles.move_controlled(["av0"], [200.0], [LANE0_Y], [0.0])
    bridge.step()
    bridge.vehicles.move_controlled(["av0"], [200.0], [LANE0_Y], [0.0])
    bridge.step()
    assert "obs" in bridge.vehicles.read_vehicles().ids
    assert bridge.vehicles.vehicle_pose("obs") == pytest.approx(pose, abs=0.01)


def test_files_from_outside(net_file: Path, tmp_path: Path) -> None:
    add = tmp_path / "types.add.xml"
    add.write_text('<additional><vType id="bus" length="12.0" width="2.5"/></additional>')
    fcd = tmp_path / "fcd.xml"
    with SumoBridge(net_file, seed=4, additional_files=[add], fcd_output=fcd) as b:
        with pytest.raises(SimulationError, match="already defined"):
            b.add_vehicle_type("bus", length_m=10.0, width_m=2.5, max_speed_mps=10.0)
        b.add_route("r", ["e0", "e1"])
        b.vehicles.add_traffic_vehicle("b0", route_id="r", type_id="bus", depart_pos_m=50.0)
        for _ in range(5):
            b.step()
        v = b.vehicles.read_vehicles()
        assert v.type_ids == ("bus",) and (v.length_m[0], v.width_m[0]) == (12.0, 2.5)
    text = fcd.read_text()
    assert "<fcd-export" in text and 'id="b0"' in text


def test_controlled_vehicle_past_route_end_is_not_lost(bridge: SumoBridge) -> None:
    bridge.add_route("short", ["e0"])
    bridge.vehicles.add_controlled(
        "av0", route_id="short", type_id="av", x=280.0, y=LANE0_Y, yaw=0.0
    )
    # moved along e0, onto e1 (not on its route) and off the end of the network
    path = [(280.0 + 2.0 * k, LANE0_Y, 0.0) for k in range(15)]
    path += [(352.0, 40.0 + 2.0 * k, math.pi / 2) for k in range(15)]
    for x, y, yaw in path:
        bridge.vehicles.move_controlled(["av0"], [x], [y], [yaw])
        bridge.step()
        assert bridge.vehicles.vehicle_pose("av0") == pytest.approx((x, y, yaw), abs=1e-3)
    # not moved for a while, SUMO drives it to the end of its route and removes it
    bridge.vehicles.move_controlled(["av0"], [285.0], [LANE0_Y], [0.0])
    bridge.step()
    for _ in range(100):
        bridge.step()
    assert "av0" not in bridge.vehicles.read_vehicles().ids
    bridge.vehicles.move_controlled(["av0"], [100.0], [LANE0_Y], [0.0])
    assert bridge.vehicles.readded_count == 1
    bridge.step()
    assert bridge.vehicles.vehicle_pose("av0") == pytest.approx((100.0, LANE0_Y, 0.0), abs=1e-3)
    assert bridge.vehicles.controlled_ids == ("av0",)


def _traffic_run(b: SumoBridge) -> list[tuple[tuple[str, ...], np.ndarray]]:
    b.add_vehicle_type("noisy", length_m=4.0, width_m=1.8, max_speed_mps=15.0,
                       params={"sigma": 0.8, "speedDev": 0.2})  # fmt: skip
    b.add_route("r", ["e0", "e1"])
    out = []
    for k in range(200):
        if k % 20 == 0:
            b.vehicles.add_traffic_vehicle(
                f"t{k}", route_id="r", type_id="noisy", depart_lane=k // 20 % 2
            )
        b.step()
        v = b.vehicles.read_vehicles()
        out.append((v.ids, np.stack([v.x, v.y, v.yaw, v.speed_mps])))
    return out


def test_same_seed_same_trajectories(net_file: Path) -> None:
    with SumoBridge(net_file, seed=7) as b:
        first = _traffic_run(b)
        b.reset(7)
        second = _traffic_run(b)
        b.reset(8)
        other = _traffic_run(b)
    assert len(first[-1][0]) >= 5
    for (ids1, s1), (ids2, s2) in zip(first, second, strict=True):
        assert ids1 == ids2
        assert np.array_equal(s1, s2)
    differs = any(
        ids1 != ids3 or not np.array_equal(s1, s3)
        for (ids1, s1), (ids3, s3) in zip(first, other, strict=True)
    )
    assert differs


def test_car_follow_model_is_applied(bridge: SumoBridge) -> None:
    common = {"length_m": 4.0, "width_m": 1.8, "max_speed_mps": 13.0}
    par = {"sigma": 0.0, "speedDev": 0.0, "accel": 2.0}
    bridge.add_vehicle_type("krauss", **common, params=par)
    bridge.add_vehicle_type("idm", **common, car_follow_model="IDM", params=par)
    bridge.vehicles.add_traffic_vehicle("k", route_id="r", type_id="krauss", depart_lane=0,
                               depart_speed=0.0)  # fmt: skip
    bridge.vehicles.add_traffic_vehicle(
        "i", route_id="r", type_id="idm", depart_lane=1, depart_speed=0.0
    )
    for _ in range(31):
        bridge.step()
    # Krauss (sigma 0) accelerates at `accel` up to v_max: 2 m/s^2 * 3 s = 6 m/s
    assert bridge.vehicles.vehicle_speed("k") == pytest.approx(6.0, abs=0.25)
    for _ in range(50):
        bridge.step()
    # ... and is at v_max = 13 m/s after 8 s; IDM follows dv/dt = a * (1 - (v / v0)^4)
    assert bridge.vehicles.vehicle_speed("k") == pytest.approx(13.0, abs=0.05)
    v_idm = 0.0
    for _ in range(80):
        v_idm += 0.1 * 2.0 * (1.0 - (v_idm / 13.0) ** 4)
    assert bridge.vehicles.vehicle_speed("i") == pytest.approx(v_idm, abs=0.1)
    assert v_idm < 12.4
    with pytest.raises(SimulationError, match="car-following model"):
        bridge.add_vehicle_type("idm", **common, car_follow_model="Krauss")
    with pytest.raises(ValueError, match="unknown parameter"):
        bridge.add_vehicle_type("x", **common, params={"acel": 2.0})


def test_reset_keeps_types_and_routes(bridge: SumoBridge) -> None:
    bridge.vehicles.add_controlled("av0", route_id="r", type_id="av", x=50.0, y=LANE0_Y, yaw=0.0)
    for _ in range(3):
        bridge.step()
    bridge.reset(2)
    assert (bridge.step_count, bridge.seed, bridge.vehicles.controlled_ids) == (0, 2, ())
    assert bridge.vehicles.read_vehicles().ids == ()
    bridge.vehicles.add_controlled("av0", route_id="r", type_id="av", x=70.0, y=LANE0_Y, yaw=0.0)
    bridge.step()
    assert bridge.vehicles.vehicle_pose("av0") == pytest.approx((70.0, LANE0_Y, 0.0), abs=1e-3)
    assert bridge.time_s == pytest.approx(0.1)
    bridge.vehicles.remove("av0")
    assert bridge.vehicles.read_vehicles().ids == () and bridge.vehicles.controlled_ids == ()


def test_numpy_scalars_accepted(bridge: SumoBridge) -> None:
    f32, i64 = np.float32, np.int64
    bridge.vehicles.add_controlled("av0", route_id="r", type_id="av", x=f32(50.0), y=f32(LANE0_Y),
                          yaw=f32(0.0))  # fmt: skip
    bridge.vehicles.move_controlled(["av0"], np.array([f32(52.0)]), np.array([LANE0_Y], np.float32),
                           np.zeros(1, np.float32))  # fmt: skip
    bridge.vehicles.add_obstacle("obs", x=np.float64(200.0), y=f32(1.0), yaw=f32(0.0),
                        length_m=f32(4.0), width_m=i64(2))  # fmt: skip
    bridge.vehicles.add_traffic_vehicle("t", route_id="r", type_id="car", depart_pos_m=f32(10.0),
                               depart_lane=i64(1), depart_speed=f32(5.0))  # fmt: skip
    bridge.step()
    assert set(bridge.vehicles.read_vehicles().ids) == {"av0", "obs", "t"}
    assert bridge.vehicles.vehicle_pose("av0")[0] == pytest.approx(52.0, abs=1e-3)
    bridge.reset(i64(3))
    assert bridge.seed == 3


def test_bad_pose_and_unknown_vehicle_rejected(bridge: SumoBridge) -> None:
    bridge.vehicles.add_controlled("av0", route_id="r", type_id="av", x=50.0, y=LANE0_Y, yaw=0.0)
    with pytest.raises(ValueError, match="av0"):
        bridge.vehicles.move_controlled(["av0"], [np.nan], [0.0], [0.0])
    with pytest.raises(ValueError, match="shape"):
        bridge.vehicles.move_controlled(["av0"], [1.0, 2.0], [0.0], [0.0])
    with pytest.raises(SimulationError, match="not controlled"):
        bridge.vehicles.move_controlled(["ghost"], [1.0], [0.0], [0.0])
    with pytest.raises(SimulationError, match="already exists"):
        bridge.vehicles.add_controlled("av0", route_id="r", type_id="av", x=50.0, y=0.0, yaw=0.0)
    with pytest.raises(SimulationError, match="unknown vehicle type"):
        bridge.vehicles.add_controlled("av1", route_id="r", type_id="nope", x=50.0, y=0.0, yaw=0.0)
    with pytest.raises(SimulationError, match="route 'bad'"):
        bridge.add_route("bad", ["e0", "nowhere"])
    with pytest.raises(SimulationError, match="ghost"):
        bridge.vehicles.vehicle_pose("ghost")


# ---------------------------------------------------------------- start-up failures
def test_missing_net_names_the_path(tmp_path: Path) -> None:
    missing = tmp_path / "nothere.net.xml"
    b = SumoBridge(missing, seed=0)
    with pytest.raises(NetworkError, match=r"nothere\.net\.xml"):
        b.start()
    assert not b.is_live


def test_net_without_version_never_reaches_sumo(net_file: Path, tmp_path: Path) -> None:
    text = net_file.read_text()
    bad = tmp_path / "nover.net.xml"
    bad.write_text(text.replace('<net version="', '<net nover="', 1))
    b = SumoBridge(bad, seed=0)
    with pytest.raises(NetworkError, match="version"):
        b.start()
    assert not b.is_live and not libsumo.isLoaded()


@pytest.mark.parametrize(
    ("content", "match"),
    [
        ("this is not xml <", "well-formed"),
        ('<routes version="1.20"><vType id="a"/></routes>', "not <net>"),
        ('<net version="1.20"><location netOffset="0,0"/></net>', "no <edge>"),
        ("", "well-formed|empty"),
    ],
)
def test_validate_network_rejects(tmp_path: Path, content: str, match: str) -> None:
    f = tmp_path / "x.net.xml"
    f.write_text(content)
    with pytest.raises(NetworkError, match=match):
        validate_network(f)


def test_second_live_bridge_refused(net_file: Path) -> None:
    with SumoBridge(net_file, seed=1) as first:
        second = SumoBridge(net_file, seed=2)
        with pytest.raises(SimulationError, match="one simulation per process"):
            second.start()
        first.step()  # the first one is untouched
        assert first.step_count == 1
    with SumoBridge(net_file, seed=2) as third:  # after close(), a new one may start
        third.step()


def test_gui_without_display(net_file: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    with pytest.raises(SimulationError, match="needs a display"):
        SumoBridge(net_file, seed=1, gui=True).start()


def test_gui_path_runs_through_traci(net_file: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # the traci code path, with the plain `sumo` binary standing in for sumo-gui
    import cosim.sumo.bridge as sb

    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(sb, "sumo_binary", lambda name="sumo": sumo_binary("sumo"))
    with SumoBridge(net_file, seed=1, gui=True) as b:
        b.add_vehicle_type("av", length_m=AV_LEN, width_m=AV_WID, max_speed_mps=30.0)
        b.add_route("r", ["e0", "e1"])
        b.vehicles.add_controlled("av0", route_id="r", type_id="av", x=np.float32(40.0), y=LANE0_Y,
                         yaw=0.0)  # fmt: skip
        b.step()
        assert b.vehicles.vehicle_pose("av0") == pytest.approx((40.0, LANE0_Y, 0.0), abs=1e-3)
        b.reset(5)
        assert b.vehicles.read_vehicles().ids == ()
        with pytest.raises(SimulationError, match="one simulation per process"):
            SumoBridge(net_file, seed=1).start()


def test_bad_option_and_missing_route_file_explained(net_file: Path, tmp_path: Path) -> None:
    with pytest.raises(SimulationError, match="bogus"):
        SumoBridge(net_file, seed=1, extra_args=["--bogus-option", "1"]).start()
    with pytest.raises(SimulationError, match=r"nothere\.rou\.xml"):
        SumoBridge(net_file, seed=1, route_files=[tmp_path / "nothere.rou.xml"]).start()
    with SumoBridge(net_file, seed=1) as b:  # libsumo survives the failed starts
        b.step()


def test_constructor_checks() -> None:
    with pytest.raises(ValueError, match="seed"):
        SumoBridge("x.net.xml", seed=1.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="step_length_s"):
        SumoBridge("x.net.xml", seed=1, step_length_s=0.0)
    with pytest.raises(SimulationError, match="start"):
        SumoBridge("x.net.xml", seed=1).step()


def test_bulk_read_reuses_sizes_only_while_nothing_changed(bridge: SumoBridge) -> None:
    """The read keeps the last step's ids, types and sizes while SUMO's id list is the
    same; a type redefined in place, or a car gone and another of that id back with another
    type, is read afresh."""
    bridge.add_vehicle_type("long", length_m=7.0, width_m=2.2, max_speed_mps=13.0)
    veh = bridge.vehicles
    veh.add_traffic_vehicle("t", route_id="r", type_id="car", depart_pos_m=10.0, depart_speed=5.0)
    bridge.step()
    first, again = veh.read_vehicles(), veh.read_vehicles()
    assert first.ids == again.ids == ("t",) and again.length_m[0] == CAR_LEN
    assert again.x[0] == first.x[0]  # same step: the same pose (nothing cached but sizes)
    bridge.step()
    moved = veh.read_vehicles()
    assert moved.x[0] > first.x[0] and moved.length_m[0] == CAR_LEN
    bridge.add_vehicle_type("car", length_m=5.0, width_m=1.8, max_speed_mps=13.0)
    assert veh.read_vehicles().length_m[0] == 5.0  # the type's new size
    veh.remove("t")
    veh.add_traffic_vehicle("t", route_id="r", type_id="long", depart_pos_m=30.0, depart_speed=5.0)
    bridge.step()
    back = veh.read_vehicles()
    assert back.ids == ("t",) and back.type_ids == ("long",)
    assert (back.length_m[0], back.width_m[0]) == (7.0, 2.2)
