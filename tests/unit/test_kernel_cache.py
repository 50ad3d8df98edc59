"""numba's cache folder follows the state of the sources (`cosim.kernel_cache`): an edit
in any file gives a new folder, so a kernel never runs code inlined from an old version
of another file."""

from __future__ import annotations

import os

import numba

from cosim import kernel_cache


def test_any_edit_or_new_file_gives_a_new_key(tmp_path) -> None:
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "b.py").write_text("y = 2\n")
    first = kernel_cache.sources_key(tmp_path)
    assert kernel_cache.sources_key(tmp_path) == first
    (tmp_path / "sub" / "b.py").write_text("y = 3\n")
    os.utime(tmp_path / "sub" / "b.py", ns=(1, 1))
    second = kernel_cache.sources_key(tmp_path)
    (tmp_path / "c.py").write_text("")
    assert len({first, second, kernel_cache.sources_key(tmp_path)}) == 3


def test_the_package_caches_in_its_source_state_folder(monkeypatch, tmp_path) -> None:
    assert numba.config.CACHE_DIR.endswith(kernel_cache.sources_key())
    monkeypatch.setattr(numba.config, "CACHE_DIR", numba.config.CACHE_DIR)  # restored after
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert kernel_cache.configure() is None  # the user's choice stands
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    old = tmp_path / "coopdrive" / "numba" / "stale"
    old.mkdir(parents=True)
    os.utime(old, (0, 0))
    folder = kernel_cache.configure()
    assert folder == str(tmp_path / "coopdrive" / "numba" / kernel_cache.sources_key())
    assert folder == numba.config.CACHE_DIR and not old.exists()
