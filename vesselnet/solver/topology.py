"""Checks of how vessels are coupled, and the chains of vessels glued by joins."""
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
    """Vessel index -> chain id (vessels glued by joins share reconstruction scales)."""
    parent = list(range(nvessels))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i
    for a, b in joins:
        parent[root(a)] = root(b)
    return [root(i) for i in range(nvessels)]
