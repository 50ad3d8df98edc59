"""Top-down drawing of one race frame with pygame, onto a Surface (no window needed).

One drawing path for recordings and live worlds: a `Frame` (`agents.viz.frames`) is made
from a `agents.runs.replay_io.Replay` step (`ReplayFrames`) or from a running `WorldBatch`
(`frame_from_world`), and `Renderer.draw` paints it through a `Camera` (world metres to
pixels, north up). Used by `coopdrive replay` (GIF) and `coopdrive drive` (window).
"""

from __future__ import annotations

import os

import numpy as np

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
import pygame

from agents.viz.frames import Camera, Frame, TrackLines
from cosim.scene.rectangles import rectangle_corners
from cosim.world.status import FINISHED, OUT, RACING, WAITING

BACKGROUND = (238, 238, 232)
ROAD = (196, 196, 196)
BORDER = (35, 35, 35)
DIVIDER = (255, 255, 255)
START = (30, 160, 60)
OBSTACLE = (105, 105, 105)
SUMO_CAR = (255, 140, 0)  # orange: SUMO's own cars
HUMAN = (44, 160, 44)  # green: human-driven vehicles without a colour of their own
DASH_M, GAP_M = 3.0, 3.0  # lane divider dashes [m]


def parse_colour(name: str) -> tuple[int, int, int]:
    """RGB of a plot colour ('#rrggbb' or a CSS name, as matplotlib reads it)."""
    from matplotlib.colors import to_rgb

    r, g, b = to_rgb(name)
    return round(r * 255), round(g * 255), round(b * 255)


