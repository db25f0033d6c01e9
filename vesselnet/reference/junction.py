"""NumPy/SciPy reference of the node solvers (bracketed root finding, not our Newton).

An end is a dict with the boundary-extrapolated state Ab, ub, pb, its side s (+1: the
vessel ends at the node), and A0, K0, m, n, rho.  See vesselnet/kernels/nodes.py.
"""
import numpy as np
from scipy.optimize import brentq, root

from ..model import tubelaw


def _u(A, e):
    return e["ub"] - e["s"] * tubelaw.celerity_integral(A, e["A0"], e["K0"], e["m"], e["n"],
                                                        e["rho"], A_ref=e["Ab"])


def _p(A, e):
    G3 = e["pb"] - tubelaw.psi(e["Ab"], e["A0"], e["K0"], e["m"], e["n"])
    return G3 + tubelaw.psi(A, e["A0"], e["K0"], e["m"], e["n"])


def _bracket(f, lo, hi, grow, tries=40):
    """(lo, hi) around a sign change of f, widening by grow(lo, hi) until there is one."""
    for _ in range(tries):
        if f(lo) * f(hi) <= 0:
            return lo, hi
        lo, hi = grow(lo, hi)
    raise ValueError("no sign change found")


def _solve(f, Ab):
    """The root A of f nearest Ab: the bracket starts at Ab -+ 5% and widens by 20% a try,
    so that it finds the subcritical root before the total pressure p + rho u^2/2 turns
    back (a soft vein reaches |u| = c within a factor 2 of its area)."""
    lo, hi = _bracket(f, Ab / 1.05, Ab * 1.05, lambda a, b: (a / 1.2, b * 1.2))
    return brentq(f, lo, hi, xtol=1e-15 * Ab, rtol=1e-15, maxiter=500)


def star(A, e):
    """(A, q, p) of the star state with area A."""
    return A, A * _u(A, e), _p(A, e)


def junction(ends, static=False):
    """Star states (A, q, p) of each end: mass conservation, common total (or static)
    pressure H.  Bracketed on H around the admittance-weighted mean head (the linear
    answer); where that bracket reaches heads some end cannot have (a soft vein), the
    whole system is solved by MINPACK's hybrid method instead (scipy.optimize.root)."""
    def head(A, e):
        return _p(A, e) + (0.0 if static else 0.5 * e["rho"] * _u(A, e) ** 2)

    def area(H, e):
        return _solve(lambda A: head(A, e) - H, e["Ab"])

    def mass(H):
        return sum(e["s"] * A * _u(A, e) for e in ends for A in [area(H, e)])
    c = [tubelaw.wave_speed(e["Ab"], e["A0"], e["K0"], e["m"], e["n"], e["rho"]) for e in ends]
    w = [e["Ab"] / (e["rho"] * ci) for e, ci in zip(ends, c)]
    Hb = [head(e["Ab"], e) for e in ends]
    mid = sum(wi * h for wi, h in zip(w, Hb)) / sum(w)
    half = 1e-6 * max(e["rho"] * ci ** 2 for e, ci in zip(ends, c))
    try:
        lo, hi = _bracket(mass, mid - half, mid + half,
                          lambda a, b: (mid - 2.0 * (mid - a), mid + 2.0 * (b - mid)), tries=60)
        H = brentq(mass, lo, hi, xtol=1e-12, rtol=1e-15, maxiter=500)
        return [star(area(H, e), e) for e in ends]
    except ValueError:
        pass
    pscale = max(e["rho"] * ci ** 2 for e, ci in zip(ends, c))
    qscale = sum(e["Ab"] * ci for e, ci in zip(ends, c))

    def equations(x):
        A = [e["Ab"] * np.exp(xi) for e, xi in zip(ends, x)]
        h = [head(Ai, e) for Ai, e in zip(A, ends)]
        return ([(hi - h[0]) / pscale for hi in h[1:]]
                + [sum(e["s"] * Ai * _u(Ai, e) for Ai, e in zip(A, ends)) / qscale])
    sol = root(equations, np.zeros(len(ends)), method="hybr", options={"xtol": 1e-14})
    if np.max(np.abs(equations(sol.x))) > 1e-13:      # converged to round-off, whatever it says
        raise ValueError(f"reference junction: no solution ({sol.message})")
    return [star(e["Ab"] * np.exp(xi), e) for e, xi in zip(ends, sol.x)]


def flow_inlet(Q, e):
    """Inflow Q [m^3/s] into the vessel through this end."""
    return star(_solve(lambda A: A * _u(A, e) + e["s"] * Q, e["Ab"]), e)


def rcr_outlet(PC, R1, e):
    """Outflow s A u = (p - PC) / R1."""
    return star(_solve(lambda A: R1 * e["s"] * A * _u(A, e) - (_p(A, e) - PC), e["Ab"]), e)


def pressure_inlet(P, e):
    """Prescribed pressure p = P [Pa] at this end."""
    return star(_solve(lambda A: _p(A, e) - P, e["Ab"]), e)


def resistance_outlet(R, p_out, e):
    """Outflow s A u = (p - p_out) / R."""
    return rcr_outlet(p_out, R, e)


def reflection(Rt, e):
    """The incoming characteristic's invariant is -Rt times the outgoing one's, both
    measured from the rest state A0 (Rt = 1: closed end u = 0, -1: open end A = A0,
    0: non-reflecting):  u - s I(A) = -Rt (u + s I(A)),  I(A) = int_{A0}^{A} c/a da."""
    def f(A):
        i0 = tubelaw.celerity_integral(A, e["A0"], e["K0"], e["m"], e["n"], e["rho"])
        u = _u(A, e)
        return (u - e["s"] * i0) + Rt * (u + e["s"] * i0)
    return star(_solve(f, e["Ab"]), e)
