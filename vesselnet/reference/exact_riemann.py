"""Exact Riemann solver for the elastic tube law with discontinuous properties (NumPy/SciPy).

Toro & Siviglia (2013), subcritical case, arteries and veins.  Each side K = L, R has its
own tube law p = p0_K + K_K (alpha^m - alpha^n), alpha = A/A0_K, and the same (m, n).
Solution: a left wave (shock or rarefaction), a stationary contact at the property jump
(x = x0), a right wave.  Across the contact mass A u and total pressure p + rho u^2/2 are
continuous; across rarefactions u +- int c/A dA is constant; across shocks the
Rankine-Hugoniot conditions of (A, Au) with momentum flux Au^2 + Phi(A)/rho hold, where
Phi(A) = int_{A0}^{A} a dp/da da.

    sol = solve(left, right, rho)        # left/right: dicts A0, K, p0, A, u, m, n
    A, u, p = sol.sample((x - x0) / t)

Raises ValueError for non-physical data (A, A0, K <= 0, exponents out of range) and for
data outside the subcritical structure (|u| >= c in an initial or star state).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize

from ..model import tubelaw
from ..units import RHO_PAPER


def _side(d, name, rho):
    for key in ("A0", "K", "A"):
        v = float(d[key])
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"exact Riemann solver: {name} {key} must be > 0, got {key} = {v!r}")
    for key in ("u", "p0"):
        if not np.isfinite(float(d.get(key, 0.0))):
            raise ValueError(f"exact Riemann solver: {name} {key} must be finite, got {d[key]!r}")
    m, n = float(d["m"]), float(d["n"])
    tubelaw.check_exponents(m, n, f"exact Riemann solver, {name} state")
    s = dict(A0=float(d["A0"]), K=float(d["K"]), p0=float(d.get("p0", 0.0)), A=float(d["A"]),
             u=float(d["u"]), m=m, n=n)
    c = celerity(s, s["A"], rho)
    if abs(s["u"]) >= c:
        raise ValueError(f"exact Riemann solver: {name} state is not subcritical "
                         f"(|u| = {abs(s['u']):.4g} m/s >= c = {c:.4g} m/s)")
    return s


def pressure(s, A):
    return tubelaw.F(A, s["A0"], s["K"], s["p0"], s["m"], s["n"])


def celerity(s, A, rho):
    return tubelaw.wave_speed(A, s["A0"], s["K"], s["m"], s["n"], rho)


def phi(s, A):
    """Phi(A) = int_{A0}^{A} a psi'(a) da  (momentum-flux potential, Pa m^2)."""
    a = np.asarray(A, float) / s["A0"]
    m, n = s["m"], s["n"]
    tm = m * (a ** (m + 1) - 1) / (m + 1)
    tn = n * np.log(a) if n == -1 else n * (a ** (n + 1) - 1) / (n + 1)
    return s["K"] * s["A0"] * (tm - tn)


def integral(s, A_from, A_to, rho):
    """int_{A_from}^{A_to} c(a)/a da."""
    return tubelaw.celerity_integral(A_to, s["A0"], s["K"], s["m"], s["n"], rho, A_ref=A_from)


def wave_curve(s, A, rho):
    """f_K(A): u* = u_L - f_L(A*) on the left, u* = u_R + f_R(A*) on the right."""
    AK = s["A"]
    if A <= AK:
        return float(integral(s, AK, A, rho))
    return float(np.sqrt((phi(s, A) - phi(s, AK)) * (A - AK) / (rho * A * AK)))


