"""coopdrive's public entry point: importing it registers the Gymnasium ids.

Gymnasium 1.x no longer loads environment plugins by itself, so (as with ``ale_py``)
import the package, or name it in the id::

    import gymnasium as gym
    import coopdrive

    gym.register_envs(coopdrive)  # a no-op that keeps linters from removing the import
    env = gym.make("coopdrive/Stage1-v0")
    env = gym.make("coopdrive:coopdrive/Scenario-v0", scenario="stage4_bidirectional")

The ids are listed in `coopdrive.ENV_IDS`; the classes are re-exported here.
"""

from __future__ import annotations

from cosim.envs.registration import env_ids, register_envs

register_envs()

ENV_IDS = tuple(env_ids())


def __getattr__(name: str):
    """Lazy re-exports (the envs import numba and SUMO bindings: only when used)."""
    if name == "CoopDriveEnv":
        from cosim.envs.gym_env import CoopDriveEnv

        return CoopDriveEnv
    if name == "CoopDriveParallelEnv":
        from cosim.envs.parallel_env import CoopDriveParallelEnv

        return CoopDriveParallelEnv
    if name == "load_scenario":
        from cosim.scenario.loader import load_scenario

        return load_scenario
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            return version("coopdrive")
        except PackageNotFoundError:
            return "unknown"
    raise AttributeError(f"module 'coopdrive' has no attribute {name!r}")


__all__ = ["ENV_IDS", "CoopDriveEnv", "CoopDriveParallelEnv", "load_scenario", "register_envs"]
