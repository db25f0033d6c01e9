"""Taichi kernels: one BPR(3,4,3) IMEX step over a flat array of cells.

Layout (built in solver.py).  All vessels lie side by side in one flat cell array, each
padded with two ghost cells per side.  A ghost cell j is an alias of a vessel cell
src[j] (its periodic partner, or the boundary cell for a transmissive end); every
loop computes a ghost's value by doing the work of src[j] itself, so that no extra
synchronisation is needed to refresh ghosts between stages.

Arrays (ti.ndarray, so the kernels compile once per process, whatever the mesh):
  st[slot, var, cell]  state, var = (A, q, p); slots 0/1 hold Q^n and Q^{n+1}
                       (swapped by parity), slots 2, 3, 4 hold stages 2, 3, 4.
                       The p of stage 5 is Q^{n+1}'s, A and q of stage 5 equal stage 4's.
  res[row, cell]       stored stage residuals (rows R_*).
  par[row, cell]       static per-cell data (rows P_*), including the WENO values of the
                       wall parameters at faces and Gauss points, computed once.
  scal (f64) / ints (i32)  scalars: time, dt, status, ...

Per step six top-level loops (see the docstring of `_step_body`); the stage-5 update is
pointwise and is fused with stage 4.  `advance_serial` runs many steps in one launch with
serial loops (fastest for small meshes); `step_parallel` runs one step with parallel loops.
"""
import taichi as ti

from . import imex

# static per-cell rows
P_A0, P_K0, P_KI, P_P0 = 0, 4, 8, 12           # each 4 rows: left face, right face, g-, g+
P_TAU, P_M, P_N, P_RHO, P_DX = 16, 17, 18, 19, 20
P_SA, P_SQ, P_SP = 21, 22, 23                   # reconstruction scales of A, q, p
P_A0C, P_K0C = 24, 25                           # cell averages of A0, K0 (wave speed)
P_DTPAR, P_CFLDX = 26, 27                       # nu (dx/L)^2 Tbar and CFL dx
NPAR = 28
# residual rows
R_LA, R_LQ, R_LPD = 0, 3, 6                     # stages 1..3
R_LPNC, R_REL = 9, 13                           # stages 1..4
NRES = 17
# scalars
S_T, S_DT, S_DTNEXT, S_TEND, S_EPS, S_BADT = 0, 1, 2, 3, 4, 5
I_PAR, I_STEPS, I_STATUS, I_BADCELL, I_NCELL = 0, 1, 2, 3, 4
STATUS_OK, STATUS_NONPHYSICAL = 0, 1
WENO_Z, WENO_JS = 0, 1

GL3_S = (0.5 - 15 ** 0.5 / 10, 0.5, 0.5 + 15 ** 0.5 / 10)
GL3_W = (5 / 18, 8 / 18, 5 / 18)
XI = 1.0 / (2.0 * 3 ** 0.5)                     # interior Gauss points -/+ XI
XIS = (-XI, XI)
D1_VAL = 0.5                                    # value weights at -/+ XI: (1/2, 1/2)
AE = [[float(v) for v in row] for row in imex.A_EX]
AI = [[float(v) for v in row] for row in imex.A_IM]

arr3 = ti.types.ndarray(dtype=ti.f64, ndim=3)
arr2 = ti.types.ndarray(dtype=ti.f64, ndim=2)
arr1 = ti.types.ndarray(dtype=ti.f64, ndim=1)
iarr1 = ti.types.ndarray(dtype=ti.i32, ndim=1)


# ----------------------------------------------------------------------------- WENO3
@ti.func
def _w(d0, d1, b0, b1, eps, variant: ti.template()):
    a0 = 0.0
    a1 = 0.0
    if ti.static(variant == WENO_Z):
        t = ti.abs(b0 - b1)
        a0 = d0 * (1.0 + (t / (b0 + eps)) ** 2)
        a1 = d1 * (1.0 + (t / (b1 + eps)) ** 2)
    else:
        a0 = d0 / (eps + b0) ** 2
        a1 = d1 / (eps + b1) ** 2
    return a0 / (a0 + a1), a1 / (a0 + a1)


@ti.func
def weno_left(vm, v0, vp, s, eps, variant: ti.template()):
    b0 = ((v0 - vm) / s) ** 2
    b1 = ((vp - v0) / s) ** 2
    w0, w1 = _w(2.0 / 3.0, 1.0 / 3.0, b0, b1, eps, variant)
    return w0 * (0.5 * vm + 0.5 * v0) + w1 * (1.5 * v0 - 0.5 * vp)