def _dashes(line: np.ndarray) -> np.ndarray:
    """(D, 2, 2) dash segments along a polyline [m]."""
    seg = np.hypot(*np.diff(line, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if len(line) < 2 or s[-1] <= 0:
        return np.zeros((0, 2, 2))
    a = np.arange(0.0, s[-1], DASH_M + GAP_M)
    b = np.minimum(a + DASH_M, s[-1])
    ends = np.stack([a, b], axis=1).ravel()
    pts = np.column_stack([np.interp(ends, s, line[:, 0]), np.interp(ends, s, line[:, 1])])
    return pts.reshape(-1, 2, 2)


class Renderer:
    """Draws `Frame`s at a fixed surface size; caches the track's derived geometry."""

    def __init__(self, size: tuple[int, int] = (640, 480), *, rays: bool = False, hud: bool = True):
        if len(size) != 2 or min(size) < 16:
            raise ValueError(f"size must be two integers >= 16 px, got {size}")
        self.size = (int(size[0]), int(size[1]))
        self.rays = rays
        self.hud = hud
        self._track: TrackLines | None = None
        self._dash = np.zeros((0, 2, 2))
        self._colours: dict[str, tuple[int, int, int]] = {}
        if not pygame.font.get_init():
            pygame.font.init()
        self._font = pygame.font.Font(None, 20)
        self._text: dict[str, pygame.Surface] = {}

    def _prepare(self, track: TrackLines) -> None:
        if self._track is track:
            return
        self._track = track
        self._dash = _dashes(track.divider)

    def colour(self, frame: Frame, v: int) -> tuple[int, int, int]:
        """Drawing colour of vehicle `v` (its plot colour; green for an uncoloured human)."""
        name = frame.colours[v] if v < len(frame.colours) else ""
        if not name:
            return HUMAN if frame.kinds[v] == "human" else (31, 95, 214)
        if name not in self._colours:
            try:
                self._colours[name] = parse_colour(name)
            except ValueError:
                self._colours[name] = (128, 0, 128)
        return self._colours[name]

    def draw(
        self, frame: Frame, camera: Camera, surface: pygame.Surface | None = None
    ) -> pygame.Surface:
        """Paint `frame` onto `surface` (a new one of the renderer's size if None)."""
        surf = surface if surface is not None else pygame.Surface(self.size)
        size = surf.get_size()
        self._prepare(frame.track)
        k = camera.px_per_m

        def px(xy: np.ndarray) -> np.ndarray:
            return camera.to_screen(xy, size)

        surf.fill(BACKGROUND)
        t = frame.track
        bw = max(1, round(0.2 * k))
        self._draw_road(surf, t, px(t.right_border), px(t.left_border), bw)
        if k >= 2.0 and len(self._dash):
            d = px(self._dash)
            mid = d.mean(axis=1)
            keep = (
                (mid[:, 0] > -50) & (mid[:, 0] < size[0] + 50)
                & (mid[:, 1] > -50) & (mid[:, 1] < size[1] + 50)
            )  # fmt: skip
            w = max(1, round(0.15 * k))
            for a, b in d[keep].tolist():
                pygame.draw.line(surf, DIVIDER, a, b, w)
        elif len(t.divider) > 1:
            pygame.draw.lines(surf, (150, 150, 150), False, px(t.divider).tolist(), 1)
        lw = max(2, round(0.5 * k))
        a, b = px(t.start_line.reshape(2, 2)).tolist()
        pygame.draw.line(surf, START, a, b, lw)
        self._checkered(surf, px(t.finish_line.reshape(2, 2)), lw)
        if len(frame.obstacles):
            for c in px(rectangle_corners(*np.asarray(frame.obstacles).T)).tolist():
                pygame.draw.polygon(surf, OBSTACLE, c)
                pygame.draw.polygon(surf, BORDER, c, 1)
        if len(frame.sumo_cars):
            for c in px(rectangle_corners(*frame.sumo_cars[:, :5].T)).tolist():
                pygame.draw.polygon(surf, SUMO_CAR, c)
                pygame.draw.polygon(surf, BORDER, c, 1)
        if self.rays and frame.rays_m is not None and frame.ray_angles_rad is not None:
            self._draw_rays(surf, frame, px)
        self._draw_vehicles(surf, frame, px, k)
        if self.hud:
            self._draw_hud(surf, frame)
        return surf

    def _draw_road(
        self, surf: pygame.Surface, t: TrackLines, right: np.ndarray, left: np.ndarray, bw: int
    ) -> None:
        """Asphalt and border lines, cut to the stretches near the view (pixel inputs):
        filling the whole road polygon costs ~rows x points, too slow when zoomed in."""
        if len(right) != len(left):  # borders not on one grid: the whole polygon
            pygame.draw.polygon(surf, ROAD, np.concatenate([right, left[::-1]]).tolist())
            for line in (right, left):
                if len(line) > 1:
                    pygame.draw.lines(surf, BORDER, False, line.tolist(), bw)
            return
        w, h = surf.get_size()
        m = 40.0
        vis = np.zeros(len(right), dtype=bool)
        for p in (right, left):
            vis |= (p[:, 0] > -m) & (p[:, 0] < w + m) & (p[:, 1] > -m) & (p[:, 1] < h + m)
        grown = vis.copy()
        grown[:-1] |= vis[1:]
        grown[1:] |= vis[:-1]
        edges = np.flatnonzero(np.diff(np.concatenate([[0], grown.astype(np.int8), [0]])))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            if b - a < 2:
                continue
            pygame.draw.polygon(surf, ROAD, np.concatenate([right[a:b], left[a:b][::-1]]).tolist())
            pygame.draw.lines(surf, BORDER, False, right[a:b].tolist(), bw)
            pygame.draw.lines(surf, BORDER, False, left[a:b].tolist(), bw)

    @staticmethod
    def _checkered(surf: pygame.Surface, ends: np.ndarray, width: int) -> None:
        """A black-and-white finish line between two pixel points."""
        n = 8
        pts = ends[0] + (ends[1] - ends[0]) * np.linspace(0, 1, n + 1)[:, None]
        for i in range(n):
            col = (0, 0, 0) if i % 2 == 0 else (255, 255, 255)
            pygame.draw.line(surf, col, pts[i].tolist(), pts[i + 1].tolist(), width)

    def _draw_rays(self, surf: pygame.Surface, frame: Frame, px) -> None:
        poses, rays = frame.poses, np.asarray(frame.rays_m)
        ang = np.asarray(frame.ray_angles_rad)
        for v in range(len(poses)):
            if poses[v, 4] != RACING:
                continue
            x, y, yaw = poses[v, :3]
            dist = rays[v]
            ends = np.column_stack([x + dist * np.cos(yaw + ang), y + dist * np.sin(yaw + ang)])
            o = px(np.array([x, y])).tolist()
            e = px(ends)
            col = tuple(int(c + (255 - c) * 0.45) for c in self.colour(frame, v))
            for i, p in enumerate(e.tolist()):
                pygame.draw.line(surf, col, o, p, 1)
                if dist[i] < frame.ray_range_m - 1e-3:
                    pygame.draw.circle(surf, col, p, 3)

    def _draw_vehicles(self, surf: pygame.Surface, frame: Frame, px, k: float) -> None:
        length, width = frame.vehicle_size_m
        k_small = k * length < 12
        p = frame.poses
        corners = rectangle_corners(p[:, 0], p[:, 1], p[:, 2], length, width)
        nose = rectangle_corners(
            p[:, 0] + 0.3 * length * np.cos(p[:, 2]),
            p[:, 1] + 0.3 * length * np.sin(p[:, 2]),
            p[:, 2], 0.25 * length, 0.8 * width,
        )  # fmt: skip
        for v in range(len(p)):
            status = int(p[v, 4])
            if status in (WAITING, OUT):
                continue
            col = self.colour(frame, v)
            c = px(corners[v]).tolist()
            if k_small:  # whole-track views: a dot so the car stays visible
                dot = px(p[v, :2]).tolist()
                pygame.draw.circle(surf, col, dot, 4, 0 if status == RACING else 2)
            if status == FINISHED:
                pygame.draw.polygon(surf, col, c, 2)
                continue
            pygame.draw.polygon(surf, col, c)
            pygame.draw.polygon(surf, (255, 255, 255), px(nose[v]).tolist())
            pygame.draw.polygon(surf, BORDER, c, 1)

    def _label(self, text: str, colour: tuple[int, int, int] = (255, 255, 255)) -> pygame.Surface:
        key = f"{colour}{text}"
        img = self._text.get(key)
        if img is None:
            if len(self._text) > 512:
                self._text.clear()
            img = self._text[key] = self._font.render(text, True, colour)
        return img

    def _draw_hud(self, surf: pygame.Surface, frame: Frame) -> None:
        lines = [f"{frame.scenario}  {frame.title}".rstrip(), f"t = {frame.time_s:6.1f} s"]
        rows = []
        for v, name in enumerate(frame.names):
            lap = frame.lap_times_s[v]
            status = int(frame.poses[v, 4])
            if lap is not None:
                what = f"finished  lap {lap:.2f} s"
            elif status == WAITING:
                what = "crashed, waiting"
            elif status == OUT:
                what = "out"
            else:
                what = f"{frame.poses[v, 3] * 3.6:5.1f} km/h"
            rows.append((self.colour(frame, v), f"{name} ({frame.kinds[v]}): {what}"))
        labels = [self._label(text) for text in lines]
        swatches = [(col, self._label(text)) for col, text in rows]
        wide = max([i.get_width() + 12 for i in labels] + [i.get_width() + 28 for _, i in swatches])
        box = pygame.Surface((min(surf.get_width(), wide), 18 * len(labels + swatches) + 8))
        box.set_alpha(150)  # a dark, see-through panel
        surf.blit(box, (0, 0))
        y = 4
        for img in labels:
            surf.blit(img, (6, y))
            y += 18
        for col, img in swatches:
            pygame.draw.rect(surf, col, (6, y + 3, 10, 10))
            surf.blit(img, (22, y))
            y += 18


def surface_rgb(surface: pygame.Surface) -> bytes:
    """The surface's pixels as packed RGB bytes (row-major), e.g. for Pillow."""
    return pygame.image.tobytes(surface, "RGB")
