"""Argument types of the entry kernels.

Float arrays are f64, or (lane mode) vectors of L f64 (their element type is left open, so
each kernel compiles once for scalars and once per lane count); integer arrays are i32.
"""
import taichi as ti

arr3 = ti.types.ndarray(ndim=3)
arr2 = ti.types.ndarray(ndim=2)
arr1 = ti.types.ndarray(dtype=ti.f64, ndim=1)
sarr = ti.types.ndarray(ndim=2)        # scal[row, pack]: f64, or lane vectors
iarr1 = ti.types.ndarray(dtype=ti.i32, ndim=1)
iarr2 = ti.types.ndarray(dtype=ti.i32, ndim=2)
