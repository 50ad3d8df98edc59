"""Pluggable top-down renderers for the environments' ``render()``.

The drawing lives in `agents/` (pygame, the same code as `coopdrive replay`); `cosim`
only defines what a renderer is and finds implementations by name through the
``coopdrive.renderers`` entry point, as it finds drivers, so `cosim` never imports
`agents`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from cosim.plugins import load_plugins

if TYPE_CHECKING:
    from cosim.world.batch import WorldBatch

DEFAULT = "pygame"


@runtime_checkable
class EnvRenderer(Protocol):
    """Draws world `w` of a running batch, following vehicle slot `follow`."""

    def rgb(self, world: WorldBatch, w: int, follow: int) -> np.ndarray:
        """The frame as an (H, W, 3) uint8 array."""

    def show(self, world: WorldBatch, w: int, follow: int, fps: float) -> None:
        """Draw the frame into a window and wait to keep `fps` (render_mode "human")."""

    def close(self) -> None:
        """Release the window and fonts."""


RendererFactory = Callable[[tuple[int, int]], EnvRenderer]
"""Builds a renderer for frames of (width, height) pixels."""

_REGISTRY: dict[str, RendererFactory] = {}


def register_renderer(name: str, factory: RendererFactory) -> None:
    """Make `factory` available as renderer `name` (the envs use ``pygame``)."""
    _REGISTRY[name] = factory


def make_renderer(size: tuple[int, int], name: str = DEFAULT) -> EnvRenderer:
    """A renderer registered as `name`; RuntimeError if none is installed."""
    load_plugins("coopdrive.renderers")
    if name not in _REGISTRY:
        raise RuntimeError(
            f"no renderer {name!r} is registered (install coopdrive with its agents package); "
            f"registered: {', '.join(sorted(_REGISTRY)) or 'none'}"
        )
    return _REGISTRY[name](size)