@ti.func
def weno_right(vm, v0, vp, s, eps, variant: ti.template()):
    b0 = ((v0 - vm) / s) ** 2
    b1 = ((vp - v0) / s) ** 2
    w0, w1 = _w(1.0 / 3.0, 2.0 / 3.0, b0, b1, eps, variant)
    return w0 * (-0.5 * vm + 1.5 * v0) + w1 * (0.5 * v0 + 0.5 * vp)


@ti.func
def weno_gauss(vm, v0, vp, s, eps, xi, variant: ti.template()):
    """Value and d/dxi slope at interior point xi = -/+ XI."""
    b0 = ((v0 - vm) / s) ** 2
    b1 = ((vp - v0) / s) ** 2
    w0, w1 = _w(1.0 - D1_VAL, D1_VAL, b0, b1, eps, variant)
    val = w0 * (v0 + (v0 - vm) * xi) + w1 * (v0 + (vp - v0) * xi)
    z0, z1 = _w(0.5 - xi, 0.5 + xi, b0, b1, eps, variant)
    slope = z0 * (v0 - vm) + z1 * (vp - v0)
    return val, slope


# ----------------------------------------------------------------------------- tube law
@ti.func
def powe(a, e):
    """a**e with fast paths for the exponents of arteries (1/2, 0); pow() is slow."""
    r = 1.0
    if e == 0.5:
        r = ti.sqrt(a)
    elif e != 0.0:
        r = a ** e
    return r


@ti.func
def law_terms(a, m, n):
    """(alpha^m - alpha^n, m alpha^m - n alpha^n)."""
    am = powe(a, m)
    an = powe(a, n)
    return am - an, m * am - n * an


@ti.func
def d_coeff(A, A0, K0, m, n):
    _e, g = law_terms(A / A0, m, n)
    return K0 * g / A


# ----------------------------------------------------------------------------- DOT


@ti.func
def dot_parts(AL, qL, pL, AR, qR, pR, A0L, K0L, A0R, K0R, m, n, rho, full: ti.template()):
    """C = sum w M dQ and V = sum w |M| dQ on the segment path (3-point Gauss-Legendre).

    With full = False only the p row of C (which needs A and q only) is computed.
    """
    dA = AR - AL
    dq = qR - qL
    dp = pR - pL
    C = ti.Vector([0.0, 0.0, 0.0])
    V = ti.Vector([0.0, 0.0, 0.0])
    for g in ti.static(range(3)):
        s = GL3_S[g]
        w = GL3_W[g]
        A = AL + s * dA
        A0 = A0L + s * (A0R - A0L)
        K0 = K0L + s * (K0R - K0L)
        d = d_coeff(A, A0, K0, m, n)
        if ti.static(full):
            q = qL + s * dq
            u = q / A
            c = ti.sqrt(A * d / rho)
            M0 = dq
            M1 = -u * u * dA + 2.0 * u * dq + A / rho * dp
            M2 = d * dq
            # |M| = a1 M + a2 M^2 (eigenvalues u - c, 0, u + c), valid in any flow regime
            l1 = u - c
            l3 = u + c
            s1 = ti.math.sign(l1)
            s3 = ti.math.sign(l3)
            a1 = (s1 * l3 - s3 * l1) / (l3 - l1)
            a2 = (s3 - s1) / (l3 - l1)
            C += w * ti.Vector([M0, M1, M2])
            V += w * (a1 * ti.Vector([M0, M1, M2])
                      + a2 * ti.Vector([M1, -u * u * M0 + 2.0 * u * M1 + A / rho * M2, d * M1]))
        else:
            C[2] += w * d * dq
    return C, V


