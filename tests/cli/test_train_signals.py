"""Stops that keep the work: `coopdrive train` in a subprocess gets SIGINT in the middle of
the imitation (DAgger) warm-up and SIGTERM in the middle of PPO; each time it saves within
seconds and exits 130, and `--resume` continues from where it stopped and finishes.

Also: the evaluation worker is stopped at once when a stop is requested mid-evaluation,
and the DAgger state file round-trips.
"""

from __future__ import annotations

import json
import queue
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import REPO
from test_train import tiny_curriculum

from agents.training.dagger_state import (
    DaggerProgress,
    DaggerSnapshot,
    load_snapshot,
    save_snapshot,
)

IMITATION_ITERATIONS, STEPS_PER_ITERATION, WORLDS = 3, 400, 4


def signal_curriculum(folder: Path) -> Path:
    """The tiny one-stage curriculum with imitation and PPO long enough to be hit."""
    path = tiny_curriculum(folder, stages=1)
    text = path.read_text()
    for a, b in (
        ("iterations = 2", f"iterations = {IMITATION_ITERATIONS}"),
        ("steps_per_iteration = 30", f"steps_per_iteration = {STEPS_PER_ITERATION}"),
        ("ppo_steps = 256", "ppo_steps = 4096"),
        ("min_ppo_steps = 128", "min_ppo_steps = 2048"),
        ("eval_every_steps = 128", "eval_every_steps = 2048"),
    ):
        assert a in text, a
        text = text.replace(a, b)
    path.write_text(text)
    return path


