"""Stage updates of the BPR(3,4,3) IMEX scheme and the pass over the cells that does them.

Stage k (k = 2..5) with j < k (paper section 4.2, eqs. (34)-(35) and the closed form of the
implicit p, eq. (40)):

    A^(k) = A^n + dt sum_j ae_kj L_A^(j),      q^(k) likewise,
    p^(k) (tau + dt ai_kk) = tau X - dt S + dt ai_kk F(A^(k)),
    X = p^n + dt sum_{j<=k} ai_kj L_pnc^(j) + dt sum_j ae_kj L_pd^(j),
    S = sum_j ai_kj (p^(j) - F(A^(j))).

The implicit matrix is lower triangular, so each stage's p is one division.  Stage 5 is
Q^{n+1} (globally stiffly accurate) and has the A and q of stage 4.
"""
import taichi as ti

from .lanemath import vabs
from .lanes import all_lanes, atomic_min, pack_of, zero, zeros
from .layout import (GHOST_SKIP, I_BADCELL, I_NCP, I_STATUS, P_TAU, R_LA, R_LPD, R_LPNC, R_LQ,
                     R_REL, S_DT, S_DTNEXT, S_IEPS, SLOT_STAGE4, STATUS_NONPHYSICAL, V_A, V_P,
                     V_Q, NVAR, linear_ghosts)
from .multirate import cell_rate, steps_now
from .residual import relaxed_law, residual
from .tableau import AE, AI
from .timestep import HUGE, cfl_dt, macro_factor, sound_speed2

BLOCK = 64                                     # cells per block of the cell loops


@ti.func
def _explicit_update(st: ti.template(), res: ti.template(), s, k: ti.template(), b, dt,
                     LA_k, Lq_k):
    """A and q of stage k+1 at cell s, given the stage-k residual (not yet stored)."""
    A = st[b, V_A, s]
    q = st[b, V_Q, s]
    for j in ti.static(range(k)):
        if ti.static(AE[k + 1][j] != 0.0):
            A += dt * AE[k + 1][j] * res[R_LA + j, s]
            q += dt * AE[k + 1][j] * res[R_LQ + j, s]
    A += dt * AE[k + 1][k] * LA_k
    q += dt * AE[k + 1][k] * Lq_k
    return A, q


@ti.func
def implicit_p(st: ti.template(), res: ti.template(), par: ti.template(), s, k: ti.template(),
               b, dt, Lpnc_k, F_k, p4, cfg: ti.template()):
    """p of stage k+1 (0-based k = 1..4) at cell s: the closed form of eq. (40), with X and
    S of the module docstring from the stored residuals of stages 1..min(k, 3).

    k = 4 is stage 5 (= p^{n+1}): its A and q are stage 4's, so L_pnc^(5) = L_pnc^(4) and
    F^(5) = F^(4); stage 4's values are not stored and come in as Lpnc_k, F_k and p4 (its
    p; unused for k < 4)."""
    tau = par[P_TAU, s]
    X = st[b, V_P, s]
    S = tau * 0.0                         # a zero of the mode's type (scalar or lanes)
    for j in ti.static(range(min(k, 3))):
        if ti.static(AI[k][j] != 0.0):
            S += AI[k][j] * res[R_REL + j, s]
    if ti.static(k == 4):
        S += AI[4][3] * (p4 - F_k)
    if not all_lanes(tau == 0.0, cfg):
        # X enters multiplied by tau: an elastic cell (tau = 0) needs none of it
        for j in ti.static(range(min(k, 3))):
            if ti.static(AE[k][j] != 0.0):
                X += dt * AE[k][j] * res[R_LPD + j, s]
        for j in ti.static(range(min(k, 3))):
            if ti.static(AI[k][j] != 0.0):
                X += dt * AI[k][j] * res[R_LPNC + j, s]
        if ti.static(k == 4):
            X += dt * (AI[4][3] + AI[4][4]) * Lpnc_k
        else:
            X += dt * AI[k][k] * Lpnc_k
    return _relaxed_p(tau, X, S, F_k, dt, AI[k][k])


