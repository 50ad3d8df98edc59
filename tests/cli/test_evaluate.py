"""`coopdrive evaluate`: a small matrix on two workers, its results files against the
races themselves, the worker-crash fault injection, and bad matrix files (exit 2, one
line, nothing written)."""

from __future__ import annotations

import io
import json
import os
from pathlib import Path

import numpy as np
import pytest
from conftest import DATA, REPO, SCRIPTED, time_limit

from agents.cli import main
from agents.evaluation.matrix import load_matrix
from agents.evaluation.results import ResultStore
from agents.policy_io import PolicyWeights, save_policy
from agents.runs.races import race_seeds, run_race
from agents.runs.stats import wilson_interval
from cosim.errors import CoopDriveError

MATRICES = DATA / "matrices"
SMALL = MATRICES / "small.toml"
BAD = sorted(MATRICES.glob("bad_*.toml"))
SCEN = REPO / "scenarios"


def rows_of(out: Path) -> list[dict]:
    """Every row of out/results.jsonl."""
    return [json.loads(x) for x in (out / "results.jsonl").read_text().splitlines()]


def outcome(row: dict) -> tuple:
    """What a race decided: identity, winner, accident, each vehicle's lap and crashes."""
    laps = tuple((r["vehicle"], r["lap_time_s"], r["crashes"]) for r in row["records"])
    return (row["label"], row["seed"], row["race"], row["winner"], row["accident"], laps)


def evaluate(argv: list[str]) -> tuple[int, str, str]:
    """`main(["evaluate", ...])` with stdout and stderr captured."""
    mp, out, err = pytest.MonkeyPatch(), io.StringIO(), io.StringIO()
    mp.setattr("sys.stdout", out)
    mp.setattr("sys.stderr", err)
    try:
        rc = main(["evaluate", *argv])
    finally:
        mp.undo()
    return rc, out.getvalue(), err.getvalue()


def small_variant(folder: Path, seeds: str = "[0]", cells: int = 1, extra: str = "") -> Path:
    """small.toml with other seeds / fewer cells, written into `folder`."""
    text = SMALL.read_text().replace('"../scripted/', f'"{SCRIPTED}/')
    text = text.replace("seeds = [0, 1]", f"seeds = {seeds}")
    if cells == 1:
        text = text[: text.index("[[cells]]", text.index("[[cells]]") + 1)]
    path = folder / "matrix.toml"
    path.write_text(text + extra)
    return path


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """The small matrix (2 cells x 2 seeds x 3 races) on two workers."""
    out = tmp_path_factory.mktemp("eval") / "out"
    with time_limit(90):
        rc, stdout, stderr = evaluate([str(SMALL), "--workers", "2", "--out", str(out), "--quiet"])
    return rc, stdout, stderr, out


def test_twelve_unique_ok_rows_with_their_races_seeds(small_run) -> None:
    rc, _, stderr, out = small_run
    assert rc == 0, stderr
    rows = rows_of(out)
    assert len(rows) == 12 and all(r["status"] == "ok" for r in rows)
    ids = {(r["cell"], r["seed"], r["race"]) for r in rows}
    assert len(ids) == 12
    assert {(r["label"], r["seed"], r["race"]) for r in rows} == {
        (c, s, i) for c in ("no_v2v", "v2v_lossy") for s in (0, 1) for i in range(3)
    }
    for r in rows:
        assert [x["vehicle"] for x in r["records"]] == ["blue", "red"]
        assert {x["seed"] for x in r["records"]} == {race_seeds(r["seed"], 3)[r["race"]]}
        assert r["accident"] == any(x["crashes"] > 0 for x in r["records"])
        winners = [x["vehicle"] for x in r["records"] if x["winner"]]
        assert winners == ([r["winner"]] if r["winner"] not in (None, "tie") else [])
        assert r["worker"] in (1, 2) and r["wall_s"] > 0 and isinstance(r["metrics"], dict)


