"""Scenario physics settings -> the dynamics model's `VehicleParams` (the one mapping)."""

from __future__ import annotations

import math
from dataclasses import replace

from cosim.scenario.schema import PhysicsConfig
from cosim.vehicle.dynamics import VehicleParams


def vehicle_params(physics: PhysicsConfig) -> VehicleParams:
    """SkyCar parameters with the scenario's friction, top speed and steering lock."""
    base = VehicleParams()
    tyre = replace(base.tyre, mu_peak=physics.friction_peak, mu_slide=physics.friction_slide)
    return replace(
        base,
        tyre=tyre,
        top_speed_mps=physics.top_speed_kmh / 3.6,
        max_steer_rad=math.radians(physics.max_steer_deg),
    )
