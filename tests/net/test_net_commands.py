"""`coopdrive net generate` and `net import-osm`: networks, scenarios, errors, determinism."""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from agents.cli import main
from cosim.errors import NetworkError
from cosim.scenario.loader import load_scenario
from cosim.scene.track import Track
from sumo_net.course import cache_key, generate_course
from sumo_net.generator import GeneratorParams

sys.path.insert(0, str(Path(__file__).resolve().parent))
from osm_fixture import write_osm


@pytest.fixture(autouse=True)
def _cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COOPDRIVE_CACHE", str(tmp_path / "cache"))


def test_same_seed_same_net_byte_for_byte(tmp_path: Path) -> None:
    a = generate_course(2, out_dir=tmp_path / "a")
    b = generate_course(2, out_dir=tmp_path / "b")
    assert a.net_file.read_bytes() == b.net_file.read_bytes()
    assert "generated on" not in a.net_file.read_text()  # the date stamp is gone
    root = ET.parse(a.net_file).getroot()
    assert root.get("version")  # SUMO needs it
    track = Track.from_net(a.net_file, a.route)
    assert track.n_lanes == 2
    assert track.length_m == pytest.approx(a.length_m, rel=0.02)
    assert generate_course(3, out_dir=tmp_path / "c").net_file.read_bytes() != (
        a.net_file.read_bytes()
    )


def test_cache_builds_once(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    a = generate_course(7, cache_dir=cache)
    mtime = a.net_file.stat().st_mtime_ns
    b = generate_course(7, cache_dir=cache)
    assert b.net_file == a.net_file and b.net_file.stat().st_mtime_ns == mtime
    assert a.net_file.parent.name == cache_key(7, GeneratorParams())
    other = generate_course(7, GeneratorParams(max_length_m=1000.0), cache_dir=cache)
    assert other.net_file != a.net_file
    assert [p.name for p in cache.iterdir() if p.name.startswith(".")] == []


def test_generate_writes_a_scenario_that_check_accepts(tmp_path: Path, capsys) -> None:
    out = tmp_path / "seed7"
    assert main(["net", "generate", "--seed", "7", "--out", str(out)]) == 0
    assert "tightest lane radius" in capsys.readouterr().out
    assert {p.name for p in out.iterdir()} >= {"course.net.xml", "scenario.toml"}
    assert main(["check", str(out / "scenario.toml")]) == 0
    cfg = load_scenario(out / "scenario.toml")
    assert cfg.obstacles.placement == "course"


@pytest.mark.parametrize(
    ("args", "flag"),
    [
        (["--max-length-m", "2000"], "--min-length-m/--max-length-m"),
        (["--min-radius-m", "5"], "--min-radius-m"),
        (["--features", "arc,loop"], "--features"),
        (["--boxes", "9"], "--boxes"),
        (["--seed", "-3"], "--seed"),
    ],
)
def test_generate_bad_input_one_line_exit_2(tmp_path: Path, capsys, args, flag) -> None:
    out = tmp_path / "x"
    argv = ["net", "generate", "--seed", "1", "--out", str(out), *args]
    if "--seed" in args:
        argv = ["net", "generate", "--out", str(out), *args]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("coopdrive: error: command line: " + flag)
    assert not out.exists()


def test_net_commands_have_help(capsys) -> None:
    for sub in ("generate", "import-osm", "zoo"):
        assert main(["net", sub, "--help"]) == 0
        assert "usage: coopdrive net " + sub in capsys.readouterr().out


def test_import_osm_picks_the_two_lane_road(tmp_path: Path, capsys) -> None:
    osm = write_osm(tmp_path / "town.osm")
    out = tmp_path / "town"
    assert main(["net", "import-osm", str(osm), "--out", str(out)]) == 0
    assert "route of" in capsys.readouterr().out
    assert main(["check", str(out / "scenario.toml")]) == 0
    cfg = load_scenario(out / "scenario.toml")
    track = Track.from_net(cfg.track.net, cfg.track.route)
    assert track.n_lanes == 2 and track.length_m > 380.0
    # the given edges are checked; a wrong one is one line, exit 2
    first = cfg.track.route[0]
    assert (
        main(["net", "import-osm", str(osm), "--out", str(tmp_path / "t2"), "--route", first]) == 0
    )
    assert (
        main(["net", "import-osm", str(osm), "--out", str(tmp_path / "t3"), "--route", "nope"]) == 2
    )
    assert "'nope' is not in the network" in capsys.readouterr().err


def test_import_osm_errors(tmp_path: Path, capsys) -> None:
    narrow = write_osm(tmp_path / "narrow.osm", two_lane=False)
    out = tmp_path / "n"
    assert main(["net", "import-osm", str(narrow), "--out", str(out)]) == 2
    assert "no road with two lanes" in capsys.readouterr().err
    assert not out.exists()
    assert main(["net", "import-osm", str(tmp_path / "missing.osm"), "--out", str(out)]) == 2
    assert "OSM file not found" in capsys.readouterr().err
    bad = tmp_path / "bad.osm"
    bad.write_text("<html/>")
    with pytest.raises(NetworkError, match="not an OSM XML file"):
        from sumo_net.osm import import_osm

        import_osm(bad, out)


def test_import_osm_two_way_road_takes_one_direction(tmp_path: Path) -> None:
    from sumo_net.osm import import_osm

    imp = import_osm(write_osm(tmp_path / "wide.osm", both_ways=True), tmp_path / "w")
    track = Track.from_net(imp.net_file, imp.route)
    assert track.n_lanes == 2 and imp.length_m > 380.0
    backward = [e.startswith("-") for e in imp.route]
    assert all(backward) or not any(backward)  # one direction only



def test_a_course_check_would_refuse_is_redrawn_deterministically(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A build that `check` refuses is replaced by the seed's next drivable RNG stream, the
    same one every time, and the cache remembers which stream it kept."""
    import sumo_net.course as course_mod
    from sumo_net.generator import draw_course

    first = draw_course(9000).attempt
    assert course_mod.drivability_problem(generate_course(9000, out_dir=tmp_path / "0")) is None
    real = course_mod.drivability_problem
    refused: list[int] = []

    def refuse_first(built):  # stands in for a course the road model finds undrivable
        if built.attempt == first:
            refused.append(built.attempt)
            return "lane 0 turns on a 5.1 m radius"
        return real(built)

    monkeypatch.setattr(course_mod, "drivability_problem", refuse_first)
    a = generate_course(9000, out_dir=tmp_path / "a")
    b = generate_course(9000, out_dir=tmp_path / "b")
    assert refused and a.attempt > first and b.attempt == a.attempt
    assert f"attempt {a.attempt}," in (tmp_path / "a" / "course.nod.xml").read_text()
    assert a.net_file.read_bytes() == b.net_file.read_bytes()
    cached = generate_course(9000, cache_dir=tmp_path / "cache")
    assert (cached.attempt, cached.route) == (a.attempt, a.route)
    assert generate_course(9000, cache_dir=tmp_path / "cache").attempt == a.attempt
