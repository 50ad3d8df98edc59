"""A world's draws at an episode start (`[draws]`): which seats race, who drives the
partners, the V2V channel, a lane swap. Drawn from the world batch's RNG, nothing drawn for a field
that is not set (older scenarios keep their seeds)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from cosim.scenario.draws import PartnerDraw
from cosim.scenario.schema import ScenarioConfig

SEAT, ABSENT = "seat", "absent"  # the partner names that are not registered drivers


@dataclass(frozen=True)
class WorldDraw:
    """One world's episode: who races, the drawn partner of each seat, its V2V channel."""

    present: tuple[bool, ...]  # per vehicle slot
    partners: tuple[PartnerDraw | None, ...]  # per slot: None = the seat's own driver
    v2v: tuple[float, int, float]  # loss probability, latency [steps], range [m]
    lanes_swapped: bool = False  # every vehicle drives the other lane this episode


def draw_world(
    cfg: ScenarioConfig, agent_slots: Sequence[int] | np.ndarray, rng: np.random.Generator
) -> WorldDraw:
    """The draws of one world's episode (all seats, their own drivers and the scenario's
    channel when `cfg.draws` is None)."""
    n = len(cfg.vehicles)
    present = [True] * n
    partners: list[PartnerDraw | None] = [None] * n
    v2v = cfg.v2v
    channel = (v2v.loss_prob, v2v.latency_steps, v2v.range_m)
    d = cfg.draws
    if d is None:
        return WorldDraw(tuple(present), tuple(partners), channel)
    # the seats that always race with their own drivers: the agents, and with
    # `partner_seats` every seat not named there (e.g. the policy an evaluation races)
    kept = set(int(a) for a in agent_slots)
    if d.partner_seats:
        kept |= {i for i, v in enumerate(cfg.vehicles) if v.name not in d.partner_seats}
    others = [i for i in range(n) if i not in kept]
    if d.vehicles is not None:
        lo, hi = d.vehicles
        count = int(rng.integers(min(lo, n), min(hi, n) + 1))
        k = max(0, min(len(others), count - len(kept)))
        keep = set(rng.permutation(others)[:k].tolist()) if others else set()
        present = [i in kept or i in keep for i in range(n)]
    if d.partners:
        weights = np.array([p.weight for p in d.partners])
        for i in others:
            if not present[i]:
                continue
            pick = d.partners[int(rng.choice(len(weights), p=weights / weights.sum()))]
            if pick.driver == ABSENT:
                present[i] = False
            elif pick.driver != SEAT:
                partners[i] = pick
    loss, latency, range_m = channel
    if d.v2v_loss_prob is not None:
        loss = float(rng.uniform(*d.v2v_loss_prob))
    if d.v2v_latency_steps is not None:
        latency = int(rng.integers(d.v2v_latency_steps[0], d.v2v_latency_steps[1] + 1))
    if d.v2v_range_m is not None:
        range_m = float(rng.uniform(*d.v2v_range_m))
    swapped = d.lane_swap_prob is not None and bool(rng.random() < d.lane_swap_prob)
    return WorldDraw(tuple(present), tuple(partners), (loss, latency, range_m), swapped)
