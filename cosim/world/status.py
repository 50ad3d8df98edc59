"""A vehicle's status in its episode: the codes every per-vehicle `status` array holds."""

from __future__ import annotations

RACING, WAITING, FINISHED, OUT = 0, 1, 2, 3  # ordered: status >= FINISHED means done
STATUS_NAMES = ("racing", "waiting", "finished", "out")
