"""The environments' ``render()``: the replay's pygame drawing of a live world.

Registered as renderer ``pygame`` in `cosim.renderers` (entry point
``coopdrive.renderers``). ``rgb`` draws off-screen (no display needed, for
``render_mode="rgb_array"`` and Gymnasium's RecordVideo); ``show`` opens a window
(without a display it draws off-screen, so ``render_mode="human"`` still runs headless).
"""

from __future__ import annotations

import os
import time
from typing import TYPE_CHECKING

import numpy as np

from agents.viz import frames, render

if TYPE_CHECKING:
    from cosim.world.batch import WorldBatch


class PygameEnvRenderer:
    """Top-down frames following one vehicle, as `coopdrive replay` draws them."""

    def __init__(self, size: tuple[int, int] = (640, 480)):
        self.size = (int(size[0]), int(size[1]))
        self._renderer = render.Renderer(self.size, rays=False, hud=True)
        self._track: frames.TrackLines | None = None
        self._world_id = -1
        self._colours: tuple[str, ...] = ()
        self._screen = None
        self._last_s = 0.0

    def _frame(self, world: WorldBatch, w: int) -> frames.Frame:
        snap = world.snapshot()
        if id(world) != self._world_id:
            from agents.viz.plots import vehicle_colours

            self._world_id = id(world)
            self._track = frames.TrackLines.from_track(snap.track)
            names = list(snap.names)
            colours = vehicle_colours(names, {v.name: v.color for v in snap.cfg.vehicles})
            self._colours = tuple(colours[n] for n in names)
        return frames.frame_from_world(snap, self._colours, self._track, w, title=snap.cfg.name)

    def draw(self, world: WorldBatch, w: int, follow: int):
        """The pygame Surface of the current frame."""
        frame = self._frame(world, w)
        return self._renderer.draw(frame, frames.follow_camera(frame, follow))

    def rgb(self, world: WorldBatch, w: int, follow: int) -> np.ndarray:
        """The frame as an (H, W, 3) uint8 array."""
        raw = render.surface_rgb(self.draw(world, w, follow))
        return np.frombuffer(raw, dtype=np.uint8).reshape(self.size[1], self.size[0], 3).copy()

    def show(self, world: WorldBatch, w: int, follow: int, fps: float) -> None:
        """Draw into a window (opened on first use) and sleep to keep `fps`."""
        import pygame

        if self._screen is None:
            shown = ("DISPLAY", "WAYLAND_DISPLAY", "SDL_VIDEODRIVER")
            if not any(os.environ.get(k) for k in shown):
                os.environ["SDL_VIDEODRIVER"] = "offscreen"  # headless (CI, check_env): no window
            pygame.display.init()
            self._screen = pygame.display.set_mode(self.size)
            pygame.display.set_caption(f"coopdrive - {world.snapshot().cfg.name}")
        self._screen.blit(self.draw(world, w, follow), (0, 0))
        pygame.event.pump()
        pygame.display.flip()
        wait = 1.0 / fps - (time.perf_counter() - self._last_s)
        if wait > 0:
            time.sleep(wait)
        self._last_s = time.perf_counter()

    def close(self) -> None:
        """Close the window, if one was opened."""
        if self._screen is not None:
            import pygame

            pygame.display.quit()
            self._screen = None


def make_pygame_renderer(size: tuple[int, int]) -> PygameEnvRenderer:
    """Factory registered as renderer ``pygame``."""
    return PygameEnvRenderer(size)