def test_matrix_json_and_summary_agree_with_the_rows(small_run) -> None:
    _, stdout, _, out = small_run
    rows = rows_of(out)
    doc = json.loads((out / "matrix.json").read_text())
    cells = {c["label"]: c for c in doc["cells"]}
    assert set(cells) == {"no_v2v", "v2v_lossy"}
    for c in doc["cells"]:
        assert len(c["key"]) == 12 and int(c["key"], 16) >= 0
        assert c["races"] == 3 and c["seeds"] == [0, 1] and c["population"] is None
        assert Path(c["scenario"]).is_file() and c["models"] == {}
    assert cells["v2v_lossy"]["overrides"]["v2v"] == {"latency_steps": 2, "loss_prob": 0.1}
    assert cells["v2v_lossy"]["scenario_name"] == "stage4_bidirectional"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is True
    for s in summary["cells"]:
        mine = [r for r in rows if r["cell"] == s["key"]]
        assert s["label"] == cells[s["label"]]["label"] and s["races"] == len(mine) == 6
        acc = sum(r["accident"] for r in mine)
        assert s["accident_races"] == acc and s["failed"] == 0
        assert s["accident_rate_ci95"] == pytest.approx(list(wilson_interval(acc, 6)))
        for name, v in s["vehicles"].items():
            recs = [x for r in mine for x in r["records"] if x["vehicle"] == name]
            laps = [x["lap_time_s"] for x in recs if x["lap_time_s"] is not None]
            assert v["wins"] == sum(x["winner"] for x in recs)
            assert v["mean_lap_time_s"] == (pytest.approx(sum(laps) / len(laps)) if laps else None)
        line = next(ln for ln in stdout.splitlines() if ln.startswith(s["label"] + " "))
        assert "6/6" in line and f"{100 * acc / 6:.1f} %" in line


def test_a_race_equals_the_same_race_run_here(small_run, closer) -> None:
    """The worker's row is the race `run_race` gives in this process (seed from identity)."""
    from agents.evaluation.worker import cell_config
    from cosim.world.batch import WorldBatch

    _, _, _, out = small_run
    cell = load_matrix(SMALL).cells[1]
    row = next(r for r in rows_of(out) if (r["cell"], r["seed"], r["race"]) == (cell.key, 1, 2))
    world = closer(WorldBatch(cell_config(cell), 1, agents=()))
    res = run_race(world, 2, race_seeds(1, 3)[2], record=True)
    assert [vars(x) for x in res.records] == row["records"]
    assert (res.winner, res.accident) == (row["winner"], row["accident"])
    metrics = pytest.importorskip("agents.runs.metrics")
    if hasattr(metrics, "pair_safety") and not hasattr(metrics, "race_metrics"):
        ttc, calls = metrics.pair_safety(res.trajectories["blue"], res.trajectories["red"])
        assert row["metrics"]["close_calls"] == calls
        assert row["metrics"]["min_ttc_s"] == (ttc if np.isfinite(ttc) else None)


def test_rerun_of_a_finished_matrix_runs_nothing(small_run) -> None:
    _, _, _, out = small_run
    before = (out / "results.jsonl").read_bytes()
    rc, _, stderr = evaluate([str(SMALL), "--out", str(out), "--quiet"])
    assert rc == 0 and "12 done, 0 to run" in stderr
    assert (out / "results.jsonl").read_bytes() == before


def test_dead_worker_is_replaced_and_the_race_retried_or_failed(small_run, tmp_path) -> None:
    """Race 1 kills its worker once (retried: ok), race 2 every time (recorded failed)."""
    _, _, _, ref_out = small_run
    matrix = small_variant(tmp_path)
    out = tmp_path / "out"
    mp = pytest.MonkeyPatch()
    mp.setenv("COOPDRIVE_TEST_CRASH_RACE", "no_v2v:1,no_v2v:2:always")
    try:
        with time_limit(90):
            rc, stdout, stderr = evaluate([str(matrix), "--workers", "2", "--out", str(out),
                                           "--quiet"])  # fmt: skip
    finally:
        mp.undo()
    assert rc == 1, stderr
    rows = {r["race"]: r for r in rows_of(out)}
    assert len(rows_of(out)) == 3 and sorted(rows) == [0, 1, 2]
    assert rows[0]["status"] == "ok" and rows[1]["status"] == "ok"
    assert rows[1]["worker"] > 2  # run by a replacement worker
    assert rows[2]["status"] == "failed" and "died" in rows[2]["error"]
    assert set(rows[2]) >= {"cell", "seed", "race", "status", "error"}
    ref = {(r["cell"], r["seed"], r["race"]): r for r in rows_of(ref_out)}
    for race in (0, 1):  # same cell definition -> same key -> the same race
        assert outcome(rows[race]) == outcome(ref[(rows[race]["cell"], 0, race)])
    assert "1 races failed" in stdout
    assert json.loads((out / "summary.json").read_text())["cells"][0]["failed"] == 1


def _header(path: Path) -> list[str]:
    lines = path.read_text().splitlines()
    return [ln.split(": ", 1)[1] for ln in lines[:2] if ln.startswith(("# expect:", "# field:"))]


