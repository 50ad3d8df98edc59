"""Evaluation of a policy in its own process (never beside a training env).

`Evaluator` owns one worker process (spawn) that runs races of an evaluation scenario
with the trainee driven by a policy file and the partners by theirs, and returns a
summary. libsumo allows one simulation per process, and the training process already
has one.
"""

from __future__ import annotations

import multiprocessing as mp
import signal
import traceback
from collections.abc import Callable
from dataclasses import replace
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from pathlib import Path
from types import MappingProxyType
from typing import Any

from cosim.scenario.schema import ScenarioConfig
from cosim.world.status import RACING


def with_policies(cfg: ScenarioConfig, policies: dict[str, Path]) -> ScenarioConfig:
    """`cfg` with the named vehicles driven by the given policy files."""
    vehicles = []
    for v in cfg.vehicles:
        if v.name in policies:
            v = replace(
                v,
                driver="policy",
                driver_options=MappingProxyType({"model_path": str(policies[v.name])}),
            )
        vehicles.append(v)
    return replace(cfg, vehicles=tuple(vehicles))


def selection_set(cfg: ScenarioConfig) -> str:
    """Which obstacle layouts an evaluation scenario races on: 'validation', 'heldout'
    (the test set), 'train', 'any' (drawn freely), or 'fixed' / 'none'."""
    obs = cfg.obstacles
    return obs.layout_set if obs.mode == "random" else obs.mode


def check_selection(cfg: ScenarioConfig, file: str, field: str) -> None:
    """ConfigError unless weights picked on `cfg` are picked apart from the test sets:
    random layouts must come from the validation set (fixed or no boxes are allowed) and
    generated courses from the track zoo's validation set only (never a test or a
    training course)."""
    from cosim.errors import ConfigError
    from cosim.scene.courses import zoo_sets_drawn

    gen = cfg.track.generator
    bad = sorted(zoo_sets_drawn(gen) - {"validation"}) if gen is not None else []
    if bad:
        raise ConfigError(
            file,
            field,
            f"{cfg.name} draws courses from the track zoo's {' and '.join(bad)} set; weights "
            "must be selected on the validation courses ({zoo = 'validation'}), never on "
            "test or training courses",
        )
    chosen = selection_set(cfg)
    if chosen in ("heldout", "any", "train"):
        raise ConfigError(
            file,
            field,
            f"{cfg.name} races on layout_set '{chosen}'; weights must be selected on the "
            "validation layouts (e.g. scenarios/validation/stage1_val.toml)",
        )


def check_training_courses(cfg: ScenarioConfig, file: str, field: str) -> None:
    """ConfigError if a training scenario may drive a validation or a test course of the
    track zoo (they are kept for selection and evaluation)."""
    from cosim.errors import ConfigError
    from cosim.scene.courses import zoo_sets_drawn

    gen = cfg.track.generator
    bad = sorted(zoo_sets_drawn(gen) & {"validation", "test"}) if gen is not None else []
    if bad:
        raise ConfigError(
            file,
            field,
            f"{cfg.name} trains on courses of the track zoo's {' and '.join(bad)} set; "
            "training draws from {zoo = 'train'} only",
        )


def evaluate_policies(
    scenario: str, policies: dict[str, str], trainee: str, laps: int, seed: int
) -> dict[str, Any]:
    """Races of `scenario` with these policies; the trainee's crash-free share and more."""
    from agents.runs.races import run_races
    from cosim.scenario.loader import load_scenario

    cfg = with_policies(load_scenario(scenario), {k: Path(v) for k, v in policies.items()})
    lanes = OwnLaneCounter([v.name for v in cfg.vehicles].index(trainee))
    results = run_races(cfg, laps, seed, record=False, on_step=lanes)
    mine = [rec for r in results for rec in r.records if rec.vehicle == trainee]
    clean = sum(rec.finished and rec.crashes == 0 for rec in mine)
    times = [rec.lap_time_s for rec in mine if rec.lap_time_s is not None]
    return {
        "laps": laps,
        "crash_free": clean / laps,
        "crashed_laps": sum(rec.crashes > 0 for rec in mine),
        "finished": len(times),
        "accidents": sum(r.accident for r in results),
        "mean_lap_time_s": sum(times) / len(times) if times else None,
        "own_lane_share": lanes.share(),
    }


