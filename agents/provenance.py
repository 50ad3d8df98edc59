"""What made a result: package and dependency versions, the commit, the scenario's hash.

Written into every results.json (``meta.provenance``), evaluation summary and model
manifest, so a number can be traced to the code and the inputs that produced it. The
commit is read only when coopdrive runs from a source checkout (None after pip install).
"""

from __future__ import annotations

import hashlib
import platform
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any

from cosim.catalog import is_source_checkout

PACKAGE_ROOT = Path(__file__).resolve().parents[1]
_DEPENDENCIES = (
    "libsumo", "eclipse-sumo", "numpy", "gymnasium", "pettingzoo", "stable-baselines3", "torch",
)  # fmt: skip


def package_version() -> str:
    """coopdrive's installed version ('unknown' when not installed)."""
    try:
        return metadata.version("coopdrive")
    except metadata.PackageNotFoundError:
        return "unknown"


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(
            ["git", *args], capture_output=True, text=True, timeout=10, cwd=PACKAGE_ROOT
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def git_commit(short: bool = False) -> str:
    """HEAD of the checkout this code runs from (``--short`` with `short`), or 'unknown':
    the commit that results, reports and model manifests name."""
    return (_git("rev-parse", "--short", "HEAD") if short else _git("rev-parse", "HEAD")) or (
        "unknown"
    )


def git_dirty() -> bool | None:
    """True if tracked files differ from HEAD, None if git cannot tell."""
    out = _git("status", "--porcelain", "--untracked-files=no")
    return None if out is None else bool(out)


def commit() -> str | None:
    """HEAD of the source checkout coopdrive runs from, or None (an installed package)."""
    if not is_source_checkout(PACKAGE_ROOT):
        return None
    return _git("rev-parse", "HEAD") or None


def commit_dirty() -> bool | None:
    """True if tracked files differ from HEAD; None outside a checkout."""
    if not is_source_checkout(PACKAGE_ROOT):
        return None
    return git_dirty()


def versions() -> dict[str, str | None]:
    """Python and the versions of the dependencies that shape results (not imported)."""
    out: dict[str, str | None] = {"python": platform.python_version()}
    for name in _DEPENDENCIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def scenario_chain(path: Path) -> list[Path]:
    """A scenario file and the files it `extends`, top file first."""
    import tomllib

    chain, seen = [], set()
    p = Path(path).resolve()
    while p.is_file() and p not in seen and len(chain) < 16:
        seen.add(p)
        chain.append(p)
        try:
            parent = tomllib.loads(p.read_text(encoding="utf-8")).get("extends")
        except (OSError, tomllib.TOMLDecodeError):
            break
        if not isinstance(parent, str):
            break
        p = (p.parent / parent).resolve()
    return chain


def file_hash(paths: list[Path]) -> str:
    """sha256 over the bytes of `paths` in order ('sha256:<hex>')."""
    h = hashlib.sha256()
    for p in paths:
        h.update(p.read_bytes())
        h.update(b"\0")
    return f"sha256:{h.hexdigest()}"


def scenario_hash(path: Path | None) -> str | None:
    """The hash of a scenario file together with the files it extends (None if no file)."""
    if path is None or not Path(path).is_file():
        return None
    return file_hash(scenario_chain(Path(path)))


def provenance(scenario_file: Path | None = None) -> dict[str, Any]:
    """The provenance block: version, commit, dependency versions, scenario hash."""
    return {
        "coopdrive": package_version(),
        "commit": commit(),
        "commit_dirty": commit_dirty(),
        "versions": versions(),
        "scenario_sha256": scenario_hash(scenario_file),
    }


def relative_path(path: Path | str, base: Path) -> str:
    """`path` relative to `base` (with ``..`` if needed); the path itself if on another
    root. Manifests and summaries name files this way, never by a machine's absolute path."""
    import os

    p, b = Path(path).resolve(), Path(base).resolve()
    try:
        return Path(os.path.relpath(p, b)).as_posix()
    except ValueError:
        return p.as_posix()
