"""The SUMO bridge's data types, constants and helpers that need no libsumo.

`validate_network` and `sumo_binary` are re-exported by `cosim.sumo.bridge`.
"""

from __future__ import annotations

import contextlib
import gzip
import math
import os
import shutil
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from cosim.errors import NetworkError, SimulationError
from cosim.scenario.traffic_tables import CAR_FOLLOW_MODELS

#: vehicle-type parameters `SumoBridge.add_vehicle_type(params=...)` accepts, mapped to the
#: `vehicletype` setter that applies them (units as in SUMO: m, s, m/s, m/s^2).
VTYPE_PARAM_SETTERS: Mapping[str, str] = {
    "accel": "setAccel",  # [m/s^2]
    "decel": "setDecel",  # [m/s^2]
    "emergencyDecel": "setEmergencyDecel",  # [m/s^2]
    "apparentDecel": "setApparentDecel",  # [m/s^2]
    "tau": "setTau",  # [s] desired time headway
    "sigma": "setImperfection",  # [-] Krauss driver imperfection, 0..1
    "minGap": "setMinGap",  # [m] standstill gap to the leader
    "speedFactor": "setSpeedFactor",  # [-] multiplier on the lane speed limit
    "speedDev": "setSpeedDeviation",  # [-] spread of the per-vehicle speed factor
    "actionStepLength": "setActionStepLength",  # [s]
    "maxSpeedLat": "setMaxSpeedLat",  # [m/s]
    "minGapLat": "setMinGapLat",  # [m]
    "impatience": "setImpatience",  # [-]
    "height": "setHeight",  # [m]
    "mass": "setMass",  # [kg]
}

#: prefix of the template vType ids (``__cf_IDM`` ...).
CF_TEMPLATE_PREFIX = "__cf_"


def cf_template_xml() -> str:
    """The additional-file text that defines one template vType per car-following model."""
    rows = "\n".join(
        f'    <vType id="{CF_TEMPLATE_PREFIX}{m}" carFollowModel="{m}"/>' for m in CAR_FOLLOW_MODELS
    )
    return f"<additional>\n{rows}\n</additional>\n"


@dataclass(frozen=True)
class SumoVehicles:
    """A snapshot of SUMO's vehicles: centre poses in our convention (x, y [m], yaw [rad]).

    Every array has shape (N,), float64, in the order of `ids`.
    """

    ids: tuple[str, ...]
    x: NDArray[np.float64]  # [m] body centre
    y: NDArray[np.float64]  # [m] body centre
    yaw: NDArray[np.float64]  # [rad] CCW from east, (-pi, pi]
    speed_mps: NDArray[np.float64]  # [m/s]
    length_m: NDArray[np.float64]  # [m]
    width_m: NDArray[np.float64]  # [m]
    type_ids: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.ids)


@dataclass(frozen=True)
class VehicleTypeSpec:
    """What `add_vehicle_type` was asked for, kept so the type is re-created after a reset."""

    type_id: str
    length_m: float
    width_m: float
    max_speed_mps: float
    vclass: str = "passenger"
    color: tuple[int, int, int, int] = (255, 255, 0, 255)
    car_follow_model: str | None = None
    params: tuple[tuple[str, float], ...] = field(default=())

    @classmethod
    def build(
        cls,
        type_id: str,
        *,
        length_m: float,
        width_m: float,
        max_speed_mps: float,
        vclass: str,
        color: tuple[int, ...],
        car_follow_model: str | None,
        params: Mapping[str, float] | None,
    ) -> VehicleTypeSpec:
        """Check every argument (ValueError naming the bad one) and freeze them."""
        if not isinstance(type_id, str) or not type_id:
            raise ValueError(f"type_id must be a non-empty string, got {type_id!r}")
        dims = {"length_m": length_m, "width_m": width_m, "max_speed_mps": max_speed_mps}
        for name, value in dims.items():
            if not _positive_finite(value):
                raise ValueError(f"vehicle type {type_id!r}: {name} must be > 0, got {value!r}")
        rgba = tuple(int(c) for c in color)
        if len(rgba) == 3:
            rgba = (*rgba, 255)
        if len(rgba) != 4 or any(not 0 <= c <= 255 for c in rgba):
            raise ValueError(
                f"vehicle type {type_id!r}: color must be 3 or 4 ints in 0..255, got {color!r}"
            )
        if car_follow_model is not None and car_follow_model not in CAR_FOLLOW_MODELS:
            raise ValueError(
                f"vehicle type {type_id!r}: unknown car_follow_model {car_follow_model!r}; "
                f"known: {', '.join(CAR_FOLLOW_MODELS)}"
            )
        items: list[tuple[str, float]] = []
        for key, value in sorted((params or {}).items()):
            if key not in VTYPE_PARAM_SETTERS:
                raise ValueError(
                    f"vehicle type {type_id!r}: unknown parameter {key!r}; "
                    f"known: {', '.join(VTYPE_PARAM_SETTERS)}"
                )
            fval = float(value)
            if not math.isfinite(fval):
                raise ValueError(f"vehicle type {type_id!r}: {key} must be finite, got {value!r}")
            items.append((key, fval))
        return cls(
            type_id=type_id,
            length_m=float(length_m),
            width_m=float(width_m),
            max_speed_mps=float(max_speed_mps),
            vclass=str(vclass),
            color=rgba,  # type: ignore[arg-type]
            car_follow_model=car_follow_model,
            params=tuple(items),
        )


