"""Limits that protect a run from input it cannot be meant to have (sizes, memory).

The cell limit is checked before anything is allocated; VESSELNET_MAX_CELLS overrides it.
"""
from __future__ import annotations

import os

DEFAULT_MAX_CELLS = 2_000_000
# memory of one cell in the solver: 5 state slots x 3 variables, 15 residual rows, 29
# static rows (8 bytes each), index rows, and the host copies made while building
BYTES_PER_CELL = 8 * (5 * 3 + 15 + 29) * 3


def max_cells() -> int:
    """The most cells a run may have: VESSELNET_MAX_CELLS, else DEFAULT_MAX_CELLS."""
    raw = os.environ.get("VESSELNET_MAX_CELLS")
    if raw is None:
        return DEFAULT_MAX_CELLS
    try:
        value = int(float(raw))
    except ValueError:
        value = 0
    if value < 1:
        raise ValueError(f"VESSELNET_MAX_CELLS must be a positive integer, got {raw!r}")
    return value


def check_cells(ncells: int, what: str) -> None:
    """ValueError naming `what` when ncells passes the limit (with the memory it would take
    and how to raise the limit)."""
    limit = max_cells()
    if ncells > limit:
        gb = ncells * BYTES_PER_CELL / 1e9
        raise ValueError(f"{what} has {ncells:,} cells (about {gb:.3g} GB of memory), over the "
                         f"limit of {limit:,}; use a coarser mesh (dx), or raise the limit with "
                         f"VESSELNET_MAX_CELLS")
