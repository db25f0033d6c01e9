"""Multirate time stepping: each vessel advances with its own step, a power of two of a base step.

A macro step Dt is NMICRO = 2^K base steps d = Dt / NMICRO.  Every cell has a rate r (1, 2,
4, ... <= NMICRO, par row P_RATE, the same along a chain of joined vessels): it takes one
step of r d at every base step m (0 <= m < NMICRO, ints[I_MICRO]) with m % r = 0, from the
base time t_m, and idles otherwise (its state is carried from slot to slot).  The base step
is the smallest of the cells' CFL steps over their rates, so every cell keeps its own
stability limit (solver/multirate.py picks the rates from each vessel's own step).

A node whose ends all have one rate is solved as in single-rate stepping, at that rate's
stage times.  At a node whose ends step at different rates (a "mixed" node, NI_SINK >= 0)
each rate's ends get their own solve at their own stage times (at the first stage, where
every rate that starts a step is at t_m, one solve for all of them); in it the ends of the
other rates take their boundary-extrapolated state (A, q, p) from its history, the line through
its values at its last two step times T1 < T2 (interpolation where the other vessel is
ahead, extrapolation where it is behind):

    v(t) = v2 + (t - T2) / (T2 - T1) (v2 - v1).

The ends then see slightly different node states, so the mass the ends pass to the node,
M_e = sum over the end's steps of dt sum_j b_j s_e q*_e,j (b: the explicit weights of the
new solution, eq. (57)), no longer sums to zero exactly.  At the end of every macro step,
when all vessels are at one time, the node's imbalance is shared out among the end cells
of its slowest ends (END_SHARE, solver/multirate.mark_nodes) in proportion to the blood
each holds, so every one changes by the same fraction: A += A0 (sum_e M_e) / sum_e' A0 dx,
with p moved along the relaxed tube law by the same fraction as the implicit stage update
would (dt a / (tau + dt a)).  So the volume of the network is conserved to round-off, as
with one rate.  (Into the one end cell holding most blood, the rule before, the
correction and the next macro step's imbalance fed each other where that cell was a fast
end's: PWDB-116 at N = 60 grew an odd-even oscillation at its celiac junction and failed
at CFL 0.9.)  Only the sink end's cell (solver/multirate.sink_ends) may be one that ghosts
across a join repeat: they are kept equal to it.

The 0D part steps with the base step.  A vessel end of rate r > 1 at it (NI_MR_LUMP: a
coupled end at a compliance compartment, an RCR draining into one) is solved at its own
stage times with the compartment's current pressure; the 0D part takes its flow as last
solved at every base stage, R_e = sum of d b_j q_e (lumped_received), while the end passes
M_e (its own steps' weights; for an RCR, its outflow to the compartment); after each macro
step the compartment's volume gets M_e - R_e.
"""
import taichi as ti

from . import tubelaw as T
from .lanes import pack_of, uniform
from .layout import (AT_GAUSS_M, AT_GAUSS_P, EB_M, EB_R, EB_T1, EB_T2, EB_TN, EB_V1, EB_V2,
                     END_CELL, END_RATE, END_SHARE, END_SIDE, I_MICRO, I_NNODE, I_NNP, I_PAR,
                     NF_PC, NF_Q2,
                     NI_END0, NI_LA, NI_MR_LUMP, NI_NENDS, NI_SINK, NI_SINK_G, NI_TYPE,
                     NODE_COUPLED, NSINK_G, NVAR, P_A0C, P_INV_DX, P_KI, P_M, P_N, P_RATE, P_TAU,
                     S_DT, V_A, V_P, V_Q)
from .tableau import AE, AE_ROW_FINAL, AI


@ti.func
def cell_rate(par: ti.template(), j, cfg: ti.template()):
    """Cell j's rate r (its step in base steps) as an integer."""
    return ti.cast(uniform(par[P_RATE, j], cfg), ti.i32)


@ti.func
def steps_now(ints: ti.template(), r):
    """Whether something of rate r starts a step at this base step."""
    return (ints[I_MICRO] & (r - 1)) == 0     # m % r for a power of two r, without a division


@ti.func
def final_weight(k):
    """b_k: the weight of explicit stage k (0-based, run time) in the new solution."""
    w = 0.0
    for kk in ti.static(range(3)):
        if k == kk:
            w = AE[AE_ROW_FINAL][kk]
    return w


@ti.func
def history(eb: ti.template(), e, v, t):
    """Variable v (0: A, 1: q, 2: p) of end e's boundary state at time t, from its line."""
    t1 = eb[EB_T1, e]
    t2 = eb[EB_T2, e]
    v1 = eb[EB_V1 + v, e]
    v2 = eb[EB_V2 + v, e]
    th = ti.select(t2 > t1, (t - t2) / (t2 - t1 + ti.select(t2 > t1, 0.0, 1.0)), 0.0)
    return v2 + th * (v2 - v1)


@ti.func
def record(eb: ti.template(), e, A, q, p, t, dt_own):
    """At the first stage of a base step: end e's state in the current slot (A, q, p) is new
    when the step it took ended after its newest recorded time (TN > T2): the line moves on
    to it.  dt_own: the step the end starts now (0 when it does not step now)."""
    new = eb[EB_TN, e] > eb[EB_T2, e]
    for v in ti.static(range(NVAR)):
        x = (A, q, p)[v]
        eb[EB_V1 + v, e] = ti.select(new, eb[EB_V2 + v, e], eb[EB_V1 + v, e])
        eb[EB_V2 + v, e] = ti.select(new, x, eb[EB_V2 + v, e])
    eb[EB_T1, e] = ti.select(new, eb[EB_T2, e], eb[EB_T1, e])
    eb[EB_T2, e] = ti.select(new, eb[EB_TN, e], eb[EB_T2, e])
    record_start(eb, e, t, dt_own)


