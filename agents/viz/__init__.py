"""Pictures of races: pygame frames (replays, live worlds, the envs' render) and matplotlib
trajectory plots."""