# ----------------------------------------------------------------------------- residual
@ti.func
def residual(st: ti.template(), par: ti.template(), slot, i, eps, variant: ti.template(),
             full: ti.template()):
    """Residual parts of cell i for the state in `slot`.

    Returns (LA, Lq, Lpnc, Lpd, Fbar); with full = False only Lpnc and Fbar are computed
    (they depend on A and q only).  See reference/scheme.py for the formulas.
    """
    rho = par[P_RHO, i]
    m = par[P_M, i]
    n = par[P_N, i]
    dx = par[P_DX, i]
    sA = par[P_SA, i]
    sq = par[P_SQ, i]
    sp = par[P_SP, i]
    Am2 = st[slot, 0, i - 2]
    Am1 = st[slot, 0, i - 1]
    A00 = st[slot, 0, i]
    Ap1 = st[slot, 0, i + 1]
    Ap2 = st[slot, 0, i + 2]
    qm2 = st[slot, 1, i - 2]
    qm1 = st[slot, 1, i - 1]
    q00 = st[slot, 1, i]
    qp1 = st[slot, 1, i + 1]
    qp2 = st[slot, 1, i + 2]
    # faces: right edge of i-1, both edges of i, left edge of i+1
    A_rm = weno_right(Am2, Am1, A00, sA, eps, variant)
    A_li = weno_left(Am1, A00, Ap1, sA, eps, variant)
    A_ri = weno_right(Am1, A00, Ap1, sA, eps, variant)
    A_lp = weno_left(A00, Ap1, Ap2, sA, eps, variant)
    q_rm = weno_right(qm2, qm1, q00, sq, eps, variant)
    q_li = weno_left(qm1, q00, qp1, sq, eps, variant)
    q_ri = weno_right(qm1, q00, qp1, sq, eps, variant)
    q_lp = weno_left(q00, qp1, qp2, sq, eps, variant)
    p_rm = 0.0
    p_li = 0.0
    p_ri = 0.0
    p_lp = 0.0
    pm1 = 0.0
    p00 = 0.0
    pp1 = 0.0
    if ti.static(full):
        pm2 = st[slot, 2, i - 2]
        pm1 = st[slot, 2, i - 1]
        p00 = st[slot, 2, i]
        pp1 = st[slot, 2, i + 1]
        pp2 = st[slot, 2, i + 2]
        p_rm = weno_right(pm2, pm1, p00, sp, eps, variant)
        p_li = weno_left(pm1, p00, pp1, sp, eps, variant)
        p_ri = weno_right(pm1, p00, pp1, sp, eps, variant)
        p_lp = weno_left(p00, pp1, pp2, sp, eps, variant)
    CL, VL = dot_parts(A_rm, q_rm, p_rm, A_li, q_li, p_li,
                       par[P_A0 + 1, i - 1], par[P_K0 + 1, i - 1], par[P_A0, i], par[P_K0, i],
                       m, n, rho, full)
    CR, VR = dot_parts(A_ri, q_ri, p_ri, A_lp, q_lp, p_lp,
                       par[P_A0 + 1, i], par[P_K0 + 1, i], par[P_A0, i + 1], par[P_K0, i + 1],
                       m, n, rho, full)
    Iq = 0.0
    Ip = 0.0
    Fbar = 0.0
    for g in ti.static(range(2)):
        xi = XIS[g]
        Ag, _sA = weno_gauss(Am1, A00, Ap1, sA, eps, xi, variant)
        _qg, qs = weno_gauss(qm1, q00, qp1, sq, eps, xi, variant)
        A0g = par[P_A0 + 2 + g, i]
        K0g = par[P_K0 + 2 + g, i]
        Kig = par[P_KI + 2 + g, i]
        p0g = par[P_P0 + 2 + g, i]
        Ip += 0.5 * d_coeff(Ag, A0g, K0g, m, n) * qs
        e, _g = law_terms(Ag / A0g, m, n)
        Fbar += 0.5 * (p0g + Kig * e)
        if ti.static(full):
            _pg, ps = weno_gauss(pm1, p00, pp1, sp, eps, xi, variant)
            Iq += 0.5 * Ag / rho * ps
    Lpnc = -(0.5 * CL[2] + 0.5 * CR[2] + Ip) / dx
    LA = 0.0
    Lq = 0.0
    Lpd = 0.0
    if ti.static(full):
        fA = q_ri - q_li
        fq = q_ri * q_ri / A_ri - q_li * q_li / A_li
        LA = -(0.5 * (CL[0] + VL[0]) + 0.5 * (CR[0] - VR[0]) + fA) / dx
        Lq = -(0.5 * (CL[1] + VL[1]) + 0.5 * (CR[1] - VR[1]) + fq + Iq) / dx
        Lpd = -(0.5 * VL[2] - 0.5 * VR[2]) / dx
    return LA, Lq, Lpnc, Lpd, Fbar


