"""The lumped (0D) part inside the time step: stage values, right-hand sides, final update.

The equations are those of model/lumped.py (its NumPy twin): compartments p = (V - V0)/C
or p = E(t)(V - V0); elements resistor, rl (L dQ/dt = p_a - p_b - (R + B|Q|) Q; one-way:
a valve with inertia, Q >= 0), valve (smooth or diode); coupled elements (a link,
resistor, diode valve or rl, whose flow is the end's) join a vessel end to a compartment,
and RCR outlets may drain into one.  Every 0D state y (NF_PC) advances with the explicit BPR(3,4,3) tableau, as an
RCR capacitor does (kernels/nodes.py), so that volume leaves a vessel end and enters a
compartment with the same weights:

    stage k:  y_k = y^n + dt sum_{j<k} a_kj F_j         lumped_stage(k), before the node solve
              F_k = f(t_k, y_k, vessel-end flows of k)   lumped_rhs(k), after it
    step:     y^{n+1} = y^n + dt sum_j b_j F_j           lumped_update

The items are few (tens), so one thread runs these passes, between the same barriers as
the node solves.  In lane mode every value is a vector of the pack's members (their own
parameters, time and time step) and the branches on values are selects.
"""
import math

import taichi as ti

from .layout import (END_SIDE, I_NLUMP, I_NMICRO, I_NNODE, LAW_CHAMBER, LAW_DIODE, LAW_IDEAL, LAW_RL,
                     LAW_SMOOTH, LF_ACC, LF_B, LF_C, LF_EA, LF_EB, LF_K, LF_L, LF_ONEWAY, LF_P,
                     LF_R, LF_RMAX, LF_RMIN, LF_TC0, LF_TCD, LF_TRD, LF_V0, LF_YK, NF_F, NF_PC,
                     NF_PERIOD, NF_POUT, NF_Q2, NI_END0, NI_LA, NI_LAW, NI_LB, NI_TYPE, NI_VEND,
                     NODE_COMPARTMENT, NODE_COUPLED, NODE_ELEMENT, NODE_RCR, I_NNP, S_DT, S_T, V_A,
                     V_P, V_Q)
from .lanemath import lanes_of, lanewise, vabs
from .lanes import pack_of, zero
from .multirate import lumped_received
from .tableau import AE, AE_ROW_FINAL, NEXPLICIT, ae_at, ce_at


@ti.func
def _has_state(node_i: ti.template(), nd):
    typ = node_i[NI_TYPE, nd]
    return typ == NODE_COMPARTMENT or ((typ == NODE_ELEMENT or typ == NODE_COUPLED)
                                       and node_i[NI_LAW, nd] == LAW_RL)


@ti.func
def _rl_rate(node_f: ti.template(), nd, dp):
    """dQ/dt of rl element nd at its stage flow for dp = p_a - p_b (model/lumped.py):
    (dp - (R + B |Q|) Q) / L, and 0 for a one-way element (a valve) that is shut (Q <= 0
    under dp <= 0)."""
    Q = node_f[LF_YK, nd]
    rate = (dp - (node_f[LF_R, nd] + node_f[LF_B, nd] * vabs(Q)) * Q) / node_f[LF_L, nd]
    shut = (node_f[LF_ONEWAY, nd] > 0.5) & (Q <= 0.0) & (dp <= 0.0)
    return ti.select(shut, 0.0 * rate, rate)


@ti.func
def _clip(node_f: ti.template(), nd, y):
    """y, or 0 where a one-way rl element's (a valve's) flow would run backwards."""
    return ti.select((node_f[LF_ONEWAY, nd] > 0.5) & (y < 0.0), 0.0 * y, y)


@ti.func
def _atan(x):
    """atan(x), one lane at a time on a lane vector."""
    r = x
    if ti.static(lanes_of(x) > 0):
        for ll in ti.static(range(lanes_of(x))):
            r[ll] = ti.atan2(x[ll], 1.0)
    else:
        r = ti.atan2(x, 1.0)
    return r


