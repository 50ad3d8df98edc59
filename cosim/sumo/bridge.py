"""The SUMO bridge: the only module that imports libsumo / traci.

It starts SUMO with an explicit seed, drives our (controlled) vehicles with moveToXY, puts
static obstacles on lanes as stopped SUMO vehicles, adds SUMO-driven traffic and reads
SUMO's vehicles back as centre poses in our convention (see docs/sumo_bridge.md).
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import subprocess
import sys
import tempfile
import weakref
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import ModuleType, TracebackType
from typing import Any

from cosim.errors import SimulationError
from cosim.sumo.types import (
    CF_TEMPLATE_PREFIX,
    VTYPE_PARAM_SETTERS,
    SumoVehicles,
    VehicleTypeSpec,
    captured_fd2,
    cf_template_xml,
    check_seed,
    sumo_binary,
    validate_network,
)
from cosim.sumo.vehicles import (
    KEEP_ROUTE_FREE,
    LANE_CHANGE_MODE_CONTROLLED,
    MATCH_THRESHOLD_M,
    OBSTACLE_STOP_S,
    SPEED_MODE_CONTROLLED,
    VehicleCommands,
    controlled_speed_factor,
    slowest_lane_mps,
)

__all__ = [
    "KEEP_ROUTE_FREE",
    "LANE_CHANGE_MODE_CONTROLLED",
    "MATCH_THRESHOLD_M",
    "OBSTACLE_STOP_S",
    "SPEED_MODE_CONTROLLED",
    "SumoBridge",
    "SumoVehicles",
    "controlled_speed_factor",
    "slowest_lane_mps",
    "sumo_binary",
    "validate_network",
]

_live: weakref.ref[SumoBridge] | None = None  # the one live bridge of this process
_live_pid: int | None = None


def _shutdown(api: ModuleType | None, tmpdir: str | None) -> None:
    """Close the simulation and delete the bridge's temporary folder (finalizer body)."""
    if api is not None:
        with contextlib.suppress(Exception):
            api.close()
    if tmpdir is not None:
        shutil.rmtree(tmpdir, ignore_errors=True)


def _live_bridge() -> SumoBridge | None:
    if _live is None or _live_pid != os.getpid():
        return None
    return _live()


