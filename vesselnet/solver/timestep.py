"""The time-step rule on the host (NumPy twin of kernels/timestep.py), for planning runs.

    dt = min over cells of max( CFL dx / (f |u| + f c) ,  nu (dx / L)^2 Tbar )

with the wave speed c of the instantaneous modulus (paper section 4.1) and f = 1 but in
the end cells of joined vessels (join_speed_factors).  The kernels apply the same rule
every step (f folded into their CFL dx, solver/layout.py); this one serves the host
before a run (multirate rates, ensemble grouping, summaries).
"""
from __future__ import annotations

import numpy as np

from ..kernels.dot import GL_S                 # the DOT path's Gauss-Legendre nodes on [0, 1]
from ..model import tubelaw
from ..model.nodes import LUMPED_KINDS
from .layout import T_BAR


# the CFL number of a run that names none: 1 where no 0D part is coupled (open networks: the
# same errors as at 0.9 and 10% fewer steps, with at least 1.25x from every stability limit
# measured), the paper's 0.9 with one (a heart's valve opens and closes within a step, so
# the step counts there); docs/numerics.md, section "The CFL number"
CFL_OPEN, CFL_LUMPED = 1.0, 0.9


def default_cfl(nodes) -> float:
    """The CFL number of a run on vessels with these nodes (model.nodes.Node) that names
    none: CFL_LUMPED if any node is a lumped (0D) item or a vessel end coupled to one, else
    CFL_OPEN."""
    return CFL_LUMPED if any(nd.kind in LUMPED_KINDS for nd in nodes) else CFL_OPEN


def check_cfl(cfl, what: str = "cfl"):
    """cfl if it is a CFL number this scheme takes, in (0, 1] (docs/numerics.md: the
    stability limits measured), else ValueError naming `what`."""
    if not (0 < cfl <= 1):
        raise ValueError(f"{what} must be in (0, 1], got {cfl!r}")
    return cfl


def cfl_time_step(built: list, cfl: float, nu: float = 0.0, joins=()) -> float:
    """The time step of the state of built vessels (dicts of Vessel.build) with these
    joins (pairs (a, b): a's outlet joined to b's inlet)."""
    return min([np.inf] + vessel_time_steps(built, cfl, nu, joins))


def vessel_time_steps(built: list, cfl: float, nu: float = 0.0, joins=()) -> list:
    """The time step each built vessel would allow on its own (the rule above over its
    cells); one global step is their minimum, so the vessel with the smallest sets the pace
    of every cell of the network."""
    out = []
    for b, fac in zip(built, cell_speed_factors(built, joins)):
        c = tubelaw.wave_speed(b["A"], b["A0"], b["K0"], b["m"], b["n"], b["rho"])
        hyp = cfl * b["dx"] / ((np.abs(b["q"] / b["A"]) + c) * fac)
        out.append(float(np.min(np.maximum(hyp, nu * (b["dx"] / b["length"]) ** 2 * T_BAR))))
    return out


def join_speed_factors(built: list, joins) -> np.ndarray:
    """(vessels, 2): how much faster than a vessel's own waves those are that the scheme
    carries across the face of its first (column 0) and last cell (column 1) with the
    vessel joined there; 1 where it has no join.

    A join is an interior face of the scheme: its DOT fluctuations integrate the system
    matrix along the straight path between the two cells' states and wall parameters
    (kernels/dot.py), so across a jump in stiffness (a stent, E x 100) the path's wave
    speeds reach the stiffer side's, and the softer cell, stepping by its own wave speed,
    took them at several times its CFL number: thoracic_aorta_stented on the pulse mesh
    at 35 to 55 cells per wavelength, where the soft cells step near CFL 0.9, blew up
    within 0.03 s (a viscoelastic wall; elastic ones swung to -500 mmHg).  The factor is
    the mean over the DOT's two Gauss points of the wave speed at rest along the path over
    the cell's own, sqrt(K0(s) / K0_cell) with K0 linear along it (c^2 = K0 (m - n) / rho
    at rest, and a join has one law on both sides), at least 1: 6.8 on the soft side of
    a 100-fold stiffer stent, 1 on the stiff side, at most 1.07 at ADAN56's 16 joins and
    1.44 at ADAN86's 53."""
    f = np.ones((len(built), 2))
    for a, b in joins:
        Ka, Kb = float(built[a]["K0"][-1]), float(built[b]["K0"][0])
        for vi, col, Kc in ((a, 1, Ka), (b, 0, Kb)):
            lam = float(np.mean([np.sqrt(max(Ka + s * (Kb - Ka), 0.0) / Kc) for s in GL_S]))
            f[vi, col] = max(f[vi, col], lam)
    return f


def cell_speed_factors(built: list, joins) -> list:
    """Per built vessel, the factor f of the rule above for each of its cells."""
    out = []
    for b, (f0, f1) in zip(built, join_speed_factors(built, joins)):
        fac = np.ones(int(b["ncells"]))
        fac[0] = f0
        fac[-1] = max(fac[-1], f1)
        out.append(fac)
    return out