@dataclass(frozen=True)
class ControlledRecord:
    """A vehicle we drive with moveToXY: what is needed to re-add it if SUMO dropped it."""

    route_id: str
    type_id: str
    length_m: float


def _positive_finite(value: object) -> bool:
    try:
        f = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return False
    return math.isfinite(f) and f > 0.0


MAX_NET_BYTES = 256 << 20  # a network file (as stored) of at most 256 MiB
MAX_NET_HEAD_BYTES = 64 << 20  # its first <edge> within the first 64 MiB (unpacked)


class _HeadReader:
    """A binary file that refuses to read past `limit` bytes (a gzip bomb or a file
    of whitespace cannot keep the check busy)."""

    def __init__(self, fh: Any, limit: int, path: Path):
        self.fh, self.left, self.path = fh, limit, path

    def read(self, n: int = -1) -> bytes:
        if self.left <= 0:
            raise NetworkError(
                f"{self.path}: no <edge> in its first {MAX_NET_HEAD_BYTES >> 20} MiB: "
                "not a SUMO network"
            )
        data = self.fh.read(min(n, self.left) if n >= 0 else self.left)
        self.left -= len(data)
        return data


def validate_network(path: str | os.PathLike[str]) -> None:
    """Raise NetworkError unless `path` looks loadable by SUMO (cheap: reads the head only).

    Checks: the file exists, is XML, its root is <net> with a `version` attribute (a net
    without one segfaults SUMO) and it holds at least one <edge>.
    """
    p = Path(path)
    if not p.is_file():
        what = "is a directory" if p.is_dir() else "is not a regular file"
        raise NetworkError(f"SUMO network file not found: {p}" if not p.exists() else f"{p} {what}")
    if p.stat().st_size > MAX_NET_BYTES:
        raise NetworkError(f"{p}: larger than {MAX_NET_BYTES >> 20} MiB, not a network to race")
    opener: Any = gzip.open if p.suffix == ".gz" else open
    root_seen = False
    try:
        with opener(p, "rb") as raw:
            fh = _HeadReader(raw, MAX_NET_HEAD_BYTES, p)
            for _event, elem in ET.iterparse(fh, events=("start",)):
                tag = elem.tag.rsplit("}", 1)[-1]
                if not root_seen:
                    root_seen = True
                    if tag != "net":
                        raise NetworkError(f"{p}: root element is <{tag}>, not <net>")
                    if "version" not in elem.attrib:
                        raise NetworkError(
                            f"{p}: <net> has no 'version' attribute (SUMO would crash on it); "
                            "rebuild the network with netconvert"
                        )
                elif tag == "edge":
                    return
    except ET.ParseError as exc:
        raise NetworkError(f"{p}: not a well-formed XML file ({exc})") from exc
    except (OSError, EOFError) as exc:
        raise NetworkError(f"{p}: cannot read the network file ({exc})") from exc
    if not root_seen:
        raise NetworkError(f"{p}: empty file, not a SUMO network")
    raise NetworkError(f"{p}: the network has no <edge> elements")


def sumo_binary(name: str = "sumo") -> Path:
    """Path of a SUMO executable: eclipse-sumo's `SUMO_HOME/bin/<name>`, else from PATH."""
    try:
        import sumo  # eclipse-sumo wheel

        candidate = Path(sumo.SUMO_HOME) / "bin" / name
        if candidate.is_file():
            return candidate
    except ImportError:
        pass
    found = shutil.which(name)
    if found is None:
        raise SimulationError(f"cannot find the SUMO executable {name!r} (install eclipse-sumo)")
    return Path(found)


@contextlib.contextmanager
def captured_fd2() -> Iterator[list[str]]:
    """Send file descriptor 2 (where SUMO's C++ code prints its errors) into a buffer."""
    out: list[str] = []
    with contextlib.suppress(Exception):
        sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.append(tmp.read().decode("utf-8", errors="replace"))


def check_seed(seed: object) -> int:
    """The seed as an int in [0, 2**31) (SUMO's --seed); ValueError otherwise."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise ValueError(f"seed must be an int, got {seed!r}")
    value = int(seed)
    if not 0 <= value < 2**31:
        raise ValueError(f"seed must be in [0, 2**31), got {value}")
    return value