class SumoBridge:
    """One SUMO simulation (libsumo, or traci + sumo-gui when `gui`), one per process.

    Controlled vehicles are moved by us every step (moveToXY, keepRoute=2): the move
    applies at the next `step()` (one-step lag). Use as a context manager or call close().
    """

    def __init__(
        self,
        net_file: str | os.PathLike[str],
        *,
        seed: int,
        step_length_s: float = 0.1,
        gui: bool = False,
        additional_files: Sequence[str | os.PathLike[str]] = (),
        route_files: Sequence[str | os.PathLike[str]] = (),
        fcd_output: str | os.PathLike[str] | None = None,
        extra_args: Sequence[str] = (),
    ) -> None:
        self.net_file = Path(net_file)
        self.seed = check_seed(seed)
        step = float(step_length_s)
        if not math.isfinite(step) or step <= 0.0:
            raise ValueError(f"step_length_s must be > 0 [s], got {step_length_s!r}")
        self.step_length_s = step
        self.gui = bool(gui)
        self.additional_files = tuple(Path(f) for f in additional_files)
        self.route_files = tuple(Path(f) for f in route_files)
        self.fcd_output = None if fcd_output is None else Path(fcd_output)
        if isinstance(extra_args, str) or not all(isinstance(a, str) for a in extra_args):
            raise ValueError(f"extra_args must be a sequence of strings, got {extra_args!r}")
        self.extra_args = tuple(extra_args)
        self._api: Any = None
        self._errors: tuple[type[BaseException], ...] = ()
        self._tmpdir: str | None = None
        self._finalizer: weakref.finalize | None = None
        self._step_count = 0
        self._vtypes: dict[str, VehicleTypeSpec] = {}
        self._routes: dict[str, tuple[str, ...]] = {}
        self.vehicles = VehicleCommands(self)  # the vehicles we put into SUMO, and commands

    # ------------------------------------------------------------------ lifecycle
    def _clear_vehicles(self) -> None:
        self.vehicles.clear({t: (s.length_m, s.width_m) for t, s in self._vtypes.items()})

    def _build_args(self, seed: int) -> list[str]:
        assert self._tmpdir is not None  # internal invariant, set by start()
        adds = [str(Path(self._tmpdir) / "cf_templates.add.xml")]
        adds += [str(f) for f in self.additional_files]
        args = [
            "-n", str(self.net_file),
            "--seed", str(seed),
            "--step-length", repr(self.step_length_s),
            "--time-to-teleport", "-1",
            "--collision.action", "warn",
            "--no-step-log", "true",
            "--no-warnings", "true",
            "--begin", "0",
            "--additional-files", ",".join(adds),
        ]  # fmt: skip
        if self.route_files:
            args += ["--route-files", ",".join(str(f) for f in self.route_files)]
        if self.fcd_output is not None:
            args += ["--fcd-output", str(self.fcd_output)]
        if self.gui:
            args += ["--start", "true", "--quit-on-end", "true"]
        return args + list(self.extra_args)

    def start(self) -> None:
        """Validate the inputs and start SUMO (SimulationError / NetworkError say what is wrong)."""
        global _live, _live_pid
        if self._api is not None:
            raise SimulationError("this SumoBridge is already started; use reset(seed)")
        if self.gui and not os.environ.get("DISPLAY"):
            raise SimulationError("gui=True needs a display: DISPLAY is not set (use gui=False)")
        validate_network(self.net_file)
        for f in (*self.additional_files, *self.route_files):
            if not f.is_file():
                raise SimulationError(f"SUMO input file not found: {f}")
        other = _live_bridge()
        if other is not None and other is not self:
            raise SimulationError(
                f"another SumoBridge (net {other.net_file}) is live in this process; libsumo "
                "runs one simulation per process: close() it first, or use another process"
            )
        if self.gui:
            import traci as api

            binary = str(sumo_binary("sumo-gui"))
        else:
            import libsumo as api

            binary = "sumo"
        self._errors = (api.TraCIException, api.FatalTraCIError)
        self._tmpdir = tempfile.mkdtemp(prefix="coopdrive_sumo_")
        (Path(self._tmpdir) / "cf_templates.add.xml").write_text(cf_template_xml())
        args = self._build_args(self.seed)
        try:
            if self.gui:  # sumo-gui is a child process: its stderr stays ours
                api.start([binary, *args])
                captured = [""]
            else:
                with captured_fd2() as captured:
                    api.start([binary, *args])
        except self._errors as exc:
            shutil.rmtree(self._tmpdir, ignore_errors=True)
            self._tmpdir = None
            raise SimulationError(self._explain(exc, captured[0], args)) from exc
        if captured[0].strip():
            sys.stderr.write(captured[0])
        self._api = api
        self._finalizer = weakref.finalize(self, _shutdown, api, self._tmpdir)
        _live, _live_pid = weakref.ref(self), os.getpid()
        self._step_count = 0
        self._clear_vehicles()
        self._restore_definitions()

    def _explain(self, exc: BaseException, stderr_text: str, args: list[str]) -> str:
        text = stderr_text.strip()
        if not text and not self.gui:  # ask the binary; the net is validated, so it is safe
            try:
                proc = subprocess.run(
                    [str(sumo_binary("sumo")), *args, "--end", "0"],
                    capture_output=True, text=True, timeout=60, check=False,
                )  # fmt: skip
                text = (proc.stderr or proc.stdout).strip()
            except (OSError, subprocess.SubprocessError, SimulationError):
                text = ""
        msg = f"SUMO could not start on {self.net_file}: {exc}"
        return f"{msg}; SUMO says: {' '.join(text.split())}" if text else msg

    def reset(self, seed: int) -> None:
        """Reload the simulation with a new seed (~5 ms): time 0, every vehicle gone.

        Vehicle types and routes added through this bridge are re-created.
        """
        api = self._require_live()
        seed = check_seed(seed)
        args = self._build_args(seed)
        try:
            if self.gui:
                api.load(args)
                captured = [""]
            else:
                with captured_fd2() as captured:
                    api.load(args)
        except self._errors as exc:
            self.close()
            raise SimulationError(self._explain(exc, captured[0], args)) from exc
        self.seed = seed
        self._step_count = 0
        self._clear_vehicles()
        self._restore_definitions()

    def close(self) -> None:
        """Close the simulation; safe to call twice (and when never started)."""
        global _live, _live_pid
        if self._finalizer is not None:
            self._finalizer()
            self._finalizer = None
        if _live_bridge() is self:
            _live, _live_pid = None, None
        self._api = None
        self._tmpdir = None

    def __enter__(self) -> SumoBridge:
        if self._api is None:
            self.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def _require_live(self) -> Any:
        if self._api is None:
            raise SimulationError("the SumoBridge is not running: call start() first")
        return self._api

    @property
    def is_live(self) -> bool:
        """True between start() and close()."""
        return self._api is not None

    def sumo_loaded(self) -> bool:
        """True if SUMO itself still holds a simulation (False when it was closed behind
        this bridge, or is too broken to answer)."""
        if self._api is None:
            return False
        try:
            return bool(self._api.simulation.isLoaded())
        except Exception:
            return False

    @property
    def step_count(self) -> int:
        """SUMO steps done since start()/reset()."""
        return self._step_count

    @property
    def time_s(self) -> float:
        """Simulation time [s] = step_count * step_length_s."""
        return self._step_count * self.step_length_s

    @property
    def vehicle_types(self) -> frozenset[str]:
        """Ids of the vehicle types defined through this bridge."""
        return frozenset(self._vtypes)

    # ------------------------------------------------------------------ definitions
    def _restore_definitions(self) -> None:
        for spec in self._vtypes.values():
            self._apply_vtype(spec, create=True)
        for route_id, edges in self._routes.items():
            self._api.route.add(route_id, list(edges))

    def _apply_vtype(self, spec: VehicleTypeSpec, *, create: bool) -> None:
        vt = self._api.vehicletype
        tid = spec.type_id
        try:
            if create:
                model = spec.car_follow_model
                vt.copy("DEFAULT_VEHTYPE" if model is None else CF_TEMPLATE_PREFIX + model, tid)
            vt.setLength(tid, spec.length_m)
            vt.setWidth(tid, spec.width_m)
            vt.setMaxSpeed(tid, spec.max_speed_mps)
            vt.setVehicleClass(tid, spec.vclass)
            vt.setColor(tid, spec.color)
            for key, value in spec.params:
                getattr(vt, VTYPE_PARAM_SETTERS[key])(tid, value)
        except self._errors as exc:
            raise SimulationError(f"vehicle type {tid!r}: SUMO refused it: {exc}") from exc

    def add_vehicle_type(
        self,
        type_id: str,
        *,
        length_m: float,
        width_m: float,
        max_speed_mps: float,
        vclass: str = "passenger",
        color: tuple[int, ...] = (255, 255, 0),
        car_follow_model: str | None = None,
        params: Mapping[str, float] | None = None,
    ) -> None:
        """Define (or update) a vehicle type copied from SUMO's default one.

        `params` keys: see `cosim.sumo.types.VTYPE_PARAM_SETTERS` (accel, decel, tau, sigma,
        minGap, ...). `car_follow_model` (e.g. "IDM") is fixed when the type is created.
        """
        self._require_live()
        spec = VehicleTypeSpec.build(
            type_id,
            length_m=length_m,
            width_m=width_m,
            max_speed_mps=max_speed_mps,
            vclass=vclass,
            color=color,
            car_follow_model=car_follow_model,
            params=params,
        )
        old = self._vtypes.get(type_id)
        if old is None and type_id in self._api.vehicletype.getIDList():
            raise SimulationError(
                f"vehicle type {type_id!r} is already defined (by a route or additional file)"
            )
        if old is not None and old.car_follow_model != spec.car_follow_model:
            raise SimulationError(
                f"vehicle type {type_id!r}: its car-following model ({old.car_follow_model}) "
                "cannot change; use a new type id"
            )
        self._apply_vtype(spec, create=old is None)
        self._vtypes[type_id] = spec
        self.vehicles.set_type_dims(type_id, spec.length_m, spec.width_m)

    def add_route(self, route_id: str, edges: Sequence[str]) -> None:
        """Define a route (edge ids in driving order); re-adding the same route is a no-op."""
        self._require_live()
        edge_ids = tuple(str(e) for e in edges)
        if not isinstance(route_id, str) or not route_id or not edge_ids:
            raise ValueError(f"route needs an id and at least one edge, got {route_id!r}, {edges}")
        old = self._routes.get(route_id)
        if old is not None:
            if old != edge_ids:
                raise SimulationError(f"route {route_id!r} already exists with edges {old}")
            return
        try:
            self._api.route.add(route_id, list(edge_ids))
        except self._errors as exc:
            raise SimulationError(f"route {route_id!r}: SUMO refused it: {exc}") from exc
        self._routes[route_id] = edge_ids

    def step(self) -> None:
        """Advance SUMO by one step of step_length_s (applies the pending moves first)."""
        api = self._require_live()
        try:
            api.simulationStep()
        except self._errors as exc:
            raise SimulationError(f"SUMO step {self._step_count + 1} failed: {exc}") from exc
        self._step_count += 1
        self.vehicles.forget_arrived(api.simulation.getArrivedIDList())
