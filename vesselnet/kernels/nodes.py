"""Boundary nodes: the star states of the vessel ends at every node, one Newton for all kinds.

Each node couples the ends of the vessels that meet there.  For vessel end i with sign
s_i (+1: the vessel ends at the node, -1: it starts there) and boundary-extrapolated state
(A_b, u_b, p_b), the star state (A*, u*, p*) obeys (paper section 4.4, Riemann invariants
of section 3, eqs. (23)-(24))

    u* + s I(A*) = u_b + s I(A_b)             outgoing invariant (Gamma_2 at an outlet end,
                                              Gamma_1 at an inlet end), I = int c/A dA with E0
    p* = Gamma_3 + psi_E0(A*),  Gamma_3 = p_b - psi_E0(A_b)      viscoelastic invariant

and one condition per node: prescribed flow, prescribed pressure, the RCR relation
A*u* = (p* - P_C)/R1 (eq. (54)), or, at a junction, mass sum_i s_i A_i* u_i* = 0 and a
common total pressure H = p* + rho u*^2/2 (or static pressure p*).  A junction is one
Newton on the areas of its ends and the common head H together (_junction_newton: one
tube-law evaluation per end and iteration; the linear system is an arrowhead solved in
closed form), from the linearised (acoustic) head; the other nodes are a scalar Newton per
end.  Every Newton has a fixed maximum number of iterations; a node that does not converge
sets the status and its residual.
The NumPy twin is vesselnet/reference/junction.py.
"""
import taichi as ti

from . import tubelaw as T
from .lanemath import vabs
from .lanes import all_lanes, izero, pack_of, uniform, zero
from .layout import (AT_LEFT, AT_RIGHT, EB_A, EB_A0, EB_AIT, EB_CB, EB_DH, EB_G3, EB_H, EB_K0, EB_U,
                     EB_UIT, END_CELL,
                     END_SIDE, I_BADNODE, I_NNODE, I_NNP, I_STATUS, NF_C, NF_F, NF_FAIL, NF_PC,
                     NF_PERIOD, NF_POUT, NF_R1, NF_R2, NF_RES, NF_RT, NI_END0, NI_NENDS, NI_STATIC,
                     NI_TYPE, NI_WAVE0, NI_WAVEN, NODE_FLOW, NODE_JUNCTION, NODE_PRESSURE, NODE_RCR,
                     NODE_REFLECT, NODE_RESIST, NODE_COMPARTMENT, NODE_ELEMENT, NODE_COUPLED,
                     NI_LA, NI_LB, NI_LAW, LAW_LINK, LAW_DIODE, LAW_IDEAL, LAW_RL, LF_YK, LF_P,
                     LF_R, LF_RMIN, LF_RMAX,
                     NF_Q2, nlanes, P_A0, P_K0, P_M, P_N, P_RHO, P_SA, P_SP, P_SQ,
                     S_DT, S_IEPS, S_T, STATUS_NODE, V_A, V_P, V_Q, END_RATE, NI_SINK, EB_M,
                     NI_MR_LUMP, EB_DU, EB_TN, EB_T2, NF_HA, NF_HJ)
from .tableau import AE, NEXPLICIT, ae_at, ce_at
from .waveform import waveform
from .ghosts import end_stencil
from .multirate import final_weight, history, record, record_start, steps_now
from .weno import weno_right

MAX_OUTER = 40       # junction Newton iterations (areas and head together)
MAX_INNER = 40       # per-end Newton iterations on A (single-end nodes)
TOL = 1e-14          # relative step of the per-end Newton on A (the last step is not applied)
# a Newton step below this fraction of the area is taken and ends the iteration: Newton
# converges quadratically, so what remains after it is of order step^2 / A (the tube laws'
# A h''/h' is at most ~10, at the veins' collapse), below 1e-14 of A; u moves along its
# derivative, to the same order.  It saves the evaluation that only confirmed convergence
TOL_QUAD = 1e-8
TOL_MASS = 1e-13     # junction mass residual relative to sum A c
# a junction also stops when its head update is below this fraction of the pressure
# scale rho c^2: a round-off limit, reached where the mass residual cannot get smaller
TOL_HEAD = 1e-14


