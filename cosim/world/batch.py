"""`WorldBatch`: B independent worlds of one scenario, stepped together in one SUMO.

A world holds the scenario's vehicles (AVs and human-driven cars, in the order of the
scenario file), its obstacles and its share of SUMO's traffic. Vehicle `v` of world
`w` has the global index ``w * V + v`` in every per-vehicle array. Vehicles named in
`agents` take their actions from the caller; every other vehicle is driven by the
registered driver the scenario names.

One step (`WorldBatch.step`), in this order:

1. validate the agents' actions (NaN / inf -> ValueError naming the vehicle), clip to [-1, 1];
2. non-learning drivers act on the previous step's snapshot;
3. vehicle dynamics for `substeps` physics steps;
4. push the controlled poses into SUMO (moveToXY), step SUMO, read SUMO's own cars.
   One-step lag: SUMO's cars plan this step against the AV poses of this step;
5. track projection and rays on the new snapshot;
6. collisions, checkpoints, finish, reward terms; crashed vehicles go back to the start
   line (or leave the episode when ``end_on_crash``);
7. V2V exchange, observations, episode flags.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cosim import rewards
from cosim.drivers import AGENT, Driver
from cosim.errors import ConfigError, NetworkError
from cosim.observation import ObservationLayout, build_observations, fill_own_payload
from cosim.scenario.schema import LANE_INDEX, ScenarioConfig
from cosim.scene.rays import DEFAULT_RAY_ANGLES_DEG
from cosim.scene.shapes import SceneGeometry
from cosim.scene.track import Track, load_track
from cosim.sumo.outputs import sumo_option_args
from cosim.sumo.sync import SumoSync
from cosim.sumo.traffic import TrafficManager
from cosim.sumo.types import validate_network
from cosim.v2v import V2VChannel
from cosim.vehicle import dynamics
from cosim.vehicle.actions import clip_finite
from cosim.vehicle.params import vehicle_params
from cosim.world.checks import check_draws, check_driver_options, check_track_fit, obstacle_slots
from cosim.world.episodes import Episodes
from cosim.world.fused import FusedStep
from cosim.world.reference import ReferenceStep, StepBuffers, StepResult
from cosim.world.shaping import BoxInPath
from cosim.world.snapshot import WorldSnapshot, snapshot_of
from cosim.world.status import FINISHED, RACING
from cosim.world.vehicle_arrays import VehicleArrays


class WorldBatch:
    """B worlds of `cfg` sharing one SUMO simulation; see the module docstring."""

    def __init__(
        self,
        cfg: ScenarioConfig,
        n_worlds: int = 1,
        *,
        agents: Sequence[str] | None = None,
        gui: bool = False,
        fcd_output=None,
    ):
        if n_worlds < 1:
            raise ValueError("n_worlds must be at least 1")
        self.cfg = cfg
        self.file = str(cfg.file or cfg.name)
        self.B = n_worlds
        self.names = cfg.vehicle_names
        self.V = len(self.names)
        self.N = self.B * self.V
        self.dt_s = cfg.physics.control_dt_s
        self.track: Track = self._load_track()
        self.params = vehicle_params(cfg.physics)
        self.obstacle_slots = obstacle_slots(cfg, self.track, self.params)
        check_track_fit(cfg, self.track, self.params, self.file, self.obstacle_slots)
        agents = self._check_agents(agents)
        self.agent_names = tuple(agents)
        self.agent_slots = np.array([self.names.index(a) for a in agents], dtype=np.int64)
        angles = cfg.sensors.ray_angles_deg or DEFAULT_RAY_ANGLES_DEG
        self.ray_angles_rad = np.radians(np.asarray(angles, dtype=np.float64))
        self.range_m = cfg.sensors.range_m
        self.layout = ObservationLayout(len(self.ray_angles_rad), cfg.v2v.partner_slots)
        self.geometry = SceneGeometry(self.track, self.B, self.V, self.params)
        drawn_latency = cfg.draws.v2v_latency_steps if cfg.draws is not None else None
        self.v2v = V2VChannel(cfg.v2v, self.names, self.B, self.layout.payload_dim,
                              None if drawn_latency is None else drawn_latency[1])  # fmt: skip
        self.partners = self._partner_matrix()
        self.sumo = SumoSync(
            cfg.track.net,
            cfg.track.route,
            self.B,
            step_length_s=self.dt_s,
            vehicle_length_m=self.params.length_m,
            vehicle_width_m=self.params.width_m,
            top_speed_mps=self.params.top_speed_mps,
            gui=gui,
            fcd_output=fcd_output,
            extra_args=sumo_option_args(cfg.sumo, gui),
        )
        self.traffic = TrafficManager(cfg.traffic, self.sumo, self.track, self.dt_s)
        self._alloc_state()
        self.episodes = Episodes(self)  # resets, respawns; what each episode drew
        self.rng = np.random.default_rng(cfg.seed)
        self._alloc_step_scratch()
        self._started = False
        self._snapshot: WorldSnapshot | None = None
        # the step on fused numba kernels (cosim.world.fused); False: reference_step, the
        # same results through the separate stages (kept for tests and profiling)
        self.fused = True
        self._fused = FusedStep(self)
        self._reference = ReferenceStep(self)

    # -- set-up ------------------------------------------------------------------------
    def _load_track(self) -> Track:
        """The scenario's validated network and route as a `Track`; ConfigError naming the field."""
        cfg = self.cfg
        try:
            validate_network(cfg.track.net)
        except NetworkError as err:
            raise ConfigError(self.file, "[track].net", str(err)) from None
        try:
            return load_track(
                cfg.track.net,
                cfg.track.route,
                start_s_m=cfg.track.start_s_m,
                finish_from_end_m=cfg.track.finish_from_end_m,
                gate_spacing_m=cfg.track.gate_spacing_m,
            )
        except (NetworkError, ValueError) as err:
            # a fault of the file itself (not of the route through it) names [track].net
            of_net = isinstance(err, NetworkError) and "route" not in str(err)
            blame = "[track].net" if of_net else "[track].route"
            raise ConfigError(self.file, blame, str(err)) from None

    def _check_agents(self, agents: Sequence[str] | None) -> Sequence[str]:
        """The agent-controlled vehicle names (default: those with driver 'agent'), checked."""
        cfg = self.cfg
        if agents is None:
            agents = [v.name for v in cfg.vehicles if v.driver == AGENT]
        unknown = [a for a in agents if a not in self.names]
        if unknown:
            raise ValueError(f"agents {unknown} are not vehicles of {self.file}")
        for v in cfg.vehicles:
            if v.driver == AGENT and v.name not in agents:
                raise ValueError(f"vehicle {v.name!r} has driver 'agent' but no agent controls it")
        check_driver_options(cfg, agents, self.file)
        check_draws(cfg, agents, self.file)
        return agents

    def _alloc_state(self) -> None:
        """Per-vehicle and per-world state arrays (filled by the resets)."""
        cfg = self.cfg
        n = self.N
        self.vehicles = VehicleArrays.allocate(
            self.B,
            [LANE_INDEX[v.lane] for v in cfg.vehicles],
            n_terms=len(rewards.TERMS),
            n_crash_codes=len(rewards.CRASH_NAMES),
        )
        self.kind = tuple(v.kind for v in cfg.vehicles)
        self.steps = np.zeros(self.B, dtype=np.int64)
        self.obstacle_boxes: list[np.ndarray] = [np.zeros((0, 5)) for _ in range(self.B)]
        self.obstacle_sd: list[np.ndarray] = [np.zeros((0, 2)) for _ in range(self.B)]
        self._pending_obstacle_readback = np.zeros(self.B, dtype=bool)
        self._any_pending_readback = False
        self.drivers: dict[int, Driver] = {}
        self.observation = np.zeros((n, self.layout.dim), dtype=np.float32)
        self.rays_m = np.full((n, len(self.ray_angles_rad)), self.range_m)
        self.ray_hit = np.full((n, len(self.ray_angles_rad)), -1, dtype=np.int64)

    def _alloc_step_scratch(self) -> None:
        """SUMO ids, reward constants and scratch buffers the step reuses."""
        cfg, n = self.cfg, self.N
        self._sumo_ids = [
            self.sumo.vehicle_id(int(w), self.names[v])
            for w, v in zip(self.vehicles.world_of, self.vehicles.slot_of, strict=True)
        ]
        self._no_arrivals = (
            np.zeros(0, np.int64),
            np.zeros((0, self.layout.payload_dim), np.float32),
            np.zeros((0, 2)),
            np.zeros(0, np.int64),
        )
        self._agent_idx = (np.arange(self.B)[:, None] * self.V + self.agent_slots[None, :]).reshape(
            -1
        )
        self._weights = rewards.weights(cfg.rewards)
        self._smooth_rad = float(np.radians(cfg.rewards.smooth_max_steer_change_deg))
        self._smooth_min_speed_mps = float(cfg.rewards.smooth_min_speed_mps)
        self._partner_weights = self.partners.astype(np.float64)
        self._buf = StepBuffers(n)
        self._box_in_path = BoxInPath(self)
        self._payload = np.zeros((n, self.layout.payload_dim), dtype=np.float32)
        self._limit_steps = round(cfg.episode.time_limit_s / self.dt_s)
        # a world's episode is over when all its agents are done (all vehicles if no agent)
        watched = np.zeros(self.V, dtype=bool)
        watched[self.agent_slots if len(self.agent_slots) else slice(None)] = True
        self._unwatched = np.tile(~watched, self.B)

    def _partner_matrix(self) -> np.ndarray:
        """(V, V) bool: v and u are V2V partners (a link either way) — for caring."""
        m = np.zeros((self.V, self.V), dtype=bool)
        from cosim.v2v import links_for

        for a, b in links_for(self.cfg.v2v, self.names):
            m[a, b] = m[b, a] = True
        return m

    # -- episodes -----------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> np.ndarray:
        """Full reset: (re)start SUMO with a seed drawn from `seed`, reset every world;
        the first observation (B, V, obs_dim)."""
        return self.episodes.reset(seed)

    def reset_worlds(self, worlds: Sequence[int]) -> None:
        """Start a new episode in the given worlds only (SUMO keeps running)."""
        self.episodes.reset_worlds(worlds)

    # -- stepping ------------------------------------------------------------------------
    def step(self, agent_actions: np.ndarray | None = None) -> StepResult:
        """Advance every world by one control step (see the module docstring)."""
        if self.fused:
            return self._fused.step(agent_actions)
        return self._reference.step(agent_actions)

    def reference_step(self, agent_actions: np.ndarray | None = None) -> StepResult:
        """`step` through the separate stages (`cosim.world.reference`): the same results
        as the fused step, kept for tests and profiling."""
        return self._reference.step(agent_actions)

    def _check_actions(self, actions: np.ndarray | None) -> np.ndarray:
        """The agents' actions as (B, A, 2) in [-1, 1]; ValueError for a bad shape, NaN, inf."""
        shape = (self.B, len(self.agent_slots), 2)
        if actions is None:
            raise ValueError(f"step() needs actions of shape {shape} for agents {self.agent_names}")
        acts = np.asarray(actions, dtype=np.float64)
        if acts.shape != shape:
            if acts.size != 2 * shape[0] * shape[1]:
                raise ValueError(f"actions must have shape {shape}, got {acts.shape}")
            acts = acts.reshape(shape)
        clipped = np.empty(shape)  # a new array: the caller's actions stay as given
        bad = clip_finite(acts.reshape(-1), clipped.reshape(-1))
        if bad >= 0:
            w, a, _ = np.unravel_index(bad, shape)
            raise ValueError(
                f"action of agent {self.agent_names[a]!r} in world {w} is not finite: "
                f"{acts[w, a].tolist()}"
            )
        return clipped

    def _push_to_sumo(self, racing: np.ndarray) -> None:
        if racing.all():  # the usual case: everybody moves
            st, ids, world = self.vehicles.state, self._sumo_ids, self.vehicles.world_of
            self.sumo.move(ids, world, st[:, dynamics.X], st[:, dynamics.Y], st[:, dynamics.YAW])
            return
        idx = np.flatnonzero(racing)
        ids = [self._sumo_ids[g] for g in idx]
        st = self.vehicles.state[idx]
        self.sumo.move(
            ids,
            self.vehicles.world_of[idx],
            st[:, dynamics.X],
            st[:, dynamics.Y],
            st[:, dynamics.YAW],
        )

    def _advance_sumo(self) -> None:
        """Background traffic enters, SUMO steps, its cars (and new obstacles) are read back."""
        if self.traffic.active:
            self.traffic.step(self.steps * self.dt_s, self.rng)
        self.sumo.step()
        self.steps += 1
        cars = self.sumo.read_cars()
        if self._any_pending_readback:
            self._readback_obstacles()
        self.geometry.set_sumo_cars(cars)

    def _mark_finished(self, finished_now: np.ndarray) -> None:
        """Vehicles that crossed the finish this step: their finish step, out of SUMO."""
        for g in np.flatnonzero(finished_now):
            self.vehicles.status[g] = FINISHED
            self.vehicles.finish_step[g] = self.steps[self.vehicles.world_of[g]]
            self._remove_from_sumo(int(g))

    def _remove_from_sumo(self, g: int) -> None:
        """Vehicle g out of SUMO (it finished, waits to respawn or is out)."""
        veh = self.vehicles
        self.sumo.remove_controlled(int(veh.world_of[g]), self.names[veh.slot_of[g]])

    def _readback_obstacles(self) -> None:
        for w in np.flatnonzero(self._pending_obstacle_readback):
            poses = self.sumo.obstacle_poses(int(w))
            boxes = self.obstacle_boxes[w].copy()
            boxes[:, :3] = poses
            self.obstacle_boxes[w] = boxes
            s, d, _ = self.track.project(np.ascontiguousarray(poses[:, :2]))
            self.obstacle_sd[w] = np.column_stack([s, d])
            self.geometry.set_obstacles(int(w), boxes)
            self._pending_obstacle_readback[w] = False
        self._any_pending_readback = False

    def _observe(self, first: bool = False, worlds: Sequence[int] | None = None) -> None:
        """Rays, V2V exchange and observation rows (only `worlds`' rows if given)."""
        racing = self.vehicles.status == RACING
        if first:
            self.geometry.update_vehicles(self.vehicles.state, racing)
        self.geometry.cast(
            self.vehicles.state,
            racing,
            self.ray_angles_rad,
            self.range_m,
            self.rays_m,
            self.ray_hit,
        )
        payload = self._payload
        st = self.vehicles.state
        fill_own_payload(
            self.rays_m,
            st[:, dynamics.VX],
            st[:, dynamics.VY],
            self.range_m,
            self.params.top_speed_mps,
            payload,
        )
        pose = np.ascontiguousarray(self.vehicles.state[:, dynamics.X : dynamics.YAW + 1])
        if first or self.v2v.n_links == 0:
            arrivals = self._no_arrivals
        else:
            arrivals = self.v2v.exchange(payload, pose[:, :2], racing, self.rng)
        if worlds is None:
            build_observations(
                self.layout, payload, self.vehicles.lane_flag, pose, arrivals, out=self.observation
            )
            return
        obs = build_observations(self.layout, payload, self.vehicles.lane_flag, pose, arrivals)
        rows = np.concatenate([np.arange(w * self.V, (w + 1) * self.V) for w in worlds])
        self.observation[rows] = obs[rows]

    # -- queries -------------------------------------------------------------------------
    def snapshot(self) -> WorldSnapshot:
        """The read-only window outside code reads the world through (`WorldSnapshot`;
        built again only when the track or the scene geometry was replaced)."""
        snap = self._snapshot
        if snap is None or snap.track is not self.track or snap.geometry is not self.geometry:
            snap = self._snapshot = snapshot_of(self)
        return snap

    def time_s(self, world: int = 0) -> float:
        """Time since world `world`'s episode began [s]."""
        return float(self.steps[world]) * self.dt_s

    def close(self) -> None:
        """Close SUMO; safe to call twice."""
        self.sumo.close()
        self._started = False
