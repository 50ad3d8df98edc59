"""The world step's numeric stages fused into three numba calls (issue 11).

A world step used to call a dozen small kernels, each through numba's dispatcher (about
0.1 us per array argument) with numpy glue between them (masks, contiguous copies,
scratch arrays: 1-5 us each on arrays of a few elements). These kernels chain the very
same kernels inside numba, in the same order, on the world's preallocated arrays:

- `step_front`: action check and clip, racing / timed masks, the agents' commands,
  vehicle dynamics and the SUMO front-bumper poses of the moved vehicles;
- `step_post`: track projection, rectangles, lane, collisions, crash codes, scoring;
- `step_observe`: rays, own payload, V2V delivery, observation rows, episode flags.

Every number they write is the one the separate kernels wrote (the same operations in
the same order; `tests/unit/test_step_kernels.py` and `tests/sumo/test_fused_step.py`
compare both paths bit for bit). `cosim.world.fused` drives them.
"""

from __future__ import annotations

import numba
import numpy as np

from cosim.observation import _fill, fill_own_payload
from cosim.scene.collisions import _collide_kernel
from cosim.scene.projection import _project_kernel
from cosim.scene.rays import _cast_kernel
from cosim.scene.rectangles import fill_rectangle_corners
from cosim.scene.shapes import _crash_codes, _groups_into
from cosim.scene.track import _lane_of_kernel
from cosim.scoring import ScoreVehicles, episode_flags, score_step
from cosim.sumo.coords import front_poses_into
from cosim.v2v import _exchange_kernel
from cosim.vehicle.kernels import step_kernel as _step_kernel
from cosim.world.status import RACING, WAITING

HAS_WAITING = -2  # step_front: a vehicle waits to respawn (nothing written; retry first)
OK = -1


@numba.njit(cache=True)
def step_front(
    acts: np.ndarray,
    agent_idx: np.ndarray,
    status: np.ndarray,
    check_waiting: bool,
    steer: np.ndarray,
    throttle: np.ndarray,
    racing: np.ndarray,
    timed: np.ndarray,
    do_dynamics: bool,
    state: np.ndarray,
    packed: np.ndarray,
    h: float,
    substeps: int,
    half_length: np.ndarray,
    offsets: np.ndarray,
    world_of: np.ndarray,
    front: np.ndarray,
) -> tuple[int, int]:
    """Masks, commands and (with `do_dynamics`) dynamics plus SUMO poses, in place.

    `acts`: the agents' actions flat (B * A * 2); returns (code, bad pose): code the
    index of the first non-finite action, `HAS_WAITING` (with `check_waiting`; nothing
    written), or `OK`; bad pose as `step_dynamics` returns it. `front` (N, 3):
    SUMO's front-bumper x, y [m] and angle [deg] of every racing row.
    """
    n = status.shape[0]
    for i in range(acts.shape[0]):
        if not np.isfinite(acts[i]):
            return i, -1
    if check_waiting:
        for i in range(n):
            if status[i] == WAITING:
                return HAS_WAITING, -1
    for i in range(n):
        steer[i] = 0.0
        throttle[i] = 0.0
        racing[i] = status[i] == RACING
        timed[i] = status[i] <= WAITING
    for k in range(agent_idx.shape[0]):
        a = acts[2 * k]
        steer[agent_idx[k]] = -1.0 if a < -1.0 else (1.0 if a > 1.0 else a)
        a = acts[2 * k + 1]
        throttle[agent_idx[k]] = -1.0 if a < -1.0 else (1.0 if a > 1.0 else a)
    bad = -1
    if do_dynamics:
        bad = step_dynamics(
            state, steer, throttle, packed, h, substeps, racing, half_length, offsets,
            world_of, front,
        )  # fmt: skip
    return OK, bad


@numba.njit(cache=True)
def step_dynamics(
    state: np.ndarray,
    steer: np.ndarray,
    throttle: np.ndarray,
    packed: np.ndarray,
    h: float,
    substeps: int,
    racing: np.ndarray,
    half_length: np.ndarray,
    offsets: np.ndarray,
    world_of: np.ndarray,
    front: np.ndarray,
) -> int:
    """Dynamics of the racing rows, then their SUMO poses into `front` (N, 3): the world's
    local centre pose plus its world's offset (none with one world: `offsets` empty).
    Returns the first racing row with a non-finite pose, -1 if none."""
    _step_kernel(state, steer, throttle, packed, h, substeps, racing, True)
    return front_poses_into(state, racing, half_length, offsets, world_of, front)


