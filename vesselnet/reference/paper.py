"""The test cases of Bertaglia & Pareschi, as data and small builders (SI units).

Shared by examples/paper/*.py and the tests.  Unit conversions: 1 mmHg = 133.322387415 Pa,
areas given in mm^2 / cm^2 in the paper, moduli in MPa, viscosities in kPa s.
"""
from __future__ import annotations

import numpy as np

from ..model import tubelaw, wall
from ..model.vessel import Vessel, cell_average
from ..units import MMHG, MPA, RHO_PAPER

# ---------------------------------------------------------------------------- section 5.1
# Table 1: E0bar [Pa], tau_r [s] per regime, and the paper's relative L2 errors
ACCURACY_REGIMES = {"SLS": (1.0e6, 1.0e-1), "KV": (5.0e8, 1.0e-4), "EL": (8.0e5, 0.0)}
ACCURACY_NX = (15, 45, 135, 405)
TABLE1 = {
    "SLS": {"A": [4.21e-03, 1.98e-04, 8.64e-06, 2.26e-07],
            "Au": [3.64e-02, 1.77e-03, 5.46e-05, 1.47e-06],
            "p": [1.05e-03, 5.37e-05, 2.34e-06, 4.22e-08]},
    "KV": {"A": [2.37e-02, 2.29e-03, 7.83e-05, 1.04e-06],
           "Au": [1.84e-01, 7.88e-03, 1.81e-04, 3.66e-06],
           "p": [6.89e-03, 6.28e-04, 2.08e-05, 2.69e-07]},
    "EL": {"A": [4.37e-03, 2.32e-04, 9.69e-06, 2.50e-07],
           "Au": [4.16e-02, 1.86e-03, 5.98e-05, 1.66e-06],
           "p": [9.86e-04, 5.35e-05, 2.23e-06, 4.28e-08]},
}
ACCURACY_T_END = 0.25


def accuracy_vessel(regime: str, ncells: int) -> Vessel:
    """Section 5.1: periodic 1 m artery, h0 = 1.5 mm, smooth A0, p0, E0, Einf; Au = 5e-5 m^3/s,
    A = A0, p from the elastic tube law (= p0 since alpha = 1).  Cell averages of the
    parameters, including K = E/W(x), by 6-point Gauss quadrature."""
    E0bar, tau = ACCURACY_REGIMES[regime]
    L, h0 = 1.0, 1.5e-3
    S = lambda x: np.sin(2 * np.pi * x / L)
    A0f = lambda x: 5e-4 + 1e-4 * S(x)
    Wf = lambda x: tubelaw.wall_factor(A0f(x), h0, "artery")
    avg = lambda f: cell_average(f, L, ncells)
    A0 = avg(A0f)
    p0 = avg(lambda x: 5000.0 + 500.0 * S(x))
    return Vessel(length=L, ncells=ncells, A0=A0, kind="artery", p0=p0, rho=RHO_PAPER,
                  wall=wall.sls(E0bar, 8.0e5, tau) if tau > 0 else wall.elastic(8.0e5),
                  K0=avg(lambda x: (E0bar + 2e5 * S(x)) / Wf(x)),
                  Kinf=avg(lambda x: (8e5 + 2e5 * S(x)) / Wf(x)),
                  A=A0, q=5e-5, p=p0, bc="periodic", name=f"accuracy-{regime}-{ncells}")


def relative_l2(coarse, fine):
    """Relative L2 error of a coarse solution against a 3x refined one (3 fine cells per
    coarse cell averaged), as in the paper."""
    fine = np.asarray(fine).reshape(len(coarse), 3).mean(axis=1)
    return float(np.sqrt(np.sum((coarse - fine) ** 2) / np.sum(fine ** 2)))