def train(cfg: Path, out: Path, *extra: str, stop_after: str | None = None, sig=None):
    """Run `coopdrive train` in a subprocess; with `stop_after`, send `sig` once a stderr
    line contains it. Returns (exit status, stderr, seconds from the signal to exit)."""
    cmd = [sys.executable, "-m", "agents.cli", "train", str(cfg), "--out", str(out), "--quiet"]
    proc = subprocess.Popen(
        [*cmd, *extra], cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    lines: queue.Queue[str | None] = queue.Queue()

    def pump() -> None:
        for line in proc.stderr:
            lines.put(line)
        lines.put(None)

    threading.Thread(target=pump, daemon=True).start()
    seen: list[str] = []
    latency = None
    deadline = time.monotonic() + 400
    while True:
        line = lines.get(timeout=max(1.0, deadline - time.monotonic()))
        if line is None:
            break
        seen.append(line)
        if stop_after is not None and latency is None and stop_after in line:
            time.sleep(0.1)  # inside the phase, not at its boundary
            t_sig = time.monotonic()
            proc.send_signal(sig)
            proc.wait(timeout=120)
            latency = time.monotonic() - t_sig
    rc = proc.wait(timeout=120)
    return rc, "".join(seen), latency


def no_temp_files(sdir: Path) -> bool:
    return not [p for p in sdir.iterdir() if ".tmp" in p.name]


@pytest.mark.slow
def test_sigint_in_imitation_and_sigterm_in_ppo_resume_to_the_end(tmp_path: Path) -> None:
    cfg = signal_curriculum(tmp_path)
    out = tmp_path / "out"
    sdir = out / "stage1"
    # 1. Ctrl-C once the first DAgger iteration is done (it lands in the second, or in the
    # third when the machine is fast: the stderr line reaches the test late)
    rc, err, latency = train(cfg, out, stop_after="imitation 1/", sig=signal.SIGINT)
    assert rc == 130, err
    assert latency is not None and latency < 15, latency  # saved within seconds
    assert "state saved" in err and "--resume" in err
    assert (sdir / "imitation_state.pt").exists() and not (sdir / "imitation.zip").exists()
    saved = load_snapshot(sdir / "imitation_state.pt").progress
    assert 2 <= saved.iteration <= IMITATION_ITERATIONS, saved
    assert saved.env_steps > (saved.iteration - 1) * STEPS_PER_ITERATION * WORLDS
    assert no_temp_files(sdir)
    # 2. --resume continues the imitation at that iteration; SIGTERM in PPO
    rc, err, latency = train(cfg, out, "--resume", stop_after="PPO, up to", sig=signal.SIGTERM)
    assert rc == 130, err
    assert latency is not None and latency < 15, latency
    assert f"imitation resumed at iteration {saved.iteration}" in err
    assert (sdir / "imitation.zip").exists() and not (sdir / "imitation_state.pt").exists()
    assert (sdir / "checkpoint.zip").exists() and not (sdir / "manifest.json").exists()
    assert no_temp_files(sdir)
    # 3. --resume finishes the stage from the checkpoint
    rc, err, _ = train(cfg, out, "--resume")
    assert rc == 0, err
    assert "resumed at" in err and "imitation warm-up" not in err
    m = json.loads((sdir / "manifest.json").read_text())
    assert m["complete"] and m["steps"]["ppo"] >= 4096
    # every DAgger step counted once: stopped, continued, not restarted
    assert m["steps"]["imitation"] == IMITATION_ITERATIONS * STEPS_PER_ITERATION * WORLDS
    log = (sdir / "imitation.csv").read_text().splitlines()
    assert [r.split(",")[0] for r in log[1:]] == ["1", "2", "3"]


def test_dagger_state_round_trips_atomically(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    lin = torch.nn.Linear(3, 2)
    opt = torch.optim.Adam(lin.parameters())
    lin(torch.ones(1, 3)).sum().backward()
    opt.step()
    prog = DaggerProgress(iteration=2, phase="fit", step_in_iteration=5, env_steps=40, loss=0.5)
    prog.rng_state = rng.bit_generator.state
    snap = DaggerSnapshot(
        prog,
        rng.random((7, 3)).astype(np.float32),
        rng.random((7, 2)).astype(np.float32),
        lin.state_dict(),
        opt.state_dict(),
        lin.state_dict(),
        None,
    )
    path = tmp_path / "imitation_state.pt"
    save_snapshot(path, snap)
    back = load_snapshot(path)
    assert back.progress == prog and back.best is None
    np.testing.assert_array_equal(back.x, snap.x)
    np.testing.assert_array_equal(back.y, snap.y)
    assert torch.equal(back.policy["weight"], lin.state_dict()["weight"])
    assert back.optimizer["state"][0]["step"] == opt.state_dict()["state"][0]["step"]
    assert [p.name for p in tmp_path.iterdir()] == ["imitation_state.pt"]  # no temp file left
    path.write_bytes(b"not a state file")
    with pytest.raises(Exception):  # noqa: B017 -- torch's own error for a corrupt file
        load_snapshot(path)


def test_a_stop_ends_a_running_evaluation_at_once() -> None:
    from agents.training.evaluation import Evaluator

    scenario = REPO / "scenarios" / "validation" / "stage1_val.toml"
    model = REPO / "agents" / "models" / "stage1" / "policy.npz"
    t0 = time.monotonic()
    with Evaluator() as ev:
        res = ev.evaluate(
            scenario, {"blue": model}, "blue", 20, 0, should_stop=lambda: time.monotonic() > t0 + 2
        )
        assert res is None and ev._proc is None  # the worker was terminated
    assert time.monotonic() - t0 < 10  # 20 full laps would take far longer


def _dagger(folder: Path, state_file: Path | None, stop_at_call: int | None):
    """Run the tiny curriculum's DAgger (seeded); stop at the n-th stop() check if given.
    Returns (actor weights, report)."""
    from agents.training.config import load_curriculum
    from agents.training.imitation import run_dagger
    from agents.training.model import export_weights, make_model
    from agents.training.vec_env import BatchedVecEnv
    from cosim.scenario.loader import load_scenario

    cfg = load_curriculum(tiny_curriculum(folder, stages=1))
    st = cfg.stages[0]
    calls = {"n": 0}

    def stop() -> bool:
        calls["n"] += 1
        return stop_at_call is not None and calls["n"] >= stop_at_call

    env = BatchedVecEnv(load_scenario(st.scenario), cfg.n_worlds, st.trainee, seed=5)
    try:
        model = make_model(env, cfg.ppo, 5, None)
        rep = run_dagger(model, env, cfg.imitation, 5, lambda m: None, stop, state_file=state_file)
        return [w for w, _ in export_weights(model, cfg.ppo.activation).pi], rep
    finally:
        env.close()


def test_a_stop_in_the_last_fit_resumes_to_the_uninterrupted_weights(tmp_path: Path) -> None:
    """2 iterations of 30 steps on 4 worlds: stop() is asked once per env step, once per
    minibatch (one of 1024 per epoch, 4 epochs) and once after iteration 1; call
    30 + 4 + 1 + 30 + 2 falls in the fit of iteration 2."""
    plain, rep = _dagger(tmp_path / "a", None, None)
    assert not rep.interrupted and rep.env_steps == 2 * 30 * 4
    state = tmp_path / "imitation_state.pt"
    undone, cut = _dagger(tmp_path / "b", state, 30 + 4 + 1 + 30 + 2)
    assert cut.interrupted  # the unfinished fit was undone: not yet the final weights
    assert not all(np.array_equal(x, y) for x, y in zip(plain, undone, strict=True))
    saved = load_snapshot(state).progress
    assert (saved.iteration, saved.phase, saved.env_steps) == (2, "fit", 240)
    resumed, rep = _dagger(tmp_path / "c", state, None)
    assert not rep.interrupted and rep.env_steps == 240
    assert all(np.array_equal(x, y) for x, y in zip(plain, resumed, strict=True))
