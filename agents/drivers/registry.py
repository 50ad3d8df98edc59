"""Registers coopdrive's own drivers in `cosim.drivers` (loaded via the entry point)."""

from __future__ import annotations

from cosim.drivers import register_driver


def register_builtin_drivers() -> None:
    """Entry point ``coopdrive.drivers``: make the built-in drivers known by name."""
    from agents.drivers.human import make_human
    from agents.drivers.idle import make_idle
    from agents.drivers.keyboard import make_keyboard
    from agents.drivers.lane_keeping import make_lane_keeping
    from agents.drivers.policy import make_policy_driver

    register_driver("idle", make_idle, description="stands still with the brake on")
    register_driver(
        "lane_keeping",
        make_lane_keeping,
        description="scripted pure pursuit on the assigned lane with a curvature speed plan",
    )
    register_driver(
        "policy",
        make_policy_driver,
        description="a trained model (options: model = shipped name, or model_path = file)",
    )
    register_driver(
        "human",
        make_human,
        description="scripted human driver (options: preset, behaviours, participant, "
        "population_seed; docs/human_drivers.md)",
    )
    register_driver(
        "keyboard",
        make_keyboard,
        description="you, at the keyboard: arrows / WASD (`coopdrive drive`; options: "
        "steer_rate, centre_rate, throttle_rate [1/s])",
    )


def register_builtin_renderer() -> None:
    """Entry point ``coopdrive.renderers``: the pygame drawing behind the envs' render()."""
    from agents.viz.env_render import make_pygame_renderer
    from cosim.renderers import register_renderer

    register_renderer("pygame", make_pygame_renderer)
