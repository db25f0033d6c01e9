"""The semi-discrete residual of one cell (paper section 4.1), split for the IMEX scheme.

    dQ_i/dt = -1/dx [ D+_{i-1/2} + D-_{i+1/2} + F(Q-_{i+1/2}) - F(Q+_{i-1/2})
                      + sum_g 1/2 B(P(xi_g)) dP/dxi(xi_g) ]

in the parts L_A, L_q (explicit), L_pnc (the p row of the central part: implicit), L_pd
(the p row of the DOT dissipation: explicit) and the cell average of the relaxed tube
law F(A).  The NumPy twin is vesselnet/reference/scheme.py.
"""
import taichi as ti

from .dot import dot_parts
from .ghosts import modes, stencil
from .lanes import pack6, row, uniform, zero
from .layout import (AT_GAUSS_M, AT_LEFT, AT_RIGHT, P_A0, P_FRIC, P_INV_DX, P_K0, P_KI, P_M, P_N,
                     P_P0, P_RHO, P_SA, P_SP, P_SQ, V_A, V_P, V_Q, linear_ghosts)
from .tubelaw import alpha_inv_area, law_terms
from .weno import factors, left_face, weno_cell, weno_cell_g, weno_right


@ti.func
def residual(st: ti.template(), par: ti.template(), src: ti.template(), bf: ti.template(),
             bs: ti.template(), slot, i, ie, cfg: ti.template(), full: ti.template(), use, cf, cC,
             cV, cg, law):
    """Residual parts of cell i for the state in `slot`.

    Returns (LA, Lq, Lpnc, Lpd, Fbar, faceR, CR, VR, gR); with full = False only Lpnc and Fbar
    are computed (they depend on A and q only).  See reference/scheme.py for the formulas.
    law = 0 (run time): the tube law at the Gauss points is not evaluated, and the Lpnc and
    Fbar returned mean nothing (the full passes of stages 2 and 3 do not use them: the
    implicit p takes them from the p-only pass).

    Face reuse (loops over blocks of cells): with use = 1 the left face of cell i is taken from the
    previous cell's right face (cf: its reconstructed values on both sides, cC, cV: its
    fluctuation parts) and the WENO factors of its stencil from those the previous cell
    computed for that face (cg: A, q, p, two each), which the caller passes on from the
    last call (gR); the same numbers, computed once instead of twice.

    A face at a boundary node (bf[0 or 1, i] = end index >= 0) uses the star state of that
    end, bs[:, end], as its outer state; its p-row central part is then treated explicitly
    (it goes to Lpd, since the star state depends on p through Gamma_3).
    """
    inv_rho = 1.0 / par[P_RHO, i]
    m = uniform(par[P_M, i], cfg)
    n = uniform(par[P_N, i], cfg)
    inv_dx = par[P_INV_DX, i]
    sA = par[P_SA, i]
    sq = par[P_SQ, i]
    mL, mR, Am2, Am1, A00, Ap1, Ap2 = _area_stencil(st, src, bf, slot, i, cfg)
    qm2 = st[slot, V_Q, i - 2]
    qm1 = st[slot, V_Q, i - 1]
    q00 = st[slot, V_Q, i]
    qp1 = st[slot, V_Q, i + 1]
    qp2 = st[slot, V_Q, i + 2]
    qm2, qm1, qp1, qp2 = stencil(mL, mR, qm2, qm1, q00, qp1, qp2, False, cfg)
    # faces: right edge of i-1, both edges of i, left edge of i+1
    A_rm = row(cf, 0, cfg)
    A_li = row(cf, 3, cfg)
    q_rm = row(cf, 1, cfg)
    q_li = row(cf, 4, cfg)
    gA0, gA1 = row(cg, 0, cfg), row(cg, 1, cfg)
    gq0, gq1 = row(cg, 2, cfg), row(cg, 3, cfg)
    if use == 0:
        gA0, gA1 = factors(Am1, A00, Ap1, sA, ie, cfg)
        gq0, gq1 = factors(qm1, q00, qp1, sq, ie, cfg)
    wA = weno_cell_g(Am1, A00, Ap1, gA0, gA1)
    wq = weno_cell_g(qm1, q00, qp1, gq0, gq1)
    if use == 0:
        A_rm = weno_right(Am2, Am1, A00, sA, ie, cfg)
        A_li = wA[0]
        q_rm = weno_right(qm2, qm1, q00, sq, ie, cfg)
        q_li = wq[0]
    A_ri = wA[1]
    nA0, nA1 = factors(A00, Ap1, Ap2, sA, ie, cfg)   # the next cell's stencil
    A_lp = left_face(A00, Ap1, Ap2, nA0, nA1)
    q_ri = wq[1]
    nq0, nq1 = factors(q00, qp1, qp2, sq, ie, cfg)
    q_lp = left_face(q00, qp1, qp2, nq0, nq1)
    p_rm, p_li, p_ri, p_lp, sp0, sp1, np0, np1 = _p_faces(st, par, mL, mR, slot, i, cf, cg, use,
                                                         ie, full, cfg)
    eL = bf[0, i]
    eR = bf[1, i]
    # outer states of the two faces: the neighbour's reconstruction, or at a boundary node
    # the star state of that vessel end (with this cell's face parameters)
    oAL, oqL, opL = A_rm, q_rm, p_rm
    A0L, K0L = par[P_A0 + AT_RIGHT, i - 1], par[P_K0 + AT_RIGHT, i - 1]
    oAR, oqR, opR = A_lp, q_lp, p_lp
    A0R, K0R = par[P_A0 + AT_LEFT, i + 1], par[P_K0 + AT_LEFT, i + 1]
    if eL >= 0:
        oAL, oqL, opL = bs[V_A, eL], bs[V_Q, eL], bs[V_P, eL]
        A0L, K0L = par[P_A0 + AT_LEFT, i], par[P_K0 + AT_LEFT, i]
    if eR >= 0:
        oAR, oqR, opR = bs[V_A, eR], bs[V_Q, eR], bs[V_P, eR]
        A0R, K0R = par[P_A0 + AT_RIGHT, i], par[P_K0 + AT_RIGHT, i]
    CL = cC
    VL = cV
    if use == 0:
        CL, VL = dot_parts(oAL, oqL, opL, A_li, q_li, p_li, A0L, K0L, par[P_A0 + AT_LEFT, i], par[P_K0 + AT_LEFT, i],
                           m, n, inv_rho, full, cfg)
    CR, VR = dot_parts(A_ri, q_ri, p_ri, oAR, oqR, opR, par[P_A0 + AT_RIGHT, i], par[P_K0 + AT_RIGHT, i],
                       A0R, K0R, m, n, inv_rho, full, cfg)
    # at a node the interface state is the star state: the whole jump enters the cell
    # (D+ = C on the left, D- = C on the right), so the mass flux there is the star flux
    if eL >= 0:
        VL = CL
    if eR >= 0:
        VR = -1.0 * CR
    bLf = ti.select(eL >= 0, 1.0, 0.0)
    bRf = ti.select(eR >= 0, 1.0, 0.0)
    Iq = zero(cfg)
    Ip = zero(cfg)
    Fbar = zero(cfg)
    for g in ti.static(range(2)):
        Ag = wA[2 + g]
        if law:
            qs = wq[4 + g]
            A0g = par[P_A0 + AT_GAUSS_M + g, i]
            K0g = par[P_K0 + AT_GAUSS_M + g, i]
            Kig = par[P_KI + AT_GAUSS_M + g, i]
            p0g = par[P_P0 + AT_GAUSS_M + g, i]
            alpha, inv_Ag = alpha_inv_area(Ag, A0g)
            e, lg = law_terms(alpha, m, n)        # one evaluation for d(A) and F(A)
            Ip += 0.5 * K0g * lg * inv_Ag * qs
            Fbar += 0.5 * (p0g + Kig * e)
        if ti.static(full):
            Iq += 0.5 * Ag * inv_rho * (sp0, sp1)[g]
    Lpnc = -1.0 * (0.5 * row(CL, 2, cfg) * (1.0 - bLf) + 0.5 * row(CR, 2, cfg) * (1.0 - bRf)
                   + Ip) * inv_dx
    LA = zero(cfg)
    Lq = zero(cfg)
    Lpd = zero(cfg)
    if ti.static(full):
        fA = q_ri - q_li
        fq = (q_ri * q_ri * A_li - q_li * q_li * A_ri) / (A_ri * A_li)
        LA = -1.0 * (0.5 * (row(CL, 0, cfg) + row(VL, 0, cfg))
                     + 0.5 * (row(CR, 0, cfg) - row(VR, 0, cfg)) + fA) * inv_dx
        Lq = -1.0 * (0.5 * (row(CL, 1, cfg) + row(VL, 1, cfg))
                     + 0.5 * (row(CR, 1, cfg) - row(VR, 1, cfg))
                     + fq + Iq) * inv_dx - par[P_FRIC, i] * q00 / A00
        Lpd = -1.0 * (0.5 * row(VL, 2, cfg) - 0.5 * row(VR, 2, cfg) + 0.5 * row(CL, 2, cfg) * bLf
                      + 0.5 * row(CR, 2, cfg) * bRf) * inv_dx
    faceR = pack6(A_ri, q_ri, p_ri, A_lp, q_lp, p_lp, cfg)
    gR = pack6(nA0, nA1, nq0, nq1, np0, np1, cfg)
    return LA, Lq, Lpnc, Lpd, Fbar, faceR, CR, VR, gR


