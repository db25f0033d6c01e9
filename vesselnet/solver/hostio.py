"""Copies between host NumPy arrays and the kernels' ti.ndarrays.

On the CPU an ndarray's memory is host memory: it is read and written in place through
a NumPy view of it.  Taichi's own from_numpy / to_numpy launch a copy kernel, compiled
(or loaded from the offline cache) once per dtype and rank and launched per call, which
was about a tenth of a second of every small run's start (docs/performance.md,
"Start-up").  On a GPU the memory is the device's: Taichi's copies are used.
"""
from __future__ import annotations

import ctypes
from math import prod

import numpy as np
import taichi as ti

from ..backend import current_arch

_TYPES = {"f64": (ctypes.c_double, np.float64), "i32": (ctypes.c_int32, np.int32)}


def _view(arr):
    """A NumPy array sharing arr's memory (CPU), or None (another arch or dtype)."""
    if current_arch() != "cpu":
        return None
    kind = _TYPES.get(str(arr.arr.element_data_type()))
    if kind is None:
        return None
    shape = tuple(arr.arr.total_shape())
    ptr = ti.lang.impl.get_runtime().prog.get_ndarray_data_ptr_as_int(arr.arr)
    buf = (kind[0] * prod(shape)).from_address(ptr)
    return np.frombuffer(buf, kind[1]).reshape(shape)


def read(arr) -> np.ndarray:
    """A host copy of the ndarray arr (shape: arr's, with the vector lanes last)."""
    v = _view(arr)
    if v is None:
        return arr.to_numpy()
    ti.sync()
    return v.copy()


def write(arr, a) -> None:
    """Fill the ndarray arr from the array a (the same shape as read(arr) gives)."""
    v = _view(arr)
    if v is None:
        arr.from_numpy(np.ascontiguousarray(a))
        return
    a = np.asarray(a)
    if a.shape != v.shape:
        raise ValueError(f"shape {a.shape} for an array of shape {v.shape}")
    v[...] = a
