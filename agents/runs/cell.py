"""One cell of an evaluation: the record `coopdrive evaluate` writes to DIR/matrix.json and
the report reads back (the results contract, docs/evaluation.md).

A cell carries, besides what the matrix wrote, the values in force in its scenario once
the overrides are applied (V2V settings, control step, reward weights), so that nothing
downstream re-parses overrides or assumes a default.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any

from cosim import rewards
from cosim.scenario.schema import ScenarioConfig

_REQUIRED = ("key", "label", "scenario", "scenario_name", "races", "seeds", "v2v",
             "step_length_s", "reward_weights")  # fmt: skip


def effective_values(cfg: ScenarioConfig) -> dict[str, Any]:
    """The `Cell` fields read from a loaded scenario: V2V, control step, reward weights."""
    v = cfg.v2v
    return {
        "v2v": {
            "topology": v.topology,
            "latency_steps": int(v.latency_steps),
            "loss_prob": float(v.loss_prob),
        },
        "step_length_s": float(cfg.physics.control_dt_s),
        "reward_weights": dict(
            zip(rewards.TERMS, (float(w) for w in rewards.weights(cfg.rewards)), strict=True)
        ),
    }


@dataclass(frozen=True)
class Cell:
    """One expanded cell: what a worker needs to rebuild its scenario, and its identity.

    Plain data (picklable): workers reload the scenario from `scenario` + `overrides`."""

    key: str
    label: str
    scenario: str  # absolute path of the scenario file
    scenario_name: str
    models: dict[str, str]  # vehicle -> model as written in the matrix
    model_files: dict[str, str]  # vehicle -> absolute path of the policy file
    population: dict[str, Any] | None  # the population override as written
    overrides: dict[str, Any]  # merged into the scenario (population not included)
    races: int  # per seed (with a population: per participant)
    seeds: tuple[int, ...]
    participants: tuple[tuple[int, str], ...] = ()  # (number, preset) of the population
    effective_population: dict[str, Any] | None = None  # the scenario's [population] in force
    # the values in force once the overrides are applied (what the report reads):
    v2v: dict[str, Any] = field(default_factory=dict)  # topology, latency_steps, loss_prob, ...
    step_length_s: float = 0.0  # one control step [s]
    reward_weights: dict[str, float] = field(default_factory=dict)  # term -> weight

    @property
    def races_per_seed(self) -> int:
        """Races of one seed: `races`, times the participants with a population."""
        return self.races * max(1, len(self.participants))

    def scenario_overrides(self) -> dict[str, Any]:
        """The overrides passed to `load_scenario`, the population override included."""
        out = copy.deepcopy(self.overrides)
        if self.population is not None:
            out["population"] = copy.deepcopy(self.population)
        return out

    def to_json(self) -> dict[str, Any]:
        """The cell as written to DIR/matrix.json (the results contract)."""
        return {
            "key": self.key,
            "label": self.label,
            "scenario": self.scenario,
            "scenario_name": self.scenario_name,
            "models": dict(self.models),
            "population": self.effective_population,
            "overrides": copy.deepcopy(self.overrides),
            "races": self.races,
            "seeds": list(self.seeds),
            "races_per_seed": self.races_per_seed,
            "participants": [list(p) for p in self.participants],
            "v2v": copy.deepcopy(self.v2v),
            "step_length_s": self.step_length_s,
            "reward_weights": dict(self.reward_weights),
        }

    @classmethod
    def from_json(cls, d: dict[str, Any], where: str = "matrix.json") -> Cell:
        """The cell from its `to_json` form; KeyError naming what is missing (a matrix.json
        written before the effective values were recorded: evaluate again)."""
        missing = [k for k in _REQUIRED if k not in d]
        if missing:
            raise KeyError(f"{where}: cell {d.get('label', '?')!r} lacks {', '.join(missing)}")
        return cls(
            key=str(d["key"]),
            label=str(d["label"]),
            scenario=str(d["scenario"]),
            scenario_name=str(d["scenario_name"]),
            models=dict(d.get("models") or {}),
            model_files={},
            population=d.get("population"),
            overrides=dict(d.get("overrides") or {}),
            races=int(d["races"]),
            seeds=tuple(int(s) for s in d["seeds"]),
            participants=tuple((int(n), str(p)) for n, p in d.get("participants") or ()),
            effective_population=d.get("population"),
            v2v=dict(d["v2v"]),
            step_length_s=float(d["step_length_s"]),
            reward_weights={str(k): float(v) for k, v in d["reward_weights"].items()},
        )
