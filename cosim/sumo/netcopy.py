"""B disjoint copies of one SUMO network in a single `.net.xml`, for batched worlds.

Copy k has every node, edge, connection and traffic-light id prefixed with ``w{k}_`` and
is shifted along x by ``k * spacing_m``: a world's local (x, y) + ``offsets[k]`` = SUMO's
(x, y). Built through netconvert's plain-XML round trip and cached by content hash.
"""

from __future__ import annotations

import gzip
import hashlib
import math
import os
import shutil
import subprocess
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cosim.errors import NetworkError
from cosim.sumo.types import sumo_binary, validate_network

FORMAT_VERSION = 2  # bump when the copy algorithm changes: invalidates cached copies
DEFAULT_GAP_M = 100.0  # [m] free space between neighbouring copies by default
MIN_GAP_M = 20.0  # [m] least gap accepted (convBoundary ignores lane widths)
PLAIN_PRECISION = 6  # decimals of the plain-XML dump: never fewer than the net has
# netconvert's plain-XML file kinds and the config key that loads each (node-files, ...)
_PLAIN_FILES = {"nod": "node", "edg": "edge", "con": "connection", "tll": "tllogic", "typ": "type"}
_PLAIN_KINDS = tuple(_PLAIN_FILES)
_CFG_KEYS = {kind: f"{name}-files" for kind, name in _PLAIN_FILES.items()}


@dataclass(frozen=True)
class ReplicatedNet:
    """A network holding `copies` disjoint copies of `source`; copy k = world k."""

    net_file: Path
    offsets: NDArray[np.float64]  # (copies, 2) [m]: world-local (x, y) + offsets[k] = SUMO
    source: Path
    copies: int
    spacing_m: float  # [m] x distance between neighbouring copies
    cached: bool  # True when this call found the file in the cache

    def _check_k(self, k: int) -> int:
        if isinstance(k, bool) or not isinstance(k, int | np.integer) or not 0 <= k < self.copies:
            raise ValueError(f"copy index must be an int in [0, {self.copies}), got {k!r}")
        return int(k)

    def prefix(self, k: int) -> str:
        """The id prefix of copy k ("w{k}_")."""
        return f"w{self._check_k(k)}_"

    def edge_id(self, k: int, edge: str) -> str:
        """Copy k's id of the original edge (or lane) `edge`; internal ':x' ids keep the ':'."""
        if edge.startswith(":"):
            return ":" + self.prefix(k) + edge[1:]
        return self.prefix(k) + edge


def default_cache_dir() -> Path:
    """`$COOPDRIVE_CACHE/nets` if COOPDRIVE_CACHE is set, else `~/.cache/coopdrive/nets`."""
    root = os.environ.get("COOPDRIVE_CACHE")
    base = Path(root) if root else Path.home() / ".cache" / "coopdrive"
    return base / "nets"


def _net_header(net_file: Path) -> tuple[tuple[float, float, float, float], int]:
    """The net's convBoundary [m] and the decimals netconvert wrote it with (its
    --precision: the copies are written with the same, so a copy's geometry matches)."""
    boundary = None
    opener: Any = gzip.open if net_file.suffix == ".gz" else open
    with opener(net_file, "rb") as fh:
        for _event, elem in ET.iterparse(fh, events=("start",)):
            if elem.tag == "location":
                vals = [float(v) for v in elem.attrib["convBoundary"].split(",")]
                boundary = (vals[0], vals[1], vals[2], vals[3])
            elif elem.tag == "lane" and "shape" in elem.attrib and boundary is not None:
                numbers = elem.attrib["shape"].replace(",", " ").split()
                decimals = max(len(v.partition(".")[2]) for v in numbers)
                return boundary, max(decimals, 2)
    raise NetworkError(f"{net_file}: no <location convBoundary=...> or no lane shape")


