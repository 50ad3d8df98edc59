"""The observation vector of one vehicle: the paper's 37 numbers for one partner slot.

Layout (R rays, K partner slots), every value in [-1, 1]:

| index | content | normalisation |
|---|---|---|
| 0 .. R-1 | own ray distances | distance / range, in [0, 1] |
| R | own speed | speed / top speed, in [0, 1] |
| R+1 | lane flag | 0 = right lane, 1 = left lane |
| then K blocks of R+3 | partner rays, speed, position | rays and speed as above; position |

The partner position is relative to the ego, in the ego frame (x forward, y left), divided
by `POSITION_SCALE_M` and clipped to [-1, 1].

A partner block is all zeros when nothing arrives over V2V for that slot at this step.
Slots are filled nearest sender first. R = 16, K = 1 gives 17 + 1 + 19 = 37.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

POSITION_SCALE_M = 100.0  # [m] partner offsets beyond 100 m saturate at +-1


@dataclass(frozen=True)
class ObservationLayout:
    """Sizes of the observation blocks."""

    n_rays: int
    partner_slots: int

    @property
    def own_dim(self) -> int:
        """Own rays + speed."""
        return self.n_rays + 1

    @property
    def payload_dim(self) -> int:
        """What a V2V message carries besides the position: rays + speed."""
        return self.n_rays + 1

    @property
    def slot_dim(self) -> int:
        """One partner block: rays, speed, relative x and y."""
        return self.n_rays + 3

    @property
    def dim(self) -> int:
        """Total length of the observation vector."""
        return self.own_dim + 1 + self.partner_slots * self.slot_dim

    def slot_start(self, k: int) -> int:
        """Index where partner slot `k` begins."""
        return self.own_dim + 1 + k * self.slot_dim


@numba.njit(cache=True)
def _fill(
    out: np.ndarray,
    own: np.ndarray,
    lane_flag: np.ndarray,
    pose: np.ndarray,
    receiver: np.ndarray,
    payload: np.ndarray,
    sender_pos: np.ndarray,
    slots: int,
    scale: float,
) -> None:
    """Write every observation row; partner slots nearest sender first (numba)."""
    n, own_dim = own.shape
    slot_dim = own_dim + 2
    for i in range(n):
        for j in range(out.shape[1]):
            out[i, j] = 0.0
        for j in range(own_dim):
            out[i, j] = own[i, j]
        out[i, own_dim] = lane_flag[i]
    if slots == 0:
        return
    m = receiver.shape[0]
    dist = np.empty(m)
    for k in range(m):
        r = receiver[k]
        dist[k] = math.hypot(sender_pos[k, 0] - pose[r, 0], sender_pos[k, 1] - pose[r, 1])
    order = np.argsort(dist)  # nearest first, then fill each receiver's slots in that order
    used = np.zeros(n, dtype=np.int64)
    for q in range(m):
        k = order[q]
        r = receiver[k]
        if used[r] >= slots:
            continue
        start = own_dim + 1 + used[r] * slot_dim
        used[r] += 1
        for j in range(own_dim):
            out[r, start + j] = payload[k, j]
        dx = sender_pos[k, 0] - pose[r, 0]
        dy = sender_pos[k, 1] - pose[r, 1]
        c = math.cos(pose[r, 2])
        s = math.sin(pose[r, 2])
        out[r, start + own_dim] = min(max((c * dx + s * dy) / scale, -1.0), 1.0)
        out[r, start + own_dim + 1] = min(max((-s * dx + c * dy) / scale, -1.0), 1.0)


def build_observations(
    layout: ObservationLayout,
    own_payload: np.ndarray,
    lane_flag: np.ndarray,
    pose: np.ndarray,
    arrivals: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    out: np.ndarray | None = None,
) -> np.ndarray:
    """Observation rows (N, dim) float32 for every vehicle.

    `own_payload` (N, R+1): normalised rays and speed; `lane_flag` (N,); `pose` (N, 3):
    x, y [m], yaw [rad]; `arrivals`: (receiver, payload, sender position, sender) from
    :meth:`cosim.v2v.V2VChannel.exchange`.
    """
    n = len(own_payload)
    if out is None:
        out = np.zeros((n, layout.dim), dtype=np.float32)
    receiver, payload, sender_pos, _sender = arrivals
    _fill(
        out,
        np.asarray(own_payload, dtype=np.float32),
        np.asarray(lane_flag, dtype=np.float32),
        np.asarray(pose, dtype=np.float64),
        np.asarray(receiver, dtype=np.int64),
        np.asarray(payload, dtype=np.float32),
        np.asarray(sender_pos, dtype=np.float64),
        layout.partner_slots,
        POSITION_SCALE_M,
    )
    return out


@numba.njit(cache=True)
def fill_own_payload(
    rays_m: np.ndarray, speed_x_mps: np.ndarray, speed_y_mps: np.ndarray, range_m: float,
    top_speed_mps: float, out: np.ndarray,
) -> None:  # fmt: skip
    """Own block (N, R+1) in place: ray distances / range, then speed / top speed, in [0, 1]."""
    n_rays = rays_m.shape[1]
    inv_range = 1.0 / range_m
    for i in range(rays_m.shape[0]):
        for j in range(n_rays):
            out[i, j] = rays_m[i, j] * inv_range
        out[i, n_rays] = min(math.hypot(speed_x_mps[i], speed_y_mps[i]) / top_speed_mps, 1.0)
