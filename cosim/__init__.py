"""coopdrive co-simulation core: SUMO world, vehicle dynamics, sensors, V2V, environments.

Nothing in this package imports `agents`, stable-baselines3 or torch.
"""

from cosim import kernel_cache

kernel_cache.configure()  # before any kernel is defined: see cosim/kernel_cache.py