@ti.func
def _end_state(st: ti.template(), par: ti.template(), bf: ti.template(), slot, c, s, ie,
               cfg: ti.template()):
    """Boundary-extrapolated (A, u, p) at the node-side face of end cell c (WENO3; the
    ghost beyond it a linear extrapolation, kernels/ghosts.py).

    The left-face value is the right-face formula on the mirrored stencil (exactly), so
    one reconstruction per variable serves both ends."""
    cm = c - 1
    cp = c + 1
    if s < 0:
        cm = c + 1
        cp = c - 1
    aA, gA = end_stencil(bf, c, s, st[slot, V_A, c], st[slot, V_A, cm], st[slot, V_A, cp], True, cfg)
    aq, gq = end_stencil(bf, c, s, st[slot, V_Q, c], st[slot, V_Q, cm], st[slot, V_Q, cp], False, cfg)
    ap, gp = end_stencil(bf, c, s, st[slot, V_P, c], st[slot, V_P, cm], st[slot, V_P, cp], False, cfg)
    A = weno_right(aA, st[slot, V_A, c], gA, par[P_SA, c], ie, cfg)
    q = weno_right(aq, st[slot, V_Q, c], gq, par[P_SQ, c], ie, cfg)
    p = weno_right(ap, st[slot, V_P, c], gp, par[P_SP, c], ie, cfg)
    face = AT_RIGHT if s > 0 else AT_LEFT
    return A, q / A, p, par[P_A0 + face, c], par[P_K0 + face, c]


@ti.func
def _end_law(par: ti.template(), ends: ti.template(), e, cfg: ti.template()):
    """Vessel end e: its end cell c, side s (+1: the vessel ends at the node, -1: it starts
    there) and that vessel's tube-law exponents m, n and density rho."""
    c = ends[END_CELL, e]
    return (c, ti.cast(ends[END_SIDE, e], ti.f64), uniform(par[P_M, c], cfg), uniform(par[P_N, c], cfg),
            par[P_RHO, c])


@ti.func
def _end_eval(A, Ab, cb, ub, G3, A0, K0, m, n, rho, s, cQ, cP, cK, cU, c0):
    """At area A of one end: u(A) from its outgoing invariant, c(A), the node condition
    h(A) and dh/dA (see solve_nodes), from one evaluation of the tube law: int_{Ab}^{A} c/a
    is (2/m)(c(A) - c(Ab)) when n = 0 (cb = c(Ab)), else Gauss (tubelaw.cint)."""
    e, g = T.law_terms(A / A0, m, n)
    c = ti.sqrt(K0 * g / rho)
    I = A * 0.0
    if n == 0.0:
        I = (2.0 / m) * (c - cb)
    else:
        I = T.cint(Ab, A, A0, K0, m, n, rho)
    u = ub - s * I
    du = -s * c / A
    h = cQ * A * u + cP * (G3 + K0 * e) + cK * 0.5 * rho * u * u + cU * u + c0
    dh = cQ * (u + A * du) + cP * rho * c * c / A + cK * rho * u * du + cU * du
    return u, c, h, dh


