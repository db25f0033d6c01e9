"""Multirate stepping on the host: each vessel's rate, the nodes whose ends step at different
rates (and the end that takes their mass imbalance), and the cells of each rate.

A vessel's rate r is the power of two of base steps it takes per step (kernels/multirate.py):
the largest with r d <= dt_own, where dt_own is the step its own cells allow in the initial
state (solver/timestep.py) and the base step d the one that needs the fewest cell-steps
(choose_rates), at most MAX_RATE; a chain of joined vessels takes its smallest member's
rate (its cells read across the joins), after the joins between vessels of different rates
have been made junctions (split_joins).  The rates only decide how the work is shared out: every cell's step
stays within its own CFL limit whatever they are, because the base step is the smallest of
the cells' CFL steps over their rates, recomputed every macro step (kernels/timestep.py):
no margin for the wave speeds growing with the pressure is needed (one would scale every
candidate alike and leave the rates as they are).
"""
from __future__ import annotations

import numpy as np

from ..kernels import layout as L
from .layout import NG
from .topology import apply_split, chains, split_wall_jumps
from .timestep import vessel_time_steps

MAX_RATE = 1 << (L.NLEVELS - 1)
# a base step's work besides its cells, in cell-steps: it stands for the node solves too
# (ADAN56 on one thread: a cell-step ~0.35 us, a node solve ~0.3-0.45 us per node and
# stage, the rest of a base step ~1 us); 5 plus 2 per node end-solve chose smaller base
# steps and more cell-steps at the same speed (docs/performance.md)
STEP_CELLS = 40
# the rates of the ends at one node differ by at most NODE_RATIO, by SLOW_RATIO where two
# one-cell vessels or a vessel at the heart meet at the node: at 2 everywhere, a short
# vessel's step held its neighbours' back in a cascade (ADAN56 with its one-cell aortic
# segments given two cells: 299k instead of 279k cell-steps per cycle at N = 16,
# docs/numerics.md); 4 failed between two one-cell aortic segments and between the
# ascending aorta at the aortic valve and the next segment (ADAN86's closed loops), whose
# states change within a few steps of the fast side; 4 beside a single one-cell vessel
# runs (every bundled network on 11 meshes, random trees) with the same errors and 8%
# fewer cell-steps on ADAN56 at N = 16 than 2 there
NODE_RATIO = 4
SLOW_RATIO = 2


def node_groups(nodes: list) -> list:
    """The vessels at each node with more than one end (junctions)."""
    return [[vi for vi, _side in nd.ends] for nd in nodes if len(nd.ends) > 1]


SMOOTH_LAWS = ("link", "resistor")      # coupled elements whose flow has no state or switch


def lumped_vessels(nodes: list) -> set:
    """The vessels that step with the base step because an end of theirs meets the 0D part
    where its state changes fast: a coupled end at a heart chamber, or through a valve or an
    inertial (rl) element, and an RCR draining into a chamber.  Ends at compliance
    compartments (venules, veins) through a link or a resistor, and RCRs draining into
    them, step at their own rate (kernels/multirate.py)."""
    out = set()
    for nd in nodes:
        if nd.kind == "coupled":
            a = nodes[nd.lump["a"]]
            fast = a.lump["law"] == "chamber" or nd.lump["law"] not in SMOOTH_LAWS
        elif nd.kind == "rcr" and nd.drain >= 0:
            fast = nodes[nd.drain].lump["law"] == "chamber"
        else:
            continue
        if fast:
            out.update(vi for vi, _side in nd.ends)
    return out


def node_ratio(group, cells, pinned=()) -> int:
    """The largest ratio of the rates of the ends at one node (the vessels `group`, their
    `cells`): NODE_RATIO, or SLOW_RATIO where two one-cell vessels or one of `pinned` (the
    vessels at the heart, lumped_vessels) meet at it."""
    one_cell = sum(1 for i in group if cells[i] < 2)
    return SLOW_RATIO if one_cell >= 2 or any(i in pinned for i in group) else NODE_RATIO


