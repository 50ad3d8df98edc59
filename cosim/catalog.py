"""Bundled scenario, matrix, curriculum and network files, found by name.

The files ship inside the installed package (the top-level ``scenarios`` and ``sumo_net``
packages), so ``coopdrive run stage4_bidirectional`` works after ``pip install`` from any
folder. A reference is tried in order: an existing path as given; a bundled name
(``stage4_bidirectional``, ``beyond/four_avs_two_pairs``, with or without ``.toml``);
a path written from the checkout's root (``scenarios/stage1_blue_solo.toml``) looked up
in the installed copy.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

SCENARIO_DIRS = ("", "beyond", "training", "validation")  # where `run`/`check`/envs look
MATRIX_DIRS = ("matrices",)
CURRICULUM_DIRS = ("", "beyond")


def _package_dir(package: str) -> Path | None:
    spec = importlib.util.find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(next(iter(spec.submodule_search_locations)))


def scenarios_dir() -> Path | None:
    """The folder of the bundled scenario files (None if the package is missing)."""
    return _package_dir("scenarios")


def networks_dir() -> Path | None:
    """The folder of the bundled SUMO networks (``sumo_net``)."""
    return _package_dir("sumo_net")


def resolve_file(ref: str | Path, subdirs: tuple[str, ...] = SCENARIO_DIRS) -> Path:
    """The file a user means by `ref`: the path itself if it exists, else a bundled file.

    Returns `ref` unchanged when nothing matches, so the caller's "file not found"
    names what the user typed.
    """
    path = Path(ref).expanduser()
    if path.exists():
        return path
    root = scenarios_dir()
    if root is None:
        return path
    text = str(ref).replace("\\", "/")
    if text.startswith("scenarios/"):
        candidate = root / text.removeprefix("scenarios/")
        if candidate.is_file():
            return candidate
    name = text if text.endswith(".toml") else f"{text}.toml"
    for sub in subdirs:
        candidate = (root / sub / name) if sub else (root / name)
        if candidate.is_file():
            return candidate
    return path


def resolve_network(ref: str) -> Path | None:
    """A bundled network by name (``urban_track`` or ``urban_track.net.xml``), or None."""
    root = networks_dir()
    if root is None or "/" in ref or "\\" in ref:
        return None
    name = ref if ref.endswith(".net.xml") else f"{ref}.net.xml"
    candidate = root / name
    return candidate if candidate.is_file() else None


def bundled(subdirs: tuple[str, ...] = SCENARIO_DIRS) -> dict[str, Path]:
    """Bundled files by the name that finds them (``beyond/x`` for a sub-folder file)."""
    root = scenarios_dir()
    if root is None:
        return {}
    out: dict[str, Path] = {}
    for sub in subdirs:
        folder = root / sub if sub else root
        for p in sorted(folder.glob("*.toml")):
            out[f"{sub}/{p.stem}" if sub else p.stem] = p
    return out


def is_source_checkout(path: Path) -> bool:
    """True if `path` lies in a source checkout (a folder above holds pyproject.toml and
    .git), not in an installed package."""
    for parent in [path, *path.parents]:
        if (parent / "pyproject.toml").is_file() and (parent / ".git").exists():
            return "site-packages" not in parent.parts
    return False