@ti.func
def record_start(eb: ti.template(), e, t, dt_own):
    """record's part where the line stays (no step has ended since): the end time of the
    step the end starts now (dt_own > 0)."""
    eb[EB_TN, e] = ti.select(dt_own > 0.0, t + dt_own, eb[EB_TN, e])


@ti.func
def reflux(st: ti.template(), par: ti.template(), node_i: ti.template(), node_f: ti.template(),
           ends: ti.template(), eb: ti.template(), scal: ti.template(), ints: ti.template(),
           cfg: ti.template()):
    """At the end of a macro step (its last base step done, the new state in slot 1 -
    ints[I_PAR]): every mixed node's mass imbalance into its sink end's cell (see the
    module docstring), and every slow end's mass difference at the 0D part into its
    compartment; the accumulators restart."""
    b = 1 - ints[I_PAR]
    for _ in range(1):                     # serial: several ends may feed one compartment
        for nd in range(ints[I_NNODE]):
            _reflux_node(st, par, node_i, node_f, ends, eb, scal, ints, b, nd, cfg)


@ti.func
def _reflux_node(st: ti.template(), par: ti.template(), node_i: ti.template(),
                 node_f: ti.template(), ends: ti.template(), eb: ti.template(),
                 scal: ti.template(), ints: ti.template(), b, nd, cfg: ti.template()):
    """reflux at node nd (the new state in slot b)."""
    sink = node_i[NI_SINK, nd]
    if node_i[NI_MR_LUMP, nd] == 1:
        # a slow end at the 0D part: its compartment gets what the end passed, less
        # what it has received from it already
        e = node_i[NI_END0, nd]
        comp = node_i[NI_LA, nd]
        node_f[NF_PC, comp] = node_f[NF_PC, comp] + eb[EB_M, e] - eb[EB_R, e]
        eb[EB_M, e] = eb[EB_M, e] * 0.0
        eb[EB_R, e] = eb[EB_R, e] * 0.0
    if sink >= 0:
        e0 = node_i[NI_END0, nd]
        M = eb[EB_M, e0] * 0.0
        held = M                                # the blood its sharing end cells hold
        for e in range(e0, e0 + node_i[NI_NENDS, nd]):
            M += eb[EB_M, e]
            eb[EB_M, e] = eb[EB_M, e] * 0.0
            if ends[END_SHARE, e] == 1:
                c = ends[END_CELL, e]
                held += par[P_A0C, c] / par[P_INV_DX, c]
        for e in range(e0, e0 + node_i[NI_NENDS, nd]):
            if ends[END_SHARE, e] == 1:
                _share(st, par, scal, ints, ends, b, nd, e, M / held, cfg)
                if e == sink:
                    c = ends[END_CELL, e]
                    for gi in ti.static(range(NSINK_G)):   # ghosts that repeat it (joins)
                        gc = node_i[NI_SINK_G + gi, nd]
                        if gc >= 0:
                            st[b, V_A, gc] = st[b, V_A, c]
                            st[b, V_P, gc] = st[b, V_P, c]


@ti.func
def _share(st: ti.template(), par: ti.template(), scal: ti.template(), ints: ti.template(),
           ends: ti.template(), b, nd, e, frac, cfg: ti.template()):
    """End e's cell takes its share of its node's imbalance: A += frac A0 (frac = M / the
    blood the sharing cells hold, the same relative change in every one), p moved along the
    relaxed tube law as the implicit stage update would (module docstring)."""
    c = ends[END_CELL, e]
    A = st[b, V_A, c]
    dA = frac * par[P_A0C, c]
    m = uniform(par[P_M, c], cfg)
    n = uniform(par[P_N, c], cfg)
    _e, g = T.law_terms(A / par[P_A0C, c], m, n)
    Ki = 0.5 * (par[P_KI + AT_GAUSS_M, c] + par[P_KI + AT_GAUSS_P, c])
    dt = scal[S_DT, pack_of(nd, ints, I_NNP, cfg)] * ti.cast(ends[END_RATE, e], ti.f64)
    akk = AI[4][4]
    tau = par[P_TAU, c]
    f = dt * akk / (tau + dt * akk + ti.select(dt > 0.0, 0.0, 1.0))
    st[b, V_A, c] = A + dA
    st[b, V_P, c] = st[b, V_P, c] + f * Ki * g / A * dA


@ti.func
def lumped_received(node_i: ti.template(), node_f: ti.template(), ends: ti.template(),
                    bs: ti.template(), eb: ti.template(), scal: ti.template(),
                    ints: ti.template(), k, dtf, cfg: ti.template()):
    """After the 0D right-hand sides of base stage k: the mass each slow end at the 0D part
    has given it (its flow as last solved: a coupled end's star flow, an RCR's outflow),
    with the base step's weights (see the module docstring)."""
    for nd in range(ints[I_NNODE]):
        if node_i[NI_MR_LUMP, nd] == 1:
            e = node_i[NI_END0, nd]
            q = node_f[NF_Q2, nd]
            if node_i[NI_TYPE, nd] == NODE_COUPLED:
                q = ti.cast(ends[END_SIDE, e], ti.f64) * bs[V_Q, e]
            d = dtf * scal[S_DT, pack_of(nd, ints, I_NNP, cfg)]
            eb[EB_R, e] = eb[EB_R, e] + d * final_weight(k) * q