# ----------------------------------------------------------------------------- stages
@ti.func
def _explicit_update(st: ti.template(), res: ti.template(), s, k: ti.template(), b, dt,
                     LA_k, Lq_k):
    """A and q of stage k+1 at cell s, given the stage-k residual (not yet stored)."""
    A = st[b, 0, s]
    q = st[b, 1, s]
    for j in ti.static(range(k)):
        if ti.static(AE[k + 1][j] != 0.0):
            A += dt * AE[k + 1][j] * res[R_LA + j, s]
            q += dt * AE[k + 1][j] * res[R_LQ + j, s]
    A += dt * AE[k + 1][k] * LA_k
    q += dt * AE[k + 1][k] * Lq_k
    return A, q


@ti.func
def _implicit_p(st: ti.template(), res: ti.template(), par: ti.template(), s, k: ti.template(),
                b, dt, Lpnc_k, F_k):
    """p of stage k (k >= 1, 0-based) at cell s, closed form of eq. IMEX_p."""
    tau = par[P_TAU, s]
    X = st[b, 2, s]
    S = 0.0
    for j in ti.static(range(min(k, 3))):
        if ti.static(AE[k][j] != 0.0):
            X += dt * AE[k][j] * res[R_LPD + j, s]
    for j in ti.static(range(min(k, 4))):
        if ti.static(AI[k][j] != 0.0):
            X += dt * AI[k][j] * res[R_LPNC + j, s]
            S += AI[k][j] * res[R_REL + j, s]
    akk = AI[k][k]
    X += dt * akk * Lpnc_k
    return (tau * X - dt * S + dt * akk * F_k) / (tau + dt * akk)


@ti.func
def _loop_full(st: ti.template(), res: ti.template(), par: ti.template(), src: ti.template(),
               ncell, k: ti.template(), b, dt, eps, variant: ti.template()):
    """Full residual of stage k, stored; then A, q of stage k+1 (into slot k+1)."""
    for j in range(ncell):
        s = src[j]
        slot = b                      # stage 1 is Q^n; stage k+1 (0-based k) lives in slot k+1
        if ti.static(k > 0):
            slot = k + 1
        LA, Lq, Lpnc, Lpd, Fbar = residual(st, par, slot, s, eps, variant, True)
        if s == j:
            res[R_LA + k, j] = LA
            res[R_LQ + k, j] = Lq
            res[R_LPD + k, j] = Lpd
            if ti.static(k == 0):
                res[R_LPNC, j] = Lpnc
                res[R_REL, j] = st[b, 2, j] - Fbar
        A, q = _explicit_update(st, res, s, k, b, dt, LA, Lq)
        st[k + 2, 0, j] = A
        st[k + 2, 1, j] = q


@ti.func
def _loop_p(st: ti.template(), res: ti.template(), par: ti.template(), src: ti.template(),
            ncell, k: ti.template(), b, dt, eps, variant: ti.template()):
    """Implicit p of stage k (k = 1, 2), from the p-transport term of stage-k A, q."""
    for j in range(ncell):
        s = src[j]
        _a, _b, Lpnc, _c, Fbar = residual(st, par, k + 1, s, eps, variant, False)
        p = _implicit_p(st, res, par, s, k, b, dt, Lpnc, Fbar)
        if s == j:
            res[R_LPNC + k, j] = Lpnc
            res[R_REL + k, j] = p - Fbar
        st[k + 1, 2, j] = p


@ti.func
def _loop_last(st: ti.template(), res: ti.template(), par: ti.template(), src: ti.template(),
               scal: ti.template(), ints: ti.template(), ncell, b, dt, eps,
               variant: ti.template()):
    """Stage 4 p, then stage 5 (= Q^{n+1}) pointwise; next dt and physical checks."""
    nb = 1 - b
    for j in range(ncell):
        s = src[j]
        _a, _b, Lpnc4, _c, F4 = residual(st, par, 4, s, eps, variant, False)
        p4 = _implicit_p(st, res, par, s, 3, b, dt, Lpnc4, F4)
        # stage 5: same A, q as stage 4, so L_pnc^(5) = L_pnc^(4) and F^(5) = F^(4)
        tau = par[P_TAU, s]
        X = st[b, 2, s]
        S = 0.0
        for jj in ti.static(range(3)):
            if ti.static(AE[4][jj] != 0.0):
                X += dt * AE[4][jj] * res[R_LPD + jj, s]
        for jj in ti.static(range(3)):
            if ti.static(AI[4][jj] != 0.0):
                X += dt * AI[4][jj] * res[R_LPNC + jj, s]
                S += AI[4][jj] * res[R_REL + jj, s]
        X += dt * (AI[4][3] + AI[4][4]) * Lpnc4
        S += AI[4][3] * (p4 - F4)
        a55 = AI[4][4]
        p5 = (tau * X - dt * S + dt * a55 * F4) / (tau + dt * a55)
        A = st[4, 0, j]
        q = st[4, 1, j]
        st[nb, 0, j] = A
        st[nb, 1, j] = q
        st[nb, 2, j] = p5
        if s == j:
            m = par[P_M, j]
            n = par[P_N, j]
            _e, g = law_terms(A / par[P_A0C, j], m, n)
            c2 = par[P_K0C, j] * g / par[P_RHO, j]
            u = q / A
            ok = A > 0.0 and c2 > 0.0 and p5 == p5 and q == q and ti.abs(p5) < 1e300
            if ok:
                c = ti.sqrt(c2)
                dt_j = ti.max(par[P_CFLDX, j] / (ti.abs(u) + c), par[P_DTPAR, j])
                ti.atomic_min(scal[S_DTNEXT], dt_j)
            if not ok:
                ints[I_STATUS] = STATUS_NONPHYSICAL
                ti.atomic_min(ints[I_BADCELL], j)


