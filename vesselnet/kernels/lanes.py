"""Values of the current mode: scalars, or lane vectors of L ensemble members.

Lane mode: every float array element holds L members of an ensemble that share one
topology (the same cells, nodes and ends), so that one cell's arithmetic runs on all of
them at once.  Lane kernels are compiled with Taichi's LLVM vectors (the solver wraps
their calls in backend.vector_codegen), so a lane vector is one LLVM vector and its
arithmetic SIMD instructions; lanemath.py lists what that code path lacks.  The kernels
are written once for both modes: values are scalars or lane vectors, per-lane decisions
are masks (ti.select), and only values that are equal in every lane (the tube-law
exponents, the topology) steer branches.  `cfg` is the compile-time configuration
(layout.make_cfg); nlanes(cfg) = 0 in scalar mode.
"""
import taichi as ti

from .layout import nlanes


@ti.func
def zero(cfg: ti.template()):
    """0.0 as a value of this mode (a lane vector in lane mode)."""
    if ti.static(nlanes(cfg) > 0):
        return ti.Vector.zero(ti.f64, ti.static(nlanes(cfg)))
    else:
        return 0.0


@ti.func
def izero(cfg: ti.template()):
    if ti.static(nlanes(cfg) > 0):
        return ti.Vector.zero(ti.i32, ti.static(nlanes(cfg)))
    else:
        return 0


@ti.func
def zeros(nrow: ti.template(), cfg: ti.template()):
    """nrow values of this mode (a vector, or nrow x lanes in lane mode)."""
    if ti.static(nlanes(cfg) > 0):
        return ti.Matrix.zero(ti.f64, nrow, ti.static(nlanes(cfg)))
    else:
        return ti.Vector.zero(ti.f64, nrow)


@ti.func
def pack3(a, b, c, cfg: ti.template()):
    if ti.static(nlanes(cfg) > 0):
        return ti.Matrix.rows([a, b, c])
    else:
        return ti.Vector([a, b, c])


@ti.func
def pack6(a, b, c, d, e, f, cfg: ti.template()):
    if ti.static(nlanes(cfg) > 0):
        return ti.Matrix.rows([a, b, c, d, e, f])
    else:
        return ti.Vector([a, b, c, d, e, f])


@ti.func
def row(M, i: ti.template(), cfg: ti.template()):
    """Value i of a pack3/pack6/zeros container."""
    if ti.static(nlanes(cfg) > 0):
        return ti.Vector([M[i, ll] for ll in ti.static(range(nlanes(cfg)))])
    else:
        return M[i]


@ti.func
def all_lanes(c, cfg: ti.template()):
    """True where every lane of a condition holds.  The mask becomes integers first: lanes of
    a mask read one by one come out wrong in Taichi's LLVM vectors (see lanemath)."""
    if ti.static(nlanes(cfg) > 0):
        m = ti.select(c, 1, 0)
        r = m[0]
        for ll in ti.static(range(1, nlanes(cfg))):
            r = r & m[ll]
        return r
    else:
        return c


@ti.func
def fill(x, cfg: ti.template()):
    """The scalar x as a value of this mode (every lane x)."""
    return zero(cfg) + x


@ti.func
def atomic_min(a: ti.template(), i, p, v, cfg: ti.template()):
    """a[i, p] = min(a[i, p], v), lane by lane; read first: rare writes, no cache-line
    contention."""
    if ti.static(nlanes(cfg) > 0):
        for ll in ti.static(range(nlanes(cfg))):
            if v[ll] < a[i, p][ll]:
                ti.atomic_min(a[i, p][ll], v[ll])
    else:
        if v < a[i, p]:
            ti.atomic_min(a[i, p], v)


@ti.func
def pack_of(i, ints: ti.template(), per: ti.template(), cfg: ti.template()):
    """The pack (scal column) of cell, node or end i (per: I_NCP, I_NNP or I_NEP); 0 in
    scalar mode, where a flat batch shares one time step."""
    p = 0
    if ti.static(nlanes(cfg) > 0):
        p = i // ints[per]
    return p


@ti.func
def uniform(v, cfg: ti.template()):
    """A value that is the same in every lane (the tube-law exponents), as a scalar."""
    if ti.static(nlanes(cfg) > 0):
        return v[0]
    else:
        return v
