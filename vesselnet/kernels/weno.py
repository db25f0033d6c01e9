"""WENO3 reconstruction in Taichi (the NumPy definition is vesselnet/model/weno.py).

Face values and interior Gauss-point values and slopes of one cell from the averages of
cells i-1, i, i+1, with WENO-Z (default) or Jiang-Shu weights (paper section 4.1; the
weights are homogeneous of degree 0, which the division-free factors below use).
"""
import taichi as ti

from .layout import WENO_Z, weno_of

XI = 1.0 / (2.0 * 3 ** 0.5)                     # interior Gauss points -/+ XI (cell [-1/2, 1/2])
XIS = (-XI, XI)


@ti.func
def factors(vm, v0, vp, s, ie, cfg: ti.template()):
    """Nonlinear factors g0, g1 of the two sub-stencils: a weight is d_k g_k / sum d_j g_j
    for linear weights d_k.  `s` is the INVERSE of the variable's reconstruction scale (par
    rows P_SA, P_SQ, P_SP hold 1/scale) and `ie` = 1/eps: the smoothness indicators are
    b_k = ((v0 - vm) / scale)^2, used here as beta_k = b_k / eps.

    Every weight is homogeneous of degree 0 in (g0, g1), so the paper's factors may be
    multiplied by any common positive number; multiplying by (1 + beta_0)^2 (1 + beta_1)^2
    clears their denominators.  WENO-Z, 1 + (|b_0 - b_1| / (b_k + eps))^2, becomes
    B_j^2 (B_k^2 + (beta_0 - beta_1)^2) with B = 1 + beta and j the other sub-stencil;
    WENO-JS, 1 / (eps + b_k)^2, becomes B_j^2.  No division (the slowest vector operation),
    and g >= 1, so nothing underflows."""
    be0 = ((v0 - vm) * s) ** 2 * ie
    be1 = ((vp - v0) * s) ** 2 * ie
    B0 = be0 + 1.0
    B1 = be1 + 1.0
    if ti.static(weno_of(cfg) == WENO_Z):
        t2 = (be0 - be1) ** 2
        return B1 * B1 * (B0 * B0 + t2), B0 * B0 * (B1 * B1 + t2)
    else:
        return B1 * B1, B0 * B0


@ti.func
def left_face(vm, v0, vp, g0, g1):
    """Value at the left face of the cell holding v0 (stencil vm, v0, vp), from the
    stencil's factors (factors())."""
    a0 = (2.0 / 3.0) * g0
    a1 = (1.0 / 3.0) * g1
    return (a0 * (0.5 * vm + 0.5 * v0) + a1 * (1.5 * v0 - 0.5 * vp)) / (a0 + a1)


@ti.func
def _right_face(vm, v0, vp, g0, g1):
    a0 = (1.0 / 3.0) * g0
    a1 = (2.0 / 3.0) * g1
    return (a0 * (-0.5 * vm + 1.5 * v0) + a1 * (0.5 * v0 + 0.5 * vp)) / (a0 + a1)


@ti.func
def weno_right(vm, v0, vp, s, ie, cfg: ti.template()):
    """Value at the right face of the cell holding v0."""
    g0, g1 = factors(vm, v0, vp, s, ie, cfg)
    return _right_face(vm, v0, vp, g0, g1)


@ti.func
def weno_cell(vm, v0, vp, s, ie, cfg: ti.template()):
    """All reconstructions of one cell's stencil with the nonlinear factors computed once:
    (left face, right face, value at -XI, value at +XI, slope at -XI, slope at +XI).
    The interior weights use the normalised factors (sum 1), whose denominators lie in
    [1/2 - XI, 1/2 + XI], so the two slopes share one division."""
    g0, g1 = factors(vm, v0, vp, s, ie, cfg)
    return weno_cell_g(vm, v0, vp, g0, g1)


@ti.func
def weno_cell_g(vm, v0, vp, g0, g1):
    """weno_cell with the stencil's factors given (factors()): the cell loops pass on the
    factors of the next cell's stencil, computed for its left face (stages.cell_pass)."""
    dm = v0 - vm
    dp = vp - v0
    inv_g = 1.0 / (g0 + g1)
    w0 = g0 * inv_g
    w1 = g1 * inv_g
    # interior Gauss points +-XI: values with linear weights (1/2, 1/2), slopes with
    # (1/2 -+ xi)
    val = [w0 * (v0 + dm * XIS[k]) + w1 * (v0 + dp * XIS[k]) for k in ti.static(range(2))]
    num = [(0.5 - XIS[k]) * w0 * dm + (0.5 + XIS[k]) * w1 * dp for k in ti.static(range(2))]
    den = [(0.5 - XIS[k]) * w0 + (0.5 + XIS[k]) * w1 for k in ti.static(range(2))]
    inv_dd = 1.0 / (den[0] * den[1])
    return (left_face(vm, v0, vp, g0, g1), _right_face(vm, v0, vp, g0, g1),
            val[0], val[1], num[0] * den[1] * inv_dd, num[1] * den[0] * inv_dd)
