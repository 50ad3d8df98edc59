"""The V2V channel: a directed graph over each world's vehicles, with latency, loss, range.

Every control step each vehicle broadcasts a message: its normalised rays, normalised
speed and world position. A link (sender -> receiver) delivers it `latency_steps` steps
later unless it is lost (Bernoulli `loss_prob`, one draw per link and step from the
world batch's RNG) or the two vehicles are further apart than `range_m` when it is
sent. A receiver's partner slots hold the messages arriving at this step, nearest
sender first; a slot with nothing arriving is all zeros (SPEC). Finished vehicles
neither send nor receive. Vectorised over all worlds of a batch.
"""

from __future__ import annotations

import numba
import numpy as np

from cosim.scenario.schema import V2VConfig


def links_for(cfg: V2VConfig, names: tuple[str, ...]) -> tuple[tuple[int, int], ...]:
    """Directed (sender, receiver) index pairs of one world for the topology."""
    index = {n: i for i, n in enumerate(names)}
    if cfg.topology == "none":
        return ()
    if cfg.topology == "unidirectional":
        return ((index[str(cfg.sender)], index[str(cfg.receiver)]),)
    if cfg.topology == "bidirectional":
        if cfg.sender is not None and cfg.receiver is not None:
            a, b = index[cfg.sender], index[cfg.receiver]
        else:
            a, b = 0, 1
        return ((a, b), (b, a))
    if cfg.topology == "all":
        n = len(names)
        return tuple((a, b) for a in range(n) for b in range(n) if a != b)
    return tuple((index[a], index[b]) for a, b in cfg.links)


