"""The tube law as Taichi functions (the NumPy twin is vesselnet/model/tubelaw.py).

p = p0 + K (alpha^m - alpha^n), alpha = A/A0.  Used by the scheme (residual.py, dot.py,
timestep.py) and the boundary-node solver (nodes.py).
"""
import taichi as ti

from .lanemath import lane_pow, lanewise

GL6_X = (-0.9324695142031521, -0.6612093864662645, -0.2386191860831969,
         0.2386191860831969, 0.6612093864662645, 0.9324695142031521)
GL6_W = (0.1713244923791704, 0.3607615730111039, 0.4679139345726910,
         0.4679139345726910, 0.3607615730111039, 0.1713244923791704)


@ti.func
def powe(a, e):
    """a**e with fast paths for the exponents of arteries (1/2, 0) and of the paper's veins
    (10, -3/2: products and one square root, equal to pow() to a few ulps); pow() is slow.
    `a` is a scalar or a vector of lanes (lanes.py), e a scalar."""
    r = a * 0.0 + 1.0
    if e == 0.5:
        r = ti.sqrt(a)
    elif e == 10.0:
        a2 = a * a
        a4 = a2 * a2
        r = a4 * a4 * a2
    elif e == -1.5:
        r = 1.0 / (a * ti.sqrt(a))
    elif e != 0.0:
        r = lane_pow(a, e)
    return r


@ti.func
def law_terms(a, m, n):
    """(alpha^m - alpha^n, m alpha^m - n alpha^n)."""
    am = powe(a, m)
    an = powe(a, n)
    return am - an, m * am - n * an


@ti.func
def alpha_inv_area(A, A0):
    """(A/A0, 1/A) from one division (the cell update's slowest operation)."""
    r = 1.0 / (A * A0)
    return A * A * r, A0 * r


@ti.func
def celerity(A, A0, K0, m, n, rho):
    """Wave speed c = sqrt(A/rho dpsi/dA) with the instantaneous stiffness K0."""
    _e, g = law_terms(A / A0, m, n)
    return ti.sqrt(K0 * g / rho)


@ti.func
def psi(A, A0, K, m, n):
    """K (alpha^m - alpha^n)."""
    e, _g = law_terms(A / A0, m, n)
    return K * e


@ti.func
def cint(Aa, Ab, A0, K0, m, n, rho):
    """int_{Aa}^{Ab} c(a)/a da: closed form when n = 0, else 6-point Gauss in ln a."""
    r = Aa * 0.0
    if n == 0.0:
        r = (2.0 / m) * (celerity(Ab, A0, K0, m, n, rho) - celerity(Aa, A0, K0, m, n, rho))
    else:
        la = lanewise(ti.log, Aa)
        lb = lanewise(ti.log, Ab)
        h = 0.5 * (lb - la)
        mid = 0.5 * (lb + la)
        gx = ti.Vector(GL6_X)
        gw = ti.Vector(GL6_W)
        for g in range(6):          # a loop, not unrolled: keeps the kernels small
            r += gw[g] * celerity(lanewise(ti.exp, mid + h * gx[g]), A0, K0, m, n, rho)
        r *= h
    return r