def _smooth(rates: np.ndarray, limits: list) -> np.ndarray:
    """Lower rates until the vessels of each group of `limits` (group, ratio) differ by at
    most that ratio: node_ratio at a node (its slowest ends then extrapolate the fastest by
    at most that many of their steps), 1 along a chain of joined vessels (its cells read
    across the joins)."""
    changed = True
    while changed:
        changed = False
        for g, ratio in limits:
            lo = min(rates[i] for i in g)
            for i in g:
                if rates[i] > ratio * lo:
                    rates[i] = ratio * lo
                    changed = True
    return rates


def choose_rates(built: list, joins: list, cfl: float, nu: float, max_rate: int = MAX_RATE,
                 pinned=(), groups=()) -> list:
    """The rate of every built vessel (see the module docstring): for each candidate base
    step d (a vessel's own step over a power of two), every vessel takes the largest rate r
    with r d <= dt_own, and the candidate with the fewest cell-steps per unit of
    time wins, sum(cells / r) / d, with STEP_CELLS cells' worth added for the fixed work of
    each base step (node loops, barriers).  `pinned` vessels (lumped_vessels) take rate 1;
    the vessels of each of `groups` (the vessels at one node) differ by at most node_ratio
    (NODE_RATIO; SLOW_RATIO where two one-cell vessels or a pinned one are among them),
    and a chain of joined vessels shares one rate."""
    pinned = set(pinned)
    dts = np.array(vessel_time_steps(built, cfl, nu, joins))
    cells = np.array([b["ncells"] for b in built], float)
    members = {}
    for i, c in enumerate(chains(len(built), joins)):
        members.setdefault(c, []).append(i)
    chain_groups = [g for g in members.values() if len(g) > 1]
    limits = ([(g, node_ratio(g, cells, pinned)) for g in groups]
              + [(g, 1) for g in chain_groups])
    best = None
    for d in sorted({float(t) / (1 << k) for t in dts for k in range(L.NLEVELS)}):
        if d > dts.min():
            continue                       # the vessel with the smallest step sets d at most
        rates = np.minimum(2.0 ** np.floor(np.log2(dts / d) + 1e-12), max_rate)
        rates[list(pinned)] = 1.0
        rates = _smooth(rates, limits)
        rates, d = rates / rates.min(), d * rates.min()      # the fastest at rate 1
        cost = float((np.sum(cells / rates) + STEP_CELLS) / d)
        if best is None or cost < best[0] * (1.0 - 1e-12):
            best = (cost, rates)
    return [int(r) for r in best[1]]


def check_options(lanes: int, members: int, linear_ghosts: bool) -> None:
    """Refuse what multirate stepping does not cover yet, with one line each (in SIMD
    lanes, the kernels' cells must be one member's, laid out by rate: one vector)."""
    if lanes and members != lanes:
        raise ValueError(f"multirate stepping in SIMD lanes takes one vector of members "
                         f"(members = lanes = {lanes}), got {members} members")
    if not linear_ghosts:
        raise ValueError("multirate stepping needs node_ghosts='linear'")


def setup(built: list, joins: list, nodes: list, cfl: float, nu: float, given=None,
          members: int = 1) -> tuple:
    """(joins, nodes, rates) of a Solver's multirate run.  given: the rates of a plan made
    elsewhere, one per vessel (an ensemble's base network: every member steps alike, in
    whatever batch it runs), checked (check_rates); else plan().  members > 1 (SIMD lanes):
    the members are copies of one topology and step with the rates of member 0's plan,
    which must split no join (the ensemble splits them in every member beforehand)."""
    if given is not None:
        rates = check_rates(built, joins, nodes, given)
        return list(joins), list(nodes), rates
    if members == 1:
        return plan(built, joins, nodes, cfl, nu)
    nv, nn = len(built) // members, len(nodes) // members
    joins0 = [j for j in joins if j[0] < nv]
    _j, nodes0, rates0 = plan(built[:nv], joins0, nodes[:nn], cfl, nu)
    if len(nodes0) != nn:
        raise ValueError("lanes and multirate: the joins between vessels of different rates "
                         "must be made junctions first (vesselnet.run.ensemble does it)")
    return list(joins), list(nodes), list(rates0) * members


