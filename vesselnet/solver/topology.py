"""Checks of how vessels are coupled, the chains of vessels glued by joins and the
connected domains they make with the junctions, and the joins solved as junctions."""
from __future__ import annotations

from ..model.nodes import Node

# a join where the wall's area or stiffness changes by more than this factor is a jump: a
# one-cell vessel there is coupled through a junction instead (wall_jump_joins)
WALL_JUMP = 1.5


def end_name(side: int) -> str:
    """'outlet' for side +1 (the vessel ends there), 'inlet' for -1."""
    return "outlet" if side > 0 else "inlet"


def check_topology(vessels: list, joins: list, nodes: list) -> None:
    """ValueError unless every join and node refers to existing vessel ends, joined vessels
    share m, n and rho, no end is coupled twice and no periodic vessel has a node.
    `vessels` are built vessels (dicts of Vessel.build)."""
    nv = len(vessels)
    used = {}
    for a, b in joins:
        for i in (a, b):
            if not (0 <= i < nv):
                raise ValueError(f"join ({a}, {b}): no vessel {i}")
        va, vb = vessels[a], vessels[b]
        for key in ("m", "n", "rho"):
            if va[key] != vb[key]:
                raise ValueError(f"join of {va['name']!r} and {vb['name']!r}: {key} differs "
                                 f"({va[key]} vs {vb[key]}); couple them with a junction")
        for end in ((a, +1), (b, -1)):
            if end in used:
                raise ValueError(f"vessel {vessels[end[0]]['name']!r}: its "
                                 f"{end_name(end[1])} is coupled twice")
            used[end] = "join"
    for nd in nodes:
        for vi, side in nd.ends:
            if not (0 <= vi < nv) or side not in (-1, 1):
                raise ValueError(f"node {nd.name!r}: bad vessel end ({vi}, {side})")
            if (vi, side) in used:
                raise ValueError(f"vessel {vessels[vi]['name']!r}: its {end_name(side)} is "
                                 f"coupled twice")
            if vessels[vi]["bc"] == "periodic":
                raise ValueError(f"vessel {vessels[vi]['name']!r} is periodic and "
                                 f"cannot have boundary nodes")
            used[(vi, side)] = nd.name


def wall_jump_joins(vessels: list, joins: list) -> list:
    """The joins (a, b) with a one-cell vessel on either side across a jump in the wall
    (A0 or K0 of the two cells facing each other differing by more than a factor
    WALL_JUMP), which split_wall_jumps makes junctions.  Across a join the cells read each
    other (their reconstructions and the ghosts beyond a node end are lines through the
    neighbouring cells, kernels/ghosts.py); a one-cell vessel's only neighbour along the
    chain is then the other vessel's cell, and where the wall jumps, lines through it are
    wrong by the jump: random trees with a one-cell vessel 50 to 120 times stiffer than the
    one joined to it failed next to it (benchmarks/random_networks.py, seeds 1021, 1025,
    1036, 1075).  A junction couples the two by the node solve instead, as at any
    branching, and the one-cell vessel keeps copies of its cell beyond its ends.  Smooth
    joins stay joins (a vessel cut into joined pieces is still exactly one vessel).
    `vessels`: built vessels (Vessel.build)."""
    out = []
    for a, b in joins:
        va, vb = vessels[a], vessels[b]
        if int(va["ncells"]) != 1 and int(vb["ncells"]) != 1:
            continue
        ratios = [float(va[k][-1]) / float(vb[k][0]) for k in ("A0", "K0")]
        if any(not (1.0 / WALL_JUMP <= r <= WALL_JUMP) for r in ratios):
            out.append((a, b))
    return out


def apply_split(names: list, joins: list, nodes: list, split: list) -> tuple:
    """(joins, nodes) with the joins (a, b) of `split` made junctions (a's outlet meets b's
    inlet, the file format's coupling "riemann"), appended to the nodes; names: the
    vessels' names."""
    split = {tuple(j) for j in split}
    keep = [tuple(j) for j in joins if tuple(j) not in split]
    added = [Node(f"join {names[a]} - {names[b]}", "junction", [(a, 1), (b, -1)]).check()
             for a, b in (tuple(j) for j in joins) if (a, b) in split]
    return keep, list(nodes) + added


def split_wall_jumps(vessels: list, joins: list, nodes: list) -> tuple:
    """(joins, nodes) with the joins of wall_jump_joins made junctions."""
    return apply_split([v["name"] for v in vessels], joins, nodes,
                       wall_jump_joins(vessels, joins))


def chains(nvessels: int, joins: list) -> list:
    """Vessel index -> chain id (vessels glued by joins: their cells read across)."""
    return _components(nvessels, [tuple(j) for j in joins])


def domains(nvessels: int, joins: list, node_groups=()) -> list:
    """Vessel index -> domain id: the vessels connected through joins and through the nodes
    whose ends they share (node_groups: the vessels at each node), i.e. one connected 1D
    network (its vessels share the reconstruction scales, solver/layout.py).  An ensemble's
    members, stacked in one solver, are domains of their own."""
    pairs = [tuple(j) for j in joins]
    for g in node_groups:
        pairs += [(g[0], vi) for vi in g[1:]]
    return _components(nvessels, pairs)


def _components(n: int, pairs: list) -> list:
    """Index -> the root of its connected component of the graph with edges `pairs`."""
    parent = list(range(n))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    for a, b in pairs:
        parent[root(a)] = root(b)
    return [root(i) for i in range(n)]
