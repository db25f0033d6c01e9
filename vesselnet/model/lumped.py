"""The lumped-parameter (0D) layer: compartments, elements and their equations (NumPy, SI).

A compartment holds a blood volume V [m^3] and has a pressure

    compliance   p = (V - V0) / C                        C [m^3/Pa], unstressed volume V0
    chamber      p = E(t) (V - V0),  E(t) = EB + EA e(t)  time-varying elastance [Pa/m^3]

with the activation e(t) of Blanco & Feijoo 2010, as used by Regazzoni et al. 2022
(J Comput Phys 457:111083, eq. (3)): within each beat of length T, with phases
tc = (t - tC) mod T and tr = (t - tC - TC) mod T,

    e = (1 - cos(pi tc / TC)) / 2   for tc < TC          (contraction)
    e = (1 + cos(pi tr / TR)) / 2   for tr < TR          (relaxation)
    e = 0                           otherwise            (rest; TC + TR <= T)

An element carries a flow Q [m^3/s] from its `a` end to its `b` end:

    resistor   Q = (p_a - p_b) / R
    rl         L dQ/dt = p_a - p_b - (R + B |Q|) Q       (Q is a state; B: Bernoulli loss)
               one_way (a valve with inertia, Blanco & Feijoo, Med Eng Phys 35 (2013) 652:
               the four heart valves of the closed-loop ADAN86): Q >= 0; an adverse
               gradient decelerates a forward flow, and once Q = 0 under p_a < p_b the
               valve stays closed (dQ/dt = 0) until p_a exceeds p_b again.  The stage
               values and the step's result of Q are clipped at 0.
    valve      Q = (p_a - p_b) / R_v(p_a - p_b), with
               smooth: R_v = Rmin (Rmax/Rmin)^H(p_b - p_a),  H(x) = atan(pi k x / 2)/pi + 1/2
                       (Regazzoni et al. 2022, the `circulation` package: k = 200 / mmHg)
               diode:  R_v = Rmin for p_a > p_b, Rmax otherwise
               ideal:  Q = (p_a - p_b) / Rmin for p_a > p_b, 0 otherwise (no backflow)
    link       no resistance: a vessel end at the compartment's pressure

and every compartment obeys dV/dt = sum of the flows into it minus those out of it.  An
element end may be a 1D vessel end (a network node): there the kernels solve the flow
with the vessel's Riemann invariants (kernels/lumped.py); here, in the pure 0D model,
every end is a compartment.

The states y = (V of every compartment, Q of every rl element) advance with the explicit
tableau of BPR(3,4,3) (model/imex.py: c = 0, 1, 2/3; b = 1/4, 0, 3/4, third order), the
same one the 1D scheme and the kernels' lumped pass use, so that blood volume moves
between the 1D and 0D parts with the same weights and is conserved to round-off.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..units import MMHG
from .imex import A_EX, B_EX, C_EX, EXPLICIT_USED

COMPARTMENT_KINDS = ("compliance", "chamber")
ELEMENT_KINDS = ("resistor", "rl", "valve", "link")
VALVE_LAWS = ("smooth", "diode", "ideal")
VALVE_STEEPNESS = 200.0 / MMHG          # k of the smooth diode [1/Pa] (200 per mmHg)


@dataclass
class Compartment:
    name: str
    kind: str                  # "compliance" | "chamber"
    V: float                   # initial volume [m^3]
    V0: float = 0.0            # unstressed volume [m^3]
    C: float = 0.0             # compliance [m^3/Pa]
    EA: float = 0.0            # active elastance [Pa/m^3]
    EB: float = 0.0            # passive elastance [Pa/m^3]
    tC: float = 0.0            # start of contraction within the beat [s]
    TC: float = 0.0            # duration of contraction [s]
    TR: float = 0.0            # duration of relaxation [s]
    period: float = 1.0        # beat length [s]


@dataclass
class Element:
    name: str
    kind: str                  # "resistor" | "rl" | "valve" | "link"
    a: str                     # compartment (or network node) the flow leaves
    b: str                     # compartment (or network node) the flow enters
    R: float = 0.0             # [Pa s/m^3]
    L: float = 0.0             # inertance [Pa s^2/m^3]
    Rmin: float = 0.0          # valve open [Pa s/m^3]
    Rmax: float = 0.0          # valve closed [Pa s/m^3]
    law: str = "smooth"
    steepness: float = VALVE_STEEPNESS
    Q: float = 0.0             # initial flow of an rl element [m^3/s]
    B: float = 0.0             # Bernoulli loss of an rl element [Pa s^2/m^6]
    one_way: bool = False      # an rl element driven only by p_a >= p_b (a valve)


def activation(t, tC, TC, TR, period):
    """e(t) in [0, 1] of a chamber (module docstring); t a float or an array."""
    tc = np.mod(np.asarray(t, float) - tC, period)
    tr = np.mod(np.asarray(t, float) - tC - TC, period)
    e = np.where(tc < TC, 0.5 * (1.0 - np.cos(np.pi * tc / TC)),
                 np.where(tr < TR, 0.5 * (1.0 + np.cos(np.pi * tr / TR)), 0.0))
    return np.clip(e, 0.0, 1.0)


@dataclass
class LumpedModel:
    """A closed or open 0D circulation: compartments joined by elements (no vessel ends).
    The equations are evaluated on arrays (one NumPy operation per term, not per item)."""
    compartments: list
    elements: list

    def __post_init__(self):
        cs, es = self.compartments, self.elements
        self.index = {c.name: k for k, c in enumerate(cs)}
        self.rl = np.array([k for k, e in enumerate(es) if e.kind == "rl"], int)
        self.nc = len(cs)
        col = lambda items, key: np.array([getattr(x, key) for x in items], float)
        self.chamber = np.array([c.kind == "chamber" for c in cs])
        self.C = np.where(self.chamber, 1.0, col(cs, "C"))
        for key in ("V0", "EA", "EB", "tC", "TC", "TR", "period"):
            setattr(self, "c_" + key, col(cs, key))
        self.TC_safe = np.where(self.chamber, self.c_TC, 1.0)
        self.TR_safe = np.where(self.chamber, self.c_TR, 1.0)
        self.ia = np.array([self.index[e.a] for e in es], int)
        self.ib = np.array([self.index[e.b] for e in es], int)
        kind = [e.kind for e in es]
        for bad in ("link",):
            if bad in kind:
                raise ValueError(f"element {es[kind.index(bad)].name!r}: a {bad} joins a vessel "
                                 f"end, not two compartments")
        self.is_res = np.array([k == "resistor" for k in kind])
        self.is_valve = np.array([k == "valve" for k in kind])
        self.smooth = np.array([e.law == "smooth" for e in es])
        self.ideal = self.is_valve & np.array([e.law == "ideal" for e in es])
        self.R = np.where(self.is_res | (np.array(kind) == "rl"), col(es, "R"), 1.0)
        self.L = col(es, "L")
        self.B = col(es, "B")
        self.one_way = np.array([bool(e.one_way) for e in es])
        self.logRmin = np.log(np.where(self.is_valve, col(es, "Rmin"), 1.0))
        self.logRatio = np.log(np.where(self.is_valve & ~self.ideal, col(es, "Rmax"), 1.0)) - self.logRmin
        self.Rmin = np.exp(self.logRmin)
        self.Rmax = np.exp(self.logRmin + self.logRatio)
        self.Rmax = np.where(self.ideal, np.inf, self.Rmax)
        self.k = col(es, "steepness")
        # incidence: dV/dt = M Q
        self.M = np.zeros((self.nc, len(es)))
        for j in range(len(es)):
            self.M[self.ia[j], j] -= 1.0
            self.M[self.ib[j], j] += 1.0

    @property
    def nstate(self) -> int:
        return self.nc + len(self.rl)

    def initial_state(self) -> np.ndarray:
        """y0 = (V of every compartment, Q of every rl element)."""
        return np.array([c.V for c in self.compartments] + [self.elements[k].Q for k in self.rl])

    def pressures(self, t: float, V: np.ndarray) -> np.ndarray:
        """p [Pa] of every compartment at time t for volumes V."""
        e = activation(t, self.c_tC, self.TC_safe, self.TR_safe, self.c_period)
        E = np.where(self.chamber, self.c_EB + self.c_EA * e, 1.0 / self.C)
        return E * (V - self.c_V0)

    def evaluate(self, t: float, y: np.ndarray):
        """(p of every compartment, Q of every element, dy/dt) at time t and state y."""
        p = self.pressures(t, y[:self.nc])
        dp = p[self.ia] - p[self.ib]
        H = np.arctan(0.5 * math.pi * self.k * (-dp)) / math.pi + 0.5
        Rv = np.where(self.smooth, np.exp(self.logRmin + self.logRatio * H),
                      np.where(dp > 0.0, self.Rmin, self.Rmax))
        Q = np.where(self.is_valve, dp / Rv, dp / self.R)
        Q = np.where(self.ideal & (dp <= 0.0), 0.0, Q)
        Q[self.rl] = y[self.nc:]
        dy = np.empty_like(y)
        dy[:self.nc] = self.M @ Q
        r = self.rl
        rate = (dp[r] - (self.R[r] + self.B[r] * np.abs(Q[r])) * Q[r]) / self.L[r]
        shut = self.one_way[r] & (Q[r] <= 0.0) & (dp[r] <= 0.0)
        dy[self.nc:] = np.where(shut, 0.0, rate)
        return p, Q, dy

    def step(self, t: float, y: np.ndarray, dt: float) -> np.ndarray:
        """One step of the explicit BPR(3,4,3) tableau (module docstring)."""
        F = []
        for k in EXPLICIT_USED:
            yk = self.clip(y + dt * sum(A_EX[k, j] * F[j] for j in range(k))) if k else y
            F.append(self.evaluate(t + C_EX[k] * dt, yk)[2])
        return self.clip(y + dt * sum(B_EX[j] * F[j] for j in EXPLICIT_USED if B_EX[j] != 0.0))

    def clip(self, y: np.ndarray) -> np.ndarray:
        """y with the flows of one-way rl elements (valves) clipped at 0."""
        q = y[self.nc:]
        y[self.nc:] = np.where(self.one_way[self.rl] & (q < 0.0), 0.0, q)
        return y

    def volume(self, y: np.ndarray) -> float:
        """Total blood volume [m^3] of a state."""
        return float(np.sum(y[:self.nc]))


def stiffest_rate(compartments: list, elements: list) -> tuple:
    """(rate [1/s], element name) of the fastest 0D-0D exchange: for a resistor or open
    valve between compartments a and b, (E_a + E_b) / R with E = 1/C or a chamber's largest
    elastance EB + EA; for an rl element, R/L and its oscillation sqrt((E_a + E_b)/L).
    The explicit tableau is stable for rate x dt below about 2.5 (third-order Runge-Kutta)."""
    E = {c.name: (c.EB + c.EA) if c.kind == "chamber" else 1.0 / c.C for c in compartments}
    best = (0.0, None)
    for e in elements:
        if e.a not in E or e.b not in E:
            continue
        Es = E[e.a] + E[e.b]
        if e.kind in ("resistor", "valve"):
            rate = Es / (e.R if e.kind == "resistor" else e.Rmin)
        elif e.kind == "rl":
            rate = max(e.R / e.L, math.sqrt(Es / e.L))
        else:
            continue
        best = max(best, (rate, e.name), key=lambda x: x[0])
    return best