@ti.func
def _pressure(node_i: ti.template(), node_f: ti.template(), nd, V, t):
    """p [Pa] of compartment nd at volume V and time t."""
    p = (V - node_f[LF_V0, nd]) / node_f[LF_C, nd]
    if node_i[NI_LAW, nd] == LAW_CHAMBER:
        T = node_f[NF_PERIOD, nd]
        TC = node_f[LF_TCD, nd]
        TR = node_f[LF_TRD, nd]
        tc = t - node_f[LF_TC0, nd]
        tc = tc - T * lanewise(ti.floor, tc / T)
        tr = tc - TC
        tr = tr - T * lanewise(ti.floor, tr / T)
        up = 0.5 * (1.0 - lanewise(ti.cos, math.pi * tc / TC))
        down = 0.5 * (1.0 + lanewise(ti.cos, math.pi * tr / TR))
        e = ti.select(tc < TC, up, ti.select(tr < TR, down, 0.0 * tc))
        e = ti.min(ti.max(e, 0.0), 1.0)
        p = (node_f[LF_EB, nd] + node_f[LF_EA, nd] * e) * (V - node_f[LF_V0, nd])
    return p


@ti.func
def lumped_stage(node_i: ti.template(), node_f: ti.template(), scal: ti.template(),
                 ints: ti.template(), k, cfg: ti.template()):
    """Stage k's value of every 0D state (LF_YK) and of every compartment's pressure (LF_P),
    which the node solve of stage k reads."""
    if ints[I_NLUMP] > 0:
        for nd in range(ints[I_NNODE]):
            if _has_state(node_i, nd):
                pk = pack_of(nd, ints, I_NNP, cfg)
                dt = scal[S_DT, pk]
                tk = scal[S_T, pk] + ce_at(k) * dt
                y = node_f[NF_PC, nd]
                for jj in ti.static(range(NEXPLICIT)):
                    if jj < k:
                        y += dt * ae_at(k, jj) * node_f[NF_F + jj, nd]
                node_f[LF_YK, nd] = _clip(node_f, nd, y)
                if node_i[NI_TYPE, nd] == NODE_COMPARTMENT:
                    node_f[LF_P, nd] = _pressure(node_i, node_f, nd, y, tk)
        for nd in range(ints[I_NNODE]):
            # an RCR that drains into a compartment sees its pressure as p_out
            if node_i[NI_TYPE, nd] == NODE_RCR and node_i[NI_LA, nd] >= 0:
                node_f[NF_POUT, nd] = node_f[LF_P, node_i[NI_LA, nd]]


@ti.func
def _element_flow(node_i: ti.template(), node_f: ti.template(), nd, dp):
    """Q [m^3/s] of an algebraic 0D-0D element for dp = p_a - p_b."""
    law = node_i[NI_LAW, nd]
    R = node_f[LF_R, nd]
    if law == LAW_SMOOTH:
        H = _atan(-0.5 * math.pi * node_f[LF_K, nd] * dp) / math.pi + 0.5
        lo = lanewise(ti.log, node_f[LF_RMIN, nd])
        R = lanewise(ti.exp, lo + (lanewise(ti.log, node_f[LF_RMAX, nd]) - lo) * H)
    elif law == LAW_DIODE:
        R = ti.select(dp > 0.0, node_f[LF_RMIN, nd], node_f[LF_RMAX, nd])
    q = dp / R
    if law == LAW_IDEAL:                   # no backward flow at all
        q = ti.select(dp > 0.0, dp / node_f[LF_RMIN, nd], 0.0 * dp)
    return q