def replicate_network(
    net_file: str | os.PathLike[str],
    copies: int,
    *,
    spacing_m: float | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
) -> ReplicatedNet:
    """Build (or fetch from the cache) a net with `copies` copies of `net_file` side by side.

    `spacing_m` [m] defaults to the net's x extent + 100 m (rounded up to a metre); it must
    exceed the extent by at least 20 m. The cache is keyed by (net content, copies, spacing).
    """
    src = Path(net_file).resolve()
    validate_network(src)
    if isinstance(copies, bool) or not isinstance(copies, int | np.integer) or copies < 1:
        raise ValueError(f"copies must be an int >= 1, got {copies!r}")
    copies = int(copies)
    (xmin, _ymin, xmax, _ymax), precision = _net_header(src)
    width = xmax - xmin
    if spacing_m is None:
        spacing = float(math.ceil(width + DEFAULT_GAP_M))
    else:
        spacing = float(spacing_m)
        if not math.isfinite(spacing) or spacing < width + MIN_GAP_M:
            raise ValueError(
                f"spacing_m={spacing_m!r} would make copies of {src} (x extent {width:.1f} m) "
                f"overlap: use at least {width + MIN_GAP_M:.1f} m"
            )
    offsets = np.zeros((copies, 2), dtype=np.float64)
    offsets[:, 0] = spacing * np.arange(copies)
    offsets.setflags(write=False)

    digest = hashlib.sha256(src.read_bytes())
    digest.update(f"|copies={copies}|spacing={spacing:.4f}|v{FORMAT_VERSION}".encode())
    stem = src.name.removesuffix(".gz").removesuffix(".xml").removesuffix(".net")
    folder = (Path(cache_dir) if cache_dir is not None else default_cache_dir()).resolve()
    out = folder / f"{stem}.x{copies}.{digest.hexdigest()[:16]}.net.xml"
    cached = out.is_file()
    if not cached:
        folder.mkdir(parents=True, exist_ok=True)
        _build(src, offsets, out, precision)
    return ReplicatedNet(
        net_file=out, offsets=offsets, source=src, copies=copies, spacing_m=spacing, cached=cached
    )


def _netconvert(args: list[str], what: str) -> None:
    cmd = [str(sumo_binary("netconvert")), *args]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=False)
    except (OSError, subprocess.SubprocessError) as exc:
        raise NetworkError(f"netconvert failed while {what}: {exc}") from exc
    if proc.returncode != 0:
        msg = " ".join((proc.stderr or proc.stdout).split())
        raise NetworkError(f"netconvert failed while {what} (rc {proc.returncode}): {msg}")


def _build(src: Path, offsets: NDArray[np.float64], out: Path, precision: int) -> None:
    """Plain-XML round trip: dump src, write k rewritten copies, netconvert them into `out`."""
    work = Path(tempfile.mkdtemp(prefix=".netcopy_", dir=out.parent))
    try:
        plain = work / "plain"
        _netconvert(
            ["-s", str(src), "--plain-output-prefix", str(plain),
             "--offset.disable-normalization", "true", "--precision", str(PLAIN_PRECISION)],
            f"reading {src}",
        )  # fmt: skip
        merged: dict[str, Path] = {}
        for kind in _PLAIN_KINDS:
            path = Path(f"{plain}.{kind}.xml")
            if not path.is_file():
                continue
            tree = ET.parse(path)
            root = tree.getroot()
            if kind != "typ":
                originals = list(root)
                for child in originals:
                    root.remove(child)
                for k, (dx, dy) in enumerate(offsets):
                    for child in originals:
                        if k > 0 and child.tag == "location":
                            continue
                        root.append(_copy_element(child, kind, f"w{k}_", dx, dy, path))
            merged[kind] = work / f"merged.{kind}.xml"
            tree.write(merged[kind], encoding="UTF-8", xml_declaration=True)
        cfg = ET.parse(f"{plain}.netccfg")
        inputs = cfg.getroot().find("input")
        if inputs is None:
            raise NetworkError(f"netconvert wrote no <input> in {plain}.netccfg")
        for elem in list(inputs):
            inputs.remove(elem)
        for kind, path in merged.items():
            ET.SubElement(inputs, _CFG_KEYS[kind], value=str(path))
        cfg.write(work / "merged.netccfg", encoding="UTF-8", xml_declaration=True)
        tmp_out = work / "out.net.xml"
        _netconvert(
            ["-c", str(work / "merged.netccfg"), "-o", str(tmp_out),
             "--offset.disable-normalization", "true", "--precision", str(precision)],
            f"building {out.name}",
        )  # fmt: skip
        validate_network(tmp_out)
        os.replace(tmp_out, out)  # atomic: readers see the old state or the whole file
    finally:
        shutil.rmtree(work, ignore_errors=True)


