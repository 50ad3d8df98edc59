"""Agents' actions on the way into a world step: finite or refused, then clipped to [-1, 1]."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def clip_finite(actions: np.ndarray, out: np.ndarray) -> int:
    """Clip `actions` (flat float64) into `out`; the index of the first NaN / inf, else -1.

    One pass instead of numpy's isfinite + clip (each a few microseconds on tiny arrays).
    """
    for i in range(actions.shape[0]):
        a = actions[i]
        if not np.isfinite(a):
            return i
        out[i] = -1.0 if a < -1.0 else (1.0 if a > 1.0 else a)
    return -1