@ti.func
def _junction_newton(par: ti.template(), ends: ti.template(), eb: ti.template(), e0, ne, H, cP,
                     cK, qscale, pscale, cfg: ti.template()):
    """A junction: one Newton on the areas A_i of its ends and the common head H at once
    (each iteration one evaluation per end, from the iterates in eb).  With h_i(A_i) = H_i(A_i) - H
    (the condition of solve_nodes with c0 = -H) and the mass sum g = sum s_i A_i u_i, the linear
    system  h_i' dA_i - dH = -h_i,  sum q_i' dA_i = -g  (q_i' = d(s_i A_i u_i)/dA_i = s_i (u_i - s_i c_i))
    is solved in closed form: dH = -(g - sum q_i' h_i / h_i') / sum q_i' / h_i',
    dA_i = (dH - h_i) / h_i'.  Converged when every end's own Newton step is below TOL of its
    area and the mass residual is at round-off (or the head update is below round-off of
    the pressure scale rho c^2): the iterate that passes is kept with its u; or when every
    step is below TOL_QUAD of its area (and of rho c^2): that step is taken, each u moved
    along its du/dA, and the iteration ends.  Returns (converged, relative mass residual
    before the last step, the head)."""
    converged = izero(cfg)
    resid = zero(cfg)
    for _it in range(MAX_OUTER):
        if not all_lanes(converged, cfg):
            act = converged == 0                       # lanes still iterating
            g = zero(cfg)
            sw = zero(cfg)
            sr = zero(cfg)
            small = izero(cfg) + 1
            for e in range(e0, e0 + ne):
                c, s, m, n, rho = _end_law(par, ends, e, cfg)
                A = eb[EB_AIT, e]
                u, cs, h, dh = _end_eval(A, eb[EB_A, e], eb[EB_CB, e], eb[EB_U, e],
                                         eb[EB_G3, e], eb[EB_A0, e], eb[EB_K0, e], m, n, rho, s,
                                         0.0, cP, cK, 0.0, -1.0 * H)
                eb[EB_UIT, e] = ti.select(act, u, eb[EB_UIT, e])
                eb[EB_H, e] = h
                eb[EB_DH, e] = dh
                eb[EB_DU, e] = -1.0 * s * cs / A
                small = small * ti.select(vabs(h / dh) <= TOL * A, 1, 0)
                g += s * A * u
                qp = s * (u - s * cs)
                sw += qp / dh
                sr += qp * h / dh
            rn = vabs(g) / qscale
            dH = (g - sr) / sw                         # the head moves by -dH
            now = (small == 1) & ((rn < TOL_MASS) | (vabs(dH) < TOL_HEAD * pscale))
            # the last step, when every end's is below TOL_QUAD of its area (and the head's
            # of rho c^2): taken, u along du/dA, and the iteration ends
            quad = act & ~now & (vabs(dH) <= TOL_QUAD * pscale)
            for e in range(e0, e0 + ne):
                dA = (dH + eb[EB_H, e]) / eb[EB_DH, e]
                eb[EB_H, e] = dA                       # h is not needed again: the step
                quad = quad & (vabs(dA) <= TOL_QUAD * eb[EB_AIT, e])
            resid = ti.select(act, rn, resid)
            converged = ti.select(act & (now | quad), 1, converged)
            upd = act & ~now
            H = ti.select(upd, H - dH, H)
            for e in range(e0, e0 + ne):
                A = eb[EB_AIT, e]
                dA = eb[EB_H, e]
                A_new = A - dA
                A_new = ti.select(A_new <= 0.0, 0.5 * A, A_new)   # stay in A > 0
                eb[EB_AIT, e] = ti.select(upd, A_new, A)
                eb[EB_UIT, e] = ti.select(quad, eb[EB_UIT, e] - eb[EB_DU, e] * dA,
                                          eb[EB_UIT, e])
    return converged, resid, H


