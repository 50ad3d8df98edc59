"""What a run of races writes: results.csv, results.json (settings and provenance),
trajectories.png, the printed per-lap table and one recording per race (`coopdrive run` and
`coopdrive drive` write the same)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from agents.provenance import git_commit
from cosim.scenario.schema import ScenarioConfig

if TYPE_CHECKING:
    from agents.runs.races import RaceResult
    from cosim.scene.track import Track
    from cosim.world.batch import WorldBatch


def replay_saver(
    out: Path, cfg: ScenarioConfig, probe: WorldBatch, colours: dict[str, str]
) -> Callable[[RaceResult], None]:
    """A per-race callback writing ``out/replays/race_NNNN.npz`` (`coopdrive replay`)."""
    from agents.runs.replay_io import replay_path, save_replay

    def save(result: RaceResult) -> None:
        save_replay(
            replay_path(out, result.race + 1),
            result,
            scenario=cfg.name,
            track=probe.track,
            kinds=[v.kind for v in cfg.vehicles],
            colours=[colours[n] for n in cfg.vehicle_names],
            dt_s=cfg.physics.control_dt_s,
            ray_angles_rad=probe.ray_angles_rad,
            vehicle_size_m=(probe.params.length_m, probe.params.width_m),
        )

    return save



def run_meta(
    cfg: ScenarioConfig,
    *,
    scenario_file: str,
    laps: int,
    seed: int,
    meta_extra: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The `meta` block of results.json: the run's settings and provenance (no wall time,
    no dates: the same run writes the same bytes)."""
    from agents.provenance import provenance

    return {
        "scenario": cfg.name,
        "scenario_file": scenario_file,
        "laps": laps,
        "seed": seed,
        "commit": git_commit(short=True),
        "provenance": provenance(cfg.file),
        "vehicles": {
            v.name: {
                "lane": v.lane,
                "kind": v.kind,
                "driver": v.driver,
                "driver_options": dict(v.driver_options),
            }
            for v in cfg.vehicles
        },
        "v2v": cfg.v2v.topology,
        "population": None
        if cfg.population is None
        else vars(cfg.population) | {"behaviours": list(cfg.population.behaviours)},
    } | dict(meta_extra or {})



def write_tables(out: Path, results: list[RaceResult], meta: dict[str, Any]) -> None:
    """Write results.csv and results.json (atomically) for the races in `results`."""
    from agents.runs.results_io import atomic_write_text, results_csv, results_json

    atomic_write_text(out / "results.csv", results_csv(results))
    atomic_write_text(out / "results.json", results_json(results, meta))



def write_results(
    out: Path,
    cfg: ScenarioConfig,
    results: list[RaceResult],
    *,
    scenario_file: str,
    laps: int,
    seed: int,
    track: Track,
    colours: dict[str, str],
    recorded: bool,
    meta_extra: dict[str, Any] | None = None,
) -> None:
    """Write results.csv, results.json and trajectories.png into `out`; print the per-lap
    table, the summary and what was written (shared by `run` and `drive`)."""
    from agents.runs.results_io import lap_table, summary_text
    from agents.viz.plots import plot_trajectories

    meta = run_meta(cfg, scenario_file=scenario_file, laps=laps, seed=seed, meta_extra=meta_extra)
    write_tables(out, results, meta)
    plot_trajectories(
        track,
        results,
        out / "trajectories.png",
        colours=colours,
        title=f"{cfg.name}: {len(results)} races",
    )
    print(lap_table(results))
    print(summary_text(results))
    extra = f", {out / 'replays'}/" if recorded else ""
    print(f"wrote {out / 'results.csv'}, {out / 'results.json'}, {out / 'trajectories.png'}{extra}")
