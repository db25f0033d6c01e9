"""Multirate stepping on the host: each vessel's rate, the nodes whose ends step at different
rates (and the end that takes their mass imbalance), and the cells of each rate.

A vessel's rate r is the power of two of base steps it takes per step (kernels/multirate.py):
the largest with r dt_min <= dt_own / MARGIN, where dt_own is the step its own cells allow
in the initial state (solver/timestep.py) and dt_min the smallest of those, at most
MAX_RATE; a chain of joined vessels takes its smallest member's rate (its cells read
across the joins).  The rates only decide how the work is shared out: every cell's step
stays within its own CFL limit whatever they are, because the base step is the smallest of
the cells' CFL steps over their rates (kernels/timestep.py).  MARGIN leaves room for the
wave speeds to grow with the pressure during the run.
"""
from __future__ import annotations

import math

import numpy as np

from ..kernels import layout as L
from .layout import NG
from .topology import chains
from .timestep import vessel_time_steps

MAX_RATE = 1 << (L.NLEVELS - 1)
MARGIN = 1.25


def choose_rates(built: list, joins: list, cfl: float, nu: float, margin: float = MARGIN,
                 max_rate: int = MAX_RATE) -> list:
    """The rate of every built vessel (see the module docstring)."""
    dts = vessel_time_steps(built, cfl, nu)
    dmin = min(dts)
    rates = []
    for d in dts:
        k = int(math.floor(math.log2(max(d / (dmin * margin), 1.0)) + 1e-12))
        rates.append(min(1 << k, max_rate))
    chain = chains(len(built), joins)
    low = {}
    for i, c in enumerate(chain):
        low[c] = min(low.get(c, max_rate), rates[i])
    return [low[chain[i]] for i in range(len(built))]


def mark_nodes(built: list, nodes: list, end_of: dict, rates: list, ends: np.ndarray,
               node_i: np.ndarray) -> int:
    """Every end's rate (ends row END_RATE) and, at each node whose ends have different
    rates, its sink end (node_i row NI_SINK): the slowest, and of those the one whose end
    cell holds most blood.  Returns the number of such nodes."""
    nmixed = 0
    for k, nd in enumerate(nodes):
        idx = [end_of[(vi, side)] for vi, side in nd.ends]
        for (vi, side), e in zip(nd.ends, idx):
            ends[L.END_RATE, e] = rates[vi]
        if len({rates[vi] for vi, _side in nd.ends}) > 1:
            def size(pair):
                vi, side = pair
                v = built[vi]
                cell = v["ncells"] - 1 if side > 0 else 0
                return (rates[vi], float(v["A0"][cell]) * v["dx"])
            best = max(range(len(nd.ends)), key=lambda j: size(nd.ends[j]))
            node_i[L.NI_SINK, k] = idx[best]
            nmixed += 1
    return nmixed


def level_starts(built: list, rates: list, ncells: int) -> list:
    """The first flat cell of each level (rate 2^lv) and the end: the vessels are laid
    out by rate (solver/layout.py), each with its ghost cells."""
    starts = []
    for lv in range(L.NLEVELS):
        cells = [v["offset"] - NG for v, r in zip(built, rates) if r == 1 << lv]
        starts.append(min(cells) if cells else None)
    out = [0] * (L.NLEVELS + 1)
    out[L.NLEVELS] = ncells
    for lv in range(L.NLEVELS - 1, -1, -1):
        out[lv] = starts[lv] if starts[lv] is not None else out[lv + 1]
    return out