def _refused(argv: list[str], out: Path, capfd) -> str:
    capfd.readouterr()
    with time_limit(20):
        rc = main(["evaluate", *argv, "--out", str(out)])
    err = capfd.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    assert not out.exists(), "nothing may be written for a bad matrix"
    return err[0]


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_matrix_file(path: Path, tmp_path, capfd) -> None:
    line = _refused([str(path)], tmp_path / "out", capfd)
    assert str(path) in line
    for want in _header(path):
        assert want in line


def _model_matrix(folder: Path, model: str) -> Path:
    path = folder / "m.toml"
    path.write_text(f'name = "m"\nraces = 1\n[[cells]]\nlabel = "a"\nscenario = '
                    f'"{SCRIPTED}/stage2_two_avs_no_v2v.toml"\n'
                    f'models = {{ blue = "{model}" }}\n')  # fmt: skip
    return path


def test_corrupt_model_file_is_refused(tmp_path, capfd) -> None:
    bad = tmp_path / "corrupt.npz"
    bad.write_bytes(np.random.default_rng(7).bytes(4096))
    line = _refused([str(_model_matrix(tmp_path, "corrupt.npz"))], tmp_path / "out", capfd)
    assert "[cells[0].models].blue" in line and "corrupt.npz" in line


def test_a_pickle_in_a_model_file_is_never_run(tmp_path, capfd) -> None:
    marker = tmp_path / "pwned"

    class Evil:
        def __reduce__(self):
            return (Path.touch, (marker,))

    np.savez(tmp_path / "evil.npz", pi_w0=np.array([Evil()], dtype=object))
    line = _refused([str(_model_matrix(tmp_path, "evil.npz"))], tmp_path / "out", capfd)
    assert "evil.npz" in line and not marker.exists()


def _policy(path: Path, obs_dim: int) -> Path:
    rng = np.random.default_rng(0)
    layer = (rng.normal(size=(obs_dim, 2)).astype(np.float32), np.zeros(2, np.float32))
    return save_policy(path, PolicyWeights((layer,), (), np.zeros(2, np.float32), "tanh"))


def test_model_of_the_wrong_observation_size_is_refused(tmp_path, capfd) -> None:
    _policy(tmp_path / "small" / "policy.npz", 10)
    line = _refused([str(_model_matrix(tmp_path, "small/policy.npz"))], tmp_path / "out", capfd)
    assert "takes 10 observations" in line and "gives 37" in line


def test_a_good_model_file_drives_its_vehicle_and_its_content_is_in_the_key(tmp_path) -> None:
    path = _policy(tmp_path / "pol" / "policy.npz", 37)
    m = load_matrix(_model_matrix(tmp_path, "pol/policy.npz"))
    assert m.cells[0].model_files == {"blue": str(path)}
    assert m.cells[0].models == {"blue": "pol/policy.npz"}
    from agents.evaluation.worker import cell_config

    blue = cell_config(m.cells[0]).vehicle("blue")
    assert blue.driver == "policy" and blue.driver_options["model_path"] == str(path)
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["pi_w0"] = arrays["pi_w0"] + np.float32(1.0)  # "retrained": other weights
    np.savez(path, **arrays)
    assert load_matrix(_model_matrix(tmp_path, "pol/policy.npz")).cells[0].key != m.cells[0].key


def test_ray_backend_without_ray_is_one_line(tmp_path, capfd, monkeypatch) -> None:
    monkeypatch.setitem(__import__("sys").modules, "ray", None)  # import ray -> ImportError
    line = _refused([str(SMALL), "--backend", "ray"], tmp_path / "out", capfd)
    assert "needs Ray" in line and "pip install" in line


@pytest.mark.parametrize(
    ("argv", "want"),
    [(["--workers", "0"], "--workers: must be at least 1, got 0"),
     (["--ray-address", "127.0.0.1:6379"], "--ray-address: needs --backend ray")],
    ids=["workers", "ray_address"],
)  # fmt: skip
def test_bad_options_are_one_line(argv, want, tmp_path, capfd) -> None:
    assert want in _refused([str(SMALL), *argv], tmp_path / "out", capfd)


