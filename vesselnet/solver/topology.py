"""Checks of how vessels are coupled, the chains of vessels glued by joins and the
connected domains they make with the junctions."""
from __future__ import annotations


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
