"""`coopdrive plot-training` and agents/report/training_plots on a synthetic training folder."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agents.cli import main
from agents.report.training_plots import (
    imitation_steps,
    read_stage,
    rolling_mean,
    stage_folders,
    term_bins,
    x_label,
)
from cosim.rewards import TERMS

PNG = b"\x89PNG\r\n\x1a\n"


def write_stage(
    folder: Path,
    name: str,
    steps: list[int],
    rewards: list[float],
    time_terms: list[float],
    evals: bool = True,
) -> Path:
    """DIR/<name>/episodes.csv (columns of agents.training.callbacks) and evals.csv."""
    d = folder / name
    d.mkdir(parents=True)
    head = "stage,timesteps,reward,length,status,crashes," + ",".join(TERMS)
    lines = [head]
    for s, r, t in zip(steps, rewards, time_terms, strict=True):
        terms = {k: 0.0 for k in TERMS} | {"time": t, "checkpoint_own": 2.0}
        lines.append(f"{name},{s},{r},10,finished,0," + ",".join(f"{terms[k]}" for k in TERMS))
    (d / "episodes.csv").write_text("\n".join(lines) + "\n")
    if evals:
        (d / "evals.csv").write_text(
            "stage,timesteps,crash_free,crashed_laps,finished,accidents,mean_lap_time_s\n"
            f"{name},0,0.5,1,2,0,70.0\n{name},{steps[-1]},1.0,0,2,0,69.0\n"
        )
    return d


def test_rolling_mean_by_hand() -> None:
    np.testing.assert_allclose(
        rolling_mean(np.array([1.0, 2, 3, 4, 5]), 2), [1.0, 1.5, 2.5, 3.5, 4.5]
    )
    np.testing.assert_allclose(rolling_mean(np.array([3.0, 0, 6, 9]), 3), [3.0, 1.5, 3.0, 5.0])
    np.testing.assert_allclose(rolling_mean(np.array([4.0, 8.0]), 10), [4.0, 6.0])
    with pytest.raises(ValueError, match="window"):
        rolling_mean(np.array([1.0]), 0)


def test_read_stage_sorts_and_bins_terms(tmp_path: Path) -> None:
    # written out of order: the reader sorts by steps
    d = write_stage(
        tmp_path, "stage1", [30, 0, 20, 10], [4.0, 1.0, 3.0, 2.0], [-7.0, -1.0, -5.0, -3.0]
    )
    cur = read_stage(d)
    np.testing.assert_array_equal(cur.timesteps, [0, 10, 20, 30])
    np.testing.assert_array_equal(cur.reward, [1.0, 2.0, 3.0, 4.0])
    np.testing.assert_array_equal(cur.eval_crash_free, [0.5, 1.0])
    centres, means = term_bins(cur, bins=2)  # bins [0, 15) and [15, 30]
    np.testing.assert_allclose(centres, [7.5, 22.5])
    np.testing.assert_allclose(means["time"], [-2.0, -6.0])
    np.testing.assert_allclose(means["checkpoint_own"], [2.0, 2.0])
    np.testing.assert_allclose(means["finish"], [0.0, 0.0])


def test_plot_training_writes_png(tmp_path: Path, capsys) -> None:
    n = 40
    write_stage(
        tmp_path, "stage1", list(range(0, 100 * n, 100)), [float(i) for i in range(n)], [-1.0] * n
    )
    write_stage(tmp_path, "stage10", [5, 6], [1.0, 2.0], [-1.0, -2.0], evals=False)
    write_stage(tmp_path, "stage2", [1, 2, 3], [0.0, 1.0, 2.0], [-1.0] * 3)
    assert [p.name for p in stage_folders(tmp_path)] == ["stage1", "stage2", "stage10"]
    out = tmp_path / "curves.png"
    assert main(["plot-training", str(tmp_path), "--out", str(out), "--window", "5"]) == 0
    assert out.read_bytes()[:8] == PNG and out.stat().st_size > 20_000
    assert "3 stages: stage1, stage2, stage10" in capsys.readouterr().out
    one = tmp_path / "one"
    write_stage(one, "stage1", [1, 2], [0.0, 1.0], [-1.0, -1.0], evals=False)
    assert main(["plot-training", str(one)]) == 0  # default: DIR/training_curves.png
    assert (one / "training_curves.png").read_bytes()[:8] == PNG


@pytest.mark.parametrize(
    "case, needle",
    [
        ("empty", "no */episodes.csv"),
        ("missing", "not a folder"),
        ("not_png", "--out: must be a .png file"),
        ("window", "--window: must be >= 1"),
        ("bad_column", "missing column(s) ['reward']"),
    ],
)
def test_plot_training_bad_input(tmp_path: Path, capsys, case: str, needle: str) -> None:
    folder = tmp_path / "train"
    folder.mkdir()
    extra: list[str] = []
    if case == "missing":
        folder = tmp_path / "nope"
    elif case == "not_png":
        write_stage(folder, "stage1", [1], [1.0], [-1.0])
        extra = ["--out", str(tmp_path / "curves.pdf")]
    elif case == "window":
        write_stage(folder, "stage1", [1], [1.0], [-1.0])
        extra = ["--window", "0"]
    elif case == "bad_column":
        (folder / "stage1").mkdir()
        (folder / "stage1" / "episodes.csv").write_text("stage,timesteps\nstage1,1\n")
    assert main(["plot-training", str(folder), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("coopdrive: error:") and needle in err
    assert not list(tmp_path.rglob("*.png")) and not list(tmp_path.rglob("*.pdf"))


def test_x_axis_counts_imitation_steps_and_marks_the_kept_weights(tmp_path: Path) -> None:
    d = write_stage(tmp_path, "stage1", [100, 200], [1.0, 2.0], [-1.0, -1.0])
    (d / "imitation.csv").write_text(
        "iteration,env_steps,expert_share,samples,loss,own_episodes,clean_share\n"
        "1,600,1.0,600,0.1,0,0.0\n2,1200,0.0,1200,0.05,3,0.33\n"
    )
    head = "stage,timesteps,reward,length,status,crashes," + ",".join(TERMS)
    zeros = ",".join("0" for _ in TERMS)
    (d / "imitation_episodes.csv").write_text(
        f"{head}\nstage1,900,5.0,10,crashed,1,{zeros}\nstage1,300,4.0,10,crashed,1,{zeros}\n"
    )
    (d / "manifest.json").write_text(
        '{"steps": {"imitation": 1200, "ppo": 200}, "evaluation": {"timesteps": 100, '
        '"crash_free": 0.9}}'
    )
    cur = read_stage(d)
    assert (cur.imitation_steps, cur.imitation_source) == (1200, "imitation.csv")
    np.testing.assert_array_equal(cur.timesteps, [1300, 1400])  # imitation, then PPO
    np.testing.assert_array_equal(cur.eval_steps, [1200, 1400])  # eval at PPO 0 = imitation end
    np.testing.assert_array_equal(cur.imitation_x, [300, 900])
    assert cur.shipped_x == 1300 and cur.shipped_crash_free == 0.9
    assert x_label(cur).startswith("env steps from stage start")
    assert main(["plot-training", str(tmp_path)]) == 0


def test_logs_without_imitation_counts_are_said_so(tmp_path: Path) -> None:
    old = write_stage(tmp_path, "stage1", [100, 200], [1.0, 2.0], [-1.0, -1.0])
    cur = read_stage(old)
    assert cur.imitation_steps is None and cur.offset == 0 and cur.shipped_x is None
    np.testing.assert_array_equal(cur.timesteps, [100, 200])
    assert "not recorded" in x_label(cur)
    (old / "manifest.json").write_text('{"steps": {"imitation": 5000, "ppo": 200}}')
    assert imitation_steps(old) == (5000, "manifest.json")
    (old / "manifest.json").unlink()
    (old / "state.json").write_text('{"wall_s_before": 3.0}')  # pure PPO: no warm-up ran
    assert imitation_steps(old) == (0, "state.json")
    assert main(["plot-training", str(tmp_path)]) == 0


def test_shipped_models_put_their_imitation_first() -> None:
    import json

    from conftest import REPO

    sdir = REPO / "agents" / "models" / "stage1"
    m = json.loads((sdir / "manifest.json").read_text())
    cur = read_stage(sdir)
    assert cur.imitation_steps == m["steps"]["imitation"] > 0
    # shipped with the imitation logs: the warm-up's own episodes come first on the x axis
    assert cur.imitation_source == "imitation.csv" and len(cur.imitation_x) > 0
    assert cur.imitation_x.max() <= cur.imitation_steps
    assert cur.shipped_x == m["steps"]["imitation"] + m["evaluation"]["timesteps"]
    assert cur.timesteps.min() >= cur.imitation_steps
