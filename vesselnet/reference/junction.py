"""NumPy/SciPy reference of the node solvers (bracketed root finding, no Newton).

An end is a dict with the boundary-extrapolated state Ab, ub, pb, its side s (+1: the
vessel ends at the node), and A0, K0, m, n, rho.  See vesselnet/kernels/nodes.py.
"""
from scipy.optimize import brentq

from ..model import tubelaw


def _u(A, e):
    return e["ub"] - e["s"] * tubelaw.celerity_integral(A, e["A0"], e["K0"], e["m"], e["n"],
                                                        e["rho"], A_ref=e["Ab"])


def _p(A, e):
    G3 = e["pb"] - tubelaw.psi(e["Ab"], e["A0"], e["K0"], e["m"], e["n"])
    return G3 + tubelaw.psi(A, e["A0"], e["K0"], e["m"], e["n"])


def _solve(f, Ab):
    return brentq(f, Ab * 0.5, Ab * 2.0, xtol=1e-15 * Ab, rtol=1e-15, maxiter=500)


def star(A, e):
    """(A, q, p) of the star state with area A."""
    return A, A * _u(A, e), _p(A, e)


def junction(ends, static=False):
    """Star states (A, q, p) of each end: mass conservation, common total (or static)
    pressure H; bracketed on H."""
    def area(H, e):
        return _solve(lambda A: _p(A, e) + (0.0 if static else 0.5 * e["rho"] * _u(A, e) ** 2) - H,
                      e["Ab"])

    def mass(H):
        return sum(e["s"] * A * _u(A, e) for e in ends for A in [area(H, e)])
    Hs = [e["pb"] for e in ends]
    span = max(Hs) - min(Hs) + 1e3
    H = brentq(mass, min(Hs) - span, max(Hs) + span, xtol=1e-12, rtol=1e-15, maxiter=500)
    return [star(area(H, e), e) for e in ends]


def flow_inlet(Q, e):
    """Inflow Q [m^3/s] into the vessel through this end."""
    return star(_solve(lambda A: A * _u(A, e) + e["s"] * Q, e["Ab"]), e)


def rcr_outlet(PC, R1, e):
    """Outflow s A u = (p - PC) / R1."""
    return star(_solve(lambda A: R1 * e["s"] * A * _u(A, e) - (_p(A, e) - PC), e["Ab"]), e)