# --------------------------------------------------------------------- id / coordinate rewriting
def _shift_shape(shape: str, dx: float, dy: float) -> str:
    points = []
    for point in shape.split():
        vals = [float(v) for v in point.split(",")]
        vals[0] += dx
        vals[1] += dy
        points.append(",".join(f"{v:.{PLAIN_PRECISION}f}" for v in vals))
    return " ".join(points)


def _rules(prefix: str, dx: float, dy: float) -> dict[str, Callable[[str], str]]:
    def one(v: str) -> str:
        return prefix + v

    def many(v: str) -> str:
        return " ".join(prefix + x for x in v.split())

    def arrow(v: str) -> str:  # prohibitions: "from->to"
        return "->".join(prefix + x for x in v.split("->"))

    return {
        "id": one, "from": one, "to": one, "node": one, "tl": one, "bidi": one, "lane": one,
        "nodes": many, "edges": many, "controlledInner": many,
        "prohibitor": arrow, "prohibited": arrow,
        "shape": lambda v: _shift_shape(v, dx, dy),
        "x": lambda v: f"{float(v) + dx:.{PLAIN_PRECISION}f}",
        "y": lambda v: f"{float(v) + dy:.{PLAIN_PRECISION}f}",
    }  # fmt: skip


# attributes that hold ids or coordinates, per (plain file kind, element tag); every other
# attribute is copied verbatim, and an element not listed here stops the copy.
_REWRITE: dict[tuple[str, str], tuple[str, ...]] = {
    ("nod", "location"): (),
    ("nod", "node"): ("id", "x", "y", "shape", "tl", "controlledInner"),
    ("nod", "join"): ("nodes",),
    ("edg", "edge"): ("id", "from", "to", "shape", "bidi"),
    ("edg", "lane"): ("shape",),
    ("edg", "neigh"): ("lane",),
    ("edg", "stopOffset"): (),
    ("edg", "roundabout"): ("nodes", "edges"),
    ("con", "connection"): ("from", "to", "shape", "tl"),
    ("con", "prohibition"): ("prohibitor", "prohibited"),
    ("con", "crossing"): ("node", "edges", "shape", "tl"),
    ("con", "walkingArea"): ("node", "edges", "shape"),
    ("con", "delete"): ("from", "to"),
    ("tll", "tlLogic"): ("id",),
    ("tll", "phase"): (),
    ("tll", "condition"): (),
    ("tll", "assignment"): (),
    ("tll", "function"): (),
    ("tll", "connection"): ("from", "to", "tl"),
}


def _copy_element(elem: ET.Element, kind: str, prefix: str, dx: float, dy: float,
                  path: Path) -> ET.Element:  # fmt: skip
    """A deep copy of `elem` with its ids prefixed and its coordinates shifted."""
    rules = _rules(prefix, dx, dy)

    def rec(e: ET.Element) -> ET.Element:
        if e.tag == "param":
            return _plain_copy(e)
        attrs = _REWRITE.get((kind, e.tag))
        if attrs is None:
            raise NetworkError(
                f"netcopy cannot copy <{e.tag}> found in {path.name} (netconvert plain output); "
                "extend cosim.sumo.netcopy._REWRITE"
            )
        new = ET.Element(e.tag)
        for key, value in e.attrib.items():
            new.set(key, rules[key](value) if key in attrs else value)
        new.text, new.tail = e.text, e.tail
        new.extend(rec(child) for child in e)
        return new

    return rec(elem)


def _plain_copy(e: ET.Element) -> ET.Element:
    new = ET.Element(e.tag, dict(e.attrib))
    new.text, new.tail = e.text, e.tail
    new.extend(_plain_copy(c) for c in e)
    return new
