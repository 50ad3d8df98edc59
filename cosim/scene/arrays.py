"""Argument checks of the scene's numba kernels: C-contiguous arrays of a dtype and shape,
written for speed (called a dozen times per ray cast)."""

from __future__ import annotations

import numpy as np


def as_array(name: str, arr: np.ndarray, dtype: np.dtype, shape: tuple[int, ...]) -> np.ndarray:
    """`arr` as a C-contiguous array of dtype with this shape; ``shape[0] == -1``: any length.

    Written for speed (a few hundred ns): it is called a dozen times per ray cast.
    """
    if not (type(arr) is np.ndarray and arr.dtype == dtype and arr.flags.c_contiguous):
        arr = np.ascontiguousarray(arr, dtype=dtype)
    got = arr.shape
    if len(got) != len(shape) or got[1:] != shape[1:] or (shape[0] != -1 and got[0] != shape[0]):
        want = "(" + ", ".join("*" if w == -1 else str(w) for w in shape) + ")"
        raise ValueError(f"{name} must have shape {want}, got {got}")
    return arr


def out_array(
    name: str, arr: np.ndarray | None, dtype: np.dtype, shape: tuple[int, int]
) -> np.ndarray:
    """A new output array, or the caller's after checking it can be written in place."""
    if arr is None:
        return np.empty(shape, dtype=dtype)
    if not (
        type(arr) is np.ndarray
        and arr.shape == shape
        and arr.dtype == dtype
        and arr.flags.c_contiguous
        and arr.flags.writeable
    ):
        raise ValueError(f"{name} must be a writeable C-contiguous {dtype} array of shape {shape}")
    return arr


F64 = np.dtype(np.float64)


I64 = np.dtype(np.int64)