# ---------------------------------------------------------------------------- section 5.2
# Tables 2 and 3.  Per side (L, R): A0 [mm^2], A [mm^2], u [m/s], p [mmHg], p0 [mmHg], Einf [MPa]
RP_DATA = {
    "RP1": dict(L=0.2, x0=0.10, t_end=0.100, kind="artery", A0=(627.06, 313.53),
                A=(641.38, 312.82), u=(0.0, 0.0), p=(80.0, 80.0), p0=(75.0, 85.0),
                Einf=(2.7655, 19.555)),
    "RP2": dict(L=0.2, x0=0.05, t_end=0.007, kind="artery", A0=(156.77, 313.53),
                A=(250.82, 329.21), u=(1.0, 0.0), p=(146.67, 108.78), p0=(30.0, 0.0),
                Einf=(1.3828, 19.555)),
    "RP3": dict(L=0.2, x0=0.05, t_end=0.015, kind="vein", A0=(110.00, 130.00),
                A=(99.00, 208.00), u=(0.0, 0.0), p=(9.97, 46.05), p0=(10.0, 5.0),
                Einf=(0.4604, 5.9153)),
    "RP4": dict(L=0.2, x0=0.10, t_end=0.010, kind="artery", A0=(313.53, 313.53),
                A=(470.30, 219.47), u=(0.0, 0.0), p=(178.99, 8.05), p0=(80.0, 80.0),
                Einf=(1.9555, 1.9555)),
    "RP5": dict(L=0.5, x0=0.25, t_end=0.050, kind="vein", A0=(28.274, 29.688),
                A=(31.00, 31.00), u=(-0.2, 0.1), p=(0.9099, 5.0303), p0=(0.50, 0.50),
                Einf=(0.4000, 12.911)),
}
# Table 3: case -> (E0_L, E0_R) [MPa], (eta_L, eta_R) [kPa s], tau_r [s]
RP_CASES = {
    "RP1": {"": ((3.4569, 24.444), (8.6423, 61.111), 0.0005)},
    "RP2": {"a": ((1.3828, 19.555), (0.0, 0.0), 0.0), "b": ((1.7285, 24.444), (4.3212, 61.111), 0.0005),
            "c": ((1.7285, 24.444), (86.423, 1222.2), 0.01)},
    "RP3": {"a": ((0.4604, 5.9153), (0.0, 0.0), 0.0), "b": ((0.5755, 7.3941), (1.4388, 18.485), 0.0005),
            "c": ((0.5755, 7.3941), (5.7552, 73.941), 0.002)},
    "RP4": {"a": ((1.9555, 1.9555), (0.0, 0.0), 0.0), "b": ((2.4444, 2.4444), (6.1111, 6.1111), 0.0005),
            "c": ((2.4444, 2.4444), (24.444, 24.444), 0.002)},
    "RP5": {"a": ((0.400, 12.911), (0.0, 0.0), 0.0), "b": ((0.500, 16.139), (2.500, 80.693), 0.001),
            "c": ((0.500, 16.139), (250.00, 8069.3), 0.10)},
}
RP_H0 = 0.3e-3
RP_RHO = RHO_PAPER


def rp_sides(name: str, case: str = "a"):
    """Left and right states and parameters of a Riemann problem (SI), as dicts.

    Pressures are recomputed from the areas with the tube law, p = F(A) (the tabulated
    pressures agree to their printed digits); RP1 is built exactly at rest: p = 80 mmHg on
    both sides and A from inverting each side's law.  tau_r = 0 means elastic (case a).
    """
    d = RP_DATA[name]
    (E0L, E0R), _eta, tau = RP_CASES[name]["" if name == "RP1" else case]
    m, n = tubelaw.exponents(d["kind"])
    sides = []
    for k, E0 in ((0, E0L), (1, E0R)):
        A0 = d["A0"][k] * 1e-6
        W = float(tubelaw.wall_factor(A0, RP_H0, d["kind"]))
        s = dict(A0=A0, W=W, K0=E0 * MPA / W, Kinf=d["Einf"][k] * MPA / W, p0=d["p0"][k] * MMHG,
                 tau=tau, u=d["u"][k], m=m, n=n)
        if name == "RP1":
            s["p"] = d["p"][k] * MMHG
            s["A"] = float(tubelaw.area_from_pressure(s["p"], A0, s["Kinf"], s["p0"], m, n))
        else:
            s["A"] = d["A"][k] * 1e-6
            s["p"] = float(tubelaw.F(s["A"], A0, s["Kinf"], s["p0"], m, n))
        sides.append(s)
    return sides[0], sides[1]


def rp_vessel(name: str, case: str = "a", ncells: int = 100) -> Vessel:
    """The Riemann problem on a uniform mesh with transmissive ends (step at x0)."""
    d = RP_DATA[name]
    sL, sR = rp_sides(name, case)
    x = (np.arange(ncells) + 0.5) * d["L"] / ncells
    left = x < d["x0"]
    pick = lambda key: np.where(left, sL[key], sR[key])
    A = pick("A")
    tau = pick("tau")
    return Vessel(length=d["L"], ncells=ncells, A0=pick("A0"), kind=d["kind"],
                  wall=wall.WallLaw(pick("K0"), pick("Kinf"), tau, "sls"),
                  K0=pick("K0"), Kinf=pick("Kinf"), p0=pick("p0"), A=A, q=A * pick("u"),
                  p=pick("p"), rho=RP_RHO, bc="transmissive", name=f"{name}{case}-{ncells}")


def rp_exact(name: str):
    """Exact elastic solution (case a) of a Riemann problem: a RiemannSolution."""
    from . import exact_riemann
    sL, sR = rp_sides(name, "a")
    mk = lambda s: dict(A0=s["A0"], K=s["Kinf"], p0=s["p0"], A=s["A"], u=s["u"], m=s["m"], n=s["n"])
    return exact_riemann.solve(mk(sL), mk(sR), RP_RHO)


def rp_exact_cell_averages(name: str, ncells: int, sub: int = 16):
    """Exact A, u, p at t_end averaged over each cell (sub samples per cell)."""
    d = RP_DATA[name]
    sol = rp_exact(name)
    dx = d["L"] / ncells
    xs = (np.arange(ncells * sub) + 0.5) * dx / sub
    A, u, p = sol.sample((xs - d["x0"]) / d["t_end"])
    avg = lambda v: v.reshape(ncells, sub).mean(axis=1)
    return avg(A), avg(u), avg(p)


def relative_l1(num, exact):
    return float(np.sum(np.abs(num - exact)) / np.sum(np.abs(exact)))