@numba.njit(cache=True)
def step_post(
    state, racing, timed, hint, hint_in, s, d,
    ref, nrm, ref_s, window,
    length, width, veh_corners, veh_group, world_of, owner,
    lane_grid, ds, lane_table, lane_now,
    grid_params, cell_start, cell_items, segs,
    rect_corners, rect_group, rect_owner, rect_kind,
    hit_static, hit_rect, crash,
    lane_assigned, memory, gates, constants, out,
):  # fmt: skip
    """Projection, rectangles, lane, collisions, crash codes and scoring of one step.

    `memory`, `gates`, `constants`, `out`: the groups of `cosim.scoring.score_step`.

    Returns (any finished, any crash, error, index): error 1 / 2 = NaN or inf in the
    vehicles' / the other rectangles' corners (at `index`), as `collide_into` raises.
    """
    n = state.shape[0]
    for i in range(n):
        hint_in[i] = hint[i]
    _project_kernel(ref, nrm, ref_s, state[:, 0:2], hint_in, window, False, s, d, hint)
    fill_rectangle_corners(state[:, 0], state[:, 1], state[:, 2], length, width, veh_corners)
    _groups_into(racing, world_of, veh_group)
    _lane_of_kernel(s, d, lane_grid, ds, lane_table, lane_now)
    code, index = _collide_kernel(
        veh_corners, True, (grid_params, cell_start, cell_items, segs),
        (rect_corners, rect_group, rect_owner), (world_of, owner), hit_static, hit_rect,
    )  # fmt: skip
    if code:
        return False, False, code, index
    _crash_codes(hit_static, hit_rect, rect_kind, racing, lane_now, crash)
    any_crash = False
    for i in range(n):
        if crash[i] != 0:
            any_crash = True
    vehicles = ScoreVehicles(s, racing, timed, lane_now, lane_assigned, crash, state)
    any_finished = score_step(vehicles, memory, gates, constants, out)
    return any_finished, any_crash, 0, -1


@numba.njit(cache=True)
def step_observe(
    status, racing, state, angles, range_m,
    grid_params, cell_start, cell_items, segs,
    rect_corners, rect_group, rect_owner, world_of, owner,
    rays_m, ray_hit, top_speed_mps, payload,
    use_v2v, sender, receiver, link_world, draws, loss_prob, v2v_range_m, latency, step,
    depth, buf_payload, buf_pos, buf_ok, sent, delivered, link_idx, link_slot,
    lane_flag, slots, scale, observation,
    n_vehicles, done_from, unwatched, steps, limit_steps, done, truncated, over,
):  # fmt: skip
    """Rays, own payload, V2V, observation rows and episode flags after the crashes.

    `racing` is written here (status == RACING now). Returns (error, index) of the ray
    kernel (1 bad origin or yaw, 2 bad rectangle, 3 bad angle), (0, -1) if none.
    """
    n = status.shape[0]
    all_racing = True
    for i in range(n):
        racing[i] = status[i] == RACING
        if not racing[i]:
            all_racing = False
    code, index = _cast_kernel(
        state[:, 0:2], state[:, 2], angles, range_m, True,
        (grid_params, cell_start, cell_items, segs), (rect_corners, rect_group, rect_owner),
        (world_of, owner), rays_m, ray_hit,
    )  # fmt: skip
    if code:
        return code, index
    if not all_racing:
        for i in range(n):
            if not racing[i]:
                for j in range(rays_m.shape[1]):
                    rays_m[i, j] = range_m
                    ray_hit[i, j] = -1
    fill_own_payload(rays_m, state[:, 3], state[:, 4], range_m, top_speed_mps, payload)
    pose = state[:, 0:3]
    m = 0
    if use_v2v:
        m = _exchange_kernel(
            sender, receiver, link_world, payload, state[:, 0:2], racing, draws, loss_prob,
            v2v_range_m, latency, step, depth, buf_payload, buf_pos, buf_ok, sent, delivered,
            link_idx, link_slot,
        )  # fmt: skip
    got_receiver = np.empty(m, dtype=np.int64)
    got_payload = np.empty((m, buf_payload.shape[2]), dtype=buf_payload.dtype)
    got_pos = np.empty((m, 2))
    for q in range(m):  # each arrival from its link's slot (latency may differ per link)
        k = link_idx[q]
        got_receiver[q] = receiver[k]
        got_payload[q, :] = buf_payload[link_slot[q], k, :]
        got_pos[q, :] = buf_pos[link_slot[q], k, :]
    _fill(
        observation, payload, lane_flag, pose, got_receiver, got_payload, got_pos, slots,
        scale,
    )  # fmt: skip
    episode_flags(n_vehicles, status, done_from, unwatched, steps, limit_steps, done,
                  truncated, over)  # fmt: skip
    return 0, -1
