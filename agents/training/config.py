"""The curriculum file (TOML): stages, PPO settings mapped from ML-Agents, imitation warm-up.

Validated with the same machinery as scenario files (unknown keys, types and ranges
refused with ``file: field: problem``). See docs/training.md for the mapping of the
ML-Agents PPO defaults the paper used onto stable-baselines3.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Literal

from cosim.catalog import CURRICULUM_DIRS, resolve_file
from cosim.errors import ConfigError
from cosim.scenario.validate import Context, build, read_toml, spec


@dataclass(frozen=True)
class PPOConfig:
    """PPO hyperparameters (ML-Agents default in brackets where it has one)."""

    learning_rate: float = spec(
        3e-4, doc="Adam step size, decayed linearly [3e-4 linear]", gt=0, le=1
    )
    n_steps: int = spec(
        640, doc="steps per world per update: buffer = n_steps * n_worlds [10240]", ge=8
    )
    batch_size: int = spec(1024, doc="minibatch [1024]", ge=8)
    n_epochs: int = spec(3, doc="passes over the buffer [3]", ge=1, le=50)
    gamma: float = spec(0.99, doc="discount [0.99]", gt=0, le=1)
    gae_lambda: float = spec(0.95, doc="GAE lambda [0.95]", ge=0, le=1)
    clip_range: float = spec(0.2, doc="PPO epsilon [0.2]", gt=0, le=1)
    ent_coef: float = spec(0.005, doc="entropy bonus beta [5e-3]", ge=0, le=1)
    vf_coef: float = spec(0.5, doc="value loss weight (ML-Agents: separate optimiser terms)", ge=0)
    max_grad_norm: float = spec(0.5, doc="gradient clip (SB3 default)", gt=0)
    target_kl: float = spec(
        0.03, doc="stop an update's epochs early past this KL (guards the imitated policy)", gt=0
    )
    log_std_init: float = spec(-2.0, doc="initial log std of the Gaussian policy", ge=-5, le=1)
    hidden: tuple[int, ...] = spec(
        (256, 256, 256), doc="hidden layers (paper: 3 x 256)", ge=1, min_len=1
    )
    activation: str = spec(
        "silu", doc="hidden activation (ML-Agents: swish = silu)", pattern="silu|tanh|relu"
    )
    critic_warmup_updates: int = spec(
        2, doc="first PPO updates train only the value net (the actor comes from imitation)", ge=0
    )
    anchor_coef: float = spec(
        1.0, doc="pull of the actor back to the imitated policy after each update (0 = off)", ge=0
    )
    reward_scale: float = spec(
        1.0,
        doc="PPO sees reward * this (value targets of O(1) instead of O(100) with the +100 "
        "terms); episode logs keep the unscaled reward",
        gt=0,
        le=1,
    )
    torch_threads: int = spec(
        1, doc="torch CPU threads (2-core machine: 1 leaves a core for SUMO)", ge=1
    )
    update_threads: int = spec(
        0,
        doc="torch CPU threads of each PPO update, while SUMO waits (0: torch_threads)",
        ge=0,
        le=64,
    )
    overlap_rollouts: bool = spec(
        False,
        doc="train --backend ray: the actors collect the next rollout while the driver "
        "updates on this one (one update of policy lag, as APPO's); false = on-policy PPO",
    )


@dataclass(frozen=True)
class ImitationConfig:
    """DAgger warm-up from the scripted lane-keeping driver (ML-Agents' behavioural cloning)."""

    enabled: bool = spec(True, doc="warm-start each stage by imitation before PPO")
    iterations: int = spec(8, doc="DAgger iterations at most", ge=1, le=100)
    steps_per_iteration: int = spec(3000, doc="batched env steps collected per iteration", ge=10)
    expert_iterations: int = spec(
        3, doc="iterations over which the expert's share falls from 1 to 0", ge=0
    )
    epochs: int = spec(4, doc="passes over the aggregated data per iteration", ge=1)
    batch_size: int = spec(1024, doc="minibatch", ge=8)
    learning_rate: float = spec(1e-3, doc="Adam step size of the imitation loss", gt=0)
    max_samples: int = spec(600_000, doc="aggregated data kept (oldest dropped)", ge=1000)
    action_noise: float = spec(
        0.1,
        doc="std of the noise added to the executed actions (DART: data of recoveries)",
        ge=0,
        le=1,
    )
    stop_crash_free: float = spec(
        0.97, doc="stop once this share of the policy's own episodes ends crash-free", ge=0, le=1
    )
    min_episodes: int = spec(40, doc="episodes needed before the stop rule applies", ge=1)


@dataclass(frozen=True)
class StageConfig:
    """One stage of the curriculum."""

    name: str = spec(doc="stage id (output folder, model name)", pattern=r"[a-z][a-z0-9_]{0,31}")
    scenario: Path = spec(doc="training scenario (random layouts, end_on_crash)")
    eval_scenario: Path = spec(doc="evaluation scenario (held-out layouts)")
    trainee: str = spec(doc="vehicle that learns (and whose evaluation promotes the stage)")
    trainees: tuple[str, ...] = spec(
        (),
        doc="vehicles that learn with one shared policy (parameter sharing): every one's "
        "samples train the network; must include `trainee`; empty: `trainee` alone",
        max_len=8,
    )
    partners: dict = spec(
        doc="vehicle -> earlier stage whose model drives it (frozen)", default_factory=dict
    )
    ppo: dict = spec(
        doc="[ppo] settings for this stage only (e.g. { critic_warmup_updates = 5 }), over "
        "the curriculum's [ppo]; not the network's shape (hidden, activation, log_std_init)",
        default_factory=dict,
    )
    silent_inputs: tuple[Literal["lane_flag", "partner"], ...] = spec(
        (),
        doc="observation blocks whose first-layer weights (actor and critic) start at 0 in "
        "this stage: inputs earlier stages never saw (always 0 there) keep their random "
        "initial weights, which turn the first messages into noise",
        max_len=2,
    )
    start_from: str | None = spec(
        None,
        doc="the earlier stage whose weights this stage starts from (default: the previous "
        "one), e.g. blue's stage 4 from blue's stage 1 rather than red's stage 3",
        pattern=r"[a-z][a-z0-9_]{0,31}",
    )
    start_log_std: float | None = spec(
        None,
        doc="log std of the Gaussian policy at this stage's start (default: the std the "
        "starting weights carry): fine-tuning beside another car wants less action noise "
        "than learning from nothing",
        ge=-5,
        le=1,
    )
    ppo_steps: int = spec(1_000_000, doc="PPO step budget (trainee steps)", ge=0)
    min_ppo_steps: int = spec(100_000, doc="PPO steps before promotion may stop the stage", ge=0)
    eval_every_steps: int = spec(100_000, doc="PPO steps between evaluations", ge=1)
    eval_laps: int = spec(20, doc="races per evaluation", ge=1)
    promote_crash_free: float = spec(
        0.95, doc="promotion: share of evaluation laps the trainee ends crash-free", ge=0, le=1
    )
    min_own_lane_share: float = spec(
        0.0,
        doc="selection and promotion count only evaluations whose trainee drove at least this "
        "share of its racing steps in its assigned lane (0 = any)",
        ge=0,
        le=1,
    )
    imitate: bool = spec(
        True,
        doc="run the curriculum's DAgger warm-up at this stage's start (false: PPO straight "
        "from the start weights, e.g. a PPO-only stage after an imitated one; the anchor, if "
        "any, is then those weights)",
    )
    confirm_top: int = spec(
        0,
        doc="after PPO, race the K best evaluated weights again on `confirm_laps` fresh "
        "validation races and keep the best of that round (0 = keep the best periodic "
        "evaluation): the best of many short noisy evaluations is biased up",
        ge=0,
        le=10,
    )
    confirm_laps: int = spec(100, doc="races per candidate of the confirmation round", ge=1)

    @property
    def learners(self) -> tuple[str, ...]:
        """The vehicles driven by the policy being trained (`trainees`, else `trainee`)."""
        return self.trainees or (self.trainee,)


@dataclass(frozen=True)
class CurriculumConfig:
    """The whole curriculum: stages run in order, each from the previous stage's weights."""

    name: str = spec(doc="curriculum name", pattern=r"[A-Za-z0-9_.\-]{1,64}")
    stages: tuple[StageConfig, ...] = spec(doc="[[stages]] in order", min_len=1)
    mode: Literal["imitation_ppo", "pure_ppo"] = spec(
        "imitation_ppo",
        doc="imitation_ppo: DAgger warm start from the scripted driver, then PPO; "
        "pure_ppo: PPO only (no imitation, no expert, no anchor), as in the paper",
    )
    seed: int = spec(0, doc="seed of everything (worlds, PPO, imitation)", ge=0, lt=2**31)
    n_worlds: int = spec(16, doc="batched worlds in the training process", ge=1, le=256)
    ppo: PPOConfig = spec(doc="[ppo] table", default_factory=PPOConfig)
    imitation: ImitationConfig = spec(doc="[imitation] table", default_factory=ImitationConfig)
    file: Path | None = field(default=None, metadata={"internal": True})

    @property
    def uses_imitation(self) -> bool:
        """Whether stages start with the DAgger warm-up (never in pure-PPO mode)."""
        return self.mode != "pure_ppo" and self.imitation.enabled

    def imitates(self, stage: StageConfig) -> bool:
        """Whether `stage` starts with the DAgger warm-up."""
        return self.uses_imitation and stage.imitate

    def ppo_for(self, stage: StageConfig) -> PPOConfig:
        """The PPO settings of `stage`: [ppo] with the stage's own `ppo` table over it."""
        return replace(self.ppo, **stage.ppo) if stage.ppo else self.ppo

    def stage(self, name: str) -> StageConfig:
        """The stage called `name`."""
        for s in self.stages:
            if s.name == name:
                return s
        raise KeyError(name)


def _check_trainees(cfg: CurriculumConfig, s: StageConfig, where: str, shown: str) -> None:
    """The shared-policy trainees of a stage: distinct, the evaluated trainee among them,
    none a frozen partner (with imitation, the DAgger expert shadows every one of them)."""
    t = s.trainees
    if not t:
        return
    if len(set(t)) != len(t):
        raise ConfigError(shown, f"{where}.trainees", "names a vehicle twice")
    if s.trainee not in t:
        raise ConfigError(shown, f"{where}.trainees", f"must include the trainee {s.trainee!r}")
    frozen = sorted(set(t) & set(s.partners))
    if frozen:
        raise ConfigError(shown, f"{where}.trainees", f"{frozen} are frozen partners too")


NETWORK_SHAPE = ("hidden", "activation", "log_std_init")  # fixed for the whole curriculum


def _check_stage_ppo(data: dict, s: StageConfig, ctx: Context, where: str, shown: str) -> None:
    """A stage's `ppo` table: known [ppo] fields in range, none of the network's shape."""
    if not s.ppo:
        return
    shape = sorted(set(s.ppo) & set(NETWORK_SHAPE))
    if shape:
        raise ConfigError(shown, f"{where}.{shape[0]}", "the network's shape is the curriculum's")
    base = data.get("ppo", {})
    ppo = build(PPOConfig, {**base, **s.ppo}, ctx, where)  # unknown keys and ranges, one line
    _check_ppo(ppo, data.get("mode") == "pure_ppo", int(data.get("n_worlds", 16)), where, shown)


def _check_ppo(ppo: PPOConfig, pure_ppo: bool, n_worlds: int, where: str, shown: str) -> None:
    """PPO settings ([ppo] or a stage's): no anchor in pure-PPO mode, a minibatch that fits
    the rollout buffer."""
    if pure_ppo and ppo.anchor_coef != 0:
        raise ConfigError(
            shown,
            f"{where}.anchor_coef",
            "must be 0 with mode = 'pure_ppo' (no imitated policy to pull towards)",
        )
    if ppo.batch_size > ppo.n_steps * n_worlds:
        raise ConfigError(
            shown, f"{where}.batch_size", "larger than the buffer (n_steps * n_worlds)"
        )


def _check_earlier(source: str, names: list[str], i: int, field: str, shown: str) -> None:
    """`source` (a stage named by stage `i`'s `field`) must be an earlier stage."""
    if source not in names[:i]:
        raise ConfigError(
            shown,
            f"[stages[{i}]].{field}",
            f"{source!r} is not an earlier stage (earlier: {', '.join(names[:i]) or 'none'})",
        )


def load_curriculum(path: str | Path) -> CurriculumConfig:
    """Read and validate a curriculum file (a path or a bundled name, e.g. ``curriculum``);
    ConfigError on any problem."""
    path = resolve_file(path, CURRICULUM_DIRS)
    shown = str(path)
    data = read_toml(path, shown, "curriculum file")
    ctx = Context(shown, path.resolve().parent)
    cfg = build(CurriculumConfig, data, ctx)
    if cfg.mode == "pure_ppo" and "imitation" in data:
        raise ConfigError(shown, "[imitation]", "not allowed with mode = 'pure_ppo'")
    _check_ppo(cfg.ppo, cfg.mode == "pure_ppo", cfg.n_worlds, "[ppo]", shown)
    names = [s.name for s in cfg.stages]
    for i, s in enumerate(cfg.stages):
        if names.count(s.name) > 1:
            raise ConfigError(shown, f"[stages[{i}]].name", f"duplicate stage name {s.name!r}")
        for vehicle, source in s.partners.items():
            _check_earlier(source, names, i, f"partners.{vehicle}", shown)
        if s.start_from is not None:
            _check_earlier(s.start_from, names, i, "start_from", shown)
        _check_stage_ppo(data, s, ctx, f"[stages[{i}]].ppo", shown)
        _check_trainees(cfg, s, f"[stages[{i}]]", shown)
        if s.min_ppo_steps > s.ppo_steps:
            raise ConfigError(shown, f"[stages[{i}]].min_ppo_steps", "exceeds ppo_steps")
    return replace(cfg, file=path.resolve())
