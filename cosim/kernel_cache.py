"""Where numba caches the package's compiled kernels: one folder per state of the sources.

numba's cache notices an edit only in the file of the function it caches; a kernel that
inlines jitted code from another file (`cosim.world.step_kernels` chains kernels of a
dozen modules) would keep running the old code after that file changed. So the cache
folder is named by the size and modification time of every source file of the package:
any edit, checkout or upgrade compiles afresh into a new folder, and two checkouts never
share compiled code. `NUMBA_CACHE_DIR`, when set, is respected as it is.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import time
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
KEEP_UNUSED_S = 3 * 24 * 3600.0  # folders of other source states unused this long go


def sources_key(package_dir: Path = PACKAGE_DIR) -> str:
    """A short hash of the path, size and modification time of every `.py` file below."""
    h = hashlib.sha256(str(package_dir).encode())
    for path in sorted(package_dir.rglob("*.py")):
        st = path.stat()
        h.update(f"{path.relative_to(package_dir)}:{st.st_size}:{st.st_mtime_ns};".encode())
    return h.hexdigest()[:16]


def cache_root() -> Path:
    """The user's cache folder of coopdrive's kernels ($XDG_CACHE_HOME or ~/.cache)."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "coopdrive" / "numba"


def _prune(root: Path, keep: Path) -> None:
    """Remove the folders of other source states that no process used for a while."""
    now = time.time()
    for old in root.iterdir() if root.is_dir() else ():
        try:
            if old != keep and now - old.stat().st_mtime > KEEP_UNUSED_S:
                shutil.rmtree(old, ignore_errors=True)
        except OSError:
            pass


def configure() -> str | None:
    """Point numba's cache at this source state's folder; the folder, or None if the user
    chose one with NUMBA_CACHE_DIR (or no folder can be written)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    folder = cache_root() / sources_key()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        os.utime(folder)  # marks it used (pruning)
        _prune(folder.parent, folder)
    except OSError:
        return None  # numba's default (__pycache__) then
    from numba.core import config  # (not exported: a subprocess keys its own sources)

    config.CACHE_DIR = str(folder)  # type: ignore[attr-defined]  # (numba sets it at import)
    return str(folder)