def check_rates(built: list, joins: list, nodes: list, given) -> list:
    """The given rates as ints, or ValueError: one per vessel, powers of two up to
    MAX_RATE, equal across every join, within node_ratio at every node, 1 at the
    vessels of lumped_vessels (the rules plan() follows)."""
    rates = list(given)
    if len(rates) != len(built):
        raise ValueError(f"multirate: {len(rates)} rates given for {len(built)} vessels")
    for v, r in zip(built, rates):
        if not (isinstance(r, (int, np.integer)) and 1 <= r <= MAX_RATE and r & (r - 1) == 0):
            raise ValueError(f"multirate: vessel {v['name']!r}: rate {r!r} is not a power of "
                             f"two from 1 to {MAX_RATE}")
    for a, b in joins:
        if rates[a] != rates[b]:
            raise ValueError(f"multirate: vessels {built[a]['name']!r} and {built[b]['name']!r} "
                             f"are joined but have rates {rates[a]} and {rates[b]}")
    cells = [b["ncells"] for b in built]
    pinned = lumped_vessels(nodes)
    for nd in nodes:
        rs = [rates[vi] for vi, _side in nd.ends]
        ratio = node_ratio([vi for vi, _side in nd.ends], cells, pinned)
        if rs and max(rs) > ratio * min(rs):
            raise ValueError(f"multirate: the ends at node {nd.name!r} have rates {rs}: they "
                             f"may differ by a factor of {ratio} at most")
    for vi in pinned:
        if rates[vi] != 1:
            raise ValueError(f"multirate: vessel {built[vi]['name']!r} meets the 0D part "
                             f"where it changes fast and steps with the base step (rate 1)")
    return [int(r) for r in rates]


def plan(built: list, joins: list, nodes: list, cfl: float, nu: float) -> tuple:
    """(joins, nodes, rates) of a multirate run: the joins between vessels of different
    rates split into junctions (split_joins), then every vessel's rate (choose_rates), the
    vessels at the heart pinned to the base step and the ends of a node within node_ratio.
    The joins to a one-cell vessel across a jump in the wall are junctions already
    (topology.split_wall_jumps; the Solver makes them so at any stepping)."""
    joins, nodes = split_wall_jumps(built, joins, nodes)
    joins, nodes = split_joins(built, joins, nodes, cfl, nu)
    rates = choose_rates(built, joins, cfl, nu, pinned=lumped_vessels(nodes),
                         groups=node_groups(nodes))
    return joins, nodes, rates


def split_joins(built: list, joins: list, nodes: list, cfl: float, nu: float) -> tuple:
    """(joins, nodes): the joins whose two vessels would step at different rates become
    junctions (a node with their two ends, the file format's coupling "riemann").  A join's
    cells read across it, so a chain of joined vessels steps at its slowest member's rate; a
    junction couples its ends through the node solve and lets each keep its own rate, as at
    any node.  The rates that decide are those the vessels would take if every join were
    such a node.  ADAN56 on the pulse mesh (N = 21): 6 of its 16 joins, 14% fewer cell-steps,
    the same errors (0.239 / 0.393% median / worst against 0.239 / 0.397%)."""
    if not joins:
        return list(joins), list(nodes)
    free = choose_rates(built, [], cfl, nu, pinned=lumped_vessels(nodes),
                        groups=node_groups(nodes) + [list(j) for j in joins])
    split = [(a, b) for a, b in joins if free[a] != free[b]]
    return apply_split([v["name"] for v in built], joins, nodes, split)


