"""SUMO's own outputs and options, from a scenario's ``[sumo]`` table to command-line args.

``outputs = ["fcd", "tripinfo", "summary", "collisions"]`` writes, per race,
``race_NNNN.<id>.xml`` (SUMO's --fcd-output, --tripinfo-output, --summary-output,
--collision-output). Vehicle ids in them: ``w0_<name>`` for the scenario's vehicles
(world 0), ``w0_obs<k>`` for obstacles, the flow / car ids of ``[traffic]`` for SUMO's
own cars. ``options`` pass allow-listed SUMO options through (`SUMO_OPTIONS`).
"""

from __future__ import annotations

from pathlib import Path

from cosim.scenario.traffic_tables import SUMO_OPTIONS, SumoConfig

OUTPUT_FLAGS = {
    "fcd": "--fcd-output",
    "tripinfo": "--tripinfo-output",
    "summary": "--summary-output",
    "collisions": "--collision-output",
}
__all__ = ["OUTPUT_FLAGS", "SUMO_OPTIONS", "output_args", "output_path", "sumo_option_args"]


def _value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def sumo_option_args(sumo: SumoConfig, gui: bool = False) -> tuple[str, ...]:
    """The scenario's extra SUMO options, and sumo-gui's --delay when `gui` (sumo-gui
    only: plain SUMO does not know --delay)."""
    args: list[str] = []
    for key, value in sorted(sumo.options.items()):
        args += [f"--{key}", _value(value)]
    if gui:
        args += ["--delay", _value(float(sumo.gui_delay_ms))]
    return tuple(args)


def output_path(out_dir: Path, race: int, output: str) -> Path:
    """Where output `output` of race `race` (1-based) goes."""
    return out_dir / f"race_{race:04d}.{output}.xml"


def output_args(sumo: SumoConfig, out_dir: Path, race: int) -> tuple[str, ...]:
    """The --*-output args of race `race` (1-based) for the scenario's ``outputs``."""
    args: list[str] = []
    for output in sumo.outputs:
        if output == "fcd" and sumo.fcd_output:
            continue  # fcd_output = true already writes it (OUT/fcd/)
        args += [OUTPUT_FLAGS[output], str(output_path(out_dir, race, output))]
    return tuple(args)
