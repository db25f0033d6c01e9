"""One vessel on a uniform finite-volume mesh: geometry, wall, initial state, validation.

Everything is per cell (scalars broadcast), in SI units: lengths in m, areas in m^2,
pressures and moduli in Pa, flow rate q = Au in m^3/s, density in kg/m^3, times in s.
Per-cell values are cell averages; :func:`cell_average` builds them from functions of x.

Parsing and validation live here; the solver only ever sees validated arrays.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..units import GAMMA_PROFILE, MU_BLOOD, RHO_BLOOD
from . import tubelaw
from .wall import MODULUS_SLACK, WallLaw, check_sls

BOUNDARIES = ("transmissive", "periodic")


def cell_average(f, length: float, ncells: int, order: int = 6) -> np.ndarray:
    """Cell averages of f(x) on [0, length] split in ncells cells (Gauss-Legendre)."""
    xg, wg = np.polynomial.legendre.leggauss(order)
    edges = np.linspace(0.0, length, ncells + 1)
    a, b = edges[:-1], edges[1:]
    return sum(0.5 * w * np.asarray(f(0.5 * (a + b) + 0.5 * (b - a) * x), float)
               for x, w in zip(xg, wg))


@dataclass
class Vessel:
    """A vessel and its initial state.

    Stiffness: either from the wall law moduli and the wall thickness (K = E/W with the
    Barlow factor W of the tube law, paper section 2.1), or given directly as K0, Kinf
    [Pa] (then only wall.tau_r is used).  Initial pressure defaults to the well-prepared
    value p = F(A) (paper section 4.2, eq. (41), with q_x = 0).
    """
    length: float
    ncells: int
    A0: object
    wall: WallLaw
    h0: object = None
    kind: str = "artery"
    p0: object = 0.0
    A: object = None
    q: object = 0.0
    p: object = None
    rho: float = RHO_BLOOD
    K0: object = None
    Kinf: object = None
    m: Optional[float] = None
    n: Optional[float] = None
    bc: str = "transmissive"
    name: str = "vessel"
    mu: float = MU_BLOOD     # blood viscosity [Pa s]; 0 turns wall friction off
    gamma: float = GAMMA_PROFILE   # velocity-profile parameter (openBF's gamma; 2 = Poiseuille)

    def _cells(self, field_name, value):
        v = np.asarray(value, float)
        if v.ndim == 0:
            v = np.full(self.ncells, float(v))
        if v.shape != (self.ncells,):
            raise ValueError(f"vessel {self.name!r}: {field_name} must be a scalar or have "
                             f"{self.ncells} values (one per cell), got shape {v.shape}")
        return v

    def _require(self, field_name, v, cond, what):
        bad = ~cond(v) | ~np.isfinite(v)
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(f"vessel {self.name!r}: {field_name} must be {what}, got "
                             f"{field_name} = {float(v[i])!r} at cell {i}")

    def build(self) -> dict:
        """Validated per-cell arrays for the solver (raises ValueError naming the field)."""
        nm = self.name
        if not (np.isfinite(self.length) and self.length > 0):
            raise ValueError(f"vessel {nm!r}: length must be > 0 [m], got {self.length!r}")
        if int(self.ncells) != self.ncells or self.ncells < 1:
            raise ValueError(f"vessel {nm!r}: ncells must be an integer >= 1, got {self.ncells!r}")
        if self.bc not in BOUNDARIES:
            raise ValueError(f"vessel {nm!r}: bc must be one of {BOUNDARIES}, got {self.bc!r}")
        if not (np.isfinite(self.rho) and self.rho > 0):
            raise ValueError(f"vessel {nm!r}: rho must be > 0 [kg/m^3], got {self.rho!r}")
        if self.m is None or self.n is None:
            m, n = tubelaw.exponents(self.kind)
            m = m if self.m is None else self.m
            n = n if self.n is None else self.n
        else:
            m, n = self.m, self.n
        tubelaw.check_exponents(m, n, f"vessel {nm!r}")
        A0 = self._cells("A0", self.A0)
        self._require("A0", A0, lambda v: v > 0, "> 0 [m^2]")
        p0 = self._cells("p0", self.p0)
        self._require("p0", p0, lambda v: v == v, "finite [Pa]")
        try:
            E0, Einf, tau = check_sls(self.wall.E0, self.wall.Einf, self.wall.tau_r, self.wall.law)
        except ValueError as e:
            raise ValueError(f"vessel {nm!r}: {e}") from None
        tau = self._cells("tau_r", tau)
        if self.K0 is not None or self.Kinf is not None:
            if self.K0 is None or self.Kinf is None:
                raise ValueError(f"vessel {nm!r}: give both K0 and Kinf, or neither")
            K0 = self._cells("K0", self.K0)
            Kinf = self._cells("Kinf", self.Kinf)
        else:
            if self.h0 is None:
                raise ValueError(f"vessel {nm!r}: h0 (wall thickness [m]) is required to "
                                 f"compute the stiffness E/W")
            h0 = self._cells("h0", self.h0)
            self._require("h0", h0, lambda v: v > 0, "> 0 [m]")
            kind = self.kind if self.kind in ("artery", "vein") else "artery"
            W = tubelaw.wall_factor(A0, h0, kind)
            K0 = self._cells("E0", E0) / W
            Kinf = self._cells("Einf", Einf) / W
        self._require("K0", K0, lambda v: v > 0, "> 0 [Pa]")
        self._require("Kinf", Kinf, lambda v: v >= 0, ">= 0 [Pa]")
        over = Kinf > K0 * (1 + MODULUS_SLACK)
        if np.any(over):
            i = int(np.flatnonzero(over)[0])
            raise ValueError(f"vessel {nm!r}: Einf must not exceed E0, got Kinf = {float(Kinf[i])!r} > "
                             f"K0 = {float(K0[i])!r} at cell {i}")
        A = A0.copy() if self.A is None else self._cells("A", self.A)
        self._require("A", A, lambda v: v > 0, "> 0 [m^2]")
        q = self._cells("q", self.q)
        self._require("q", q, lambda v: v == v, "finite [m^3/s]")
        if self.p is None:
            p = tubelaw.F(A, A0, Kinf, p0, m, n)
        else:
            p = self._cells("p", self.p)
            self._require("p", p, lambda v: v == v, "finite [Pa]")
        c = tubelaw.wave_speed(A, A0, K0, m, n, self.rho)
        sup = np.abs(q / A) >= c
        if np.any(sup):
            i = int(np.flatnonzero(sup)[0])
            raise ValueError(f"vessel {nm!r}: initial flow is supercritical at cell {i} "
                             f"(|u| = {abs(q[i] / A[i]):.4g} m/s >= c = {c[i]:.4g} m/s)")
        if not (np.isfinite(self.mu) and self.mu >= 0):
            raise ValueError(f"vessel {nm!r}: mu must be >= 0 [Pa s], got {self.mu!r}")
        if not (np.isfinite(self.gamma) and self.gamma > -2):
            raise ValueError(f"vessel {nm!r}: gamma must be > -2, got {self.gamma!r}")
        # wall shear of the profile u(r) ~ 1 - (r/R)^(gamma+2): q_t = ... - fric q / A
        fric = 2.0 * (self.gamma + 2.0) * np.pi * self.mu / self.rho
        dx = self.length / self.ncells
        return dict(fric=float(fric), name=nm, A0=A0, K0=K0, Kinf=Kinf, p0=p0, tau=tau, A=A, q=q, p=p,
                    m=float(m), n=float(n), rho=float(self.rho), dx=dx, length=float(self.length),
                    ncells=int(self.ncells), bc=self.bc, x=(np.arange(self.ncells) + 0.5) * dx)