@ti.func
def solve_nodes(st: ti.template(), par: ti.template(), bf: ti.template(), bs: ti.template(),
                node_i: ti.template(),
                node_f: ti.template(), ends: ti.template(), eb: ti.template(),
                wave: ti.template(), scal: ti.template(), ints: ti.template(), k,
                b, dtf, cfg: ti.template(), n0, n1):
    """Star states of every vessel end at the boundary nodes n0 <= nd < n1, for stage k (0-based,
    a run-time value: this code is compiled once per kernel, not once per stage), at the
    stage time with dt = dtf x the pack's time step (dtf = 0: at the current time).

    Every node type is one scalar condition per end, h(A) = 0:
        h = cQ Q(A) + cP p(A) + cK rho u(A)^2 / 2 + cU u(A) + c0,
    with u(A) = u_b - s int_{A_b}^{A} c/a, p(A) = Gamma_3 + psi_E0(A), Q = A u.  A junction
    wraps it in an outer Newton on the common head H (c0 = -H), whose residual is the
    mass sum.  One Newton routine serves every type, which keeps the kernel small.
    In lane mode every lane iterates until it has converged and then keeps its values
    (masks), so each lane ends with the numbers a scalar run of its member gives.
    Multirate (kernels/multirate.py): a node is solved once per rate of its ends that
    steps at this base step, at that rate's stage times (_solve_node).
    """
    slot = b
    if k > 0:
        slot = k + 1
    for nd in range(n0, n1):
        ie = scal[S_IEPS, 0]               # read in the loop, as in cell_pass
        pk = pack_of(nd, ints, I_NNP, cfg)
        typ = node_i[NI_TYPE, nd]
        if typ == NODE_COMPARTMENT or typ == NODE_ELEMENT:
            continue                       # 0D items: kernels/lumped.py
        ne = node_i[NI_NENDS, nd]
        e0 = node_i[NI_END0, nd]
        mixed = node_i[NI_SINK, nd] >= 0
        if mixed and k == 0:
            # multirate: the ends' histories move on to their new states (kernels/multirate.py)
            # (an end's state is reconstructed only where its line moves on: once per
            # step of its own, not at every base step)
            for e in range(e0, e0 + ne):
                re = ends[END_RATE, e]
                own = zero(cfg)
                if steps_now(ints, re):
                    own = dtf * scal[S_DT, pk] * ti.cast(re, ti.f64)
                if all_lanes(eb[EB_TN, e] <= eb[EB_T2, e], cfg):
                    record_start(eb, e, scal[S_T, pk], own)
                else:
                    c, s, _m, _n, _rho = _end_law(par, ends, e, cfg)
                    Ab, ub, pb, _A0, _K0 = _end_state(st, par, bf, b, c, s, ie, cfg)
                    record(eb, e, Ab, Ab * ub, pb, scal[S_T, pk], own)
        # one solve per rate of the node's ends that steps now, led by its first end; at
        # the first stage every rate that starts a step now is at the same time, t_m, with
        # the same states, so one solve (rg = 0) serves them all
        if mixed and k == 0:
            starts = False
            for e in range(e0, e0 + ne):
                if steps_now(ints, ends[END_RATE, e]):
                    starts = True
            if starts:
                _solve_node(st, par, bf, bs, node_i, node_f, ends, eb, wave, scal, ints, k,
                            slot, dtf, cfg, nd, pk, ie, typ, ne, e0, 0, mixed)
        else:
            for g in range(ne):
                rg = ends[END_RATE, e0 + g]
                lead = steps_now(ints, rg)
                for e in range(e0, e0 + g):
                    if ends[END_RATE, e] == rg:
                        lead = False
                if lead:
                    _solve_node(st, par, bf, bs, node_i, node_f, ends, eb, wave, scal, ints,
                                k, slot, dtf, cfg, nd, pk, ie, typ, ne, e0, rg, mixed)


@ti.func
def _in_solve(ends: ti.template(), ints: ti.template(), e, rg):
    """Whether end e is one of a solve's own (its rate rg; rg = 0: every rate that
    starts a step now, at a mixed node's first stage)."""
    r = ends[END_RATE, e]
    return (r == rg) | ((rg == 0) & steps_now(ints, r))


