"""Taichi kernels: one BPR(3,4,3) IMEX step over a flat array of cells.

Layout (built in solver.py).  All vessels lie side by side in one flat cell array, each
padded with two ghost cells per side.  A ghost cell j is an alias of a vessel cell
src[j] (its periodic partner, the next cells of a joined vessel, or the end cell of a
transmissive or node end); every loop computes a ghost's value by doing the work of src[j]
itself, so that no extra synchronisation is needed to refresh ghosts between stages.
Boundary nodes (junctions, inlets, outlets) give the star states bs[:, end] of the vessel
ends at every stage (_loop_nodes); bf marks the faces that use them.

Arrays (ti.ndarray, so the kernels compile once per process, whatever the mesh):
  st[slot, var, cell]  state, var = (A, q, p); slots 0/1 hold Q^n and Q^{n+1}
                       (swapped by parity), slots 2, 3, 4 hold stages 2, 3, 4.
                       The p of stage 5 is Q^{n+1}'s, A and q of stage 5 equal stage 4's.
  res[row, cell]       stored stage residuals (rows R_*).
  par[row, cell]       static per-cell data (rows P_*), including the WENO values of the
                       wall parameters at faces and Gauss points, computed once.
  scal[row, pack] / ints (i32)   scalars: time, dt, status, ...; scal has one column
                       (pack) in scalar mode and, in lane mode, one per pack of lane
                       vectors: each member keeps its own time and time step

Per step, for each of the three explicit stages: node star states, the full residual
loop and the implicit-p loop (the last also does stage 4's p, stage 5, the Windkessels and
the next time step).  Cell loops run over blocks of BLOCK consecutive cells (parallel over
blocks), computing each face once.  `advance_fused` and `advance_interp` (with in-kernel
sampling) run many steps in one launch on nw CPU threads ("workers", each with its share of
the blocks and nodes, meeting at spin barriers: see _sync); `step_parallel` runs one step as
seven launches of parallel loops (for a GPU).  The same source compiles for scalar arrays
and for arrays of lane vectors, one ensemble member per lane (see "lanes").
"""
import taichi as ti

from . import imex
from . import junctions as J
from . import tubelaw_ti as T
from .lanemath import vabs, vsign
from .tubelaw_ti import alpha_inv_area, law_terms

# static per-cell rows
P_A0, P_K0, P_KI, P_P0 = 0, 4, 8, 12           # each 4 rows: left face, right face, g-, g+
P_TAU, P_M, P_N, P_RHO, P_IDX = 16, 17, 18, 19, 20   # P_IDX: 1/dx
P_SA, P_SQ, P_SP = 21, 22, 23                   # inverse reconstruction scales of A, q, p
P_A0C, P_K0C = 24, 25                           # cell averages of A0, K0 (wave speed)
P_DTPAR, P_CFLDX = 26, 27                       # nu (dx/L)^2 Tbar and CFL dx
P_FRIC = 28                                     # wall friction 2 (gamma + 2) pi mu / rho [m^2/s]
NPAR = 29
# residual rows
R_LA, R_LQ, R_LPD = 0, 3, 6                     # stages 1..3
R_LPNC, R_REL = 9, 13                           # stages 1..4
NRES = 17
# scalars
S_T, S_DT, S_DTNEXT, S_TEND, S_IEPS, S_BADT, S_TPREV, S_STATUS = 0, 1, 2, 3, 4, 5, 6, 7
I_PAR, I_STEPS, I_STATUS, I_BADCELL, I_NCELL, I_NNODE, I_BADNODE, I_SPLIT, I_NSAMP = range(9)
I_NPACK, I_NCP, I_NNP, I_NEP, I_ALLDONE = 9, 10, 11, 12, 13   # packs; cells, nodes, ends per pack
I_LANE_NSAMP = 16                  # lane mode: samples written, per pack and lane (ints grows)
NINTS = 16
STATUS_OK, STATUS_NONPHYSICAL, STATUS_NODE = 0, 1, 2
WENO_Z, WENO_JS = 0, 1
BLOCK = 64                                     # cells per block of the cell loops

GL3_S = (0.5 - 15 ** 0.5 / 10, 0.5, 0.5 + 15 ** 0.5 / 10)
GL3_W = (5 / 18, 8 / 18, 5 / 18)
XI = 1.0 / (2.0 * 3 ** 0.5)                     # interior Gauss points -/+ XI
XIS = (-XI, XI)
AE = [[float(v) for v in row] for row in imex.A_EX]
CE = [float(v) for v in imex.C_EX]
AI = [[float(v) for v in row] for row in imex.A_IM]

# Float arrays of the scheme: f64, or (lane mode) vectors of LANES f64, one lane per
# ensemble member (see "lanes" below); the kernels compile once for each element type.
arr3 = ti.types.ndarray(ndim=3)
arr2 = ti.types.ndarray(ndim=2)
arr1 = ti.types.ndarray(dtype=ti.f64, ndim=1)
sarr = ti.types.ndarray(ndim=2)        # scal[row, pack]: f64, or lane vectors (see "lanes")
iarr1 = ti.types.ndarray(dtype=ti.i32, ndim=1)
iarr2 = ti.types.ndarray(dtype=ti.i32, ndim=2)


# ----------------------------------------------------------------------------- lanes
# Lane mode: every float array element holds LANES members of an ensemble that share one
# topology (the same cells, nodes and ends), so that one cell's arithmetic runs on all of
# them at once.  Lane kernels are compiled with Taichi's LLVM vectors (the solver wraps
# their calls in backend.vector_codegen), so a lane vector is one LLVM vector and its
# arithmetic SIMD instructions; lanemath.py lists what that code path lacks and how the
# code below avoids it.  The code is written once for both modes: values are scalars or
# lane vectors, per-lane decisions are masks (ti.select), and only values that are equal
# in every lane (the tube-law exponents, the topology) steer branches.  The compile-time
# switch `cfg` carries the WENO variant and the lane count: cfg = weno + 2 * lanes (lanes
# 0: scalars).
def make_cfg(weno, lanes=0):
    return weno + 2 * lanes


