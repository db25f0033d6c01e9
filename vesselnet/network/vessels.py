"""Solver vessels from validated vessel entries: mesh, lumen, wall law and stiffness."""
from __future__ import annotations

import numpy as np

from ..limits import check_cells
from ..model import tubelaw
from ..model import wall as walls
from ..model.vessel import Vessel, cell_average
from ..units import KV_RATIO, MU_BLOOD, RHO_BLOOD
from .errors import NetworkError

MIN_CELLS = 1      # cells of a vessel meshed by dx (short vessels would otherwise set the time step)
# ceil(length / dx) less this slack, so that a length of exactly k dx gives k cells
MESH_SLACK = 1e-9


def cells_for(length: float, dx: float) -> int:
    """Cells of a vessel of `length` [m] meshed by `dx` [m]."""
    if not (np.isfinite(dx) and dx > 0):
        raise NetworkError(f"dx must be > 0 [m], got {dx!r}")
    n = length / dx - MESH_SLACK
    if not n < 2 ** 62:
        raise NetworkError(f"a vessel of {length:g} m meshed by dx = {dx:g} m has too many cells")
    return max(MIN_CELLS, int(np.ceil(n)))


def law_exponents(v):
    """(m, n): the vessel's own, else Olufsen's (0, -1/2) with an Olufsen stiffness, else
    those of its kind."""
    if "olufsen" in v.get("stiffness", {}):
        m, n = tubelaw.OLUFSEN
    else:
        m, n = tubelaw.exponents(v["kind"])
    return (v.get("m", m), v.get("n", n))


def wall_law(w, vid):
    """WallLaw from a wall dict (elastic with unit modulus when only a stiffness is given)."""
    if w is None:
        return walls.elastic(1.0)
    law = w["law"]
    f = {k: val for k, val in w.items() if k != "law"}

    def need(*names):
        for nm in names:
            if nm not in f:
                raise ValueError(f"{law} law needs {nm}")
    if law == "elastic":
        need("E")
        return walls.elastic(f["E"])
    if law == "sls":
        need("E0", "Einf")
        if ("tau_r" in f) == ("eta" in f):
            raise ValueError("sls law needs exactly one of tau_r or eta")
        return walls.sls(f["E0"], f["Einf"], f.get("tau_r"), eta=f.get("eta"))
    if law == "maxwell":
        need("E0", "eta")
        return walls.maxwell(f["E0"], f["eta"])
    if law == "kelvin_voigt":
        need("E", "eta")
        return walls.kelvin_voigt(f["E"], f["eta"], f.get("ratio", KV_RATIO))
    if law == "second_order":
        need("E0", "Einf", "eta")
        return walls.second_order(f["E0"], f["Einf"], f["eta"], f.get("ratio", KV_RATIO))
    raise ValueError(f"unknown law {law!r}")


def make_vessel(v, data, dx=None) -> Vessel:
    """A solver Vessel from a validated vessel dict (SI units), at rest."""
    blood = data.get("blood", {})
    rho = float(blood.get("rho", RHO_BLOOD))
    mu = float(blood.get("mu", MU_BLOOD))
    L = float(v["length"])
    N = int(v["ncells"]) if dx is None else cells_for(L, dx)
    try:
        check_cells(N, f"vessel {v['id']!r}")
    except ValueError as exc:
        raise NetworkError(str(exc)) from None
    if "radius" in v:
        r0, r1 = v["radius"], v.get("radius_distal", v["radius"])
        A0 = cell_average(lambda x: np.pi * (r0 + (r1 - r0) * x / L) ** 2, L, N)
    else:
        a0, a1 = v["area"], v.get("area_distal", v["area"])
        A0 = cell_average(lambda x: a0 + (a1 - a0) * x / L, L, N)
    m0, n0 = law_exponents(v)
    law = wall_law(v.get("wall"), v["id"])
    if "poisson" in v:        # thin-wall law with Poisson ratio nu: K = E h0 / (R0 (1 - nu^2))
        f = 1.0 / (1.0 - float(v["poisson"]) ** 2)
        law = walls.WallLaw(np.asarray(law.E0) * f, np.asarray(law.Einf) * f, law.tau_r, law.law)
    kw = dict(length=L, ncells=N, A0=A0, wall=law, kind=v["kind"], p0=float(v["p0"]), rho=rho,
              mu=mu, gamma=float(v["gamma"]), name=v["id"], m=m0, n=n0)
    if "stiffness" in v:
        st = v["stiffness"]
        if "beta" in st:        # p = p0 + beta (sqrt(A) - sqrt(A0)):  K = beta sqrt(A0)
            Kinf = st["beta"] * np.sqrt(A0)
        elif "K" in st:
            Kinf = np.full(N, float(st["K"]))
        elif "olufsen" in st:   # K = 4/3 (k1 exp(k2 R0) + k3) at each cell's R0
            o = st["olufsen"]
            Kinf = tubelaw.olufsen_stiffness(A0, float(o["k1"]), float(o["k2"]), float(o["k3"]))
        else:                   # c0^2 = K (m - n) / rho at A = A0
            Kinf = np.full(N, rho * st["c0"] ** 2 / (m0 - n0))
        if not np.all(np.asarray(law.Einf) > 0):
            raise NetworkError(f"vessel {v['id']!r}: a direct stiffness needs a wall law with "
                               f"Einf > 0 (the ratio E0/Einf scales it)")
        ratio = float(np.max(np.asarray(law.E0) / np.asarray(law.Einf)))
        kw.update(K0=Kinf * ratio, Kinf=Kinf)
    else:
        h0, h1 = v["thickness"], v.get("thickness_distal", v["thickness"])
        kw["h0"] = cell_average(lambda x: h0 + (h1 - h0) * x / L, L, N)
    init = data.get("initial", {})
    p_init = v.get("p_init", init.get("p"))       # the vessel's own initial pressure first
    if p_init is not None:
        vv = Vessel(**kw)
        b = vv.build()
        A = tubelaw.area_from_pressure(np.full(N, float(p_init)), b["A0"], b["Kinf"], b["p0"],
                                       b["m"], b["n"])
        kw["A"] = A
        kw["p"] = np.full(N, float(p_init))
    if "q" in init:
        kw["q"] = float(init["q"])
    return Vessel(**kw)
