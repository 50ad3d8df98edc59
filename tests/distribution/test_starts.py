"""Staggered starts: per world and episode, the cars of one lane start ahead of the
other lane's, either lane leading, abreast a given share of the time; seeded."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import NO_JITTER, STAGE4, write_scenario

from cosim.errors import ConfigError
from cosim.scenario.loader import load_scenario
from cosim.world.batch import WorldBatch

STAGGER = NO_JITTER + "stagger_m = [5.0, 30.0]\nabreast_prob = 0.25\n[obstacles]\nmode='none'\n"


def _gaps(world: WorldBatch) -> list[tuple[int, float]]:
    """(leading lane, s of the right car - s of the left car) of every world."""
    out = []
    for w in range(world.B):
        s = world.vehicles.s[w * world.V : (w + 1) * world.V]
        out.append((world.episodes.start_stagger[w][0], float(s[0] - s[1])))
    return out


def test_staggered_starts_vary_per_world_and_repeat_per_seed(tmp_path, closer) -> None:
    """16 worlds: both lanes lead somewhere, gaps within [5, 30] m or abreast (0), the
    recorded gap is the one driven; the same seed gives the same starts."""
    cfg = load_scenario(write_scenario(tmp_path, STAGE4, STAGGER))
    world = closer(WorldBatch(cfg, 16, agents=()))
    world.reset(3)
    first = _gaps(world)
    leads, gaps = set(), []
    for w, (lead, ds) in enumerate(first):
        gap = world.episodes.start_stagger[w][1]
        assert gap == 0.0 or 5.0 <= gap <= 30.0
        if gap > 0:
            leads.add(lead)
            assert ds == pytest.approx(gap if lead == 0 else -gap, abs=0.3)
        gaps.append(gap)
    assert leads == {0, 1}
    assert len(set(np.round(gaps, 3))) > 4
    world.reset(3)
    assert _gaps(world) == first
    world.reset_worlds([0, 1, 2])  # a new episode draws a new start
    assert _gaps(world)[:3] != first[:3]


def test_stagger_range_is_checked(tmp_path) -> None:
    """[high, low] and a gap past the limit are refused with the field named."""
    bad = write_scenario(tmp_path, STAGE4, "[start]\nstagger_m = [10.0, 5.0]\n")
    with pytest.raises(ConfigError, match="stagger_m"):
        load_scenario(bad)
    bad = write_scenario(tmp_path, STAGE4, "[start]\nstagger_m = [0.0, 500.0]\n", "b.toml")
    with pytest.raises(ConfigError, match="stagger_m"):
        load_scenario(bad)