@ti.func
def _step_body(st: ti.template(), res: ti.template(), par: ti.template(), src: ti.template(),
               scal: ti.template(), ints: ti.template(), variant: ti.template()):
    """One BPR(3,4,3) step.  Six loops:
       full(1) -> p(2) -> full(2) -> p(3) -> full(3) -> p(4) + stage 5 + next dt."""
    ncell = ints[I_NCELL]
    b = ints[I_PAR]
    eps = scal[S_EPS]
    dt = ti.min(scal[S_DTNEXT], scal[S_TEND] - scal[S_T])
    scal[S_DT] = dt
    scal[S_DTNEXT] = 1e300
    _loop_full(st, res, par, src, ncell, 0, b, dt, eps, variant)
    _loop_p(st, res, par, src, ncell, 1, b, dt, eps, variant)
    _loop_full(st, res, par, src, ncell, 1, b, dt, eps, variant)
    _loop_p(st, res, par, src, ncell, 2, b, dt, eps, variant)
    _loop_full(st, res, par, src, ncell, 2, b, dt, eps, variant)
    _loop_last(st, res, par, src, scal, ints, ncell, b, dt, eps, variant)
    if ints[I_STATUS] == STATUS_OK:
        scal[S_T] = scal[S_T] + dt
        if scal[S_TEND] - scal[S_T] < 1e-13 * ti.max(1.0, ti.abs(scal[S_TEND])):
            scal[S_T] = scal[S_TEND]
    else:
        scal[S_BADT] = scal[S_T] + dt
    ints[I_PAR] = 1 - b
    ints[I_STEPS] = ints[I_STEPS] + 1


@ti.kernel
def step_parallel(st: arr3, res: arr2, par: arr2, src: iarr1, scal: arr1, ints: iarr1,
                  variant: ti.template()):
    """One time step with parallel loops over cells."""
    _step_body(st, res, par, src, scal, ints, variant)


@ti.kernel
def advance_serial(st: arr3, res: arr2, par: arr2, src: iarr1, scal: arr1, ints: iarr1,
                   max_steps: ti.i32, variant: ti.template()):
    """Up to max_steps time steps in one launch (serial loops), stopping at t_end or on
    a non-physical state."""
    ti.loop_config(serialize=True)
    for _ in range(max_steps):
        if ints[I_STATUS] == STATUS_OK and scal[S_T] < scal[S_TEND]:
            _step_body(st, res, par, src, scal, ints, variant)


@ti.kernel
def compute_dt(st: arr3, par: arr2, src: iarr1, scal: arr1, ints: iarr1):
    """dt for the state in the current base slot (first step)."""
    b = ints[I_PAR]
    scal[S_DTNEXT] = 1e300
    for j in range(ints[I_NCELL]):
        if src[j] == j:
            m = par[P_M, j]
            n = par[P_N, j]
            A = st[b, 0, j]
            _e, g = law_terms(A / par[P_A0C, j], m, n)
            c = ti.sqrt(par[P_K0C, j] * g / par[P_RHO, j])
            u = st[b, 1, j] / A
            ti.atomic_min(scal[S_DTNEXT],
                          ti.max(par[P_CFLDX, j] / (ti.abs(u) + c), par[P_DTPAR, j]))
