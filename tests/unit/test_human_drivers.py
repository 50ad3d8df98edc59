"""Scripted human drivers: parameters, options, participants, the driver's delays and
manners on hand-made views, and (with SUMO) solo laps per skill and mixed traffic."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import STAGE1, write_scenario

from agents.drivers.human import HumanDriver, OUNoise, expected_drift_m, make_human
from agents.drivers.human_params import (
    PAPER_ORDER,
    PARTICIPANT_SPREAD,
    PRESETS,
    HumanParams,
    _read_presets,
    human_params_from_options,
    lane_keeping_params,
    participant_params,
    population,
    preset,
    with_behaviours,
)
from agents.runs.metrics import lane_keeping_error, pair_safety
from agents.runs.races import run_races
from cosim.drivers import DriverContext, DriverView, available_drivers, make_driver
from cosim.scenario.loader import load_scenario
from cosim.scenario.schema import PhysicsConfig
from cosim.scene.track import load_track
from cosim.vehicle.params import vehicle_params
from sumo_net import build, design

DT = 0.1
QUIET = dict(steer_noise=0.0, throttle_noise=0.0, wander_m=0.0, lane_bias_m=0.0)


# ---------------------------------------------------------------- parameters and options


def test_presets_and_behaviours_by_name() -> None:
    assert set(PRESETS) == {"pro", "intermediate", "beginner"}
    pro, beg = preset("pro"), preset("beginner")
    assert pro.reaction_s < preset("intermediate").reaction_s < beg.reaction_s
    assert pro.speed_factor > beg.speed_factor and pro.wander_m < beg.wander_m
    with pytest.raises(ValueError, match="unknown human preset 'expert'; known: pro, interm"):
        preset("expert")
    with pytest.raises(ValueError, match="known: aggressive, lane_ignoring, defensive"):
        with_behaviours(pro, ["reckless"])
    with pytest.raises(ValueError, match="exclude each other"):
        with_behaviours(pro, ["aggressive", "defensive"])
    agg = with_behaviours(pro, ["aggressive"])
    assert agg.push_m > 0 and agg.cut_in_ahead_m > 0 and agg.follow_gap_m < pro.follow_gap_m
    assert agg.speed_factor == pytest.approx(pro.speed_factor * 1.03)
    dfn = with_behaviours(pro, ("defensive",))
    assert dfn.speed_factor == pytest.approx(0.93 * pro.speed_factor)
    assert dfn.keep_away_m > pro.keep_away_m and dfn.beside_speed_factor < 1.0
    assert dfn.follow_gap_m > pro.follow_gap_m and dfn.push_m == 0.0
    assert with_behaviours(pro, ["lane_ignoring"]).apex_shift_m == 2.2
    assert pro.apex_shift_m == 0.0  # presets keep to their lane


def test_lane_keeping_params_share_fields() -> None:
    p = replace(preset("beginner"), swerve_after_m=17.0)
    lk = lane_keeping_params(p)
    assert lk.speed_factor == p.speed_factor and lk.lookahead_s == p.lookahead_s
    assert lk.swerve_after_m == 17.0 and lk.follow_gap_m == p.follow_gap_m


def test_options_are_checked() -> None:
    p, beh = human_params_from_options({"preset": "pro", "behaviours": ["aggressive"]})
    assert beh == ("aggressive",) and p == with_behaviours(preset("pro"), ["aggressive"])
    assert human_params_from_options({})[0] == preset("intermediate")
    p, _ = human_params_from_options({"preset": "pro", "reaction_s": 1.2, "lane_bias_m": -0.2})
    assert p.reaction_s == 1.2 and p.lane_bias_m == -0.2
    bad = [
        ({"skill": "pro"}, "unknown human option"),
        ({"preset": 3}, "'preset' must be a string"),
        ({"preset": "god"}, "unknown human preset"),
        ({"behaviours": "aggressive"}, "'behaviours' must be a list"),
        ({"participant": "7"}, "'participant' must be an int >= 1"),
        ({"participant": 0}, "'participant' must be an int >= 1"),
        ({"participant": True}, "'participant' must be an int >= 1"),
        ({"population_seed": -1}, "'population_seed' must be an int >= 0"),
        ({"reaction_s": -0.5}, "'reaction_s' must be a non-negative number"),
        ({"wander_m": float("nan")}, "'wander_m' must be"),
        ({"speed_factor": "fast"}, "'speed_factor' must be"),
    ]
    for options, message in bad:
        with pytest.raises(ValueError, match=message):
            make_human(options)


def test_participant_is_the_same_driver_every_time() -> None:
    base = preset("pro")
    p7 = participant_params(base, 7, population_seed=0)
    assert p7 == participant_params(base, 7, 0)
    assert p7 == human_params_from_options({"preset": "pro", "participant": 7})[0]
    assert p7 != participant_params(base, 8, 0) and p7 != participant_params(base, 7, 1)
    # the documented draw: one standard normal per spread field, in the table's order
    z = np.random.default_rng([0, 7]).standard_normal(len(PARTICIPANT_SPREAD))
    names = list(PARTICIPANT_SPREAD)
    assert p7.reaction_s == pytest.approx(min(max(0.7 * math.exp(0.2 * z[0]), 0.3), 2.5))
    k = names.index("speed_factor")
    assert p7.speed_factor == pytest.approx(1.0 + 0.025 * z[k])
    k = names.index("lane_bias_m")
    assert p7.lane_bias_m == pytest.approx(0.6 * base.wander_m * z[k])
    assert p7.follow_gap_m == base.follow_gap_m  # fields without a spread are the preset's


def test_population_order() -> None:
    paper = population()
    assert [n for n, _ in paper] == list(range(1, 12))
    assert [s for _, s in paper] == list(PAPER_ORDER)
    assert [s for _, s in paper].count("pro") == 5 and paper[10] == (11, "beginner")
    assert population({"beginner": 1, "pro": 2}) == [(1, "pro"), (2, "beginner"), (3, "pro")]
    with pytest.raises(ValueError, match="unknown human preset"):
        population({"pro": 1, "expert": 1})
    with pytest.raises(ValueError, match="count of 'pro'"):
        population({"pro": -1})


def test_registered_by_name() -> None:
    assert "human" in available_drivers()
    drv = make_driver("human", {"preset": "beginner", "behaviours": ["defensive"]})
    assert isinstance(drv, HumanDriver) and drv.behaviours == ("defensive",)


# ---------------------------------------------------------------- the driver on hand-made views


@pytest.fixture(scope="module")
def track():
    return load_track(build.urban_track_net(), tuple(design.route()))


def _ctx(track, seed: int = 3) -> DriverContext:
    return DriverContext("h", 0, "human", track, vehicle_params(PhysicsConfig()), DT, {}, seed)


def _view(track, step: int, s_m: float, v_mps: float, others=(), lane_d: float = 0.0):
    """A view of a car on lane 0 at s_m (+ lane_d), others = rows (s, d, speed)."""
    x, y, yaw = track.pose_on_lane(0, s_m, lane_d)
    state = np.array([x, y, yaw, v_mps, 0.0, 0.0, 0.0])
    rows, sd = [], []
    for s_o, d_o, v_o in others:
        xo, yo = track.point_at(s_o, d_o)
        rows.append([xo, yo, float(np.interp(s_o, track.s, track.reference_yaw)), 3.6, 1.6, v_o])
        sd.append([s_o, d_o])
    return DriverView(
        observation=np.zeros(37, np.float32),
        state=state,
        s_m=s_m,
        d_m=-1.75 + lane_d,
        obstacles=np.zeros((0, 5)),
        others=np.array(rows).reshape(-1, 6),
        others_sd=np.array(sd).reshape(-1, 2),
        obstacles_sd=np.zeros((0, 2)),
        time_s=step * DT,
    )


def _driver(track, seed: int = 3, behaviours: tuple[str, ...] = (), **fields) -> HumanDriver:
    """A pro (with `behaviours`) without noise unless `fields` say otherwise."""
    drv = HumanDriver(replace(with_behaviours(preset("pro"), behaviours), **{**QUIET, **fields}))
    drv.reset(_ctx(track, seed))
    return drv


def test_control_delay_replays_commands_late(track) -> None:
    late = _driver(track, control_delay_s=0.3, delay_compensation=0.0)
    now = _driver(track, control_delay_s=0.0)
    views = [_view(track, k, 250.0 + 0.8 * k, 8.0, lane_d=0.3 * math.sin(k)) for k in range(12)]
    a = [late.act(v) for v in views]
    b = [now.act(v) for v in views]
    assert a[:3] == [(0.0, 0.0)] * 3
    assert a[3:] == b[:-3]
    assert len({round(s, 6) for s, _ in b}) > 5  # the commands really change
    # a restart (back at the start after a crash) empties the queue
    assert late.act(_view(track, 12, 10.0, 0.0))[0] == 0.0
    assert late.act(_view(track, 13, 10.0, 0.0)) == (0.0, 0.0)


def test_reaction_delay_to_a_stopped_car(track) -> None:
    def first_brake(reaction_s: float) -> int:
        drv = _driver(track, reaction_s=reaction_s, control_delay_s=0.0)
        for k in range(30):
            others = [(70.0, -1.75, 0.0)] if k >= 5 else []
            if drv.act(_view(track, k, 60.0, 8.0, others))[1] < 0:
                return k
        return -1

    assert first_brake(0.0) == 5
    assert first_brake(0.5) == 10  # sees the car 5 steps late
    assert first_brake(1.5) == 20


def test_others_are_seen_late_and_moved_on(track) -> None:
    drv = _driver(track, reaction_s=0.5)
    for k in range(6):
        seen = drv._perceive(_view(track, k, 60.0, 8.0, [(80.0 + 5.0 * DT * k, 1.75, 5.0)]))
    # the snapshot of step 0 (car at 80 m, 5 m/s), moved on by 0.5 s
    assert seen.others_sd[0, 0] == pytest.approx(80.0 + 5.0 * 0.5)
    assert seen.others_sd[0, 1] == pytest.approx(1.75)


def test_noise_is_seeded_and_ou(track) -> None:
    noisy = dict(steer_noise=0.05, throttle_noise=0.1, wander_m=0.3)
    views = [_view(track, k, 100.0 + k, 10.0) for k in range(30)]
    quiet = [_driver(track, 1).act(v) for v in views]
    d1, d2, d3 = (_driver(track, s, **noisy) for s in (1, 1, 2))
    r1, r2, r3 = ([d.act(v) for v in views] for d in (d1, d2, d3))
    assert r1 == r2 and r1 != r3 and r1 != quiet
    x = OUNoise(0.5, 1.0, DT, np.random.default_rng(0))
    xs = np.array([x.step() for _ in range(40000)])
    assert np.std(xs) == pytest.approx(0.5, rel=0.05)
    assert np.corrcoef(xs[:-1], xs[1:])[0, 1] == pytest.approx(math.exp(-DT / 1.0), abs=0.01)
    with pytest.raises(ValueError, match="OU noise"):
        OUNoise(-1.0, 1.0, DT, np.random.default_rng(0))


def test_target_stays_on_the_road(track) -> None:
    drv = _driver(track, lane_bias_m=-3.0)
    view = _view(track, 0, 100.0, 5.0)
    drv.act(view)
    lo = -3.5 + 0.8 + 0.3
    assert drv.target_offset(100.0, view) == pytest.approx(lo, abs=0.02)


def _settle(drv: HumanDriver, view_at, steps: int = 60) -> float:
    for k in range(steps):
        view = view_at(k)
        drv.act(view)
    return drv.target_offset(view.s_m, view)


def test_neighbour_beside_defensive_and_aggressive(track) -> None:
    def at(k):
        return _view(track, k, 100.0, 0.0, [(100.0, 1.75, 0.0)])

    dfn = _driver(track, behaviours=("defensive",))
    agg = _driver(track, behaviours=("aggressive",))
    assert _settle(dfn, at) == pytest.approx(-1.75 - 0.6, abs=0.01)  # keeps away
    assert _settle(agg, at) == pytest.approx(-1.75 + 0.9, abs=0.01)  # pushes toward it
    # defensive: at most 90 % of the neighbour's speed while beside it
    dfn = _driver(track, behaviours=("defensive",), control_delay_s=0.0)
    _, throttle = dfn.act(_view(track, 0, 100.0, 8.0, [(100.0, 1.75, 8.0)]))
    assert throttle == pytest.approx(0.6 * (0.9 * 8.0 - 8.0))


def test_aggressive_cuts_in_but_not_near_a_box(track) -> None:
    agg = _driver(track, behaviours=("aggressive",))
    assert _settle(agg, lambda k: _view(track, k, 100.0, 0.0, [(92.0, 1.75, 0.0)])) == (
        pytest.approx(1.75, abs=0.01)
    )  # 8 m ahead of the other lane's car: in front of it
    fast = _driver(track, behaviours=("aggressive",), control_delay_s=0.0)
    for k in range(3):  # at most 9.5 m/s while changing lanes
        _, throttle = fast.act(_view(track, k, 100.0, 11.0, [(92.0, 1.75, 11.0)]))
    assert 0.0 < fast._progress < 1.0 and throttle == pytest.approx(0.6 * (9.5 - 11.0))
    agg.reset(_ctx(track))

    def with_box(k):
        v = _view(track, k, 100.0, 0.0, [(92.0, 1.75, 0.0)])
        return replace(v, obstacles_sd=np.array([[130.0, 1.75]]))

    assert _settle(agg, with_box) == pytest.approx(-1.75, abs=0.01)


def test_lane_ignoring_cuts_to_the_inside(track) -> None:
    li = _driver(track, behaviours=("lane_ignoring",))
    # s = 325 m: the R15 left turn; the inside is left, across the lane divider
    target = _settle(li, lambda k: _view(track, k, 322.0, 0.0))
    assert target > 0.0
    # s = 420 m: a right turn; the right lane is already inside -> toward the right border
    li.reset(_ctx(track))
    assert _settle(li, lambda k: _view(track, k, 417.0, 0.0)) < -1.9


def test_expected_drift() -> None:
    kappa, v, ld = 1 / 80, 11.0, 8.45
    out = 0.73 * v**2 * kappa - 0.55 * kappa * ld**2
    assert expected_drift_m(kappa, v, ld) == pytest.approx(out)
    assert expected_drift_m(-kappa, v, ld) == pytest.approx(-out)
    assert expected_drift_m(0.06, 0.0, 3.5) == 0.0  # standing: nothing to cancel


@pytest.mark.parametrize(
    ("text", "problem"),
    [
        ("[pro]\nreaction = 1.0\n", r"\[pro\]\.reaction: not a HumanParams field"),
        ('[pro]\nreaction_s = "1"\n', r"\[pro\]\.reaction_s: must be a number"),
    ],
)
def test_bad_presets_file_names_file_and_field(tmp_path: Path, text: str, problem: str) -> None:
    path = tmp_path / "presets.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=f"presets.toml: {problem}"):
        _read_presets(path)


def test_human_params_fields_documented() -> None:
    src = Path(__file__).resolve().parents[2] / "agents" / "drivers" / "human_params.py"
    text = src.read_text()
    lines = text.splitlines()
    for f in HumanParams.__dataclass_fields__:
        at = lines.index(next(ln for ln in lines if ln.startswith(f"    {f}: float = ")))
        doc = []  # the field's `#:` comment block just above it (Sphinx attribute docs)
        while lines[at - 1 - len(doc)].startswith("    #: "):
            doc.append(lines[at - 1 - len(doc)])
        block = " ".join(doc)
        assert "[" in block and "(" in block, f"{f}: unit or source missing"


# ---------------------------------------------------------------- with SUMO


def _solo(folder: Path, options: str, name: str) -> Path:
    body = (
        f'name = "{name}"\n[[vehicles]]\nname = "h"\nlane = "right"\nkind = "human"\n'
        f'driver = "human"\ndriver_options = {options}\n'
    )
    return write_scenario(folder, STAGE1, body, f"{name}.toml")


# The human presets were calibrated against lane_keeping planning curves at 0.75 of the
# friction limit (its default until it dropped to 0.6 for courses of the track zoo): the
# calibration tests keep that reference driver.
LK_CALIBRATION = "{ lateral_accel_fraction = 0.75 }"


def _mixed(folder: Path, options: str, name: str) -> Path:
    body = (
        f'name = "{name}"\n[[vehicles]]\nname = "av"\nlane = "left"\ndriver = "lane_keeping"\n'
        f"driver_options = {LK_CALIBRATION}\n"
        f'[[vehicles]]\nname = "h"\nlane = "right"\nkind = "human"\ndriver = "human"\n'
        f"driver_options = {options}\n"
    )
    return write_scenario(folder, STAGE1, body, f"{name}.toml")


def solo_stats(folder: Path, options: str, laps: int) -> dict[str, float]:
    """Clean-lap time mean, RMS lane error before the boxes, crashed laps of solo races."""
    cfg = load_scenario(_solo(folder, options, f"solo{abs(hash(options)) % 10**6}"))
    track = load_track(cfg.track.net, cfg.track.route)
    res = run_races(cfg, laps, seed=2024)
    recs = [r.records[0] for r in res]
    clean = [r.lap_time_s for r in recs if r.crashes == 0 and r.finished]
    err = [lane_keeping_error(track, r.trajectories["h"], 0, s_range_m=(20, 460)) for r in res]
    return {
        "lap": float(np.mean(clean)) if clean else math.inf,
        "err": float(np.mean(err)),
        "crashed": sum(r.crashes > 0 for r in recs),
    }


def mixed_stats(folder: Path, options: str, races: int) -> dict[str, int]:
    """Close calls (TTC < 1.5 s) and accidents of the human beside the lane-keeping AV."""
    res = run_races(load_scenario(_mixed(folder, options, f"mix{len(options)}")), races, 2024)
    calls = sum(pair_safety(r.trajectories["av"], r.trajectories["h"])[1] for r in res)
    return {"close_calls": calls, "accidents": sum(r.accident for r in res)}


def test_short_solo_laps_pro_beats_beginner(tmp_path) -> None:
    pro = solo_stats(tmp_path, '{preset = "pro"}', 3)
    beg = solo_stats(tmp_path, '{preset = "beginner"}', 3)
    assert pro["crashed"] == 0
    assert pro["lap"] < beg["lap"] and pro["err"] < beg["err"]


def test_short_mixed_aggressive_has_more_close_calls(tmp_path) -> None:
    calm = mixed_stats(tmp_path, '{preset = "pro"}', 3)
    agg = mixed_stats(tmp_path, '{preset = "pro", behaviours = ["aggressive"]}', 3)
    assert calm == {"close_calls": 0, "accidents": 0}
    assert agg["close_calls"] >= 5 and agg["accidents"] >= 1


@pytest.mark.slow
def test_twenty_solo_laps_per_skill(tmp_path) -> None:
    body = (
        'name = "lk"\n[[vehicles]]\nname = "h"\nlane = "right"\ndriver = "lane_keeping"\n'
        f"driver_options = {LK_CALIBRATION}\n"
    )
    res = run_races(load_scenario(write_scenario(tmp_path, STAGE1, body, "lk.toml")), 20, 2024)
    lk_lap = float(np.mean([r.records[0].lap_time_s for r in res]))
    s = {p: solo_stats(tmp_path, f'{{preset = "{p}"}}', 20) for p in PRESETS}
    assert s["pro"]["lap"] < s["intermediate"]["lap"] < s["beginner"]["lap"]
    assert s["pro"]["err"] < s["intermediate"]["err"] < s["beginner"]["err"]
    assert s["pro"]["crashed"] <= 1 and s["beginner"]["crashed"] >= 3
    assert s["beginner"]["crashed"] > s["intermediate"]["crashed"] >= s["pro"]["crashed"]
    assert abs(s["pro"]["lap"] / lk_lap - 1.0) < 0.03
    assert 1.05 < s["beginner"]["lap"] / lk_lap < 1.15


@pytest.mark.slow
def test_twenty_mixed_races_aggressive_vs_not(tmp_path) -> None:
    calm = mixed_stats(tmp_path, '{preset = "pro"}', 20)
    agg = mixed_stats(tmp_path, '{preset = "pro", behaviours = ["aggressive"]}', 20)
    assert agg["close_calls"] >= calm["close_calls"] + 10
    assert agg["accidents"] >= calm["accidents"] + 3