@ti.func
def _relaxed_p(tau, X, S, F, dt, akk):
    """(tau X - dt S + dt akk F) / (tau + dt akk), the closed form of eq. (40); X where
    dt = 0 (a lane whose member has reached its end time keeps its state; the denominator
    is then 1, not 0/0 when tau = 0)."""
    run = dt > 0.0
    den = tau + dt * akk + ti.select(run, 0.0, 1.0)
    return ti.select(run, (tau * X - dt * S + dt * akk * F) / den, X)


@ti.func
def _after_full(st: ti.template(), res: ti.template(), s, j, k: ti.template(), b, dt,
                LA, Lq, Lpnc, Lpd, Fbar):
    """Full residual of stage k stored; A, q of stage k+1 (into slot k+2)."""
    if s == j:
        res[R_LA + k, j] = LA
        res[R_LQ + k, j] = Lq
        res[R_LPD + k, j] = Lpd
        if ti.static(k == 0):
            res[R_LPNC, j] = Lpnc
            res[R_REL, j] = st[b, V_P, j] - Fbar
    A, q = _explicit_update(st, res, s, k, b, dt, LA, Lq)
    st[k + 2, V_A, j] = A
    st[k + 2, V_Q, j] = q


@ti.func
def _after_p(st: ti.template(), res: ti.template(), par: ti.template(), s, j, k: ti.template(),
             b, dt, Lpnc, Fbar, cfg: ti.template()):
    """Implicit p of stage k (k = 1, 2), from the p-transport term of stage-k A, q."""
    p = implicit_p(st, res, par, s, k, b, dt, Lpnc, Fbar, 0.0, cfg)
    if s == j:
        res[R_LPNC + k, j] = Lpnc
        res[R_REL + k, j] = p - Fbar
    st[k + 1, V_P, j] = p


@ti.func
def _after_last(st: ti.template(), res: ti.template(), par: ti.template(), scal: ti.template(),
                ints: ti.template(), s, j, b, dt, Lpnc4, F4, fac, cfg: ti.template()):
    """Stage 4 p, then stage 5 (= Q^{n+1}) pointwise; next dt (a macro step: the cell's
    own step times fac, multirate.py) and physical checks."""
    nb = 1 - b
    p4 = implicit_p(st, res, par, s, 3, b, dt, Lpnc4, F4, 0.0, cfg)
    p5 = implicit_p(st, res, par, s, 4, b, dt, Lpnc4, F4, p4, cfg)
    A = st[SLOT_STAGE4, V_A, j]
    q = st[SLOT_STAGE4, V_Q, j]
    st[nb, V_A, j] = A
    st[nb, V_Q, j] = q
    st[nb, V_P, j] = p5
    if s == j:
        c2 = sound_speed2(par, j, A, cfg)
        u = q / A
        ok = (A > 0.0) & (c2 > 0.0) & (p5 == p5) & (q == q) & (vabs(p5) < HUGE)
        if all_lanes(ok, cfg):
            atomic_min(scal, S_DTNEXT, pack_of(j, ints, I_NCP, cfg),
                       cfl_dt(par, j, u, ti.sqrt(c2)) * fac, cfg)
        else:
            ints[I_STATUS] = STATUS_NONPHYSICAL
            ti.atomic_min(ints[I_BADCELL], j)


