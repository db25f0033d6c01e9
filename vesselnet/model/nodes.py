"""Boundary nodes as the solver sees them (plain Python, validated, SI units).

A node couples vessel ends.  An end is (vessel index, side) with side +1 when the vessel
ends at the node (its outlet) and -1 when it starts there (its inlet).  The kinds:

  junction    any number of ends; mass conservation and continuity of total pressure
              (static pressure with static=True)
  flow        one end; prescribed volumetric inflow Q(t) [m^3/s] INTO the vessel
  pressure    one end; prescribed pressure p(t) [Pa]
  rcr         one end; three-element Windkessel R1 [Pa s/m^3], C [m^3/Pa], R2, outflow
              pressure p_out [Pa]; the capacitor pressure P_C is integrated with the
              explicit Runge-Kutta tableau, consistently with the stages
  resistance  one end; q_out = (p - p_out)/R1
  reflection  one end; the incoming characteristic equals Rt times the outgoing one
              (Rt = 0: non-reflecting, 1: closed end, -1: open end at A0)
  compartment no end; a 0D compartment (model/lumped.py), `lump` holds its parameters
  element     no end; a 0D element between two compartments (nodes `lump["a"]`, `["b"]`)
  coupled     one end; a vessel end joined to compartment `lump["a"]` by a link, resistor
              or diode valve; `lump["dir"]` +1 when the element's flow runs vessel ->
              compartment, -1 when compartment -> vessel
An rcr node with drain >= 0 drains into that compartment (its pressure is p_out).

Waveforms are periodic piecewise-linear samples (t [s] within one period, values).
The Taichi side is vesselnet/kernels/nodes.py; solver/nodepack.py lays the nodes out for it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

KINDS = ("junction", "flow", "pressure", "rcr", "resistance", "reflection", "compartment",
         "element", "coupled")
LUMPED_KINDS = ("compartment", "element", "coupled")
# waveform times may overshoot [0, period] by this fraction of the period (round-off of
# times given in ms or computed from a sample rate)
WAVE_T_SLACK = 1e-9


def check_waveform(t, v, period) -> None:
    """ValueError unless (t [s], v) are periodic piecewise-linear samples of one period:
    matching 1-D arrays of finite values, increasing times within [0, period]."""
    if not (np.isfinite(period) and period > 0):
        raise ValueError(f"period must be > 0 [s], got {period!r}")
    t = np.asarray(t, float)
    v = np.asarray(v, float)
    if t.ndim != 1 or t.shape != v.shape or len(t) < 1:
        raise ValueError(f"waveform needs matching 1-D time and value arrays, got {len(t)} times "
                         f"and {len(v)} values")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
        raise ValueError("waveform has non-finite values")
    if np.any(np.diff(t) <= 0):
        i = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
        raise ValueError(f"waveform times must increase, got t[{i}] = {float(t[i])!r} s "
                         f"after {float(t[i - 1])!r} s")
    if t[0] < -WAVE_T_SLACK * period or t[-1] > period * (1 + WAVE_T_SLACK):
        raise ValueError(f"waveform times must lie in [0, period = {period} s], got "
                         f"[{t[0]}, {t[-1]}] s")


@dataclass
class Node:
    name: str
    kind: str
    ends: list                       # [(vessel index, side)], side +1 = vessel outlet
    R1: float = 0.0
    R2: float = 0.0
    C: float = 0.0
    p_out: float = 0.0
    Rt: float = 0.0
    period: float = 1.0
    wave_t: Optional[np.ndarray] = None
    wave_v: Optional[np.ndarray] = None
    static: bool = False
    P_C0: Optional[float] = None     # initial capacitor pressure (default: the end's p)
    lump: Optional[dict] = None      # a lumped item's law and parameters (nodepack.py)
    drain: int = -1                  # rcr: the compartment node it drains into

    def check(self) -> "Node":
        """This node, validated (ValueError naming the node, the field and the value)."""
        nm = f"node {self.name!r}"
        if self.kind not in KINDS:
            raise ValueError(f"{nm}: kind must be one of {sorted(KINDS)}, got {self.kind!r}")
        if self.kind in ("compartment", "element"):
            if self.ends:
                raise ValueError(f"{nm}: a lumped {self.kind} has no vessel end")
            return self
        if self.kind == "junction":
            if len(self.ends) < 2:
                raise ValueError(f"{nm}: a junction needs at least 2 vessel ends, got {len(self.ends)}")
        elif len(self.ends) != 1:
            raise ValueError(f"{nm}: a {self.kind} boundary takes exactly one vessel end, "
                             f"got {len(self.ends)}")
        for key in ("R1", "R2", "C", "p_out", "Rt", "period"):
            if not np.isfinite(getattr(self, key)):
                raise ValueError(f"{nm}: {key} must be finite, got {getattr(self, key)!r}")
        if self.kind == "rcr":
            for key in ("R1", "R2", "C"):
                if not getattr(self, key) > 0:
                    raise ValueError(f"{nm}: {key} must be > 0, got {getattr(self, key)!r}")
        if self.kind == "resistance" and not self.R1 > 0:
            raise ValueError(f"{nm}: R must be > 0, got {self.R1!r}")
        if self.kind == "reflection" and not -1.0 <= self.Rt <= 1.0:
            raise ValueError(f"{nm}: Rt must be in [-1, 1], got {self.Rt!r}")
        if self.kind in ("flow", "pressure"):
            try:
                check_waveform(self.wave_t, self.wave_v, self.period)
            except ValueError as exc:
                raise ValueError(f"{nm}: {exc}") from None
        return self
