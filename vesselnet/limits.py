"""Limits that protect a run from input it cannot be meant to have (sizes, memory).

The cell limit is checked before anything is allocated; VESSELNET_MAX_CELLS overrides it.
The step limit is checked before a run starts: a vessel of a micrometre sets a time step
that would take days per cycle; VESSELNET_MAX_STEPS_PER_CYCLE overrides it.
"""
from __future__ import annotations

import os

DEFAULT_MAX_CELLS = 2_000_000
DEFAULT_MAX_STEPS_PER_CYCLE = 10_000_000     # ADAN56 at openBF's mesh: 8,675
# memory of one cell in the solver: 5 state slots x 3 variables, 15 residual rows, 29
# static rows (8 bytes each), index rows, and the host copies made while building
BYTES_PER_CELL = 8 * (5 * 3 + 15 + 29) * 3


def _limit(name: str, default: int) -> int:
    """The environment variable `name` as a positive integer, else `default`."""
    raw = os.environ.get(name)
    if raw is None:
        return default
    try:
        value = int(float(raw))
    except ValueError:
        value = 0
    if value < 1:
        raise ValueError(f"{name} must be a positive integer, got {raw!r}")
    return value


def max_cells() -> int:
    """The most cells a run may have: VESSELNET_MAX_CELLS, else DEFAULT_MAX_CELLS."""
    return _limit("VESSELNET_MAX_CELLS", DEFAULT_MAX_CELLS)


def check_steps(steps_per_cycle: float, what: str) -> None:
    """ValueError when a run would take more time steps per cycle than the limit
    (VESSELNET_MAX_STEPS_PER_CYCLE, else DEFAULT_MAX_STEPS_PER_CYCLE); `what` says what sets
    the step."""
    limit = _limit("VESSELNET_MAX_STEPS_PER_CYCLE", DEFAULT_MAX_STEPS_PER_CYCLE)
    if not steps_per_cycle <= limit:
        raise ValueError(f"the run would take {steps_per_cycle:.3g} time steps per cycle, over "
                         f"the limit of {limit:,}: {what}; check that vessel's length and "
                         f"wall, or raise the limit with VESSELNET_MAX_STEPS_PER_CYCLE")


def check_cells(ncells: int, what: str) -> None:
    """ValueError naming `what` when ncells passes the limit (with the memory it would take
    and how to raise the limit)."""
    limit = max_cells()
    if ncells > limit:
        gb = ncells * BYTES_PER_CELL / 1e9
        raise ValueError(f"{what} has {ncells:,} cells (about {gb:.3g} GB of memory), over the "
                         f"limit of {limit:,}; use a coarser mesh (dx), or raise the limit with "
                         f"VESSELNET_MAX_CELLS")