class OwnLaneCounter:
    """`on_step` hook: the share of steps the trainee (racing, world 0) drives in its
    assigned lane. Crash-free alone hides a policy that races the other lane."""

    def __init__(self, vehicle: int):
        self.vehicle, self.own, self.racing = vehicle, 0, 0

    def __call__(self, world: Any) -> None:
        v, snap = self.vehicle, world.snapshot()
        if snap.status[v] != RACING:
            return
        lane = int(snap.track.lane_of(snap.s_m[v : v + 1], snap.d_m[v : v + 1])[0])
        self.own += lane == int(snap.lane[v])
        self.racing += 1

    def share(self) -> float | None:
        """Own-lane steps / racing steps (None before any racing step)."""
        return round(self.own / self.racing, 4) if self.racing else None


def _worker(conn: Connection) -> None:
    """Evaluation worker loop: one job (argument tuple) in, ("ok" | "error", value) out.

    It ignores SIGINT: Ctrl-C reaches the whole process group, and the trainer decides
    when to stop (it terminates this worker if an evaluation is under way)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while True:
        job = conn.recv()
        if job is None:
            return
        try:
            conn.send(("ok", evaluate_policies(*job)))
        except Exception:  # the trainer re-raises it with the traceback
            conn.send(("error", traceback.format_exc()))


class Evaluator:
    """One spawned worker process for evaluations; use as a context manager.

    An evaluation waits for its result while polling `should_stop`; when a stop is
    requested the worker is terminated at once (a new one starts for the next
    evaluation), so Ctrl-C or SIGTERM is honoured within a fraction of a second even in
    the middle of a long evaluation."""

    POLL_S = 0.2

    def __init__(self) -> None:
        self._proc: BaseProcess | None = None
        self._conn: Connection | None = None

    def _start(self) -> None:
        ctx = mp.get_context("spawn")
        parent, child = ctx.Pipe()
        self._proc = ctx.Process(target=_worker, args=(child,), daemon=True)
        self._proc.start()
        child.close()
        self._conn = parent

    def evaluate(
        self,
        scenario: Path,
        policies: dict[str, Path],
        trainee: str,
        laps: int,
        seed: int,
        should_stop: Callable[[], bool] = lambda: False,
    ) -> dict[str, Any] | None:
        """Run an evaluation in the worker and wait for it; None if stopped meanwhile."""
        if self._proc is None or not self._proc.is_alive():
            self._start()
        job = (str(scenario), {k: str(v) for k, v in policies.items()}, trainee, laps, seed)
        self._conn.send(job)
        while not self._conn.poll(self.POLL_S):
            if should_stop():
                self._kill()
                return None
            if not self._proc.is_alive():
                code = self._proc.exitcode
                self._kill()
                raise RuntimeError(f"evaluation worker died (exit code {code})")
        status, value = self._conn.recv()
        if status != "ok":
            raise RuntimeError(f"evaluation failed in the worker:\n{value}")
        return value

    def _kill(self) -> None:
        if self._proc is not None:
            self._proc.terminate()
            self._proc.join(timeout=5)
            if self._proc.is_alive():
                self._proc.kill()
                self._proc.join()
        if self._conn is not None:
            self._conn.close()
        self._proc = self._conn = None

    def close(self) -> None:
        """Stop the worker (politely if it is idle)."""
        if self._proc is not None and self._proc.is_alive() and self._conn is not None:
            try:
                self._conn.send(None)
                self._proc.join(timeout=5)
            except (OSError, BrokenPipeError):
                pass
        self._kill()

    def __enter__(self) -> Evaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