@ti.func
def _p_faces(st: ti.template(), par: ti.template(), mL, mR, slot, i, cf, cg, use, ie,
             full: ti.template(), cfg: ti.template()):
    """p at the four faces around cell i (as residual's A and q), its slopes at the
    interior Gauss points and the WENO factors of the next cell's stencil; zeros when only
    the A, q part is wanted (full = False)."""
    if ti.static(full):
        sp = par[P_SP, i]
        pm2 = st[slot, V_P, i - 2]
        pm1 = st[slot, V_P, i - 1]
        p00 = st[slot, V_P, i]
        pp1 = st[slot, V_P, i + 1]
        pp2 = st[slot, V_P, i + 2]
        pm2, pm1, pp1, pp2 = stencil(mL, mR, pm2, pm1, p00, pp1, pp2, False, cfg)
        p_rm = row(cf, 2, cfg)
        p_li = row(cf, 5, cfg)
        g0, g1 = row(cg, 4, cfg), row(cg, 5, cfg)
        if use == 0:
            g0, g1 = factors(pm1, p00, pp1, sp, ie, cfg)
        wp = weno_cell_g(pm1, p00, pp1, g0, g1)
        if use == 0:
            p_rm = weno_right(pm2, pm1, p00, sp, ie, cfg)
            p_li = wp[0]
        n0, n1 = factors(p00, pp1, pp2, sp, ie, cfg)
        return p_rm, p_li, wp[1], left_face(p00, pp1, pp2, n0, n1), wp[4], wp[5], n0, n1
    else:
        z = zero(cfg)
        return z, z, z, z, z, z, z, z


