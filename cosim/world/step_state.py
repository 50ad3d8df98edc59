"""One numba struct holding every array and constant the fused step kernels read (issue 11).

numba's dispatcher types and unboxes each argument on every call (about 0.1-0.2 us per
array): the kernels of `cosim.world.step_kernels` take about 50 arguments each. A `StepState`
is one argument: the world's persistent arrays and constants, bound once (again only
when the rectangle buffer grows); the wrappers here pass its fields on to the kernels
inside numba, where a call costs nothing. Only what changes every step (the actions,
the arrays a step returns, the V2V clock) travels as arguments.
"""

from __future__ import annotations

import numba
from numba.core import types
from numba.experimental import structref

from cosim.scoring import RewardConstants, ScoreMemory, ScoreOut, TrackGates
from cosim.world.step_kernels import step_dynamics, step_front, step_observe, step_post


@structref.register
class StepStateType(types.StructRef):
    """numba type of `StepState` (fields typed from the values bound)."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(t)) for name, t in fields)


class StepState(structref.StructRefProxy):
    """The fused step's arrays and constants (see the module docstring; fields: `FIELDS`)."""


FIELDS = (
    # front: commands, masks, dynamics, SUMO poses
    "agent_idx", "status", "steer", "throttle", "racing", "timed", "state", "packed", "h",
    "substeps", "half_length", "offsets", "world_of", "front",
    # post: projection, rectangles, lane, collisions, scoring
    "hint", "hint_in", "s", "d", "ref", "nrm", "ref_s", "window", "length", "width",
    "rect_corners", "rect_group", "rect_owner", "rect_kind", "owner", "lane_grid", "ds",
    "lane_table", "lane_now", "grid_params", "cell_start", "cell_items", "segs",
    "hit_static", "hit_rect", "n_vehicles", "lane_assigned", "gate_s", "finish_s",
    "last_gate", "best_s", "prev_steer", "partner_w", "weights", "dt_s", "smooth_rad",
    "smooth_min_mps", "scratch", "own_gates", "other_gates", "finished", "term_sums",
    # observe: rays, payload, V2V, observation rows, episode flags
    "racing_now", "angles", "range_m", "rays_m", "ray_hit", "top_speed_mps", "payload",
    "sender", "receiver", "link_world", "loss_prob", "v2v_range_m", "latency", "depth",
    "buf_payload", "buf_pos", "buf_ok", "sent", "delivered", "link_idx", "link_slot",
    "lane_flag", "slots", "scale", "observation", "done_from", "unwatched", "steps", "limit_steps",
)  # fmt: skip
structref.define_proxy(StepState, StepStateType, list(FIELDS))


@numba.njit(cache=True)
def front(st, acts, check_waiting, do_dynamics):
    """`step_front` on the state's arrays."""
    return step_front(
        acts, st.agent_idx, st.status, check_waiting, st.steer, st.throttle, st.racing,
        st.timed, do_dynamics, st.state, st.packed, st.h, st.substeps, st.half_length,
        st.offsets, st.world_of, st.front,
    )  # fmt: skip


@numba.njit(cache=True)
def dynamics(st):
    """`step_dynamics` on the state's arrays (after the drivers wrote their commands)."""
    return step_dynamics(
        st.state, st.steer, st.throttle, st.packed, st.h, st.substeps, st.racing,
        st.half_length, st.offsets, st.world_of, st.front,
    )  # fmt: skip


@numba.njit(cache=True)
def post(st, n_rects, crash, terms, reward):
    """`step_post` on the state's arrays; the first `n_rects` rectangles are in use."""
    n = st.state.shape[0]
    return step_post(
        st.state, st.racing, st.timed, st.hint, st.hint_in, st.s, st.d, st.ref, st.nrm,
        st.ref_s, st.window, st.length, st.width, st.rect_corners[:n],
        st.rect_group[:n], st.world_of, st.owner, st.lane_grid, st.ds, st.lane_table,
        st.lane_now, st.grid_params, st.cell_start, st.cell_items, st.segs,
        st.rect_corners[:n_rects], st.rect_group[:n_rects], st.rect_owner[:n_rects],
        st.rect_kind[:n_rects], st.hit_static, st.hit_rect, crash, st.lane_assigned,
        ScoreMemory(st.last_gate, st.best_s, st.prev_steer, st.term_sums),
        TrackGates(st.gate_s, st.finish_s),
        RewardConstants(
            st.n_vehicles, st.partner_w, st.weights, st.dt_s, st.smooth_rad, st.smooth_min_mps
        ),
        ScoreOut(st.scratch, st.own_gates, st.other_gates, st.finished, terms, reward),
    )  # fmt: skip


@numba.njit(cache=True)
def observe(st, n_rects, use_v2v, draws, step, done, truncated, over):
    """`step_observe` on the state's arrays."""
    return step_observe(
        st.status, st.racing_now, st.state, st.angles, st.range_m, st.grid_params,
        st.cell_start, st.cell_items, st.segs, st.rect_corners[:n_rects],
        st.rect_group[:n_rects], st.rect_owner[:n_rects], st.world_of, st.owner,
        st.rays_m, st.ray_hit, st.top_speed_mps, st.payload, use_v2v, st.sender,
        st.receiver, st.link_world, draws, st.loss_prob, st.v2v_range_m, st.latency, step,
        st.depth, st.buf_payload, st.buf_pos, st.buf_ok, st.sent, st.delivered, st.link_idx,
        st.link_slot,
        st.lane_flag, st.slots, st.scale, st.observation, st.n_vehicles, st.done_from,
        st.unwatched, st.steps, st.limit_steps, done, truncated, over,
    )  # fmt: skip