@ti.func
def _zero(cfg: ti.template()):
    """0.0 as a value of this mode (a lane vector in lane mode)."""
    if ti.static(cfg // 2 > 0):
        return ti.Vector.zero(ti.f64, cfg // 2)
    else:
        return 0.0


@ti.func
def _izero(cfg: ti.template()):
    if ti.static(cfg // 2 > 0):
        return ti.Vector.zero(ti.i32, cfg // 2)
    else:
        return 0


@ti.func
def _zeros(nrow: ti.template(), cfg: ti.template()):
    """nrow values of this mode (a vector, or nrow x lanes in lane mode)."""
    if ti.static(cfg // 2 > 0):
        return ti.Matrix.zero(ti.f64, nrow, cfg // 2)
    else:
        return ti.Vector.zero(ti.f64, nrow)


@ti.func
def _pack3(a, b, c, cfg: ti.template()):
    if ti.static(cfg // 2 > 0):
        return ti.Matrix.rows([a, b, c])
    else:
        return ti.Vector([a, b, c])


@ti.func
def _pack6(a, b, c, d, e, f, cfg: ti.template()):
    if ti.static(cfg // 2 > 0):
        return ti.Matrix.rows([a, b, c, d, e, f])
    else:
        return ti.Vector([a, b, c, d, e, f])


@ti.func
def _row(M, i: ti.template(), cfg: ti.template()):
    """Value i of a _pack3/_pack6/_zeros container."""
    if ti.static(cfg // 2 > 0):
        return ti.Vector([M[i, ll] for ll in ti.static(range(cfg // 2))])
    else:
        return M[i]


@ti.func
def _all(c, cfg: ti.template()):
    """True where every lane of a condition holds.  The mask becomes integers first: lanes of
    a mask read one by one come out wrong in Taichi's LLVM vectors (see lanemath)."""
    if ti.static(cfg // 2 > 0):
        m = ti.select(c, 1, 0)
        r = m[0]
        for ll in ti.static(range(1, cfg // 2)):
            r = r & m[ll]
        return r
    else:
        return c


@ti.func
def _fill(x, cfg: ti.template()):
    """The scalar x as a value of this mode (every lane x)."""
    return _zero(cfg) + x


@ti.func
def _atomic_min(a: ti.template(), i, p, v, cfg: ti.template()):
    """a[i, p] = min(a[i, p], v), lane by lane; read first: rare writes, no cache-line
    contention."""
    if ti.static(cfg // 2 > 0):
        for ll in ti.static(range(cfg // 2)):
            if v[ll] < a[i, p][ll]:
                ti.atomic_min(a[i, p][ll], v[ll])
    else:
        if v < a[i, p]:
            ti.atomic_min(a[i, p], v)


@ti.func
def _pack_of(i, ints: ti.template(), per: ti.template(), cfg: ti.template()):
    """The pack (scal column) of cell, node or end i (per: I_NCP, I_NNP or I_NEP); 0 in
    scalar mode, where a flat batch shares one time step."""
    p = 0
    if ti.static(cfg // 2 > 0):
        p = i // ints[per]
    return p


@ti.func
def _uni(v, cfg: ti.template()):
    """A value that is the same in every lane (the tube-law exponents), as a scalar."""
    if ti.static(cfg // 2 > 0):
        return v[0]
    else:
        return v


# ----------------------------------------------------------------------------- WENO3
@ti.func
def _factors(vm, v0, vp, s, ie, cfg: ti.template()):
    """Nonlinear factors g0, g1 of the two sub-stencils: a weight is d_k g_k / sum d_j g_j
    for linear weights d_k.  `s` is the INVERSE of the variable's reconstruction scale (par
    rows P_SA, P_SQ, P_SP hold 1/scale) and `ie` = 1/eps: the smoothness indicators are
    b_k = ((v0 - vm) / scale)^2, used here as beta_k = b_k / eps.

    Every weight is homogeneous of degree 0 in (g0, g1), so the paper's factors may be
    multiplied by any common positive number; multiplying by (1 + beta_0)^2 (1 + beta_1)^2
    clears their denominators.  WENO-Z, 1 + (|b_0 - b_1| / (b_k + eps))^2, becomes
    B_j^2 (B_k^2 + (beta_0 - beta_1)^2) with B = 1 + beta and j the other sub-stencil;
    WENO-JS, 1 / (eps + b_k)^2, becomes B_j^2.  No division (the slowest vector operation),
    and g >= 1, so nothing underflows."""
    be0 = ((v0 - vm) * s) ** 2 * ie
    be1 = ((vp - v0) * s) ** 2 * ie
    B0 = be0 + 1.0
    B1 = be1 + 1.0
    if ti.static(cfg % 2 == WENO_Z):
        t2 = (be0 - be1) ** 2
        return B1 * B1 * (B0 * B0 + t2), B0 * B0 * (B1 * B1 + t2)
    else:
        return B1 * B1, B0 * B0


# A face value is computed by the same operations whether it comes from weno_left/right or
# from weno_cell, so a face passed on from the previous cell (face reuse) equals one computed
# afresh bit for bit, wherever a loop over cells starts.
@ti.func
def _left_face(vm, v0, vp, g0, g1):
    a0 = (2.0 / 3.0) * g0
    a1 = (1.0 / 3.0) * g1
    return (a0 * (0.5 * vm + 0.5 * v0) + a1 * (1.5 * v0 - 0.5 * vp)) / (a0 + a1)


@ti.func
def _right_face(vm, v0, vp, g0, g1):
    a0 = (1.0 / 3.0) * g0
    a1 = (2.0 / 3.0) * g1
    return (a0 * (-0.5 * vm + 1.5 * v0) + a1 * (0.5 * v0 + 0.5 * vp)) / (a0 + a1)


@ti.func
def weno_left(vm, v0, vp, s, ie, cfg: ti.template()):
    """Value at the left face of the cell holding v0 (stencil vm, v0, vp)."""
    g0, g1 = _factors(vm, v0, vp, s, ie, cfg)
    return _left_face(vm, v0, vp, g0, g1)


@ti.func
def weno_right(vm, v0, vp, s, ie, cfg: ti.template()):
    """Value at the right face of the cell holding v0."""
    g0, g1 = _factors(vm, v0, vp, s, ie, cfg)
    return _right_face(vm, v0, vp, g0, g1)


@ti.func
def weno_cell(vm, v0, vp, s, ie, cfg: ti.template()):
    """All reconstructions of one cell's stencil with the nonlinear factors computed once:
    (left face, right face, value at -XI, value at +XI, slope at -XI, slope at +XI).
    The interior weights use the normalised factors (sum 1), whose denominators lie in
    [1/2 - XI, 1/2 + XI], so the two slopes share one division."""
    g0, g1 = _factors(vm, v0, vp, s, ie, cfg)
    dm = v0 - vm
    dp = vp - v0
    inv_g = 1.0 / (g0 + g1)
    w0 = g0 * inv_g
    w1 = g1 * inv_g
    # interior Gauss points +-XI: values with linear weights (1/2, 1/2), slopes with
    # (1/2 -+ xi)
    val = [w0 * (v0 + dm * XIS[k]) + w1 * (v0 + dp * XIS[k]) for k in ti.static(range(2))]
    num = [(0.5 - XIS[k]) * w0 * dm + (0.5 + XIS[k]) * w1 * dp for k in ti.static(range(2))]
    den = [(0.5 - XIS[k]) * w0 + (0.5 + XIS[k]) * w1 for k in ti.static(range(2))]
    inv_dd = 1.0 / (den[0] * den[1])
    return (_left_face(vm, v0, vp, g0, g1), _right_face(vm, v0, vp, g0, g1),
            val[0], val[1], num[0] * den[1] * inv_dd, num[1] * den[0] * inv_dd)


# ----------------------------------------------------------------------------- DOT


@ti.func
def dot_parts(AL, qL, pL, AR, qR, pR, A0L, K0L, A0R, K0R, m, n, inv_rho, full: ti.template(),
              cfg: ti.template()):
    """C = sum w M dQ and V = sum w |M| dQ on the segment path (3-point Gauss-Legendre),
    as _pack3 containers; inv_rho = 1/rho.

    With full = False only the p row of C (which needs A and q only) is computed.
    """
    dA = AR - AL
    dq = qR - qL
    dp = pR - pL
    C0, C1, C2 = _zero(cfg), _zero(cfg), _zero(cfg)
    V0, V1, V2 = _zero(cfg), _zero(cfg), _zero(cfg)
    for g in ti.static(range(3)):
        s = GL3_S[g]
        w = GL3_W[g]
        A = AL + s * dA
        A0 = A0L + s * (A0R - A0L)
        K0 = K0L + s * (K0R - K0L)
        alpha, inv_A = alpha_inv_area(A, A0)
        _e, lg = law_terms(alpha, m, n)
        Kg = K0 * lg                      # A d(A): the wave speed needs no division by A
        d = Kg * inv_A
        if ti.static(full):
            u = (qL + s * dq) * inv_A
            c = ti.sqrt(Kg * inv_rho)
            Ar = A * inv_rho
            M0 = dq
            M1 = -1.0 * u * u * dA + 2.0 * u * dq + Ar * dp
            M2 = d * dq
            # |M| = a1 M + a2 M^2 (eigenvalues u - c, 0, u + c), valid in any flow regime
            l1 = u - c
            l3 = u + c
            s1 = vsign(l1)
            s3 = vsign(l3)
            inv_2c = 0.5 / c              # l3 - l1 = 2 c
            a1 = (s1 * l3 - s3 * l1) * inv_2c
            a2 = (s3 - s1) * inv_2c
            C0 += w * M0
            C1 += w * M1
            C2 += w * M2
            V0 += w * (a1 * M0 + a2 * M1)
            V1 += w * (a1 * M1 + a2 * (-1.0 * u * u * M0 + 2.0 * u * M1 + Ar * M2))
            V2 += w * (a1 * M2 + a2 * (d * M1))
        else:
            C2 += w * d * dq
    return _pack3(C0, C1, C2, cfg), _pack3(V0, V1, V2, cfg)


# ----------------------------------------------------------------------------- residual
@ti.func
def residual(st: ti.template(), par: ti.template(), bf: ti.template(), bs: ti.template(), slot, i,
             ie, cfg: ti.template(), full: ti.template(), use, cf, cC, cV):
    """Residual parts of cell i for the state in `slot`.

    Returns (LA, Lq, Lpnc, Lpd, Fbar, faceR, CR, VR); with full = False only Lpnc and Fbar
    are computed (they depend on A and q only).  See reference/scheme.py for the formulas.

    Face reuse (loops over blocks of cells): with use = 1 the left face of cell i is taken from the
    previous cell's right face (cf: its reconstructed values on both sides, cC, cV: its
    fluctuation parts), which the caller passes on from the last call; the same numbers,
    computed once instead of twice.

    A face at a boundary node (bf[0 or 1, i] = end index >= 0) uses the star state of that
    end, bs[:, end], as its outer state; its p-row central part is then treated explicitly
    (it goes to Lpd, since the star state depends on p through Gamma_3).
    """
    inv_rho = 1.0 / par[P_RHO, i]
    m = _uni(par[P_M, i], cfg)
    n = _uni(par[P_N, i], cfg)
    inv_dx = par[P_IDX, i]
    sA = par[P_SA, i]
    sq = par[P_SQ, i]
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
    A_rm = _row(cf, 0, cfg)
    A_li = _row(cf, 3, cfg)
    q_rm = _row(cf, 1, cfg)
    q_li = _row(cf, 4, cfg)
    wA = weno_cell(Am1, A00, Ap1, sA, ie, cfg)
    wq = weno_cell(qm1, q00, qp1, sq, ie, cfg)
    if use == 0:
        A_rm = weno_right(Am2, Am1, A00, sA, ie, cfg)
        A_li = wA[0]
        q_rm = weno_right(qm2, qm1, q00, sq, ie, cfg)
        q_li = wq[0]
    A_ri = wA[1]
    A_lp = weno_left(A00, Ap1, Ap2, sA, ie, cfg)
    q_ri = wq[1]
    q_lp = weno_left(q00, qp1, qp2, sq, ie, cfg)
    p_rm, p_li, p_ri, p_lp, sp0, sp1 = _p_faces(st, par, slot, i, cf, use, ie, full, cfg)
    eL = bf[0, i]
    eR = bf[1, i]
    # outer states of the two faces: the neighbour's reconstruction, or at a boundary node
    # the star state of that vessel end (with this cell's face parameters)
    oAL, oqL, opL = A_rm, q_rm, p_rm
    A0L, K0L = par[P_A0 + 1, i - 1], par[P_K0 + 1, i - 1]
    oAR, oqR, opR = A_lp, q_lp, p_lp
    A0R, K0R = par[P_A0, i + 1], par[P_K0, i + 1]
    if eL >= 0:
        oAL, oqL, opL = bs[0, eL], bs[1, eL], bs[2, eL]
        A0L, K0L = par[P_A0, i], par[P_K0, i]
    if eR >= 0:
        oAR, oqR, opR = bs[0, eR], bs[1, eR], bs[2, eR]
        A0R, K0R = par[P_A0 + 1, i], par[P_K0 + 1, i]
    CL = cC
    VL = cV
    if use == 0:
        CL, VL = dot_parts(oAL, oqL, opL, A_li, q_li, p_li, A0L, K0L, par[P_A0, i], par[P_K0, i],
                           m, n, inv_rho, full, cfg)
    CR, VR = dot_parts(A_ri, q_ri, p_ri, oAR, oqR, opR, par[P_A0 + 1, i], par[P_K0 + 1, i],
                       A0R, K0R, m, n, inv_rho, full, cfg)
    # at a node the interface state is the star state: the whole jump enters the cell
    # (D+ = C on the left, D- = C on the right), so the mass flux there is the star flux
    if eL >= 0:
        VL = CL
    if eR >= 0:
        VR = -1.0 * CR
    bLf = ti.select(eL >= 0, 1.0, 0.0)
    bRf = ti.select(eR >= 0, 1.0, 0.0)
    Iq = _zero(cfg)
    Ip = _zero(cfg)
    Fbar = _zero(cfg)
    for g in ti.static(range(2)):
        Ag = wA[2 + g]
        qs = wq[4 + g]
        A0g = par[P_A0 + 2 + g, i]
        K0g = par[P_K0 + 2 + g, i]
        Kig = par[P_KI + 2 + g, i]
        p0g = par[P_P0 + 2 + g, i]
        alpha, inv_Ag = alpha_inv_area(Ag, A0g)
        e, lg = law_terms(alpha, m, n)            # one evaluation for d(A) and F(A)
        Ip += 0.5 * K0g * lg * inv_Ag * qs
        Fbar += 0.5 * (p0g + Kig * e)
        if ti.static(full):
            Iq += 0.5 * Ag * inv_rho * (sp0, sp1)[g]
    Lpnc = -1.0 * (0.5 * _row(CL, 2, cfg) * (1.0 - bLf) + 0.5 * _row(CR, 2, cfg) * (1.0 - bRf)
                   + Ip) * inv_dx
    LA = _zero(cfg)
    Lq = _zero(cfg)
    Lpd = _zero(cfg)
    if ti.static(full):
        fA = q_ri - q_li
        fq = (q_ri * q_ri * A_li - q_li * q_li * A_ri) / (A_ri * A_li)
        LA = -1.0 * (0.5 * (_row(CL, 0, cfg) + _row(VL, 0, cfg))
                     + 0.5 * (_row(CR, 0, cfg) - _row(VR, 0, cfg)) + fA) * inv_dx
        Lq = -1.0 * (0.5 * (_row(CL, 1, cfg) + _row(VL, 1, cfg))
                     + 0.5 * (_row(CR, 1, cfg) - _row(VR, 1, cfg))
                     + fq + Iq) * inv_dx - par[P_FRIC, i] * q00 / A00
        Lpd = -1.0 * (0.5 * _row(VL, 2, cfg) - 0.5 * _row(VR, 2, cfg) + 0.5 * _row(CL, 2, cfg) * bLf
                      + 0.5 * _row(CR, 2, cfg) * bRf) * inv_dx
    faceR = _pack6(A_ri, q_ri, p_ri, A_lp, q_lp, p_lp, cfg)
    return LA, Lq, Lpnc, Lpd, Fbar, faceR, CR, VR


@ti.func
def _p_faces(st: ti.template(), par: ti.template(), slot, i, cf, use, ie, full: ti.template(),
             cfg: ti.template()):
    """p at the four faces around cell i (as residual's A and q) and its slopes at the
    interior Gauss points; zeros when only the A, q part is wanted (full = False)."""
    if ti.static(full):
        sp = par[P_SP, i]
        pm2 = st[slot, 2, i - 2]
        pm1 = st[slot, 2, i - 1]
        p00 = st[slot, 2, i]
        pp1 = st[slot, 2, i + 1]
        pp2 = st[slot, 2, i + 2]
        p_rm = _row(cf, 2, cfg)
        p_li = _row(cf, 5, cfg)
        wp = weno_cell(pm1, p00, pp1, sp, ie, cfg)
        if use == 0:
            p_rm = weno_right(pm2, pm1, p00, sp, ie, cfg)
            p_li = wp[0]
        return p_rm, p_li, wp[1], weno_left(p00, pp1, pp2, sp, ie, cfg), wp[4], wp[5]
    else:
        z = _zero(cfg)
        return z, z, z, z, z, z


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
    S = tau * 0.0                         # a zero of the mode's type (scalar or lanes)
    for j in ti.static(range(min(k, 3))):
        if ti.static(AE[k][j] != 0.0):
            X += dt * AE[k][j] * res[R_LPD + j, s]
    for j in ti.static(range(min(k, 4))):
        if ti.static(AI[k][j] != 0.0):
            X += dt * AI[k][j] * res[R_LPNC + j, s]
            S += AI[k][j] * res[R_REL + j, s]
    akk = AI[k][k]
    X += dt * akk * Lpnc_k
    return _relaxed_p(tau, X, S, F_k, dt, akk)


@ti.func
def _relaxed_p(tau, X, S, F, dt, akk):
    """(tau X - dt S + dt akk F) / (tau + dt akk), the closed form of eq. IMEX_p; X where
    dt = 0 (a lane whose member has reached its end time keeps its state; the denominator
    is then 1, not 0/0 when tau = 0)."""
    run = dt > 0.0
    den = tau + dt * akk + ti.select(run, 0.0, 1.0)
    return ti.select(run, (tau * X - dt * S + dt * akk * F) / den, X)


PASS_FULL, PASS_P, PASS_LAST = 0, 1, 2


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
            res[R_REL, j] = st[b, 2, j] - Fbar
    A, q = _explicit_update(st, res, s, k, b, dt, LA, Lq)
    st[k + 2, 0, j] = A
    st[k + 2, 1, j] = q


@ti.func
def _after_p(st: ti.template(), res: ti.template(), par: ti.template(), s, j, k: ti.template(),
             b, dt, Lpnc, Fbar):
    """Implicit p of stage k (k = 1, 2), from the p-transport term of stage-k A, q."""
    p = _implicit_p(st, res, par, s, k, b, dt, Lpnc, Fbar)
    if s == j:
        res[R_LPNC + k, j] = Lpnc
        res[R_REL + k, j] = p - Fbar
    st[k + 1, 2, j] = p


@ti.func
def _after_last(st: ti.template(), res: ti.template(), par: ti.template(), scal: ti.template(),
                ints: ti.template(), s, j, b, dt, Lpnc4, F4, cfg: ti.template()):
    """Stage 4 p, then stage 5 (= Q^{n+1}) pointwise; next dt and physical checks."""
    nb = 1 - b
    p4 = _implicit_p(st, res, par, s, 3, b, dt, Lpnc4, F4)
    # stage 5: same A, q as stage 4, so L_pnc^(5) = L_pnc^(4) and F^(5) = F^(4)
    tau = par[P_TAU, s]
    X = st[b, 2, s]
    S = tau * 0.0
    for jj in ti.static(range(3)):
        if ti.static(AE[4][jj] != 0.0):
            X += dt * AE[4][jj] * res[R_LPD + jj, s]
    for jj in ti.static(range(3)):
        if ti.static(AI[4][jj] != 0.0):
            X += dt * AI[4][jj] * res[R_LPNC + jj, s]
            S += AI[4][jj] * res[R_REL + jj, s]
    X += dt * (AI[4][3] + AI[4][4]) * Lpnc4
    S += AI[4][3] * (p4 - F4)
    p5 = _relaxed_p(tau, X, S, F4, dt, AI[4][4])
    A = st[4, 0, j]
    q = st[4, 1, j]
    st[nb, 0, j] = A
    st[nb, 1, j] = q
    st[nb, 2, j] = p5
    if s == j:
        m = _uni(par[P_M, j], cfg)
        n = _uni(par[P_N, j], cfg)
        _e, g = law_terms(A / par[P_A0C, j], m, n)
        c2 = par[P_K0C, j] * g / par[P_RHO, j]
        u = q / A
        ok = (A > 0.0) & (c2 > 0.0) & (p5 == p5) & (q == q) & (vabs(p5) < 1e300)
        if _all(ok, cfg):
            c = ti.sqrt(c2)
            _atomic_min(scal, S_DTNEXT, _pack_of(j, ints, I_NCP, cfg),
                        ti.max(par[P_CFLDX, j] / (vabs(u) + c), par[P_DTPAR, j]), cfg)
        else:
            ints[I_STATUS] = STATUS_NONPHYSICAL
            ti.atomic_min(ints[I_BADCELL], j)


@ti.func
def _cell_pass(st: ti.template(), res: ti.template(), par: ti.template(), src: ti.template(),
               bf: ti.template(), bs: ti.template(), scal: ti.template(), ints: ti.template(),
               c0, c1, k: ti.template(), kind: ti.template(), b, cfg: ti.template()):
    """One pass over the cells c0 <= j < c1: the residual of every cell, then the stage
    update of `kind` (PASS_FULL: stage k's full residual and explicit A, q; PASS_P: stage
    k's implicit p; PASS_LAST: stage 4's p, stage 5 and the next time step).

    Blocks of BLOCK consecutive cells: parallel over blocks, sequential inside a block,
    where each face is computed once and passed on to the next cell (face reuse)."""
    slot = 4                                  # PASS_LAST: stage 4
    if ti.static(kind == PASS_FULL):
        slot = b                              # stage 1 is Q^n; stage k+1 lives in slot k+1
        if ti.static(k > 0):
            slot = k + 1
    elif ti.static(kind == PASS_P):
        slot = k + 1
    for blk in range((c1 - c0 + BLOCK - 1) // BLOCK):
        cs = -10                              # cell of the previous iteration in this block
        ie = scal[S_IEPS, 0]                  # read in the loop (lanemath: no vector may
                                              # enter a parallel loop from outside it)
        cf = _zeros(6, cfg)
        cC = _zeros(3, cfg)
        cV = _zeros(3, cfg)
        for j in range(c0 + blk * BLOCK, ti.min(c0 + (blk + 1) * BLOCK, c1)):
            s = src[j]
            dt = scal[S_DT, _pack_of(j, ints, I_NCP, cfg)]
            use = 0
            if s == cs + 1:
                use = 1
            LA, Lq, Lpnc, Lpd, Fbar, fR, CR, VR = residual(st, par, bf, bs, slot, s, ie, cfg,
                                                          ti.static(kind == PASS_FULL),
                                                          use, cf, cC, cV)
            cs = s
            cf = fR
            cC = CR
            cV = VR
            if ti.static(kind == PASS_FULL):
                _after_full(st, res, s, j, k, b, dt, LA, Lq, Lpnc, Lpd, Fbar)
            elif ti.static(kind == PASS_P):
                _after_p(st, res, par, s, j, k, b, dt, Lpnc, Fbar)
            else:
                _after_last(st, res, par, scal, ints, s, j, b, dt, Lpnc, Fbar, cfg)


# ----------------------------------------------------------------------------- nodes
@ti.func
def _ce(k):
    """CE[k] for a run-time stage index."""
    r = 0.0
    for kk in ti.static(range(len(CE))):
        if k == kk:
            r = CE[kk]
    return r


@ti.func
def _ae(k, j):
    """AE[k][j] for run-time indices (stages 0..2 of the explicit tableau)."""
    r = 0.0
    for kk in ti.static(range(3)):
        for jj in ti.static(range(kk)):
            if ti.static(AE[kk][jj] != 0.0):
                if k == kk and j == jj:
                    r = AE[kk][jj]
    return r


@ti.func
def _lane(x, lane: ti.template()):
    """Lane `lane` of x (lane < 0: x is a scalar)."""
    if ti.static(lane >= 0):
        return x[lane]
    else:
        return x


@ti.func
def _wave1(wave: ti.template(), w0, wn, period, t, lane: ti.template()):
    """Periodic piecewise-linear waveform (times wave[0, w0:w0+wn] within one period) of
    one lane (lane < 0: scalar arrays)."""
    tt = t - period * ti.floor(t / period)
    v = _lane(wave[1, w0], lane)
    if wn > 1:
        k = w0
        while k < w0 + wn - 1 and _lane(wave[0, k + 1], lane) < tt:
            k += 1
        k1 = ti.min(k + 1, w0 + wn - 1)
        t0 = _lane(wave[0, k], lane)
        t1 = _lane(wave[0, k1], lane)
        v0 = _lane(wave[1, k], lane)
        v1 = _lane(wave[1, k1], lane)
        if k >= w0 + wn - 1:
            # between the last sample and the period end: wrap to the first sample
            t0 = _lane(wave[0, w0 + wn - 1], lane)
            t1 = _lane(wave[0, w0], lane) + period
            v0 = _lane(wave[1, w0 + wn - 1], lane)
            v1 = _lane(wave[1, w0], lane)
        elif tt <= _lane(wave[0, w0], lane):
            t0 = _lane(wave[0, w0 + wn - 1], lane) - period
            t1 = _lane(wave[0, w0], lane)
            v0 = _lane(wave[1, w0 + wn - 1], lane)
            v1 = _lane(wave[1, w0], lane)
        v = v0 + (v1 - v0) * (tt - t0) / (t1 - t0)
    return v


@ti.func
def _wave(wave: ti.template(), w0, wn, period, t, cfg: ti.template()):
    """The waveform at time t; in lane mode each lane has its own samples, period and time."""
    if ti.static(cfg // 2 > 0):
        v = _zero(cfg)
        for ll in ti.static(range(cfg // 2)):
            v[ll] = _wave1(wave, w0, wn, period[ll], t[ll], ll)
        return v
    else:
        return _wave1(wave, w0, wn, period, t, -1)


@ti.func
def _end_state(st: ti.template(), par: ti.template(), slot, c, s, ie, cfg: ti.template()):
    """Boundary-extrapolated (A, u, p) at the node-side face of end cell c (WENO3).

    The left-face value is the right-face formula on the mirrored stencil (exactly), so
    one reconstruction per variable serves both ends."""
    cm = c - 1
    cp = c + 1
    if s < 0:
        cm = c + 1
        cp = c - 1
    A = weno_right(st[slot, 0, cm], st[slot, 0, c], st[slot, 0, cp], par[P_SA, c], ie, cfg)
    q = weno_right(st[slot, 1, cm], st[slot, 1, c], st[slot, 1, cp], par[P_SQ, c], ie, cfg)
    p = weno_right(st[slot, 2, cm], st[slot, 2, c], st[slot, 2, cp], par[P_SP, c], ie, cfg)
    face = 1 if s > 0 else 0
    return A, q / A, p, par[P_A0 + face, c], par[P_K0 + face, c]


@ti.func
def _end_law(par: ti.template(), ends: ti.template(), e, cfg: ti.template()):
    """Vessel end e: its end cell c, side s (+1: the vessel ends at the node, -1: it starts
    there) and that vessel's tube-law exponents m, n and density rho."""
    c = ends[0, e]
    return (c, ti.cast(ends[1, e], ti.f64), _uni(par[P_M, c], cfg), _uni(par[P_N, c], cfg),
            par[P_RHO, c])


@ti.func
def _loop_nodes(st: ti.template(), par: ti.template(), bs: ti.template(), node_i: ti.template(),
                node_f: ti.template(), ends: ti.template(), eb: ti.template(),
                wave: ti.template(), scal: ti.template(), ints: ti.template(), k,
                b, dtf, cfg: ti.template(), n0, n1):
    """Star states of every vessel end at the boundary nodes n0 <= nd < n1, for stage k (0-based,
    a run-time value: this code is compiled once per kernel, not once per stage), at the
    stage time with dt = dtf x the pack's time step (dtf = 0: at the current time).

    Every node type is one scalar condition per end, h(A) = 0 (see junctions.py):
        h = cQ Q(A) + cP p(A) + cK rho u(A)^2 / 2 + cU u(A) + c0,
    with u(A) = u_b - s int_{A_b}^{A} c/a, p(A) = Gamma_3 + psi_E0(A), Q = A u.  A junction
    wraps it in an outer Newton on the common head H (c0 = -H), whose residual is the
    mass sum.  One Newton routine serves every type, which keeps the kernel small.
    In lane mode every lane iterates until it has converged and then keeps its values
    (masks), so each lane ends with the numbers a scalar run of its member gives.
    """
    slot = b
    if k > 0:
        slot = k + 1
    for nd in range(n0, n1):
        ie = scal[S_IEPS, 0]               # read in the loop, as in _cell_pass
        pk = _pack_of(nd, ints, I_NNP, cfg)
        dt = dtf * scal[S_DT, pk]
        tk = scal[S_T, pk] + _ce(k) * dt
        typ = node_i[J.NI_TYPE, nd]
        ne = node_i[J.NI_NENDS, nd]
        e0 = node_i[J.NI_END0, nd]
        static = node_i[J.NI_STATIC, nd]
        # boundary-extrapolated states, Gamma_3, and the initial head of a junction
        num = _zero(cfg)
        den = _zero(cfg)
        qscale = _zero(cfg)
        pscale = _zero(cfg)
        for e in range(e0, e0 + ne):
            c, s, m, n, rho = _end_law(par, ends, e, cfg)
            Ab, ub, pb, A0, K0 = _end_state(st, par, slot, c, s, ie, cfg)
            eb[0, e] = Ab
            eb[1, e] = ub
            eb[2, e] = pb - T.psi(Ab, A0, K0, m, n)        # Gamma_3
            eb[3, e] = A0
            eb[4, e] = K0
            eb[5, e] = Ab                                   # Newton iterate
            cb = T.celerity(Ab, A0, K0, m, n, rho)
            w = Ab / (rho * cb)
            num += w * (pb + (1.0 - static) * 0.5 * rho * ub * ub)
            den += w
            qscale += Ab * cb
            pscale = ti.max(pscale, rho * cb * cb)
        # coefficients of h for the single-end types (cP, cK, cU: the same in every lane)
        cQ = _zero(cfg)
        cP = 0.0
        cK = 0.0
        cU = 0.0
        c0 = _zero(cfg)
        H = num / den
        nouter = 1
        PC = _zero(cfg)
        if typ == J.NODE_JUNCTION:
            cP = 1.0
            cK = 1.0 - static
            nouter = J.MAX_OUTER
        elif typ == J.NODE_FLOW:
            qin = _wave(wave, node_i[J.NI_WAVE0, nd], node_i[J.NI_WAVEN, nd],
                        node_f[J.NF_PERIOD, nd], tk, cfg)
            cQ = _zero(cfg) + 1.0
            c0 = ti.cast(ends[1, e0], ti.f64) * qin
        elif typ == J.NODE_PRESSURE:
            cP = 1.0
            c0 = -1.0 * _wave(wave, node_i[J.NI_WAVE0, nd], node_i[J.NI_WAVEN, nd],
                              node_f[J.NF_PERIOD, nd], tk, cfg)
        elif typ == J.NODE_RCR or typ == J.NODE_RESIST:
            PC = node_f[J.NF_POUT, nd]
            if typ == J.NODE_RCR:
                PC = node_f[J.NF_PC, nd]
                for jj in ti.static(range(3)):
                    if jj < k:
                        PC += dt * _ae(k, jj) * node_f[J.NF_F0 + jj, nd]
            cQ = node_f[J.NF_R1, nd] * ti.cast(ends[1, e0], ti.f64)
            cP = -1.0
            c0 = PC
        elif typ == J.NODE_REFLECT:
            # incoming invariant = -Rt x outgoing one: int_{A0}^{A*} c/a = (1 + Rt) W_out/(2 s)
            _c, s, m, n, rho = _end_law(par, ends, e0, cfg)
            Ib = T.cint(eb[3, e0], eb[0, e0], eb[3, e0], eb[4, e0], m, n, rho)
            Wout = eb[1, e0] + s * Ib
            cU = -s
            c0 = Ib + s * eb[1, e0] - (1.0 + node_f[J.NF_RT, nd]) * Wout / (2.0 * s)
        converged = _izero(cfg)
        resid = _zero(cfg)
        for _it in range(nouter):
            if not _all(converged, cfg):
                act = converged == 0                       # lanes still iterating
                if typ == J.NODE_JUNCTION:
                    c0 = -1.0 * H
                g = _zero(cfg)
                dg = _zero(cfg)
                inner_ok = _izero(cfg) + 1
                for e in range(e0, e0 + ne):
                    c, s, m, n, rho = _end_law(par, ends, e, cfg)
                    Ab = eb[0, e]
                    ub = eb[1, e]
                    G3 = eb[2, e]
                    A0 = eb[3, e]
                    K0 = eb[4, e]
                    A = eb[5, e]
                    ok = ti.select(act, 0, 1)
                    u = ub
                    cs = _zero(cfg)
                    for _i in range(J.MAX_INNER + 1):
                        if not _all(ok, cfg):
                            it = ok == 0
                            un = ub - s * T.cint(Ab, A, A0, K0, m, n, rho)
                            csn = T.celerity(A, A0, K0, m, n, rho)
                            du = -s * csn / A
                            h = cQ * A * un + cP * (G3 + T.psi(A, A0, K0, m, n)) \
                                + cK * 0.5 * rho * un * un + cU * un + c0
                            dh = cQ * (un + A * du) + cP * rho * csn * csn / A \
                                + cK * rho * un * du + cU * du
                            step = h / dh
                            done = vabs(step) <= J.TOL * A     # keep A: u and c belong to it
                            A_new = A - step
                            A_new = ti.select(A_new <= 0.0, 0.5 * A, A_new)   # stay in A > 0
                            u = ti.select(it, un, u)
                            cs = ti.select(it, csn, cs)
                            A = ti.select(it & ~done, A_new, A)
                            ok = ti.select(it & done, 1, ok)
                    inner_ok = inner_ok * ok
                    eb[6, e] = ti.select(act, u, eb[6, e])
                    eb[5, e] = ti.select(act, A, eb[5, e])
                    g += s * A * u
                    # dA/dH = 1/h'(A), so d(s A u)/dH = s (u - s c) / h'
                    dh = cP * rho * cs * cs / A + cK * rho * u * (-s * cs / A)
                    dg += s * (u - s * cs) / dh
                if typ == J.NODE_JUNCTION:
                    # converged when the mass residual is at round-off, or the head update is
                    # below round-off of the pressure scale rho c^2
                    rn = vabs(g) / qscale
                    dH = g / dg
                    now = (inner_ok == 1) & ((rn < J.TOL_MASS) | (vabs(dH) < 1e-14 * pscale))
                    resid = ti.select(act, rn, resid)
                    H = ti.select(act & ~now, H - dH, H)
                    converged = ti.select(act & now, 1, converged)
                else:
                    converged = inner_ok
        for e in range(e0, e0 + ne):
            c, s, m, n, _rho = _end_law(par, ends, e, cfg)
            A = eb[5, e]
            u = eb[6, e]
            bs[0, e] = A
            bs[1, e] = A * u
            bs[2, e] = eb[2, e] + T.psi(A, eb[3, e], eb[4, e], m, n)
            if typ == J.NODE_RCR:
                node_f[J.NF_F0 + k, nd] = (s * A * u - (PC - node_f[J.NF_POUT, nd])
                                           / node_f[J.NF_R2, nd]) / node_f[J.NF_C, nd]
        # a failure sticks (the step's later stages must not hide which node and lane failed,
        # nor the residual it failed with)
        failed = node_f[J.NF_FAIL, nd] > 0.0
        node_f[J.NF_RES, nd] = ti.select(failed, node_f[J.NF_RES, nd], resid)
        node_f[J.NF_FAIL, nd] = ti.select(failed | (converged == 0), 1.0, 0.0)
        if not _all(converged, cfg):
            ints[I_STATUS] = STATUS_NODE
            ti.atomic_min(ints[I_BADNODE], nd)


@ti.func
def _loop_node_update(node_i: ti.template(), node_f: ti.template(), scal: ti.template(),
                      ints: ti.template(), cfg: ti.template()):
    """Windkessel pressures: P_C^{n+1} = P_C^n + dt sum_j b_j F_j (explicit tableau)."""
    for nd in range(ints[I_NNODE]):
        dt = scal[S_DT, _pack_of(nd, ints, I_NNP, cfg)]
        if node_i[J.NI_TYPE, nd] == J.NODE_RCR:
            for jj in ti.static(range(3)):
                if ti.static(AE[4][jj] != 0.0):
                    node_f[J.NF_PC, nd] = (node_f[J.NF_PC, nd]
                                           + dt * AE[4][jj] * node_f[J.NF_F0 + jj, nd])


@ti.func
def _prologue(scal: ti.template(), ints: ti.template(), cfg: ti.template()):
    """dt of this step for every pack (and lane): clipped to t_end, or split into equal steps
    that land on it; 0 where t_end is reached."""
    for p in range(ints[I_NPACK]):
        dt = ti.min(scal[S_DTNEXT, p], scal[S_TEND, p] - scal[S_T, p])
        if ints[I_SPLIT] != 0:
            rem = scal[S_TEND, p] - scal[S_T, p]
            nst = ti.ceil(rem / scal[S_DTNEXT, p] * (1.0 - 1e-12))
            dt = rem / ti.max(nst, 1.0)
        scal[S_DT, p] = dt
        scal[S_DTNEXT, p] = _fill(1e300, cfg)


@ti.func
def _epilogue(scal: ti.template(), ints: ti.template(), cfg: ti.template()):
    """Time of every pack (and lane) after the step; ints[I_ALLDONE]: all at t_end."""
    done = 1
    for p in range(ints[I_NPACK]):
        dt = scal[S_DT, p]
        if ints[I_STATUS] == STATUS_OK:
            t = scal[S_T, p] + dt
            scal[S_T, p] = ti.select(
                scal[S_TEND, p] - t < 1e-13 * ti.max(1.0, vabs(scal[S_TEND, p])), scal[S_TEND, p], t)
        else:
            scal[S_BADT, p] = scal[S_T, p] + dt
        scal[S_STATUS, p] = _fill(ti.cast(ints[I_STATUS], ti.f64), cfg)  # one read: t and status
        if not _all(scal[S_T, p] >= scal[S_TEND, p], cfg):
            done = 0
    ints[I_ALLDONE] = done
    ints[I_PAR] = 1 - ints[I_PAR]
    ints[I_STEPS] = ints[I_STEPS] + 1


# ----------------------------------------------------------------------------- workers
# Fused kernels run many time steps in one launch on nw workers (CPU threads), each with its
# own share of the cells and of the nodes, meeting at a spin barrier between the loops
# that depend on each other (11 per step).  Taichi's CPU backend gives each thread one chunk
# of at least CPU_CHUNK iterations of a top-level loop (its MakeCPUMultithreadedRangeFor
# pass), so a loop over nw * CPU_CHUNK iterations whose first iteration of every chunk does
# the work starts exactly nw workers on nw threads.  The caller must keep nw <= Taichi's
# cpu_max_num_threads (else two workers share a thread and wait for each other for ever;
# the solver also checks once per process with probe_workers) and zero `sync` before each
# launch.
CPU_CHUNK = 512
SYNC_STRIDE = 16                               # i32s between counters: one cache line each


@ti.func
def _worker(part: ti.template(), wk, nw):
    """wr = (wk, nw, c0, c1, n0, n1): worker wk of nw, its cells c0 <= j < c1 and nodes
    n0 <= nd < n1 (part: the partition made by the solver)."""
    return ti.Vector([wk, nw, part[0, wk], part[0, wk + 1], part[1, wk], part[1, wk + 1]])


@ti.func
def _sync(sync: ti.template(), wr):
    """Barrier of the nw workers: the count at sync[0] reaches nw times this worker's
    generation (kept at sync[(wk + 1) * SYNC_STRIDE]).  Atomic reads keep the compiler from
    hoisting the load out of the wait loop and order this worker's earlier writes."""
    wk = wr[0]
    nw = wr[1]
    if nw > 1:
        g = sync[(wk + 1) * SYNC_STRIDE] + 1
        sync[(wk + 1) * SYNC_STRIDE] = g
        ti.atomic_add(sync[0], 1)
        while ti.atomic_add(sync[0], 0) < g * nw:
            pass


@ti.kernel
def probe_workers(sync: iarr1, nw: ti.i32, max_spins: ti.i32):
    """Do nw workers of a fused kernel run at the same time?  Each one checks in, then waits
    (at most max_spins polls) for the others; sync[(wk + 1) * SYNC_STRIDE] = 1 for a worker
    that saw them all.  Run once per process before the first fused kernel on several
    threads, so that a Taichi that schedules the workers differently costs a slower run,
    not a hang."""
    for wi in range(nw * CPU_CHUNK):
        if wi % CPU_CHUNK == 0:
            wk = wi // CPU_CHUNK
            ti.atomic_add(sync[0], 1)
            spins = 0
            while ti.atomic_add(sync[0], 0) < nw and spins < max_spins:
                spins += 1
            if ti.atomic_add(sync[0], 0) >= nw:
                sync[(wk + 1) * SYNC_STRIDE] = 1


@ti.func
def _stage(st: ti.template(), res: ti.template(), par: ti.template(), src: ti.template(),
           bf: ti.template(), bs: ti.template(), node_f: ti.template(), node_i: ti.template(),
           scal: ti.template(), ints: ti.template(), k: ti.template(), cfg: ti.template(),
           fused: ti.template(), sync: ti.template(), wr):
    """Stage k's residual loop and the implicit p that follows (k = 0, 1, 2); the last
    one also completes the step (stage 4 p, stage 5, Windkessels, time).  fused: the cells of
    worker wr (see _worker), with barriers between the loops (else: top-level parallel loops
    over all cells; wr unused).  No vector crosses from a kernel's serial part into its
    loops (Taichi's LLVM vectors cannot), so the parallel kernels get plain cell bounds."""
    b = ints[I_PAR]
    c0 = 0
    c1 = ints[I_NCELL]
    if ti.static(fused):
        c0 = wr[2]
        c1 = wr[3]
    _cell_pass(st, res, par, src, bf, bs, scal, ints, c0, c1, k, PASS_FULL, b, cfg)
    if ti.static(fused):
        _sync(sync, wr)
    if ti.static(k < 2):
        _cell_pass(st, res, par, src, bf, bs, scal, ints, c0, c1, k + 1, PASS_P, b, cfg)
    else:
        _cell_pass(st, res, par, src, bf, bs, scal, ints, c0, c1, 3, PASS_LAST, b, cfg)
        if ti.static(fused):
            _sync(sync, wr)
            if wr[0] == 0:
                _loop_node_update(node_i, node_f, scal, ints, cfg)
                _epilogue(scal, ints, cfg)
        else:
            _loop_node_update(node_i, node_f, scal, ints, cfg)
            _epilogue(scal, ints, cfg)


@ti.func
def _stage_rt(st: ti.template(), res: ti.template(), par: ti.template(), src: ti.template(),
              bf: ti.template(), bs: ti.template(), node_f: ti.template(), node_i: ti.template(),
              scal: ti.template(), ints: ti.template(), kr, cfg: ti.template(),
              sync: ti.template(), wr):
    """_stage for a run-time stage index (fused kernels loop over the stages), followed
    by the barrier that ends it."""
    if kr == 0:
        _stage(st, res, par, src, bf, bs, node_f, node_i, scal, ints, 0, cfg, True, sync, wr)
    elif kr == 1:
        _stage(st, res, par, src, bf, bs, node_f, node_i, scal, ints, 1, cfg, True, sync, wr)
    else:
        _stage(st, res, par, src, bf, bs, node_f, node_i, scal, ints, 2, cfg, True, sync, wr)
    _sync(sync, wr)


@ti.func
def _nodes_rt(st: ti.template(), par: ti.template(), bs: ti.template(), node_i: ti.template(),
              node_f: ti.template(), ends: ti.template(), eb: ti.template(), wave: ti.template(),
              scal: ti.template(), ints: ti.template(), kr, dtf, cfg: ti.template(),
              sync: ti.template(), wr):
    """The node star states of stage kr (fused kernels), followed by their barrier."""
    _loop_nodes(st, par, bs, node_i, node_f, ends, eb, wave, scal, ints, kr, ints[I_PAR], dtf,
                cfg, wr[4], wr[5])
    _sync(sync, wr)


@ti.func
def _step_body(st: ti.template(), res: ti.template(), par: ti.template(), src: ti.template(),
               bf: ti.template(), bs: ti.template(), node_i: ti.template(), node_f: ti.template(),
               ends: ti.template(), eb: ti.template(), wave: ti.template(), scal: ti.template(),
               ints: ti.template(), cfg: ti.template(), sync: ti.template(), wr):
    """One BPR(3,4,3) step of worker wk (fused kernels): for stage k = 0, 1, 2 the node
    star states, the full residual and the next implicit p; the node code appears once."""
    if wr[0] == 0:
        _prologue(scal, ints, cfg)
    _sync(sync, wr)
    for kr in range(3):
        _nodes_rt(st, par, bs, node_i, node_f, ends, eb, wave, scal, ints, kr, 1.0, cfg, sync, wr)
        _stage_rt(st, res, par, src, bf, bs, node_f, node_i, scal, ints, kr, cfg, sync, wr)


@ti.kernel
def par_begin(scal: sarr, ints: iarr1, cfg: ti.template()):
    """Parallel mode, step start: the time step."""
    _prologue(scal, ints, cfg)


@ti.kernel
def par_nodes(st: arr3, res: arr2, par: arr2, src: iarr1, bf: iarr2, bs: arr2, node_i: iarr2,
              node_f: arr2, ends: iarr2, eb: arr2, wave: arr2, scal: sarr, ints: iarr1,
              k: ti.i32, cfg: ti.template()):
    """Parallel mode: node star states of stage k (parallel over nodes)."""
    _loop_nodes(st, par, bs, node_i, node_f, ends, eb, wave, scal, ints, k, ints[I_PAR], 1.0,
                cfg, 0, ints[I_NNODE])


@ti.kernel
def par_stage(st: arr3, res: arr2, par: arr2, src: iarr1, bf: iarr2, bs: arr2, node_i: iarr2,
              node_f: arr2, ends: iarr2, eb: arr2, wave: arr2, scal: sarr, ints: iarr1,
              k: ti.template(), cfg: ti.template()):
    """Parallel mode: stage k's loops (parallel over cells)."""
    _stage(st, res, par, src, bf, bs, node_f, node_i, scal, ints, k, cfg, False, ints, 0)


def step_parallel(st, res, par, src, bf, bs, node_i, node_f, ends, eb, wave, scal, ints,
                  cfg):
    """One time step with parallel loops: 7 launches (step start, then nodes and cells for
    each of the three stages); launch costs are small next to the cells of a big mesh."""
    args = (st, res, par, src, bf, bs, node_i, node_f, ends, eb, wave, scal, ints)
    par_begin(scal, ints, cfg)
    for k in range(3):
        par_nodes(*args, k, cfg)
        par_stage(*args, k, cfg)


@ti.kernel
def advance_fused(st: arr3, res: arr2, par: arr2, src: iarr1, bf: iarr2, bs: arr2, node_i: iarr2,
                  node_f: arr2, ends: iarr2, eb: arr2, wave: arr2, scal: sarr, ints: iarr1,
                  sync: iarr1, part: iarr2, max_steps: ti.i32, nw: ti.i32,
                  cfg: ti.template()):
    """Up to max_steps time steps in one launch on nw workers, stopping at t_end or on a
    non-physical state or a failed node.  Every worker reads the stop condition between
    the same two barriers, so all take the same decision."""
    for wi in range(nw * CPU_CHUNK):
        if wi % CPU_CHUNK == 0:
            wr = _worker(part, wi // CPU_CHUNK, nw)
            for _ in range(max_steps):
                if ints[I_STATUS] == STATUS_OK and ints[I_ALLDONE] == 0:
                    _step_body(st, res, par, src, bf, bs, node_i, node_f, ends, eb, wave, scal,
                               ints, cfg, sync, wr)


@ti.kernel
def compute_dt(st: arr3, par: arr2, src: iarr1, scal: sarr, ints: iarr1, cfg: ti.template()):
    """dt for the state in the current base slot (first step)."""
    b = ints[I_PAR]
    for p in range(ints[I_NPACK]):
        scal[S_DTNEXT, p] = _fill(1e300, cfg)
    for j in range(ints[I_NCELL]):
        if src[j] == j:
            m = _uni(par[P_M, j], cfg)
            n = _uni(par[P_N, j], cfg)
            A = st[b, 0, j]
            _e, g = law_terms(A / par[P_A0C, j], m, n)
            c = ti.sqrt(par[P_K0C, j] * g / par[P_RHO, j])
            u = st[b, 1, j] / A
            _atomic_min(scal, S_DTNEXT, _pack_of(j, ints, I_NCP, cfg),
                        ti.max(par[P_CFLDX, j] / (vabs(u) + c), par[P_DTPAR, j]), cfg)


@ti.kernel
def node_states(st: arr3, res: arr2, par: arr2, src: iarr1, bf: iarr2, bs: arr2, node_i: iarr2,
                node_f: arr2, ends: iarr2, eb: arr2, wave: arr2, scal: sarr, ints: iarr1,
                cfg: ti.template()):
    """Star states of all node ends for the current state and time (for output)."""
    _loop_nodes(st, par, bs, node_i, node_f, ends, eb, wave, scal, ints, 0, ints[I_PAR], 0.0,
                cfg, 0, ints[I_NNODE])


@ti.func
def _sample(st: ti.template(), bs: ti.template(), ints: ti.template(), pc0: ti.template(),
            pc1: ti.template(), pw: ti.template(), out: ti.template(), ks):
    """out[ks, :, k] = (A, q, p) at sample point k: a star state of a node end (pc0 < 0:
    end -pc0-1) or a linear interpolation between the centres of cells pc0 and pc1."""
    b = ints[I_PAR]
    for k in range(pc0.shape[0]):
        c0 = pc0[k]
        if c0 < 0:
            for v in ti.static(range(3)):
                out[ks, v, k] = bs[v, -c0 - 1]
        else:
            w = pw[k]
            for v in ti.static(range(3)):
                out[ks, v, k] = (1.0 - w) * st[b, v, c0] + w * st[b, v, pc1[k]]


@ti.kernel
def sample_now(st: arr3, res: arr2, par: arr2, src: iarr1, bf: iarr2, bs: arr2,
               node_i: iarr2, node_f: arr2, ends: iarr2, eb: arr2, wave: arr2, scal: sarr,
               ints: iarr1, pc0: iarr1, pc1: iarr1, pw: arr1, out: arr3, ks: ti.i32,
               cfg: ti.template()):
    """Record the sample points for the current state into out[ks] (parallel mode, exact
    sampling)."""
    _loop_nodes(st, par, bs, node_i, node_f, ends, eb, wave, scal, ints, 0, ints[I_PAR], 0.0,
                cfg, 0, ints[I_NNODE])
    _sample(st, bs, ints, pc0, pc1, pw, out, ks)


@ti.func
def _record_lane(t, tp, ints: ti.template(), times: ti.template(), pc0: ti.template(),
                 out: ti.template(), buf: ti.template(), p, lane: ti.template(),
                 cfg: ti.template()):
    """Write the samples of pack p's lane `lane` (lane < 0: scalar mode, one pack) due by
    time t, interpolated between the previous step (tp, buf[0]) and this one (t, buf[1]).
    Its count of samples written: ints[I_NSAMP] (scalar mode) or ints[I_LANE_NSAMP + p L +
    lane]; returns it."""
    slot = I_NSAMP
    if ti.static(lane >= 0):
        slot = I_LANE_NSAMP + p * (cfg // 2) + lane
    ks = ints[slot]
    nsamp = times.shape[0]
    while ks < nsamp and times[ks] <= t * (1.0 + 1e-14):
        wt = 1.0
        if t > tp:
            wt = ti.min(ti.max((times[ks] - tp) / (t - tp), 0.0), 1.0)
        for k in range(out.shape[2]):
            if ti.static(lane < 0):
                for v in ti.static(range(3)):
                    out[ks, v, k] = (1.0 - wt) * buf[0, v, k] + wt * buf[1, v, k]
            else:
                c0 = pc0[k]                    # the point's pack: of its cell or node end
                pk = c0 // ints[I_NCP] if c0 >= 0 else (-c0 - 1) // ints[I_NEP]
                if pk == p:
                    for v in ti.static(range(3)):
                        out[ks, v, k][lane] = ((1.0 - wt) * buf[0, v, k][lane]
                                               + wt * buf[1, v, k][lane])
        ks += 1
        ints[slot] = ks
    return ks


@ti.func
def _record(scal: ti.template(), ints: ti.template(), times: ti.template(), pc0: ti.template(),
            out: ti.template(), buf: ti.template(), cfg: ti.template()):
    """The samples due at this step (each pack and lane at its own time), then buf[0] =
    buf[1].  ints[I_NSAMP]: the samples all have written (advance_interp's loop condition)."""
    if ti.static(cfg // 2 > 0):
        kmin = times.shape[0]
        for p in range(ints[I_NPACK]):
            t = scal[S_T, p]
            tp = scal[S_TPREV, p]
            for ll in ti.static(range(cfg // 2)):
                kmin = ti.min(kmin, _record_lane(t[ll], tp[ll], ints, times, pc0, out, buf, p,
                                                 ll, cfg))
            scal[S_TPREV, p] = t
        ints[I_NSAMP] = kmin
    else:
        _record_lane(scal[S_T, 0], scal[S_TPREV, 0], ints, times, pc0, out, buf, 0, -1, cfg)
        scal[S_TPREV, 0] = scal[S_T, 0]
    for v in ti.static(range(3)):
        for k in range(out.shape[2]):
            buf[0, v, k] = buf[1, v, k]


@ti.kernel
def advance_interp(st: arr3, res: arr2, par: arr2, src: iarr1, bf: iarr2, bs: arr2,
                   node_i: iarr2, node_f: arr2, ends: iarr2, eb: arr2, wave: arr2, scal: sarr,
                   ints: iarr1, sync: iarr1, part: iarr2, times: arr1, pc0: iarr1, pc1: iarr1,
                   pw: arr1, out: arr3, buf: arr3, nw: ti.i32, cfg: ti.template()):
    """Advance to the last sample time with the scheme's own time step and record the
    sample points at every sample time by linear interpolation in time between the two
    steps around it (one launch, nw workers as in advance_fused; worker 0 samples).  The
    point values at each step come from the step's own stage-1 node solve, so sampling
    costs no extra node solve.  ints[I_NSAMP]: samples written so far (the loop condition
    every worker reads).  buf[0] / buf[1]: the point values at the previous / current step."""
    for wi in range(nw * CPU_CHUNK):
        if wi % CPU_CHUNK == 0:
            wr = _worker(part, wi // CPU_CHUNK, nw)
            nsamp = times.shape[0]
            first = 1
            while ints[I_NSAMP] < nsamp and ints[I_STATUS] == STATUS_OK:
                fin = 0
                if ints[I_ALLDONE] == 1:       # the host set t_end = times[-1] (every pack)
                    fin = 1
                elif wr[0] == 0:
                    _prologue(scal, ints, cfg)
                _sync(sync, wr)
                for kr in range(3):
                    if fin == 0 or kr == 0:
                        _nodes_rt(st, par, bs, node_i, node_f, ends, eb, wave, scal, ints, kr,
                                  1.0 - fin, cfg, sync, wr)
                        if wr[0] == 0 and kr == 0 and ints[I_STATUS] == STATUS_OK:
                            _sample(st, bs, ints, pc0, pc1, pw, buf, 1)
                            if first == 1:
                                for p in range(ints[I_NPACK]):
                                    scal[S_TPREV, p] = scal[S_T, p]
                                first = 0
                            _record(scal, ints, times, pc0, out, buf, cfg)
                        if fin == 0:
                            _stage_rt(st, res, par, src, bf, bs, node_f, node_i, scal, ints, kr,
                                      cfg, sync, wr)
                if fin == 1:
                    _sync(sync, wr)      # worker 0 has sampled: ints[I_NSAMP] is final