class V2VChannel:
    """Message delivery for `n_worlds` worlds of `len(names)` vehicles each.

    Vehicle `v` of world `w` has global index `w * n_vehicles + v`. `payload_dim` is
    the length of a message's normalised part (rays + speed); positions travel beside.
    """

    def __init__(
        self,
        cfg: V2VConfig,
        names: tuple[str, ...],
        n_worlds: int,
        payload_dim: int,
        max_latency_steps: int | None = None,
    ):
        self.cfg = cfg
        self.n_vehicles = len(names)
        self.n_worlds = n_worlds
        self.payload_dim = payload_dim
        local = np.array(links_for(cfg, names), dtype=np.int64).reshape(-1, 2)
        offsets = (np.arange(n_worlds) * self.n_vehicles)[:, None]
        self.sender = (local[None, :, 0] + offsets).reshape(-1)
        self.receiver = (local[None, :, 1] + offsets).reshape(-1)
        self.link_world = np.repeat(np.arange(n_worlds), len(local))
        n_links = len(self.sender)
        # impairments per link (one world's links share its draw: `set_world`)
        self.loss_prob = np.full(n_links, cfg.loss_prob)
        self.latency_steps = np.full(n_links, cfg.latency_steps, dtype=np.int64)
        self.range_m = np.full(n_links, cfg.range_m)
        top = cfg.latency_steps if max_latency_steps is None else max_latency_steps
        depth = max(top, cfg.latency_steps) + 1
        self._depth = depth
        self._payload = np.zeros((depth, n_links, payload_dim), dtype=np.float32)
        self._pos = np.zeros((depth, n_links, 2), dtype=np.float64)
        self._ok = np.zeros((depth, n_links), dtype=bool)
        self._step = 0
        self.sent = np.zeros(n_worlds, dtype=np.int64)
        self.delivered = np.zeros(n_worlds, dtype=np.int64)

    @property
    def n_links(self) -> int:
        """Directed links over all worlds."""
        return len(self.sender)

    def set_world(self, w: int, loss_prob: float, latency_steps: int, range_m: float) -> None:
        """World w's channel from now on (an episode's draw); latency at most the depth
        the channel was built for."""
        if not 0 <= latency_steps < self._depth:
            raise ValueError(
                f"latency_steps must be in [0, {self._depth - 1}], got {latency_steps}"
            )
        mine = self.link_world == w
        self.loss_prob[mine] = loss_prob
        self.latency_steps[mine] = latency_steps
        self.range_m[mine] = range_m

    def reset_worlds(self, worlds: np.ndarray) -> None:
        """Drop the messages in flight of the given worlds (their episode restarts)."""
        mask = np.isin(self.link_world, worlds)
        self._ok[:, mask] = False
        self.sent[worlds] = 0
        self.delivered[worlds] = 0

    def begin_exchange(self, rng: np.random.Generator) -> tuple[int, np.ndarray]:
        """Advance the channel's clock: (this step's number, loss draws: one per link, none
        without loss), for `_exchange_kernel`."""
        step = self._step
        self._step += 1
        n_links = len(self.sender)
        lossy = n_links > 0 and bool(self.loss_prob.max() > 0.0)
        draws = rng.random(n_links) if lossy else _NO_DRAWS
        return step, draws

    def exchange(
        self,
        payload: np.ndarray,
        positions_m: np.ndarray,
        active: np.ndarray,
        rng: np.random.Generator,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Send this step's messages and return those arriving now.

        `payload` (N, payload_dim) float32, `positions_m` (N, 2), `active` (N,) bool.
        Returns (receiver, payload, sender position [m], sender) of the arrivals.
        """
        step, draws = self.begin_exchange(rng)
        n_links = len(self.sender)
        idx = np.empty(n_links, dtype=np.int64)
        slot_of = np.empty(n_links, dtype=np.int64)
        n_arrived = _exchange_kernel(
            self.sender,
            self.receiver,
            self.link_world,
            payload,
            positions_m,
            active,
            draws,
            self.loss_prob,
            self.range_m,
            self.latency_steps,
            step,
            self._depth,
            self._payload,
            self._pos,
            self._ok,
            self.sent,
            self.delivered,
            idx,
            slot_of,
        )
        idx, slots = idx[:n_arrived], slot_of[:n_arrived]
        return (
            self.receiver[idx],
            self._payload[slots, idx],
            self._pos[slots, idx],
            self.sender[idx],
        )


_NO_DRAWS = np.zeros(0)


@numba.njit(cache=True)
def _exchange_kernel(
    sender: np.ndarray,
    receiver: np.ndarray,
    link_world: np.ndarray,
    payload: np.ndarray,
    positions: np.ndarray,
    active: np.ndarray,
    draws: np.ndarray,
    loss_prob: np.ndarray,
    range_m: np.ndarray,
    latency: np.ndarray,
    step: int,
    depth: int,
    buf_payload: np.ndarray,
    buf_pos: np.ndarray,
    buf_ok: np.ndarray,
    sent: np.ndarray,
    delivered: np.ndarray,
    out_idx: np.ndarray,
    out_slot: np.ndarray,
) -> int:
    """Queue step `step`'s messages in slot step % depth; collect each link's message
    sent `latency[k]` steps ago (and the slot it is in)."""
    slot = step % depth
    for k in range(sender.shape[0]):
        a = sender[k]
        b = receiver[k]
        ok = active[a] and active[b]
        if ok:
            sent[link_world[k]] += 1
            if loss_prob[k] > 0.0 and draws[k] < loss_prob[k]:
                ok = False
            if ok and range_m[k] < np.inf:
                dx = positions[a, 0] - positions[b, 0]
                dy = positions[a, 1] - positions[b, 1]
                ok = dx * dx + dy * dy <= range_m[k] * range_m[k]
        for j in range(payload.shape[1]):
            buf_payload[slot, k, j] = payload[a, j]
        buf_pos[slot, k, 0] = positions[a, 0]
        buf_pos[slot, k, 1] = positions[a, 1]
        buf_ok[slot, k] = ok
    n = 0
    for k in range(sender.shape[0]):
        if step < latency[k]:
            continue
        arrive = (step - latency[k]) % depth
        if buf_ok[arrive, k] and active[receiver[k]]:
            out_idx[n] = k
            out_slot[n] = arrive
            n += 1
            delivered[link_world[k]] += 1
        buf_ok[arrive, k] = False
    return n
