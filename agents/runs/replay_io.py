"""Race recordings on disk (``replays/race_NNNN.npz``), enough to redraw a race anywhere.

A recording holds the track's lines (so no SUMO network is needed to draw it), every
controlled vehicle's poses at every step, SUMO's own cars, the obstacles, and the rays
when they were recorded. Plain arrays, read with ``allow_pickle=False``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agents.runs.races import RaceResult
from agents.runs.results_io import atomic_savez
from cosim.scene.track import Track

MAX_REPLAY_BYTES = 1 << 30  # a 10-minute race with rays is a few tens of MiB


@dataclass(frozen=True)
class Replay:
    """One recorded race."""

    scenario: str
    race: int
    names: tuple[str, ...]
    kinds: tuple[str, ...]
    colours: tuple[str, ...]
    dt_s: float
    poses: np.ndarray  # (V, T, 6): time, x, y, yaw, speed, status
    sumo_cars: np.ndarray  # (K, 7): step, x, y, yaw, length, width, speed
    obstacles: np.ndarray  # (M, 5)
    rays: np.ndarray | None  # (T, V, R) [m]
    ray_angles_rad: np.ndarray  # (R,)
    vehicle_size_m: tuple[float, float]  # length, width
    right_border: np.ndarray
    left_border: np.ndarray
    divider: np.ndarray
    start_line: np.ndarray  # (4,)
    finish_line: np.ndarray  # (4,)
    winner: str | None
    lap_times_s: dict[str, float | None]

    @property
    def n_steps(self) -> int:
        """Recorded frames (steps + the start)."""
        return int(self.poses.shape[1])


def save_replay(
    path: Path,
    result: RaceResult,
    *,
    scenario: str,
    track: Track,
    kinds: list[str],
    colours: list[str],
    dt_s: float,
    ray_angles_rad: np.ndarray,
    vehicle_size_m: tuple[float, float],
) -> Path:
    """Write one race's recording (atomically)."""
    names = list(result.trajectories)
    meta = {
        "scenario": scenario,
        "race": result.race,
        "names": names,
        "kinds": kinds,
        "colours": colours,
        "dt_s": dt_s,
        "vehicle_size_m": list(vehicle_size_m),
        "winner": result.winner,
        "lap_times_s": {r.vehicle: r.lap_time_s for r in result.records},
    }
    arrays = {
        "meta": np.array(json.dumps(meta)),
        "poses": np.stack([result.trajectories[n] for n in names]).astype(np.float32),
        "sumo_cars": result.sumo_cars.astype(np.float32),
        "obstacles": result.obstacles.astype(np.float32),
        "ray_angles_rad": np.asarray(ray_angles_rad, dtype=np.float32),
        "right_border": track.right_border.astype(np.float32),
        "left_border": track.left_border.astype(np.float32),
        "divider": track.reference.astype(np.float32),
        "start_line": track.line_across(track.start_s_m).astype(np.float32),
        "finish_line": track.line_across(track.finish_s_m).astype(np.float32),
    }
    if result.rays is not None:
        arrays["rays"] = result.rays.astype(np.float32)
    return atomic_savez(path, arrays)


def load_replay(path: Path) -> Replay:
    """Read a recording; ValueError with a clear message if it is not one."""
    from agents.policy_io import safe_reason, unpacked_bytes

    if not path.is_file():
        raise ValueError(f"replay file not found: {path}")
    if unpacked_bytes(path) > MAX_REPLAY_BYTES:
        raise ValueError(f"{path}: unpacks to more than {MAX_REPLAY_BYTES >> 20} MiB")
    try:
        with np.load(path, allow_pickle=False) as d:
            meta = json.loads(str(d["meta"]))
            return Replay(
                scenario=meta["scenario"],
                race=int(meta["race"]),
                names=tuple(meta["names"]),
                kinds=tuple(meta["kinds"]),
                colours=tuple(meta["colours"]),
                dt_s=float(meta["dt_s"]),
                poses=d["poses"].astype(np.float64),
                sumo_cars=d["sumo_cars"].astype(np.float64),
                obstacles=d["obstacles"].astype(np.float64),
                rays=d["rays"].astype(np.float64) if "rays" in d.files else None,
                ray_angles_rad=d["ray_angles_rad"].astype(np.float64),
                vehicle_size_m=tuple(meta["vehicle_size_m"]),
                right_border=d["right_border"].astype(np.float64),
                left_border=d["left_border"].astype(np.float64),
                divider=d["divider"].astype(np.float64),
                start_line=d["start_line"].astype(np.float64),
                finish_line=d["finish_line"].astype(np.float64),
                winner=meta["winner"],
                lap_times_s=meta["lap_times_s"],
            )
    except (KeyError, ValueError, OSError, json.JSONDecodeError) as err:
        raise ValueError(f"{path}: not a coopdrive replay ({safe_reason(err)})") from None


def replay_path(results_dir: Path, race: int) -> Path:
    """Where `coopdrive run` writes race `race` (1-based) of a run."""
    return results_dir / "replays" / f"race_{race:04d}.npz"
