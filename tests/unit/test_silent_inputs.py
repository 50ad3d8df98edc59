"""`silent_inputs`: a stage may start with the first-layer weights of inputs earlier
stages never saw (the lane flag, the partner block) at 0, so that the first V2V messages
do not act as noise through random initial weights."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from agents.policy_io import PolicyWeights
from agents.training.model import input_rows, silence_inputs
from cosim.observation import ObservationLayout


def _mlp(rng: np.random.Generator, dims: list[int]) -> tuple:
    return tuple((rng.normal(size=(a, b)), rng.normal(size=b)) for a, b in itertools.pairwise(dims))


def _act(layers: tuple, x: np.ndarray) -> np.ndarray:
    for k, (w, b) in enumerate(layers):
        x = x @ w + b
        if k < len(layers) - 1:
            x = np.tanh(x)
    return x


def test_rows_of_the_paper_layout() -> None:
    layout = ObservationLayout(16, 1)  # 37 numbers
    assert input_rows(layout, ("lane_flag",)) == [17]
    assert input_rows(layout, ("partner",)) == list(range(18, 37))
    assert input_rows(ObservationLayout(16, 2), ("partner",)) == list(range(18, 56))
    assert input_rows(layout, ()) == []


def test_silenced_policy_ignores_the_partner_and_keeps_the_rest() -> None:
    rng = np.random.default_rng(0)
    w = PolicyWeights(_mlp(rng, [37, 8, 2]), _mlp(rng, [37, 8, 1]), np.zeros(2), "tanh")
    rows = input_rows(ObservationLayout(16, 1), ("partner",))
    quiet = silence_inputs(w, rows)
    assert np.all(quiet.pi[0][0][rows] == 0) and np.all(quiet.vf[0][0][rows] == 0)
    assert np.array_equal(quiet.pi[0][0][:18], w.pi[0][0][:18]) and quiet.pi[1] is w.pi[1]
    assert np.any(w.pi[0][0][rows] != 0)  # the input was not changed in place
    obs = rng.uniform(size=(5, 37))
    alone = obs.copy()
    alone[:, 18:] = 0.0
    assert np.allclose(_act(quiet.pi, obs), _act(w.pi, alone))  # as if no message arrived
    assert np.allclose(_act(quiet.vf, obs), _act(w.vf, alone))
    assert silence_inputs(w, []) is w


def test_unknown_block_is_refused_by_the_curriculum(tmp_path) -> None:
    from conftest import REPO

    from agents.training.config import load_curriculum
    from cosim.errors import ConfigError

    text = (REPO / "scenarios" / "curriculum_pure_ppo_shaped.toml").read_text()
    assert 'silent_inputs = ["partner"]' in text  # stage 3's own setting, made a bad one
    text = text.replace('silent_inputs = ["partner"]', 'silent_inputs = ["rays"]', 1)
    text = text.replace('scenario = "', f'scenario = "{REPO}/scenarios/')
    (tmp_path / "c.toml").write_text(text)
    with pytest.raises(ConfigError, match="silent_inputs"):
        load_curriculum(tmp_path / "c.toml")
