"""Math on values that are scalars or lane vectors (Taichi functions).

The lane kernels (see lanes.py) are compiled with Taichi's LLVM vectors
(``real_matrix_scalarize=False``, see backend.vector_codegen): a lane vector is one LLVM
vector value, so its arithmetic becomes SIMD instructions directly.  That code path of
Taichi 1.7 has gaps, worked around here and in the kernels:
  - no pow, exp, log, abs, sign or unary minus on vectors: use lane_pow / lanewise / vabs /
    vsign, and write -x as -1.0 * x (the same bits);
  - a mask's lanes read one by one (c.all(), c.any(), c[l]) come out wrong: reduce with
    lanes.all_lanes, which turns the mask into integers first;
  - no atomic read-modify-write of a vector element through +=: write a = a + b;
  - a vector may not pass from a kernel's serial part into its parallel loop (compile
    crash): read it inside the loop.
Scalars (every kernel outside lane mode, compiled as before) take Taichi's own functions.
"""
import taichi as ti
from taichi.lang.expr import Expr


def lanes_of(x):
    """Lanes of a value at compile time: 0 for a scalar."""
    if isinstance(x, ti.Matrix):
        return x.n
    if isinstance(x, Expr) and x.is_tensor():
        return x.get_shape()[0]
    return 0


@ti.func
def lanewise(f: ti.template(), a):
    """f(a), one lane at a time on a lane vector (f: ti.exp, ti.log, ...)."""
    r = a
    if ti.static(lanes_of(a) > 0):
        for ll in ti.static(range(lanes_of(a))):
            r[ll] = f(a[ll])
    else:
        r = f(a)
    return r


@ti.func
def lane_pow(a, e):
    """a**e for a scalar exponent e, one lane at a time on a lane vector."""
    r = a
    if ti.static(lanes_of(a) > 0):
        for ll in ti.static(range(lanes_of(a))):
            r[ll] = a[ll] ** e
    else:
        r = a ** e
    return r


@ti.func
def vabs(x):
    """|x| (a select on lane vectors: vectorises; for x = -0.0 it gives -0.0)."""
    r = x
    if ti.static(lanes_of(x) > 0):
        r = ti.select(x < 0.0, -1.0 * x, x)
    else:
        r = ti.abs(x)
    return r


@ti.func
def vsign(x):
    """sign(x) in {-1, 0, 1}."""
    r = x
    if ti.static(lanes_of(x) > 0):
        r = ti.select(x > 0.0, 1.0, ti.select(x < 0.0, -1.0, 0.0))
    else:
        r = ti.math.sign(x)
    return r
