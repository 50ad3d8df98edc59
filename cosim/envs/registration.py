"""Gymnasium ids for coopdrive, registered through the ``gymnasium.envs`` entry point.

Importing gymnasium runs `register_envs` (namespace ``coopdrive``), so after
``pip install coopdrive`` any tool that takes an env id can make one:

    gym.make("coopdrive/Stage1-v0")                          # the paper's stage-1 training
    gym.make("coopdrive/Scenario-v0", scenario="stage4_bidirectional")  # any scenario

The stage ids train the learning vehicle of the bundled training scenarios
(``scenarios/training/stageN_train.toml``); ``Scenario-v0`` takes a bundled name or a
path, and optionally ``trainee=`` and ``render_mode=``.
"""

from __future__ import annotations

ENTRY_POINT = "cosim.envs.gym_env:CoopDriveEnv"
NAMESPACE = "coopdrive"
STAGE_SCENARIOS = {
    "Stage1-v0": "training/stage1_train",  # blue alone (right lane)
    "Stage2-v0": "training/stage2_train",  # red alone (left lane)
    "Stage3-v0": "training/stage3_train",  # red with one-way V2V from the frozen stage-1 blue
    "Stage4-v0": "training/stage4_train",  # blue with two-way V2V beside the frozen stage-3 red
}
GENERIC_ID = f"{NAMESPACE}/Scenario-v0"


def env_ids() -> list[str]:
    """Every id this package registers."""
    return [f"{NAMESPACE}/{name}" for name in STAGE_SCENARIOS] + [GENERIC_ID]


def register_envs() -> None:
    """Register the ids (idempotent: ids already in the registry are left alone)."""
    from gymnasium.envs.registration import register, registry

    for name, scenario in STAGE_SCENARIOS.items():
        env_id = f"{NAMESPACE}/{name}"
        if env_id not in registry:
            register(
                id=env_id,
                entry_point=ENTRY_POINT,
                kwargs={"scenario": scenario},
                disable_env_checker=False,
            )
    if GENERIC_ID not in registry:
        register(id=GENERIC_ID, entry_point=ENTRY_POINT)