@dataclass
class RiemannSolution:
    left: dict
    right: dict
    rho: float
    AL_star: float
    AR_star: float
    uL_star: float
    uR_star: float

    @property
    def pL_star(self):
        return float(pressure(self.left, self.AL_star))

    @property
    def pR_star(self):
        return float(pressure(self.right, self.AR_star))

    def wave_speeds(self):
        """{'left': (head, tail) or (S, S); 'right': ...}  [m/s]."""
        L, R, rho = self.left, self.right, self.rho
        if self.AL_star > L["A"]:
            S = (self.AL_star * self.uL_star - L["A"] * L["u"]) / (self.AL_star - L["A"])
            left = (S, S)
        else:
            left = (L["u"] - celerity(L, L["A"], rho), self.uL_star - celerity(L, self.AL_star, rho))
        if self.AR_star > R["A"]:
            S = (self.AR_star * self.uR_star - R["A"] * R["u"]) / (self.AR_star - R["A"])
            right = (S, S)
        else:
            right = (self.uR_star + celerity(R, self.AR_star, rho), R["u"] + celerity(R, R["A"], rho))
        return {"left": tuple(map(float, left)), "right": tuple(map(float, right))}

    def sample(self, xi):
        """(A, u, p) at similarity coordinates xi = (x - x0)/t  [m/s]."""
        xi = np.atleast_1d(np.asarray(xi, float))
        A = np.empty_like(xi)
        u = np.empty_like(xi)
        p = np.empty_like(xi)
        L, R, rho = self.left, self.right, self.rho
        ws = self.wave_speeds()
        for k, x in enumerate(xi):
            if x < 0:
                s, star_A, star_u, sign = L, self.AL_star, self.uL_star, -1.0
                head, tail = ws["left"]
                outer = x < head
                inside = head <= x < tail
            else:
                s, star_A, star_u, sign = R, self.AR_star, self.uR_star, 1.0
                tail, head = ws["right"]
                outer = x > head
                inside = tail < x <= head
            if outer:
                a, v = s["A"], s["u"]
            elif inside and star_A <= s["A"]:      # inside a rarefaction fan
                # u = u_K + sign * int_{A_K}^{A} c/a,  and u + sign * c(A) = xi
                g = lambda Aa: s["u"] + sign * float(integral(s, s["A"], Aa, rho)) \
                    + sign * float(celerity(s, Aa, rho)) - x
                a = optimize.brentq(g, min(star_A, s["A"]) * (1 - 1e-12),
                                    max(star_A, s["A"]) * (1 + 1e-12), xtol=1e-16, rtol=1e-15)
                v = s["u"] + sign * float(integral(s, s["A"], a, rho))
            else:
                a, v = star_A, star_u
            A[k], u[k] = a, v
            p[k] = pressure(s, a)
        return A, u, p


def solve(left: dict, right: dict, rho: float = RHO_PAPER) -> RiemannSolution:
    """Star states of the Riemann problem (see module docstring)."""
    if not (np.isfinite(rho) and rho > 0):
        raise ValueError(f"exact Riemann solver: rho must be > 0, got {rho!r}")
    L = _side(left, "left", rho)
    R = _side(right, "right", rho)
    if (L["m"], L["n"]) != (R["m"], R["n"]):
        raise ValueError("exact Riemann solver: both sides must have the same exponents (m, n)")

    # One unknown: the left star area.  The right star area follows from mass conservation
    # (A (u_R + f_R(A)) is increasing on the subcritical branch), and the root of the total
    # pressure mismatch is bracketed on a log grid, then refined with Brent's method.
    SPAN = 2.5
    uL_of = lambda AL: L["u"] - wave_curve(L, AL, rho)

    def right_area(Q):
        """Right star area on the subcritical branch (where A (u + f) increases) or None."""
        h = lambda AR: AR * (R["u"] + wave_curve(R, AR, rho)) - Q
        grid = R["A"] * np.exp(np.linspace(-SPAN, SPAN, 81))
        with np.errstate(all="ignore"):
            vals = np.array([h(a) for a in grid])
        rising = np.isfinite(vals[:-1]) & np.isfinite(vals[1:]) & (vals[:-1] <= 0) & (vals[1:] > 0)
        for k in np.flatnonzero(rising):
            AR = optimize.brentq(h, grid[k], grid[k + 1], xtol=1e-20, rtol=1e-15, maxiter=200)
            if abs(R["u"] + wave_curve(R, AR, rho)) < celerity(R, AR, rho):
                return AR
        return None

    def mismatch(AL):
        uL = uL_of(AL)
        AR = right_area(AL * uL)
        if AR is None:
            return np.nan
        uR = R["u"] + wave_curve(R, AR, rho)
        scale = rho * (celerity(L, L["A"], rho) ** 2 + celerity(R, R["A"], rho) ** 2)
        return (pressure(L, AL) + 0.5 * rho * uL**2 - pressure(R, AR) - 0.5 * rho * uR**2) / scale

    best = None
    grid = L["A"] * np.exp(np.linspace(-SPAN, SPAN, 201))
    with np.errstate(all="ignore"):
        vals = np.array([mismatch(a) for a in grid])
    for k in np.flatnonzero(np.isfinite(vals[:-1]) & np.isfinite(vals[1:]) & (vals[:-1] * vals[1:] <= 0)):
        with np.errstate(all="ignore"):
            AL = optimize.brentq(mismatch, grid[k], grid[k + 1], xtol=1e-20, rtol=1e-15, maxiter=200)
        uL = uL_of(AL)
        AR = right_area(AL * uL)
        uR = R["u"] + wave_curve(R, AR, rho)
        if abs(uL) < celerity(L, AL, rho) and abs(uR) < celerity(R, AR, rho):
            best = RiemannSolution(L, R, float(rho), float(AL), float(AR), float(uL), float(uR))
            break
    if best is None:
        raise ValueError("exact Riemann solver: no subcritical solution found (the data are "
                         "transcritical or resonant, outside this solver's validity)")
    return best