def base_plan(built: list, joins: list, nodes: list, cfl: float, nu: float) -> dict:
    """An ensemble's multirate plan, made once on its base network and applied to every
    member (run/ensemble.py), so that a member steps alike in whatever batch it runs:
    {"split": the joins made junctions, "rates": one per vessel}.  Any rates are stable
    (the base step is the smallest of the cells' CFL steps over their rates, per member);
    a member far from the base network only steps less efficiently."""
    kept, _nodes, rates = plan(built, joins, nodes, cfl, nu)
    kept = set(kept)
    return {"split": [tuple(j) for j in joins if tuple(j) not in kept],
            "rates": [int(r) for r in rates]}


def sink_ends(built: list, nodes: list, rates: list) -> list:
    """At each node whose ends step at different rates, the position (in the node's ends)
    of its sink end, the end whose cell may be one that join ghosts repeat and that takes
    the node's whole mass imbalance where none of its slowest ends can share it
    (mark_nodes, kernels/multirate.py); -1 at the other nodes.  The sink is the end whose
    end cell holds the most blood (A0 dx), so that the correction moves its area and
    pressure least, of the ends whose cell no
    earlier node has taken where there is one (a one-cell vessel between two such nodes), so
    that two nodes rarely correct one cell (they may: the corrections run one after the
    other).  (The slowest end, chosen before, was often a thin side branch beside
    the aorta, an intercostal artery with 1/50 of its area: the correction, fifty times
    larger there for the blood the cell holds, made ADAN56's closed loop blow up above CFL
    1.1; docs/numerics.md.)  Every scaling of an ensemble's variants (run/variants.py) scales
    all cells' A0 dx alike, so its members choose the same ends as the base network; SIMD
    lanes check that their members do (solver/lanes.py)."""
    out, taken = [], set()
    for nd in nodes:
        if len({rates[vi] for vi, _side in nd.ends}) < 2:
            out.append(-1)
            continue

        def end_cell(j):
            vi, side = nd.ends[j]
            return vi, (built[vi]["ncells"] - 1 if side > 0 else 0)

        def key(j):
            vi, cell = end_cell(j)
            return end_cell(j) not in taken, float(built[vi]["A0"][cell]) * built[vi]["dx"]
        best = max(range(len(nd.ends)), key=key)
        taken.add(end_cell(best))
        out.append(best)
    return out


def mark_nodes(built: list, nodes: list, end_of: dict, rates: list, ends: np.ndarray,
               node_i: np.ndarray, src: np.ndarray, bf: np.ndarray) -> int:
    """Every end's rate (ends row END_RATE), the nodes between a vessel of rate > 1 and the
    0D part (node_i row NI_MR_LUMP) and, at each node whose ends have different rates,
    its sink end (node_i row NI_SINK; sink_ends),
    with the ghost cells that repeat the sink's cell (src and bf of the flat layout: across
    a join; node-end ghosts are never read), which the correction must keep equal to it,
    and the ends whose cells share the node's imbalance (ends row END_SHARE,
    kernels/multirate.py): those of the slowest rate whose cell no ghost repeats (in a fast
    end's cell the correction and the next imbalance fed each other: a split join of two
    arteries at rates 1 and 2, and PWDB-116's celiac junction at N = 60, blew up at CFL 0.9).
    Where none is left the sink's cell takes it all, as before.
    Returns the number of such nodes."""
    nmixed = 0
    sinks = sink_ends(built, nodes, rates)
    repeats = _repeats(src, bf)
    for k, nd in enumerate(nodes):
        idx = [end_of[(vi, side)] for vi, side in nd.ends]
        for (vi, side), e in zip(nd.ends, idx):
            ends[L.END_RATE, e] = rates[vi]
        if (nd.kind == "coupled" or (nd.kind == "rcr" and nd.drain >= 0)) and \
                rates[nd.ends[0][0]] > 1:
            node_i[L.NI_MR_LUMP, k] = 1
        j = sinks[k]
        if j < 0:                        # the ends step at one rate
            continue
        node_i[L.NI_SINK, k] = idx[j]
        ghosts = repeats.get(int(ends[L.END_CELL, idx[j]]), [])
        if len(ghosts) > L.NSINK_G:      # two per joined side at most (NG = 2)
            raise AssertionError(f"cell {ends[L.END_CELL, idx[j]]} repeated by {len(ghosts)} "
                                 f"ghosts")
        node_i[L.NI_SINK_G:L.NI_SINK_G + L.NSINK_G, k] = (ghosts + [-1] * L.NSINK_G)[:L.NSINK_G]
        slowest = max(rates[vi] for vi, _side in nd.ends)
        for (vi, _side), e in zip(nd.ends, idx):
            ends[L.END_SHARE, e] = int(rates[vi] == slowest
                                       and int(ends[L.END_CELL, e]) not in repeats)
        if not any(ends[L.END_SHARE, e] for e in idx):
            ends[L.END_SHARE, idx[j]] = 1
        nmixed += 1
    return nmixed