@ti.func
def cell_pass(st: ti.template(), res: ti.template(), par: ti.template(), src: ti.template(),
              bf: ti.template(), bs: ti.template(), scal: ti.template(), ints: ti.template(),
              c0, c1, k, full: ti.template(), b, cfg: ti.template()):
    """One pass of stage k (k = 0, 1, 2; a run-time value or a Python int) over the cells
    c0 <= j < c1: the residual of every cell, then the stage update (full: stage k's full
    residual and the explicit A, q of the next stage; else: the implicit p of the next
    stage, which for k = 2 is stage 4's p, then stage 5 and the next time step).

    The residual is written once for all three stages (its two forms, full or p-only, are
    most of the kernels' code, and Taichi transforms and LLVM compiles every inlined copy
    at each start); only the small stage updates, which need k at compile time for the
    tableau, are chosen per cell by k.

    Blocks of BLOCK consecutive cells: parallel over blocks, sequential inside a block,
    where each face is computed once and passed on to the next cell (face reuse).

    Multirate (kernels/multirate.py): a cell of rate r steps by r base steps when the base
    step m has m % r = 0; otherwise it idles, and the last pass carries its state on to
    the next step's slot."""
    slot = k + 2                              # stage k+2 (1-based) lives in slot k+2
    if ti.static(full):
        slot = k + 1                          # stage k+1; stage 1 is Q^n (slot b)
        if k == 0:
            slot = b
    for blk in range((c1 - c0 + BLOCK - 1) // BLOCK):
        cs = -10                              # cell of the previous iteration in this block
        ie = scal[S_IEPS, 0]                  # read in the loop (lanemath: no vector may
                                              # enter a parallel loop from outside it)
        cf = zeros(6, cfg)
        cC = zeros(3, cfg)
        cV = zeros(3, cfg)
        cG = zeros(6, cfg)
        for j in range(c0 + blk * BLOCK, ti.min(c0 + (blk + 1) * BLOCK, c1)):
            if ti.static(linear_ghosts(cfg)):
                if bf[0, j] == GHOST_SKIP:     # a ghost beyond a node end: read by no one
                    continue
            s = src[j]
            r = cell_rate(par, s, cfg)
            if not steps_now(ints, r):
                if ti.static(not full):
                    if k == 2:
                        for v in ti.static(range(NVAR)):
                            st[1 - b, v, j] = st[b, v, j]
                continue
            dt = scal[S_DT, pack_of(j, ints, I_NCP, cfg)] * ti.cast(r, ti.f64)
            use = 0
            if s == cs + 1:
                use = 1
            LA = zero(cfg)
            Lq = zero(cfg)
            Lpnc = zero(cfg)
            Lpd = zero(cfg)
            Fbar = zero(cfg)
            elastic = False
            if ti.static(not full):
                elastic = all_lanes(par[P_TAU, s] == 0.0, cfg)
            if elastic:
                # tau = 0: the implicit p is F(A) - S / a_kk, which L_pnc does not enter (it
                # is multiplied by tau in eq. (40)): the relaxed law alone, the same numbers
                Fbar = relaxed_law(st, par, src, bf, slot, s, ie, cfg)
                cs = -10
            else:
                # the full passes of stages 2 and 3 need no Lpnc, Fbar (see residual)
                law = 1
                if ti.static(full):
                    if k > 0:
                        law = 0
                LA, Lq, Lpnc, Lpd, Fbar, fR, CR, VR, gR = residual(st, par, src, bf, bs, slot, s,
                                                                  ie, cfg, full, use, cf, cC, cV,
                                                                  cG, law)
                cs = s
                cf = fR
                cC = CR
                cV = VR
                cG = gR
            if ti.static(full):
                if k == 0:
                    _after_full(st, res, s, j, 0, b, dt, LA, Lq, Lpnc, Lpd, Fbar)
                elif k == 1:
                    _after_full(st, res, s, j, 1, b, dt, LA, Lq, Lpnc, Lpd, Fbar)
                else:
                    _after_full(st, res, s, j, 2, b, dt, LA, Lq, Lpnc, Lpd, Fbar)
            else:
                if k == 0:
                    _after_p(st, res, par, s, j, 1, b, dt, Lpnc, Fbar, cfg)
                elif k == 1:
                    _after_p(st, res, par, s, j, 2, b, dt, Lpnc, Fbar, cfg)
                else:
                    _after_last(st, res, par, scal, ints, s, j, b, dt, Lpnc, Fbar,
                                macro_factor(ints, r), cfg)
