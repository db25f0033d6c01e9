"""The flat cell layout: every vessel side by side in one array, two ghost cells per side.

A ghost cell j is an alias of a vessel cell src[j]: its periodic partner, the next cells of
a joined vessel, or the end cell of a transmissive or node end.  Every kernel loop does a
ghost's work by doing that of src[j] itself, so no synchronisation refreshes ghosts.

The static per-cell rows par[P_*, cell] (kernels/layout.py) are filled here, including the
WENO3 values of the wall parameters at faces and Gauss points (reconstructed once, like
the state, since they are variables of the augmented system with d/dt = 0; section 2.2),
and the per-cell constants of the time-step rule (section 4.1):

    dt = max( CFL dx / max|u +- c| ,  nu (dx / L)^2 Tbar )

The reconstruction scales make the variables dimensionless as in the paper's appendix
(section A.1): A by the mean area of the domain, q by A U and p by rho_bar U^2 with
U = L / Tbar and L the length of the domain.  The paper's domain is one vessel; a network's
is the connected 1D network (topology.domains: the vessels joined or meeting at nodes),
so all its vessels share one set of characteristic values, as one problem: L the sum of
their lengths, A their mean area over that length.  (Per chain of joined vessels instead,
a 3 mm segment had p scaled by 0.01 Pa and a 40 cm artery by 170 Pa, so the WENO weights'
epsilon meant something else in every vessel; docs/numerics.md.)
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels import layout as L
from ..model.weno import reconstruct_params
from ..units import RHO_PAPER
from .topology import domains

NG = 2             # ghost cells per side (the WENO3 stencil of a face needs two)
RHO_BAR = RHO_PAPER   # reference density of the dimensionless form [kg/m^3]
T_BAR = 1.0        # reference time [s]
CELL_ROWS = ("A0", "K0", "Kinf", "p0", "tau", "A", "q", "p")


@dataclass
class FlatLayout:
    """The flat arrays of a set of vessels (see the module docstring)."""
    ncells: int              # cells including ghosts
    src: np.ndarray          # (ncells,) i32
    par: np.ndarray          # (NPAR, ncells)
    st0: np.ndarray          # (NVAR, ncells): initial A, q, p


def ghost_sources(vessels: list, joins: list, ncells: int) -> np.ndarray:
    """src[j] for every cell; vessels carry their "offset" (first cell)."""
    src = np.arange(ncells)
    for v in vessels:
        o, N = v["offset"], v["ncells"]
        if v["bc"] == "periodic":
            src[o - NG:o] = np.arange(o + N - NG, o + N)
            src[o + N:o + N + NG] = np.arange(o, o + NG)
        else:
            src[o - NG:o] = o
            src[o + N:o + N + NG] = o + N - 1
    # joins: the ghosts beyond a joined end alias the next cells along the chain (through
    # a 1-cell vessel into the one after it); where the chain ends, its end cell
    after = {a: b for a, b in joins}
    before = {b: a for a, b in joins}

    def cells_after(vi):
        out, cur = [], after.get(vi)
        while cur is not None and len(out) < NG:
            v = vessels[cur]
            out += list(range(v["offset"], v["offset"] + v["ncells"]))
            cur = after.get(cur)
        return out

    def cells_before(vi):
        out, cur = [], before.get(vi)
        while cur is not None and len(out) < NG:
            v = vessels[cur]
            out = list(range(v["offset"], v["offset"] + v["ncells"])) + out
            cur = before.get(cur)
        return out
    for iv, v in enumerate(vessels):
        o, N = v["offset"], v["ncells"]
        nxt = cells_after(iv)
        for k in range(NG):
            if nxt:
                src[o + N + k] = nxt[min(k, len(nxt) - 1)]
        prv = cells_before(iv)
        for k in range(NG):
            if prv:
                src[o - 1 - k] = prv[max(len(prv) - 1 - k, 0)]
    return src.astype(np.int32)


GHOST_FLOOR = 0.5   # kernels/ghosts.py FLOOR: an extrapolated area or stiffness at least this


def node_ghost_values(vessels: list, joins: list, flat: dict, node_ends) -> None:
    """The wall parameters' ghosts beyond the node ends of each chain of joined vessels as
    linear extrapolations of its end cell and the next one along it, as the kernels read
    the state's (kernels/ghosts.py), written into every padded copy (the ghosts of a
    vessel in the chain that alias cells beyond the chain's end); `flat`: {key: per-cell
    values of the flat layout, ghosts aliased}, in place."""
    after = {a: b for a, b in joins}
    before = {b: a for a, b in joins}
    for first in range(len(vessels)):
        if first in before:
            continue
        chain, cur = [], first
        while cur is not None:
            chain.append(cur)
            cur = after.get(cur)
        cells = np.concatenate([np.arange(vessels[i]["offset"], vessels[i]["offset"]
                                          + vessels[i]["ncells"]) for i in chain])
        left, right = (first, -1) in node_ends, (chain[-1], 1) in node_ends
        if not (left or right) or len(cells) < 2:
            continue                          # copies (a one-cell chain has no neighbour)
        starts = np.cumsum([0] + [vessels[i]["ncells"] for i in chain])
        for key, positive in (("A0", True), ("K0", True), ("Kinf", True), ("p0", False)):
            x = flat[key][cells]
            lo = [_line(x[0], x[1], k, positive) if left else x[0] for k in (2, 1)]
            hi = [_line(x[-1], x[-2], k, positive) if right else x[-1] for k in (1, 2)]
            ext = np.concatenate([lo, x, hi])     # chain positions -2 .. len + 1
            for iv, s0 in zip(chain, starts):
                o = vessels[iv]["offset"]
                for k in range(-NG, vessels[iv]["ncells"] + NG):
                    pos = s0 + k
                    if pos < 0 or pos >= len(cells):
                        flat[key][o + k] = ext[min(max(pos, -2), len(cells) + 1) + 2]


def _line(v0, v1, k, positive):
    g = v0 + k * (v0 - v1)
    return max(g, GHOST_FLOOR * v0) if positive else g


def build_layout(vessels: list, joins: list, *, cfl: float, nu: float, weno_eps: float,
                 weno: str, node_ends=(), linear_ghosts: bool = True,
                 rates=None, members: int = 1, node_groups=(), speed_factors=None
                 ) -> FlatLayout:
    """Lay out built vessels (dicts of Vessel.build); sets each one's "offset" (its first
    cell in the flat array) and "scales" (its reconstruction scales A, q, p, those of its
    domain: see the module docstring; node_groups: the vessels at each node).  node_ends:
    the (vessel, side) pairs at boundary nodes, whose wall parameters' ghosts are linear
    extrapolations when linear_ghosts (kernels/ghosts.py).  rates: each vessel's multirate
    rate (solver/multirate.py; None: 1 for all); the vessels are laid out by rate (a
    stable sort), so that each rate's cells are one range; `members` > 1 (SIMD lanes,
    solver/lanes.py): within each member, whose cells stay one block.  speed_factors:
    per vessel, the factor of each cell's wave speed in the time-step rule (the end cells
    of joined vessels, solver/timestep.cell_speed_factors; None: 1)."""
    node_ends = set(node_ends)
    rates = [1] * len(vessels) if rates is None else list(rates)
    off = 0
    nv = len(vessels) // members
    for iv in sorted(range(len(vessels)), key=lambda i: (i // nv, rates[i])):
        v = vessels[iv]
        v["offset"] = off + NG
        off += v["ncells"] + 2 * NG
    n = off
    src = ghost_sources(vessels, joins, n)
    # per-cell values on the flat layout; ghosts take their source cell's values
    flat = {}
    for key in CELL_ROWS:
        arr = np.zeros(n)
        for v in vessels:
            arr[v["offset"]:v["offset"] + v["ncells"]] = v[key]
        flat[key] = arr[src]
    cell_values = {k: flat[k].copy() for k in ("A0", "K0")}
    if linear_ghosts:
        node_ghost_values(vessels, joins, flat, node_ends)
    domain = domains(len(vessels), joins, node_groups)
    members_of = {}
    for v, d in zip(vessels, domain):
        members_of.setdefault(d, []).append(v)
    domain_scales = {}
    for d, vs in members_of.items():
        domain_scales[d] = _domain_scales(vs)
        _check_scales(vs, domain_scales[d])
    par = np.zeros((L.NPAR, n))
    for iv, v in enumerate(vessels):
        o, N = v["offset"], v["ncells"]
        cols = slice(o - NG, o + N + NG)
        scales = domain_scales[domain[iv]]
        v["scales"] = scales
        padded = {k: flat[k][cols] for k in ("A0", "K0", "Kinf", "p0", "tau")}
        rpar = reconstruct_params(padded, scales, weno_eps, weno)
        P = np.zeros((L.NPAR, N + 2 * NG))
        for name, row in (("A0", L.P_A0), ("K0", L.P_K0), ("Kinf", L.P_KI), ("p0", L.P_P0)):
            for j in (L.AT_LEFT, L.AT_RIGHT, L.AT_GAUSS_M, L.AT_GAUSS_P):
                P[row + j, 1:-1] = rpar[name][j]   # cells 1..N+2 of the padded array
        P[L.P_TAU] = padded["tau"]
        P[L.P_M], P[L.P_N], P[L.P_RHO], P[L.P_INV_DX] = v["m"], v["n"], v["rho"], 1.0 / v["dx"]
        P[L.P_SA], P[L.P_SQ], P[L.P_SP] = (1.0 / x for x in scales)   # kernels multiply
        P[L.P_A0C], P[L.P_K0C] = cell_values["A0"][cols], cell_values["K0"][cols]
        P[L.P_DTPAR] = nu * (v["dx"] / v["length"]) ** 2 * T_BAR
        P[L.P_CFLDX] = cfl * v["dx"]
        if speed_factors is not None:
            P[L.P_CFLDX, NG:NG + N] /= speed_factors[iv]
        P[L.P_FRIC] = v["fric"]
        P[L.P_RATE] = rates[iv]
        par[:, cols] = P
    st0 = np.stack([flat["A"], flat["q"], flat["p"]])
    return FlatLayout(ncells=n, src=src, par=par, st0=st0)


def _domain_scales(members: list) -> tuple:
    """(A, q, p) reconstruction scales of one domain's vessels (the module docstring): its
    mean initial area over its length, the paper's mean[A(x, 0)]; a vessel's cells have one
    dx, so its part is the sum of its cells' areas times dx."""
    length = sum(v["length"] for v in members)
    Abar = float(sum(np.sum(v["A"]) * v["dx"] for v in members) / length)
    U = length / T_BAR
    return (Abar, Abar * U, RHO_BAR * U * U)


def _check_scales(members: list, scales: tuple) -> None:
    """ValueError naming the vessel that makes one domain's scales unusable (not finite or
    not positive): the one with the most extreme length or lumen of that domain."""
    if all(np.isfinite(x) and x > 0 for x in scales):
        return

    def extreme(v):
        logs = [abs(np.log10(x)) if np.isfinite(x) and x > 0 else np.inf
                for x in (v["length"], float(np.mean(v["A0"])))]
        return max(logs)
    v = max(members, key=extreme)
    where = f" (its network of {len(members)} vessels shares one set)" if len(members) > 1 else ""
    raise ValueError(f"vessel {v['name']!r}: its lumen ({np.mean(v['A0']):.3g} m^2) or "
                     f"length ({v['length']:.3g} m) is too small or too large to compute "
                     f"the reconstruction scales with{where}")


def locate(vessels: list, cell: int):
    """(vessel, cell index within it) of a flat cell; a ghost maps to its vessel's end cell."""
    for v in vessels:
        i = cell - v["offset"]
        if -NG <= i < v["ncells"] + NG:
            return v, min(max(i, 0), v["ncells"] - 1)
    raise IndexError(cell)
