"""What a run reports: its failure (SimulationError) and its counts (RunInfo)."""
from __future__ import annotations

from dataclasses import dataclass


class SimulationError(RuntimeError):
    """The state became non-physical (A <= 0 or NaN), or a boundary node did not converge;
    the message names vessel, cell, position and time, or the node, its vessels and the
    residual.  Attributes: `vessels` (names of the vessels involved), `node` (the node's
    name, or None), `t` [s]."""

    def __init__(self, message: str, *, vessels=(), node: str | None = None,
                 t: float | None = None):
        super().__init__(message)
        self.vessels = list(vessels)
        self.node = node
        self.t = t


@dataclass
class RunInfo:
    """What :meth:`vesselnet.Solver.run` did: steps taken, the time reached [s], wall time [s]."""
    steps: int
    t: float
    wall_s: float