def _repeats(src: np.ndarray, bf: np.ndarray) -> dict:
    """{cell: the ghost cells that repeat it and are read (across a join)}, for every cell
    that has any, found in one pass over the flat layout."""
    out = {}
    for g in np.flatnonzero((src != np.arange(len(src))) & (bf[0] != L.GHOST_SKIP)):
        out.setdefault(int(src[g]), []).append(int(g))
    return out


def level_starts(built: list, rates: list, ncells: int, members: int = 1) -> list:
    """The first flat cell of each level (rate 2^lv) and the end: the vessels are laid
    out by rate (solver/layout.py), each with its ghost cells; members > 1 (SIMD lanes):
    those of member 0, whose cells are the kernels' (each member laid out by rate)."""
    nv = len(built) // members
    built, rates, ncells = built[:nv], rates[:nv], ncells // members
    starts = []
    for lv in range(L.NLEVELS):
        cells = [v["offset"] - NG for v, r in zip(built, rates) if r == 1 << lv]
        starts.append(min(cells) if cells else None)
    out = [0] * (L.NLEVELS + 1)
    out[L.NLEVELS] = ncells
    for lv in range(L.NLEVELS - 1, -1, -1):
        out[lv] = starts[lv] if starts[lv] is not None else out[lv + 1]
    return out


def node_work(nodes: list, rates: list, nmicro: int) -> list:
    """Each node's share of a macro step's node work, to share the nodes out between the
    fused workers: its ends times the solves it takes.  At the first stage one solve
    serves every rate that starts a step (kernels/nodes.py), so nmicro / r_min of them;
    at the other two, one per step of each rate of its ends, nmicro / r each."""
    work = []
    for nd in nodes:
        rs = {rates[vi] for vi, _side in nd.ends}
        if not rs:                     # a lumped item: no vessel end
            work.append(0)
            continue
        work.append(len(nd.ends) * (nmicro // min(rs) + 2 * sum(nmicro // r for r in rs)))
    return work


def describe(solver, own: dict) -> str:
    """What multirate stepping (vesselnet run's default) makes of a single-rate solver's
    vessels, at rest (own: Solver.vessel_time_steps()): the vessels at each rate and the
    cell-steps against one global step."""
    _joins, _nodes, rates = plan(solver.vessels, solver.joins, solver.nodes, solver.cfl,
                                 solver.nu)
    names = [v["name"] for v in solver.vessels]
    cells = {v["name"]: v["ncells"] for v in solver.vessels}
    base = min(own[k] / r for k, r in zip(names, rates))
    multi = sum(cells[k] / (r * base) for k, r in zip(names, rates))
    single = sum(cells.values()) / min(own.values())
    levels = ", ".join(f"{n} at rate {r}" for r, n in per_rate(rates).items())
    return (f"(vesselnet run's default): vessels {levels} (a rate r vessel steps every r base "
            f"steps); {multi / single:.2f} of the cell-steps of one global step")


def per_rate(rates) -> dict:
    """{rate: vessels at that rate}, by rate."""
    counts = {}
    for r in rates:
        counts[int(r)] = counts.get(int(r), 0) + 1
    return dict(sorted(counts.items()))
