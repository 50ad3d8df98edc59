"""Batched core for a vectorised env: B worlds x T trainees, one SUMO simulation.

libsumo allows one simulation per process; B worlds share it, each on its own copy of
the network, so a single process steps B episodes at once without subprocesses. Every
world has the same T trainees (the vehicles that learn, one shared policy); the core
exposes B * T entries, world-major (entry ``w * T + t`` is trainee `t` of world `w`).
The semantics follow stable-baselines3's `VecEnv`: an entry whose episode ends returns
done with its last observation in ``info["terminal_observation"]``. A world is reset
when all its trainees are done or its time runs out. With T > 1 a trainee that finished
or left while the others still race is *inactive* until its world resets: its entry
returns zeros, reward 0, done False and ``active[e]`` False (a learner drops those
samples), and done True at the reset (``info["inactive"]``, no episode statistics).
With T = 1 every entry is always active and the core is the single-trainee env.
The SB3 adapter (which imports stable-baselines3) lives in `agents.training.vec_env`.
A scenario that draws its course uses one course for all B worlds (``course_index``
picks it for ``draw = "world"``; ``draw = "episode"`` redraws it at each full reset).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cosim.envs.common import (
    action_array,
    action_space,
    observation_space,
    vehicle_info,
)
from cosim.scenario.schema import ScenarioConfig
from cosim.scene.courses import (
    draws_per_episode,
    episode_course_seed,
    is_distribution,
    with_course,
    world_course_seed,
)
from cosim.world.batch import WorldBatch


def trainee_names(trainees: str | Sequence[str]) -> tuple[str, ...]:
    """One name or several as a tuple, refusing an empty or repeated list."""
    names = (trainees,) if isinstance(trainees, str) else tuple(trainees)
    if not names or len(set(names)) != len(names):
        raise ValueError(f"trainees must be distinct vehicle names, got {list(names)}")
    return names


class BatchedCore:
    """B independent episodes of T trainees each; arrays in, arrays out."""

    render_mode = None  # no rendering from a batch

    def __init__(
        self, cfg: ScenarioConfig, n_worlds: int, trainees: str | Sequence[str], *,
        course_index: int = 0
    ):  # fmt: skip
        """`cfg` validated already (the envs and the VecEnv load files with `as_config`)."""
        self._course_cfg = cfg if is_distribution(cfg) else None  # draws its course
        #: True when every full reset moves all worlds to a newly drawn course
        self.course_per_reset = draws_per_episode(cfg)
        if self._course_cfg is not None and cfg.track.generator.draw == "world":
            cfg = with_course(cfg, world_course_seed(cfg, course_index))
        self.trainees = trainee_names(trainees)
        for name in self.trainees:
            if name not in cfg.vehicle_names:
                raise ValueError(f"trainee {name!r} is not a vehicle of the scenario {cfg.name}")
        self.cfg = cfg
        self.trainee = self.trainees[0]
        self.world = WorldBatch(cfg, n_worlds, agents=self.trainees)
        self.slots = np.array([cfg.vehicle_names.index(t) for t in self.trainees], np.int64)
        self.slot = int(self.slots[0])
        self.n_worlds = n_worlds
        self.n_trainees = len(self.trainees)
        self.n_entries = n_worlds * self.n_trainees
        self.observation_space = observation_space(self.world.snapshot().obs_dim)
        self.action_space = action_space()
        self.active = np.ones(self.n_entries, dtype=bool)  # of the observations returned last
        self._ep_return = np.zeros(self.n_entries)
        self._ep_len = np.zeros(self.n_entries, dtype=np.int64)

    def _entries(self, per_vehicle: np.ndarray) -> np.ndarray:
        """(B, V, ...) -> (B * T, ...) in entry order (one trainee: a view, no copy)."""
        if self.n_trainees == 1:
            return per_vehicle[:, self.slot]
        return per_vehicle[:, self.slots].reshape(self.n_entries, *per_vehicle.shape[2:])

    def reset(self, seed: int | None = None) -> np.ndarray:
        """Reset every world (SUMO restarted); observations (B * T, obs_dim) float32.

        With ``draw = "episode"`` all B worlds move to a course drawn from `seed` (the
        worlds share one SUMO network, so a course changes only here, not per world).
        """
        if self.course_per_reset and self._course_cfg is not None:
            rng = np.random.default_rng(seed)
            cfg = with_course(self._course_cfg, episode_course_seed(self._course_cfg, rng))
            if cfg.track.net != self.cfg.track.net:
                self.world.close()
                self.cfg = cfg
                self.world = WorldBatch(cfg, self.n_worlds, agents=self.trainees)
        obs = self.world.reset(seed)
        self._ep_return[:] = 0.0
        self._ep_len[:] = 0
        self.active[:] = True
        return self._entries(obs).copy()

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict]]:
        """One step of every world: (obs (E, d), reward (E,), done (E,), infos), E = B * T."""
        B, T = self.n_worlds, self.n_trainees
        acts = self._actions(actions)
        res = self.world.step(acts.reshape(B, T, 2))
        was_active = self.active
        rew = self._entries(res.reward).astype(np.float32)
        term = self._entries(res.done)
        if T == 1:  # every entry is active: no padding
            world_over = res.over | term
            over = world_over
        else:
            rew[~was_active] = 0.0  # padding of trainees already out
            world_over = res.over | res.done[:, self.slots].all(axis=1)
            over = np.repeat(world_over, T)
        done = (over | term) & was_active
        self._ep_return += rew
        self._ep_len += 1
        obs = self._entries(res.observation).copy()
        infos: list[dict] = [{} for _ in range(self.n_entries)]
        for e in np.flatnonzero(done):
            w, t = divmod(int(e), T)
            info = vehicle_info(self.world.snapshot(), w, int(self.slots[t]), res)
            info["terminal_observation"] = obs[e].copy()
            info["TimeLimit.truncated"] = bool(res.truncated[w]) and not bool(term[e])
            info["episode"] = {"r": float(self._ep_return[e]), "l": int(self._ep_len[e])}
            infos[e] = info
        self.active = was_active & ~done
        if T > 1:  # trainees out before their world ends: padding until the reset
            idle = ~self.active
            obs[idle] = 0.0
            for e in np.flatnonzero(over & ~was_active):
                infos[e] = {"terminal_observation": obs[e].copy(), "inactive": True}
            done |= over
        ended = np.flatnonzero(world_over)
        if len(ended):
            reset = np.flatnonzero(over)
            self._ep_return[reset] = 0.0
            self._ep_len[reset] = 0
            self.world.reset_worlds(ended)
            snap = self.world.snapshot()
            fresh = snap.observation.reshape(B, snap.n_vehicles, -1)[ended][:, self.slots]
            obs[reset] = fresh.reshape(len(reset), -1)
            self.active[reset] = True
        return obs, rew, done, infos

    def _actions(self, actions: np.ndarray) -> np.ndarray:
        """The actions as float64 (E, 2), checked (`action_array`'s error otherwise)."""
        if (
            type(actions) is np.ndarray
            and actions.dtype == np.float64
            and actions.shape == (self.n_entries, 2)
        ):
            return actions
        B, T = self.n_worlds, self.n_trainees
        what = f"actions of {B} worlds" + (f" x {T} trainees" if T > 1 else "")
        return action_array(actions, (self.n_entries, 2), what)

    def close(self) -> None:
        """Close SUMO; safe to call twice."""
        self.world.close()
