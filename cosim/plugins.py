"""Entry-point plugins: each group's registration hooks, called once per process.

The driver and renderer registries (`cosim.drivers`, `cosim.renderers`) load their groups
(``coopdrive.drivers``, ``coopdrive.renderers``) lazily, on the first look-up.
"""

from __future__ import annotations

from importlib import metadata

_LOADED: set[str] = set()


def load_plugins(group: str) -> None:
    """Call every entry point of `group` once (marked loaded first: a hook that looks up
    its own registry does not load the group again)."""
    if group in _LOADED:
        return
    _LOADED.add(group)
    for ep in metadata.entry_points(group=group):
        ep.load()()
