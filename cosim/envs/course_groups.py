"""Batched worlds on several courses at once: the B worlds split into G processes.

libsumo allows one simulation per process and a `BatchedCore` puts its B worlds on one
network, so one process drives one course at a time. `CourseGroupsCore` splits the worlds
into G groups, each a `BatchedCore` in its own (spawned) process with its own SUMO, on the
course of its group index (``draw = "world"``) or on one drawn from the group's reset
seed (``draw = "episode"``: a new course per group at every full reset). It has the
`BatchedCore` interface (reset / step / close, arrays in and out, worlds in group order),
so `agents.training.vec_env.BatchedVecEnv` uses it when the scenario's ``[track] generator`` sets
``courses_at_once`` > 1. Group g's seeds are derived from (seed, g), so a run repeats.
"""

from __future__ import annotations

import contextlib
import copyreg
import multiprocessing as mp
import signal
import traceback
import types
from collections.abc import Sequence
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

import numpy as np

from cosim.envs.batched import trainee_names
from cosim.envs.common import action_array, as_config
from cosim.errors import CoopDriveError
from cosim.scenario.schema import ScenarioConfig


def read_only(items: dict) -> types.MappingProxyType:
    """A read-only mapping again (how a scenario's mappings cross to a group's process)."""
    return types.MappingProxyType(items)


# scenario configs hold read-only mappings (driver options); they travel as dicts
copyreg.pickle(types.MappingProxyType, lambda m: (read_only, (dict(m),)))

CLOSE_TIMEOUT_S = 10.0


class GroupWorkerError(CoopDriveError):
    """A course group's process failed (exit 1: a failure, not bad input)."""

    exit_status = 1


