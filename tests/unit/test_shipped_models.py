"""The shipped stage models: loadable without executing code, the paper's network, and a
manifest that says how each was made; bad policy files give clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from agents.policy_io import PolicyFileError, load_policy, read_manifest, shipped_models

STAGES = ("stage1", "stage2", "stage3", "stage4")


def test_the_four_stage_models_are_shipped_with_manifests() -> None:
    models = shipped_models()
    assert set(STAGES) <= set(models)
    for name in STAGES:
        w = load_policy(models[name])
        # the paper's network: 37 -> 256 -> 256 -> 256 -> 2
        assert [layer[0].shape for layer in w.pi] == [(37, 256), (256, 256), (256, 256), (256, 2)]
        assert w.obs_dim == 37 and w.activation == "silu"
        m = read_manifest(models[name])
        assert m["complete"] is True and m["name"] == name
        for key in ("scenario", "seed", "steps", "wall_time_s", "commit", "evaluation", "trainee"):
            assert key in m, f"{name} manifest lacks {key}"
        assert m["steps"]["total"] == m["steps"]["imitation"] + m["steps"]["ppo"] > 0
        assert m["steps"]["ppo"] > 0 and m["wall_time_s"] > 0
        acts = w.act(np.zeros((3, 37), np.float32))
        assert acts.shape == (3, 2) and np.all(np.abs(acts) <= 1.0)


def test_corrupt_and_pickled_policy_files_are_refused(tmp_path) -> None:
    junk = tmp_path / "junk.npz"
    junk.write_bytes(np.random.default_rng(0).bytes(4096))
    with pytest.raises(PolicyFileError, match="not a readable policy file"):
        load_policy(junk)
    pickled = tmp_path / "pickled.npz"
    np.savez(pickled, pi_w0=np.array([object()], dtype=object))  # needs pickle to load
    with pytest.raises(PolicyFileError):
        load_policy(pickled)
    with pytest.raises(PolicyFileError, match="not found"):
        load_policy(tmp_path / "missing.npz")


def test_numpy_policy_matches_the_torch_actor_without_overflow() -> None:
    """The .npz policy computes SB3's deterministic action, also for huge inputs (SiLU)."""
    import warnings

    import torch

    from agents.policy_io import PolicyWeights

    torch.manual_seed(0)
    hidden = [torch.nn.Linear(37, 64), torch.nn.Linear(64, 64), torch.nn.Linear(64, 2)]
    for m in hidden:
        torch.nn.init.normal_(m.weight, std=3.0)  # large pre-activations: exp(-x) overflows
    net = torch.nn.Sequential(hidden[0], torch.nn.SiLU(), hidden[1], torch.nn.SiLU(), hidden[2])
    w = PolicyWeights(
        tuple(
            (m.weight.detach().numpy().T.copy(), m.bias.detach().numpy().copy()) for m in hidden
        ),
        (),
        np.zeros(2, np.float32),
        "silu",
    )
    obs = np.random.default_rng(1).normal(0.0, 30.0, (50, 37)).astype(np.float32)
    with torch.no_grad():
        want = np.clip(net(torch.from_numpy(obs)).numpy(), -1.0, 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow RuntimeWarning fails the test
        got = w.act(obs)
    np.testing.assert_allclose(got, want, atol=1e-4)
