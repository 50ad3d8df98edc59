"""Shipped models as SB3 zips, ONNX and TorchScript exports, and the `policy` driver
reading every format (issue 14). Actions are compared with the numpy driver's."""

from __future__ import annotations

import zipfile

import numpy as np
import pytest

from agents.cli import main
from agents.drivers.policy import make_policy_driver
from agents.policy_formats import export, load_actor, load_weights
from agents.policy_io import PolicyFileError, load_policy, shipped_model_file, shipped_models

# float32 inference in another runtime (onnxruntime's / torch's sigmoid vs our tanh form of
# SiLU, another summation order in 3 x 256 layers): measured max |difference| 4e-6 (ONNX)
# to 1.2e-5 (torch) on actions in [-1, 1]; the bound is 5e-5
TOLERANCE = 5e-5


@pytest.fixture(scope="module")
def stage4():
    return load_policy(shipped_models()["stage4"])


@pytest.fixture(scope="module")
def observations(stage4):
    rng = np.random.default_rng(0)
    return rng.uniform(-1.0, 1.0, (200, stage4.obs_dim)).astype(np.float32)


def test_every_shipped_model_has_an_sb3_zip_that_ppo_loads(observations) -> None:
    from stable_baselines3 import PPO

    for name, npz in shipped_models().items():
        zip_path = shipped_model_file(name, "sb3")
        assert zip_path == npz.with_name("policy.zip") and zip_path.is_file()
        model = PPO.load(zip_path, device="cpu")
        action, _ = model.predict(observations, deterministic=True)
        ref = load_policy(npz).act(observations)
        assert np.abs(np.clip(action, -1, 1) - ref).max() < TOLERANCE, name


def test_sb3_zip_read_without_unpickling_equals_npz(stage4) -> None:
    w = load_weights(shipped_model_file("stage4", "sb3"))
    assert w.activation == stage4.activation == "silu"
    for (a, b), (c, d) in zip(w.pi + w.vf, stage4.pi + stage4.vf, strict=True):
        assert np.array_equal(a, c) and np.array_equal(b, d)
    assert np.array_equal(w.log_std, stage4.log_std)


@pytest.mark.parametrize("fmt,suffix", [("onnx", ".onnx"), ("torchscript", ".pt"),
                                        ("torch-export", ".pt2"), ("sb3", ".zip"),
                                        ("npz", ".npz")])  # fmt: skip
def test_export_gives_the_numpy_drivers_actions(fmt, suffix, stage4, observations, tmp_path):
    if fmt == "onnx":
        pytest.importorskip("onnxruntime")
    out = export(stage4, fmt, tmp_path / f"m{suffix}")
    actor = load_actor(out)
    assert actor.obs_dim == stage4.obs_dim
    diff = np.abs(actor.act(observations) - stage4.act(observations)).max()
    assert diff < TOLERANCE


def test_onnx_file_in_onnxruntime_directly(stage4, observations, tmp_path) -> None:
    ort = pytest.importorskip("onnxruntime")
    out = export(stage4, "onnx", tmp_path / "m.onnx")
    sess = ort.InferenceSession(str(out), providers=["CPUExecutionProvider"])
    (action,) = sess.run(["action"], {"obs": observations})
    assert action.shape == (200, 2)
    assert np.abs(action - stage4.act(observations)).max() < TOLERANCE


def test_export_command(tmp_path, capsys) -> None:
    pytest.importorskip("onnx")
    out = tmp_path / "stage1.onnx"
    assert main(["export", "stage1", "--format", "onnx", "--out", str(out)]) == 0
    assert out.is_file() and "wrote" in capsys.readouterr().out
    assert main(["export", "nosuch", "--format", "onnx", "--out", str(out)]) == 2
    assert "no shipped model 'nosuch'" in capsys.readouterr().err
    assert main(["export", "stage1", "--format", "pickle", "--out", str(out)]) == 2


def test_policy_driver_accepts_every_format(stage4, observations, tmp_path) -> None:
    pytest.importorskip("onnxruntime")
    ref = stage4.act(observations[:1])[0]
    for fmt, suffix in (("onnx", ".onnx"), ("torchscript", ".pt"), ("sb3", ".zip"),
                        ("torch-export", ".pt2")):  # fmt: skip
        path = export(stage4, fmt, tmp_path / f"p{suffix}")
        driver = make_policy_driver({"model_path": str(path)})
        assert driver.weights.obs_dim == stage4.obs_dim
        assert np.abs(driver.weights.act(observations[:1])[0] - ref).max() < TOLERANCE


def test_bad_files_are_refused_clearly(tmp_path) -> None:
    bad_zip = tmp_path / "x.zip"
    with zipfile.ZipFile(bad_zip, "w") as zf:
        zf.writestr("data", "{}")
    with pytest.raises(PolicyFileError, match=r"no policy\.pth"):
        load_actor(bad_zip)
    (tmp_path / "x.pkl").write_bytes(b"\x80\x04N.")
    with pytest.raises(PolicyFileError, match=r"unknown policy file type '\.pkl'"):
        load_actor(tmp_path / "x.pkl")
    (tmp_path / "x.onnx").write_bytes(b"not onnx")
    pytest.importorskip("onnxruntime")
    with pytest.raises(PolicyFileError, match="not a loadable ONNX model"):
        load_actor(tmp_path / "x.onnx")
