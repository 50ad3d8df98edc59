"""The paper's 37-number observation (K = 1) is pinned to the output of the code before
multi-agent training (commit 6fd3484): the scripted stage-4 pair, two worlds, 120 steps,
ideal channel and a lossy, late one. Regenerate only for an intended change of the
observation: ``python tests/unit/test_observation_golden.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from conftest import DATA, STAGE4, write_scenario

from cosim.scenario.loader import load_scenario
from cosim.world.batch import WorldBatch

GOLDEN = DATA / "golden" / "stage4_obs_k1.npz"
STEPS = 120
CASES = {"ideal": "", "lossy": "[v2v]\nloss_prob = 0.3\nlatency_steps = 2\n"}


def rollout(folder: Path, body: str) -> np.ndarray:
    """Observations (STEPS + 1, B = 2, V = 2, 37) of the scripted stage-4 pair, seed 3."""
    cfg = load_scenario(write_scenario(folder, STAGE4, body))
    world = WorldBatch(cfg, 2, agents=())
    try:
        out = [world.reset(3).copy()]
        for _ in range(STEPS):
            out.append(world.step().observation.copy())
    finally:
        world.close()
    return np.stack(out)


def test_k1_observation_matches_the_pinned_output(tmp_path) -> None:
    golden = np.load(GOLDEN, allow_pickle=False)
    for name, body in CASES.items():
        obs = rollout(tmp_path, body)
        assert obs.shape == (STEPS + 1, 2, 2, 37)
        np.testing.assert_array_equal(obs, golden[name], err_msg=name)


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        arrays = {name: rollout(Path(tmp), body) for name, body in CASES.items()}
    GOLDEN.parent.mkdir(exist_ok=True)
    np.savez_compressed(GOLDEN, **arrays)
    print(f"wrote {GOLDEN}: {', '.join(f'{k} {v.shape}' for k, v in arrays.items())}")