@ti.func
def _solve_node(st: ti.template(), par: ti.template(), bf: ti.template(), bs: ti.template(),
                node_i: ti.template(), node_f: ti.template(), ends: ti.template(),
                eb: ti.template(), wave: ti.template(), scal: ti.template(), ints: ti.template(),
                k, slot, dtf, cfg: ti.template(), nd, pk, ie, typ, ne, e0, rg, mixed):
    """The star states of node nd's ends of rate rg at their stage k (the ends of other
    rates, at a mixed node, enter with their histories at that time; rg = 0, at k = 0 only:
    the ends of every rate that starts a step now)."""
    dt = dtf * scal[S_DT, pk] * ti.cast(rg, ti.f64)      # (0 for rg = 0: k = 0 needs none)
    tk = scal[S_T, pk] + ce_at(k) * dt
    static = node_i[NI_STATIC, nd]
    # boundary-extrapolated states, Gamma_3, and the initial head of a junction
    num = zero(cfg)
    den = zero(cfg)
    qscale = zero(cfg)
    pscale = zero(cfg)
    for e in range(e0, e0 + ne):
        c, s, m, n, rho = _end_law(par, ends, e, cfg)
        face = AT_RIGHT if s > 0 else AT_LEFT
        A0 = par[P_A0 + face, c]
        K0 = par[P_K0 + face, c]
        Ab = zero(cfg)
        ub = zero(cfg)
        pb = zero(cfg)
        if _in_solve(ends, ints, e, rg):
            Ab, ub, pb, A0, K0 = _end_state(st, par, bf, slot, c, s, ie, cfg)
        else:                             # multirate: an end of another rate, its history
            Ab = history(eb, e, V_A, tk)
            ub = history(eb, e, V_Q, tk) / Ab
            pb = history(eb, e, V_P, tk)
        # the Newton starts from this end's last star state shifted by the change of its
        # boundary-extrapolated area since (the jump across the node changes slowly), or
        # from Ab at the first solve (eb starts at zero)
        guess = Ab + (eb[EB_AIT, e] - eb[EB_A, e])
        eb[EB_A, e] = Ab
        eb[EB_U, e] = ub
        eb[EB_G3, e] = pb - T.psi(Ab, A0, K0, m, n)        # Gamma_3
        eb[EB_A0, e] = A0
        eb[EB_K0, e] = K0
        eb[EB_AIT, e] = ti.select(guess > 0.5 * Ab, guess, Ab)   # Newton iterate
        cb = T.celerity(Ab, A0, K0, m, n, rho)
        eb[EB_CB, e] = cb
        w = Ab / (rho * cb)
        num += w * (pb + (1.0 - static) * 0.5 * rho * ub * ub)
        den += w
        qscale += Ab * cb
        pscale = ti.max(pscale, rho * cb * cb)
    # coefficients of h for the single-end types (cP, cK, cU: the same in every lane)
    cQ = zero(cfg)
    cP = 0.0
    cK = 0.0
    cU = 0.0
    c0 = zero(cfg)
    H = num / den
    nouter = 1
    PC = zero(cfg)
    if typ == NODE_JUNCTION:
        cP = 1.0
        cK = 1.0 - static
    elif typ == NODE_FLOW:
        qin = waveform(wave, node_i[NI_WAVE0, nd], node_i[NI_WAVEN, nd],
                    node_f[NF_PERIOD, nd], tk, cfg)
        cQ = zero(cfg) + 1.0
        c0 = ti.cast(ends[END_SIDE, e0], ti.f64) * qin
    elif typ == NODE_PRESSURE:
        cP = 1.0
        c0 = -1.0 * waveform(wave, node_i[NI_WAVE0, nd], node_i[NI_WAVEN, nd],
                          node_f[NF_PERIOD, nd], tk, cfg)
    elif typ == NODE_RCR or typ == NODE_RESIST:
        PC = node_f[NF_POUT, nd]
        if typ == NODE_RCR:
            PC = node_f[NF_PC, nd]
            for jj in ti.static(range(NEXPLICIT)):
                if jj < k:
                    PC += dt * ae_at(k, jj) * node_f[NF_F + jj, nd]
        cQ = node_f[NF_R1, nd] * ti.cast(ends[END_SIDE, e0], ti.f64)
        cP = -1.0
        c0 = PC
    elif typ == NODE_REFLECT:
        # incoming invariant = -Rt x outgoing one: int_{A0}^{A*} c/a = (1 + Rt) W_out/(2 s)
        _c, s, m, n, rho = _end_law(par, ends, e0, cfg)
        Ib = T.cint(eb[EB_A0, e0], eb[EB_A, e0], eb[EB_A0, e0], eb[EB_K0, e0], m, n, rho)
        Wout = eb[EB_U, e0] + s * Ib
        cU = -s
        c0 = Ib + s * eb[EB_U, e0] - (1.0 + node_f[NF_RT, nd]) * Wout / (2.0 * s)
    if typ == NODE_COUPLED:
        # a vessel end joined to a compartment (at its stage pressure) by a link
        # (p* = p_c), an rl element (its flow), a resistor or a diode valve (R s Q* - p* + p_c = 0 with R = Rmin,
        # then Rmax, or Q* = 0 for an ideal one, where the flow would run backwards:
        # see the outer loop)
        PC = node_f[LF_P, node_i[NI_LA, nd]]
        if node_i[NI_LAW, nd] == LAW_LINK:
            cP = 1.0
            c0 = -1.0 * PC
        elif node_i[NI_LAW, nd] == LAW_RL:
            # an rl element (or inertial valve) carries its state flow Q_k: the end's
            # flow out of the vessel is dir Q_k, i.e. s Q* = dir Q_k
            cQ = zero(cfg) + 1.0
            c0 = (-1.0 * ti.cast(ends[END_SIDE, e0] * node_i[NI_LB, nd], ti.f64)
                  * node_f[LF_YK, nd])
        else:
            R = node_f[LF_R, nd]
            if node_i[NI_LAW, nd] == LAW_DIODE or node_i[NI_LAW, nd] == LAW_IDEAL:
                R = node_f[LF_RMIN, nd]
                nouter = 2
            cQ = R * ti.cast(ends[END_SIDE, e0], ti.f64)
            cP = -1.0
            c0 = PC
    converged = izero(cfg)
    resid = zero(cfg)
    if typ == NODE_JUNCTION:
        # the head likewise: the last one shifted by the change of the acoustic estimate
        Ha = H
        warm = node_f[NF_HA, nd] != 0.0
        H = ti.select(warm, node_f[NF_HJ, nd] + (Ha - node_f[NF_HA, nd]), Ha)
        converged, resid, H = _junction_newton(par, ends, eb, e0, ne, H, cP, cK, qscale,
                                               pscale, cfg)
        node_f[NF_HA, nd] = Ha
        node_f[NF_HJ, nd] = H
    else:
        for _it in range(nouter):
            if not all_lanes(converged, cfg):
                act = converged == 0                       # lanes still iterating
                inner_ok = izero(cfg) + 1
                for e in range(e0, e0 + ne):
                    c, s, m, n, rho = _end_law(par, ends, e, cfg)
                    Ab = eb[EB_A, e]
                    ub = eb[EB_U, e]
                    G3 = eb[EB_G3, e]
                    A0 = eb[EB_A0, e]
                    K0 = eb[EB_K0, e]
                    A = eb[EB_AIT, e]
                    cb = eb[EB_CB, e]
                    ok = ti.select(act, 0, 1)
                    u = ub
                    for _i in range(MAX_INNER + 1):
                        if not all_lanes(ok, cfg):
                            it = ok == 0
                            un, cn, h, dh = _end_eval(A, Ab, cb, ub, G3, A0, K0, m, n, rho, s,
                                                      cQ, cP, cK, cU, c0)
                            step = h / dh
                            done = vabs(step) <= TOL * A     # keep A: u and c belong to it
                            # a step below TOL_QUAD: taken (u along du/dA = -s c / A), the last
                            last = ~done & (vabs(step) <= TOL_QUAD * A)
                            A_new = A - step
                            A_new = ti.select(A_new <= 0.0, 0.5 * A, A_new)   # stay in A > 0
                            u = ti.select(it, ti.select(last, un + s * cn / A * step, un), u)
                            A = ti.select(it & ~done, A_new, A)
                            ok = ti.select(it & (done | last), 1, ok)
                    inner_ok = inner_ok * ok
                    eb[EB_UIT, e] = ti.select(act, u, eb[EB_UIT, e])
                    eb[EB_AIT, e] = ti.select(act, A, eb[EB_AIT, e])
                converged = inner_ok
                if typ == NODE_COUPLED and nouter == 2 and _it == 0:
                    # diode: the Rmin solution is the answer where its flow runs forwards
                    # (from -> to); elsewhere the Rmax one is (the valve law and the vessel's
                    # outgoing characteristic are monotone, so exactly one holds)
                    _c, s, m, n, _rho = _end_law(par, ends, e0, cfg)
                    pst = eb[EB_G3, e0] + T.psi(eb[EB_AIT, e0], eb[EB_A0, e0], eb[EB_K0, e0], m, n)
                    dirv = ti.cast(node_i[NI_LB, nd], ti.f64)
                    back = act & (dirv * (pst - PC) <= 0.0)
                    if node_i[NI_LAW, nd] == LAW_IDEAL:
                        if ti.static(nlanes(cfg) == 0):      # closed: Q* = 0 (scalar mode)
                            if back:
                                cQ = zero(cfg) + 1.0
                                cP = 0.0
                                c0 = zero(cfg)
                    else:
                        cQ = ti.select(back, node_f[LF_RMAX, nd] * s, cQ)
                    converged = ti.select(back, 0, converged)
    for e in range(e0, e0 + ne):
        if not _in_solve(ends, ints, e, rg):
            continue                          # multirate: that rate's own solve
        dte = dtf * scal[S_DT, pk] * ti.cast(ends[END_RATE, e], ti.f64)   # this end's step
        c, s, m, n, _rho = _end_law(par, ends, e, cfg)
        A = eb[EB_AIT, e]
        u = eb[EB_UIT, e]
        bs[V_A, e] = A
        bs[V_Q, e] = A * u
        bs[V_P, e] = eb[EB_G3, e] + T.psi(A, eb[EB_A0, e], eb[EB_K0, e], m, n)
        mr_lump = node_i[NI_MR_LUMP, nd] == 1     # multirate: a slow end at the 0D part
        if mixed or (mr_lump and typ == NODE_COUPLED):
            eb[EB_M, e] = eb[EB_M, e] + dte * final_weight(k) * s * A * u
        if typ == NODE_RCR:
            node_f[NF_F + k, nd] = (s * A * u - (PC - node_f[NF_POUT, nd])
                                       / node_f[NF_R2, nd]) / node_f[NF_C, nd]
            node_f[NF_Q2, nd] = (PC - node_f[NF_POUT, nd]) / node_f[NF_R2, nd]
            if mr_lump:
                eb[EB_M, e] = eb[EB_M, e] + dte * final_weight(k) * node_f[NF_Q2, nd]
    # a failure sticks (the step's later stages must not hide which node and lane failed,
    # nor the residual it failed with)
    failed = node_f[NF_FAIL, nd] > 0.0
    node_f[NF_RES, nd] = ti.select(failed, node_f[NF_RES, nd], resid)
    node_f[NF_FAIL, nd] = ti.select(failed | (converged == 0), 1.0, 0.0)
    if not all_lanes(converged, cfg):
        ints[I_STATUS] = STATUS_NODE
        ti.atomic_min(ints[I_BADNODE], nd)


@ti.func
def update_windkessels(node_i: ti.template(), node_f: ti.template(), ends: ti.template(),
                       scal: ti.template(), ints: ti.template(), cfg: ti.template()):
    """Windkessel pressures: P_C^{n+1} = P_C^n + dt sum_j b_j F_j (explicit tableau), each
    with its vessel's step (multirate: when that vessel steps)."""
    for nd in range(ints[I_NNODE]):
        r = ends[END_RATE, node_i[NI_END0, nd]]
        dt = scal[S_DT, pack_of(nd, ints, I_NNP, cfg)] * ti.cast(r, ti.f64)
        if node_i[NI_TYPE, nd] == NODE_RCR and steps_now(ints, r):
            for jj in ti.static(range(NEXPLICIT)):
                if ti.static(AE[4][jj] != 0.0):
                    node_f[NF_PC, nd] = (node_f[NF_PC, nd]
                                           + dt * AE[4][jj] * node_f[NF_F + jj, nd])