@ti.func
def lumped_rhs(node_i: ti.template(), node_f: ti.template(), ends: ti.template(),
               bs: ti.template(), ints: ti.template(), k, cfg: ti.template()):
    """Stage k's right-hand sides F_k of the 0D states, from the stage values and the star
    flows of the vessel ends at coupled elements and draining RCRs; and the (V, Q, p) of
    every item in its virtual end, for the samples."""
    if ints[I_NLUMP] > 0:
        nn = ints[I_NNODE]
        for nd in range(nn):
            if node_i[NI_TYPE, nd] == NODE_COMPARTMENT:
                node_f[LF_ACC, nd] = zero(cfg)
        for nd in range(nn):
            typ = node_i[NI_TYPE, nd]
            a = node_i[NI_LA, nd]
            if typ == NODE_ELEMENT:
                b = node_i[NI_LB, nd]
                dp = node_f[LF_P, a] - node_f[LF_P, b]
                Q = zero(cfg)
                if node_i[NI_LAW, nd] == LAW_RL:
                    Q = node_f[LF_YK, nd]
                    node_f[NF_F + k, nd] = _rl_rate(node_f, nd, dp)
                else:
                    Q = _element_flow(node_i, node_f, nd, dp)
                node_f[LF_P, nd] = Q
                node_f[LF_ACC, a] = node_f[LF_ACC, a] - Q
                node_f[LF_ACC, b] = node_f[LF_ACC, b] + Q
            elif typ == NODE_COUPLED:
                e = node_i[NI_END0, nd]
                q_in = ti.cast(ends[END_SIDE, e], ti.f64) * bs[V_Q, e]   # vessel -> compartment
                node_f[LF_ACC, a] = node_f[LF_ACC, a] + q_in
                dirv = ti.cast(node_i[NI_LB, nd], ti.f64)
                node_f[LF_P, nd] = dirv * q_in
                if node_i[NI_LAW, nd] == LAW_RL:
                    # p_a - p_b with the vessel end at its star pressure
                    dp = dirv * (bs[V_P, e] - node_f[LF_P, a])
                    node_f[NF_F + k, nd] = _rl_rate(node_f, nd, dp)
            elif typ == NODE_RCR and a >= 0:
                node_f[LF_ACC, a] = node_f[LF_ACC, a] + node_f[NF_Q2, nd]
        for nd in range(nn):
            typ = node_i[NI_TYPE, nd]
            ve = node_i[NI_VEND, nd]
            if typ == NODE_COMPARTMENT:
                node_f[NF_F + k, nd] = node_f[LF_ACC, nd]
                bs[V_A, ve] = node_f[LF_YK, nd]
                bs[V_Q, ve] = node_f[LF_ACC, nd]
                bs[V_P, ve] = node_f[LF_P, nd]
            elif typ == NODE_ELEMENT or typ == NODE_COUPLED:
                bs[V_A, ve] = zero(cfg)
                bs[V_Q, ve] = node_f[LF_P, nd]
                bs[V_P, ve] = zero(cfg)


@ti.func
def lumped_update(node_i: ti.template(), node_f: ti.template(), scal: ti.template(),
                  ints: ti.template(), cfg: ti.template()):
    """y^{n+1} = y^n + dt sum_j b_j F_j of every 0D state (b: the final explicit row)."""
    if ints[I_NLUMP] > 0:
        for nd in range(ints[I_NNODE]):
            if _has_state(node_i, nd):
                dt = scal[S_DT, pack_of(nd, ints, I_NNP, cfg)]
                for jj in ti.static(range(NEXPLICIT)):
                    if ti.static(AE[AE_ROW_FINAL][jj] != 0.0):
                        node_f[NF_PC, nd] = (node_f[NF_PC, nd]
                                             + dt * AE[AE_ROW_FINAL][jj] * node_f[NF_F + jj, nd])
                node_f[NF_PC, nd] = _clip(node_f, nd, node_f[NF_PC, nd])


@ti.func
def lumped_after_nodes(node_i: ti.template(), node_f: ti.template(), ends: ti.template(),
                       bs: ti.template(), eb: ti.template(), scal: ti.template(),
                       ints: ti.template(), k, dtf, cfg: ti.template()):
    """After the node solve of stage k: its right-hand sides, then (within a step, dtf != 0)
    the values of stage k + 1."""
    lumped_rhs(node_i, node_f, ends, bs, ints, k, cfg)
    if ints[I_NLUMP] > 0 and ints[I_NMICRO] > 1:
        lumped_received(node_i, node_f, ends, bs, eb, scal, ints, k, dtf, cfg)
    if dtf != 0.0 and k < NEXPLICIT - 1:
        lumped_stage(node_i, node_f, scal, ints, k + 1, cfg)