def split_worlds(n_worlds: int, groups: int, what: str = "groups") -> list[int]:
    """Worlds per group (or per Ray worker: `what` names them in the error), as even as
    possible, the larger shares first."""
    if groups < 1 or n_worlds < groups:
        raise ValueError(f"need 1 <= {what} <= n_worlds, got {groups} {what}, {n_worlds} worlds")
    return [n_worlds // groups + (i < n_worlds % groups) for i in range(groups)]


def group_seed(seed: int | None, group: int) -> int | None:
    """The reset seed of group `group` (None stays None: SUMO's seed then comes from the
    group's own generator)."""
    if seed is None:
        return None
    return int(np.random.SeedSequence([int(seed), group]).generate_state(1)[0] % (2**31 - 1))


class _Group:
    """One group's `BatchedCore`, moved to a new course after `every` ended episodes
    (``redraw_every_episodes``; 0 = never): the running episodes are cut (done, truncated,
    with their terminal observation and statistics; padding entries as at a reset) and the
    group fully reset. A step also returns which entries are active afterwards."""

    def __init__(self, core: Any, index: int, every: int):
        self.core, self.index, self.every = core, index, every
        self.seed: int | None = None
        self.ended = 0
        self.redraws = 0

    def reset(self, seed: int | None) -> np.ndarray:
        self.seed, self.ended, self.redraws = seed, 0, 0
        return self.core.reset(seed)

    def step(self, actions: np.ndarray) -> tuple:
        obs, rew, done, infos = self.core.step(actions)
        self.ended += sum(1 for i in infos if "episode" in i)
        if not self.every or self.ended < self.every:
            return obs, rew, done, infos, self.core.active.copy()
        from cosim.envs.common import vehicle_info

        core = self.core
        T = core.n_trainees
        for e in np.flatnonzero(~done):
            w, t = divmod(int(e), T)
            if not core.active[e]:  # padding of a trainee already out: no episode
                infos[e] = {"terminal_observation": obs[e].copy(), "inactive": True}
                continue
            info = vehicle_info(core.world.snapshot(), w, int(core.slots[t]))
            info["terminal_observation"] = obs[e].copy()
            info["TimeLimit.truncated"] = True
            info["episode"] = {"r": float(core._ep_return[e]), "l": int(core._ep_len[e])}
            infos[e] = info
        self.ended, self.redraws = 0, self.redraws + 1
        base = 0 if self.seed is None else self.seed
        seed = int(np.random.SeedSequence([base, self.index, self.redraws]).generate_state(1)[0])
        obs = core.reset(seed % (2**31 - 1))
        return obs, rew, np.ones_like(done), infos, core.active.copy()


def _group_main(
    conn: Connection,
    cfg: ScenarioConfig,
    n_worlds: int,
    trainees: tuple[str, ...],
    course_index: int,
) -> None:
    """A group's process: one BatchedCore; ("reset", seed) / ("step", actions) /
    ("course", None) in, ("ok", value) or ("error", traceback) out, None to stop."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    from cosim.envs.batched import BatchedCore

    core = None
    try:
        core = BatchedCore(cfg, n_worlds, trainees, course_index=course_index)
        gen = cfg.track.generator
        every = gen.redraw_every_episodes if gen is not None and gen.draw == "episode" else 0
        group = _Group(core, course_index, every)
        conn.send(("ok", (core.observation_space, core.action_space)))
        while True:
            msg = conn.recv()
            if msg is None:
                break
            cmd, arg = msg
            if cmd == "reset":
                out: Any = group.reset(arg)
            elif cmd == "step":
                out = group.step(arg)
            else:  # "course": the network the group drives now
                out = str(core.cfg.track.net)
            conn.send(("ok", out))
    except (EOFError, OSError, KeyboardInterrupt):
        pass
    except Exception:  # the parent raises it with the traceback
        with contextlib.suppress(BrokenPipeError, OSError):
            conn.send(("error", traceback.format_exc()))
    finally:
        if core is not None:
            core.close()


class CourseGroupsCore:
    """`n_worlds` episodes of the trainees in `groups` processes, each on its own course;
    entries world-major (world w's trainees together), as `BatchedCore`'s."""

    render_mode = None

    def __init__(
        self,
        scenario: str | Path | ScenarioConfig,
        n_worlds: int,
        trainee: str | Sequence[str],
        *,
        groups: int,
        course_index: int = 0,
    ):
        cfg = as_config(scenario)
        self.cfg = cfg
        self.trainees = trainee_names(trainee)
        self.trainee = self.trainees[0]
        self.n_trainees = len(self.trainees)
        self.n_worlds = n_worlds
        self.n_entries = n_worlds * self.n_trainees
        self.sizes = split_worlds(n_worlds, groups)
        self.bounds = np.cumsum([0, *self.sizes]) * self.n_trainees  # entries per group
        self._active = np.ones(self.n_entries, dtype=bool)
        ctx = mp.get_context("spawn")
        self._conns: list[Connection] = []
        self._procs: list[Any] = []
        try:
            for g, b in enumerate(self.sizes):
                parent, child = ctx.Pipe()
                index = course_index * groups + g
                proc = ctx.Process(target=_group_main, args=(child, cfg, b, self.trainees, index),
                                   daemon=True, name=f"coopdrive-course-group-{g}")  # fmt: skip
                proc.start()
                child.close()
                self._conns.append(parent)
                self._procs.append(proc)
            spaces = self._gather()
        except BaseException:
            self.close()
            raise
        self.observation_space, self.action_space = spaces[0]

    @property
    def active(self) -> np.ndarray:
        """(E,) bool: which entries of the last observations are a trainee racing (the
        groups' own `active`, in group order; all True with one trainee)."""
        return self._active

    @property
    def world(self) -> Any:
        """No in-process worlds here (the imitation warm-up needs them)."""
        raise RuntimeError(
            "the worlds of a course-groups env live in other processes; the imitation "
            "warm-up (DAgger) needs them in this one: use courses_at_once = 1"
        )

    def courses(self) -> list[str]:
        """The network file each group drives now, in group order."""
        for c in self._conns:
            c.send(("course", None))
        return self._gather()

    def _gather(self) -> list[Any]:
        out = []
        for g, c in enumerate(self._conns):
            try:
                status, value = c.recv()
            except (EOFError, OSError):
                raise GroupWorkerError(f"course group {g}: its process died") from None
            if status != "ok":
                last = value.strip().splitlines()[-1] if value.strip() else "?"
                raise GroupWorkerError(f"course group {g} failed: {last}\n{value}")
            out.append(value)
        return out

    def reset(self, seed: int | None = None) -> np.ndarray:
        """Reset every group (its SUMO restarted; a new course with draw = 'episode')."""
        for g, c in enumerate(self._conns):
            c.send(("reset", group_seed(seed, g)))
        obs = np.concatenate(self._gather())
        self._active = np.ones(self.n_entries, dtype=bool)
        return obs

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        """One step of every world: (obs (E, d), reward (E,), done (E,), infos), E = B * T."""
        B, T = self.n_worlds, self.n_trainees
        what = f"actions of {B} worlds" + (f" x {T} trainees" if T > 1 else "")
        acts = action_array(actions, (self.n_entries, 2), what)
        for g, c in enumerate(self._conns):
            c.send(("step", acts[self.bounds[g] : self.bounds[g + 1]]))
        parts = self._gather()
        infos: list[dict] = [i for p in parts for i in p[3]]
        self._active = np.concatenate([p[4] for p in parts])
        return (
            np.concatenate([p[0] for p in parts]),
            np.concatenate([p[1] for p in parts]),
            np.concatenate([p[2] for p in parts]),
            infos,
        )

    def close(self) -> None:
        """Stop every group's process (its SUMO closed); safe to call twice."""
        for c in self._conns:
            with contextlib.suppress(BrokenPipeError, OSError):
                c.send(None)
        for p in self._procs:
            p.join(CLOSE_TIMEOUT_S)
            if p.is_alive():
                p.terminate()
                p.join(1.0)
        for c in self._conns:
            c.close()
        self._conns, self._procs = [], []
