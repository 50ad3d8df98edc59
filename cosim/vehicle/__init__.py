"""One vehicle's physics: state columns in SI, params from the scenario, tyre and dynamics
kernels (numba), action checks."""