@ti.func
def relaxed_law(st: ti.template(), par: ti.template(), src: ti.template(), bf: ti.template(),
                slot, i, ie, cfg: ti.template()):
    """Fbar of residual() alone (the cell average of the relaxed tube law at the WENO3
    Gauss points of A), by the same operations: what the implicit p of an elastic cell
    (tau = 0) needs."""
    m = uniform(par[P_M, i], cfg)
    n = uniform(par[P_N, i], cfg)
    _mL, _mR, _Am2, Am1, A00, Ap1, _Ap2 = _area_stencil(st, src, bf, slot, i, cfg)
    wA = weno_cell(Am1, A00, Ap1, par[P_SA, i], ie, cfg)
    Fbar = zero(cfg)
    for g in ti.static(range(2)):
        Ag = wA[2 + g]
        A0g = par[P_A0 + AT_GAUSS_M + g, i]
        Kig = par[P_KI + AT_GAUSS_M + g, i]
        p0g = par[P_P0 + AT_GAUSS_M + g, i]
        alpha, _inv_Ag = alpha_inv_area(Ag, A0g)
        e, _lg = law_terms(alpha, m, n)
        Fbar += 0.5 * (p0g + Kig * e)
    return Fbar


@ti.func
def _area_stencil(st: ti.template(), src: ti.template(), bf: ti.template(), slot, i,
                  cfg: ti.template()):
    """The ghost modes of cell i and the five areas around it, the ghosts beyond a node end
    read as linear extrapolations (kernels/ghosts.py)."""
    Am2 = st[slot, V_A, i - 2]
    Am1 = st[slot, V_A, i - 1]
    A00 = st[slot, V_A, i]
    Ap1 = st[slot, V_A, i + 1]
    Ap2 = st[slot, V_A, i + 2]
    mL, mR = 0, 0
    if ti.static(linear_ghosts(cfg)):
        mL, mR = modes(bf, src, i)
    Am2, Am1, Ap1, Ap2 = stencil(mL, mR, Am2, Am1, A00, Ap1, Ap2, True, cfg)
    return mL, mR, Am2, Am1, A00, Ap1, Ap2