def test_grid_expands_into_labelled_cells(tmp_path) -> None:
    path = tmp_path / "grid.toml"
    path.write_text(f"""name = "g"
races = 4
[grid]
scenarios = ["{SCEN}/stage2_two_avs_no_v2v.toml", "{SCEN}/stage4_bidirectional.toml"]
v2v = [{{}}, {{ latency_steps = 2, loss_prob = 0.1 }}]
seeds = [0, 1]
overrides = {{ rewards = {{ caring = 0.0 }} }}
""")
    m = load_matrix(path)
    assert len(m.cells) == 8 and m.total_races == 32
    labels = [c.label for c in m.cells]
    assert len(set(labels)) == 8 and len({c.key for c in m.cells}) == 8
    assert labels[0] == "stage2_two_avs_no_v2v__v2v-default__seed0"
    assert "stage4_bidirectional__v2v-latency_steps=2,loss_prob=0.1__seed1" in labels
    lossy = m.cells[labels.index("stage4_bidirectional__v2v-latency_steps=2,loss_prob=0.1__seed1")]
    assert lossy.seeds == (1,) and lossy.overrides == {
        "rewards": {"caring": 0.0}, "v2v": {"latency_steps": 2, "loss_prob": 0.1}
    }  # fmt: skip
    assert [c.key for c in load_matrix(path).cells] == [c.key for c in m.cells]  # stable


def test_the_example_matrix_is_valid() -> None:
    m = load_matrix(SCEN / "matrices" / "example.toml")
    labels = [c.label for c in m.cells]
    assert labels[:5] == ["stage2_no_v2v", "stage3_unidirectional", "stage4_bidirectional",
                          "stage4_no_caring", "humans_solo"]  # fmt: skip
    assert "stage4_bidirectional__v2v-latency_steps=2,loss_prob=0.1" in labels
    humans = m.cells[4]
    assert len(humans.participants) == 11 and humans.races_per_seed == 55
    assert m.total_races == 8 * 100 + 55


def test_population_override_numbers_races_like_run(tmp_path) -> None:
    from agents.evaluation.worker import race_plan

    path = tmp_path / "pop.toml"
    path.write_text(f'name = "p"\nraces = 2\n[[cells]]\nlabel = "humans"\nscenario = '
                    f'"{SCRIPTED}/stage2_two_avs_no_v2v.toml"\npopulation = {{ vehicle = "red", '
                    'pro = 1, intermediate = 1, beginner = 0, seed = 3 }\n')  # fmt: skip
    cell = load_matrix(path).cells[0]
    assert cell.participants == ((1, "pro"), (2, "intermediate")) and cell.races_per_seed == 4
    seeds = race_seeds(5, 4)
    assert [race_plan(cell, 5, i) for i in range(4)] == [
        (1, "pro", seeds[0]), (1, "pro", seeds[1]),
        (2, "intermediate", seeds[2]), (2, "intermediate", seeds[3]),
    ]  # fmt: skip
    assert cell.to_json()["population"]["pro"] == 1


def test_population_races_are_the_races_of_coopdrive_run(tmp_path) -> None:
    """A worker runs each participant's races, numbered and seeded as `run_races` does."""
    from agents.evaluation.worker import cell_config, close_world, run_task
    from agents.runs.races import run_races

    path = small_variant(tmp_path)
    text = path.read_text().replace("races = 3", "races = 1")
    text = text.replace('label = "no_v2v"', 'label = "humans"\npopulation = { vehicle = "red", '
                        'pro = 1, intermediate = 1, beginner = 0, seed = 3 }')  # fmt: skip
    path.write_text(text)
    cell = load_matrix(path).cells[0]
    try:
        with time_limit(60):
            rows = [run_task(cell, 0, race, worker=0, out_dir=str(tmp_path)) for race in (1, 0)]
    finally:
        close_world()
    rows.reverse()
    assert [(r["participant"], r["skill"]) for r in rows] == [(1, "pro"), (2, "intermediate")]
    ref = run_races(cell_config(cell), 1, 0, record=False)
    assert [[vars(x) for x in r.records] for r in ref] == [r["records"] for r in rows]
    assert rows[1]["records"][1]["driver"] == "human"
    assert rows[1]["records"][1]["skill"] == "intermediate"


def test_store_drops_a_cut_last_line_and_refuses_a_broken_one(tmp_path) -> None:
    path = tmp_path / "results.jsonl"
    good = {"cell": "abc", "seed": 0, "race": 0, "status": "ok"}
    path.write_text(json.dumps(good) + "\n" + json.dumps(good | {"race": 1})[:-7])
    store = ResultStore(path)
    assert list(store.load()) == [("abc", 0, 0)]
    assert path.read_text() == json.dumps(good) + "\n"  # the cut line is gone from the file
    store.append(good | {"race": 1})
    store.append(good)  # already there: not written twice
    store.close()
    assert [json.loads(x)["race"] for x in path.read_text().splitlines()] == [0, 1]
    path.write_text("not json\n" + json.dumps(good) + "\n")
    with pytest.raises(CoopDriveError, match="line 1"):
        ResultStore(path).load()
    assert os.path.getsize(path) > 0
