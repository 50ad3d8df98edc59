"""The keyboard driver: a person steers one vehicle with the arrow keys or WASD.

Keys give targets (up/W throttle +1, down/S brake -1, left/A steer +1 = left, right/D
steer -1 = right); the commands move towards them at a limited rate, so a tap gives a
smooth input like a game pad's stick. The key state comes from a key source, a callable
returning the set of pressed directions ("up", "down", "left", "right"); the default
reads `pygame.key.get_pressed()`. Tests and `coopdrive drive` swap it with
`use_key_source`.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

from cosim.drivers import DriverContext, DriverView
from cosim.errors import CoopDriveError

KeySource = Callable[[], "set[str] | frozenset[str]"]
DIRECTIONS = ("up", "down", "left", "right")
DEFAULTS = {"steer_rate": 3.0, "centre_rate": 5.0, "throttle_rate": 4.0}
# steer_rate: [1/s] steering command change per second while a steer key is held
# centre_rate: [1/s] return towards 0 with no steer key (or when reversing direction)
# throttle_rate: [1/s] throttle command change per second


def pygame_keys() -> set[str]:
    """Pressed directions from pygame's keyboard state (arrows and WASD)."""
    from agents.viz.render import pygame

    if not pygame.display.get_init():
        raise CoopDriveError(
            "the keyboard driver reads the keys of the `coopdrive drive` window; "
            "drive this scenario with `coopdrive drive`, not `run`"
        )
    k = pygame.key.get_pressed()
    out = set()
    if k[pygame.K_UP] or k[pygame.K_w]:
        out.add("up")
    if k[pygame.K_DOWN] or k[pygame.K_s]:
        out.add("down")
    if k[pygame.K_LEFT] or k[pygame.K_a]:
        out.add("left")
    if k[pygame.K_RIGHT] or k[pygame.K_d]:
        out.add("right")
    return out


_source: KeySource = pygame_keys


@contextlib.contextmanager
def use_key_source(source: KeySource) -> Iterator[None]:
    """Within the block, keyboard drivers built by the registry read keys from `source`."""
    global _source
    old, _source = _source, source
    try:
        yield
    finally:
        _source = old


def key_targets(keys: set[str] | frozenset[str]) -> tuple[float, float]:
    """(steer, throttle) targets in [-1, 1] of a set of pressed directions; + steer = left.

    Opposite keys held together cancel."""
    unknown = set(keys) - set(DIRECTIONS)
    if unknown:
        raise ValueError(f"unknown key directions {sorted(unknown)}; known: {DIRECTIONS}")
    steer = float("left" in keys) - float("right" in keys)
    throttle = float("up" in keys) - float("down" in keys)
    return steer, throttle


def _towards(value: float, target: float, step: float) -> float:
    return min(value + step, target) if target > value else max(value - step, target)


@dataclass(eq=False)  # identity equality and hashing, as a plain class
class KeyboardDriver:
    """Steering and throttle from held keys, rate-limited (see the module docstring)."""

    steer_rate: float = DEFAULTS["steer_rate"]
    centre_rate: float = DEFAULTS["centre_rate"]
    throttle_rate: float = DEFAULTS["throttle_rate"]
    key_source: KeySource | None = None
    dt_s: float = field(default=0.1, init=False)
    steer: float = field(default=0.0, init=False)
    throttle: float = field(default=0.0, init=False)

    def reset(self, ctx: DriverContext) -> None:
        """Centre the wheel and release the pedals for a new race."""
        self.dt_s = ctx.dt_s
        self.steer = self.throttle = 0.0

    def act(self, view: DriverView) -> tuple[float, float]:
        """Move the commands one control step towards the keys' targets."""
        source = self.key_source if self.key_source is not None else _source
        steer_t, throttle_t = key_targets(source())
        toward_centre = steer_t == 0.0 or steer_t * self.steer < 0.0
        rate = self.centre_rate if toward_centre else self.steer_rate
        if steer_t * self.steer < 0.0:  # reversing: back to centre fast, then build up
            self.steer = _towards(self.steer, 0.0, rate * self.dt_s)
        else:
            self.steer = _towards(self.steer, steer_t, rate * self.dt_s)
        self.throttle = _towards(self.throttle, throttle_t, self.throttle_rate * self.dt_s)
        return self.steer, self.throttle


def make_keyboard(options: Mapping[str, Any]) -> KeyboardDriver:
    """Factory registered as ``keyboard``; options steer_rate, centre_rate, throttle_rate
    [1/s], each a number in (0, 100]."""
    unknown = sorted(set(options) - set(DEFAULTS))
    if unknown:
        raise ValueError(f"unknown keyboard driver options {unknown}; known: {sorted(DEFAULTS)}")
    values = {}
    for key, default in DEFAULTS.items():
        v = options.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ValueError(f"{key} must be a number, got {v!r}")
        if not math.isfinite(v) or not 0.0 < v <= 100.0:
            raise ValueError(f"{key} must be in (0, 100] [1/s], got {v}")
        values[key] = float(v)
    return KeyboardDriver(**values)
