"""cosim.sumo.netcopy: disjoint, shifted, prefixed copies of a network (sumolib and SUMO)."""

from __future__ import annotations

import math
import subprocess
from pathlib import Path

import numpy as np
import pytest
import sumolib

from cosim.errors import NetworkError
from cosim.sumo.bridge import SumoBridge, sumo_binary
from cosim.sumo.netcopy import ReplicatedNet, default_cache_dir, replicate_network


@pytest.fixture(scope="module")
def tls_net(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A T: A -> B -> C (400 m east) and a curved branch B -> D (north), traffic light at B.

    Written with 4 decimals: a copy made through a 2-decimal dump would be 5 mm off.
    """
    d = tmp_path_factory.mktemp("tnet")
    (d / "n.nod.xml").write_text(
        '<nodes><node id="A" x="0" y="0"/><node id="B" x="200" y="0" type="traffic_light"/>'
        '<node id="C" x="400" y="0"/><node id="D" x="260" y="60"/></nodes>'
    )
    arc = " ".join(
        f"{200 + 60 * math.sin(t):.3f},{60 - 60 * math.cos(t):.3f}"
        for t in np.linspace(0.0, math.pi / 2, 9)
    )
    (d / "n.edg.xml").write_text(
        '<edges><edge id="ab" from="A" to="B" type="t2" shape="0,0 200,0" spreadType="center"/>'
        '<edge id="bc" from="B" to="C" type="t2" shape="200,0 400,0" spreadType="center"/>'
        f'<edge id="bd" from="B" to="D" type="t2" shape="{arc}" spreadType="center"/></edges>'
    )
    (d / "n.typ.xml").write_text(
        '<types><type id="t2" numLanes="2" width="3.5" speed="13.89"/></types>'
    )
    out = d / "n.net.xml"
    subprocess.run(
        [str(sumo_binary("netconvert")), "-n", str(d / "n.nod.xml"), "-e", str(d / "n.edg.xml"),
         "-t", str(d / "n.typ.xml"), "--offset.disable-normalization", "true",
         "--precision", "4", "-o", str(out)],
        check=True, capture_output=True, timeout=60,
    )  # fmt: skip
    return out


@pytest.fixture(scope="module")
def three(tls_net: Path, tmp_path_factory: pytest.TempPathFactory) -> ReplicatedNet:
    return replicate_network(tls_net, 3, cache_dir=tmp_path_factory.mktemp("cache"))


def test_copies_are_shifted_originals(tls_net: Path, three: ReplicatedNet) -> None:
    assert not three.cached
    assert three.spacing_m == 400.0 + 100.0  # x extent + 100 m
    assert np.array_equal(three.offsets, [[0.0, 0.0], [500.0, 0.0], [1000.0, 0.0]])
    orig = sumolib.net.readNet(str(tls_net), withInternal=True)
    copy = sumolib.net.readNet(str(three.net_file), withInternal=True)
    orig_edges = orig.getEdges(withInternal=True)
    assert len(copy.getEdges(withInternal=True)) == 3 * len(orig_edges)
    assert any(e.getID().startswith(":") for e in orig_edges)  # internal lanes checked too
    worst = 0.0
    for k in range(3):
        for edge in orig_edges:
            twin = copy.getEdge(three.edge_id(k, edge.getID()))
            assert len(twin.getLanes()) == len(edge.getLanes())
            for lane, twin_lane in zip(edge.getLanes(), twin.getLanes(), strict=True):
                a, b = np.array(lane.getShape()), np.array(twin_lane.getShape())
                assert a.shape == b.shape, lane.getID()
                worst = max(worst, float(np.abs(a + three.offsets[k] - b).max()))
                assert twin_lane.getWidth() == lane.getWidth()
    assert worst < 1e-3
    ids = {e.getID() for e in copy.getEdges(withInternal=False)}
    assert ids == {f"w{k}_{e}" for k in range(3) for e in ("ab", "bc", "bd")}
    assert {t.getID() for t in copy.getTrafficLights()} == {"w0_B", "w1_B", "w2_B"}


def test_second_call_hits_the_cache(tls_net: Path, three: ReplicatedNet) -> None:
    mtime = three.net_file.stat().st_mtime_ns
    again = replicate_network(tls_net, 3, cache_dir=three.net_file.parent)
    assert again.cached and again.net_file == three.net_file
    assert three.net_file.stat().st_mtime_ns == mtime
    assert np.array_equal(again.offsets, three.offsets)
    assert [p.name for p in three.net_file.parent.iterdir()] == [three.net_file.name]  # no temp


def test_sumo_drives_every_copy(three: ReplicatedNet) -> None:
    with SumoBridge(three.net_file, seed=0) as b:
        b.add_vehicle_type("car", length_m=4.0, width_m=1.8, max_speed_mps=13.0,
                           params={"sigma": 0.0, "speedDev": 0.0})  # fmt: skip
        for k in range(3):
            b.add_route(f"r{k}", [three.edge_id(k, "ab"), three.edge_id(k, "bd")])
            b.vehicles.add_traffic_vehicle(
                f"c{k}", route_id=f"r{k}", type_id="car", depart_pos_m=150.0, depart_speed=10.0
            )
        for _ in range(100):
            b.step()
        v = b.vehicles.read_vehicles()
        assert v.ids == ("c0", "c1", "c2")
        local_x = v.x - three.offsets[:, 0]
        # all three went through their copy's junction and up the curve, identically
        assert np.all(local_x > 205.0) and np.all(v.y > 5.0)
        assert np.allclose(local_x, local_x[0], atol=1e-6) and np.allclose(v.y, v.y[0])


def test_cache_dir_from_environment(
    tls_net: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("COOPDRIVE_CACHE", "cc")  # a relative folder works too
    assert default_cache_dir() == Path("cc") / "nets"
    one = replicate_network(tls_net, 1, spacing_m=450.0)
    assert one.net_file.parent == (tmp_path / "cc" / "nets").resolve() and not one.cached
    assert one.net_file.is_absolute() and one.net_file.is_file()
    assert one.prefix(0) == "w0_" and one.edge_id(0, ":B_0") == ":w0_B_0"
    with pytest.raises(ValueError, match="copy index"):
        one.prefix(1)


def test_bad_arguments(tls_net: Path, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="overlap"):
        replicate_network(tls_net, 2, spacing_m=410.0, cache_dir=tmp_path)
    with pytest.raises(ValueError, match="copies"):
        replicate_network(tls_net, 0, cache_dir=tmp_path)
    with pytest.raises(NetworkError, match=r"missing\.net\.xml"):
        replicate_network(tmp_path / "missing.net.xml", 2, cache_dir=tmp_path)
    assert list(tmp_path.iterdir()) == []
