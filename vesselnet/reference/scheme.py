"""Semi-discrete residual and one BPR(3,4,3) IMEX step for one vessel, NumPy reference.

Cell arrays are padded with two ghost cells per side (index 2..N+1 is the vessel).  The
residual of cell i (paper section 4, path-conservative finite volumes):

    dQ_i/dt = -1/dx [ D^+_{i-1/2} + D^-_{i+1/2} + F(Q^-_{i+1/2}) - F(Q^+_{i-1/2})
                      + sum_g 1/2 B(P(xi_g)) dP/dxi(xi_g) ]

with the conservative part of the cell-interior integral exact (flux difference) and the
non-conservative part by 2-point Gauss on the WENO3 reconstruction (third order).  It is
returned in four parts:  L_A, L_q (explicit), L_pnc (p row of the central part, depends on
A and q only: implicit) and L_pd (p row of the DOT dissipation: explicit), together with
the third-order cell average of the relaxed tube law F(A) used by the relaxation term.
"""
import numpy as np

from ..model import imex
from ..model.weno import reconstruct, reconstruct_params
from . import dot


def pad(v, bc):
    """Two ghost cells per side: 'periodic' or 'transmissive' (zero-order extrapolation)."""
    v = np.asarray(v, float)
    if bc == "periodic":
        return np.concatenate([v[-2:], v, v[:2]])
    if bc == "transmissive":
        return np.concatenate([[v[0], v[0]], v, [v[-1], v[-1]]])
    raise ValueError(f"unknown boundary {bc!r}")


def residual(A, q, p, par, m, n, rho, dx, scales, eps, variant="z"):
    """(L_A, L_q, L_pnc, L_pd, Fbar) for the N vessel cells; inputs padded (length N+4)."""
    sA, sq, sp = scales
    rA = reconstruct(A, sA, eps, variant)
    rq = reconstruct(q, sq, eps, variant)
    rp = reconstruct(p, sp, eps, variant)
    rpar = reconstruct_params(par, scales, eps, variant)
    # index k in the reconstruction arrays <-> padded cell k+1
    leftQ = np.stack([rA[0], rq[0], rp[0]], -1)     # Q^+ at the left face of each cell
    rightQ = np.stack([rA[1], rq[1], rp[1]], -1)    # Q^- at the right face
    A0l, A0r = rpar["A0"][:2]
    K0l, K0r = rpar["K0"][:2]
    # faces between reconstruction cells k and k+1 (padded cells k+1, k+2), k = 0..N
    C, V = dot.fluctuation_parts(rightQ[:-1], leftQ[1:],
                                 {"A0": A0r[:-1], "K0": K0r[:-1]}, {"A0": A0l[1:], "K0": K0l[1:]},
                                 m, n, rho)
    CL, VL = C[:-1], V[:-1]     # left face of vessel cells
    CR, VR = C[1:], V[1:]       # right face
    c = slice(1, -1)            # vessel cells in reconstruction indexing
    QmR, QpL = rightQ[c], leftQ[c]

    def flux(Q):
        return np.stack([Q[..., 1], Q[..., 1] ** 2 / Q[..., 0], np.zeros(Q.shape[:-1])], -1)

    Fcons = flux(QmR) - flux(QpL)
    N = len(QmR)
    Iq, Ip, Fbar = np.zeros(N), np.zeros(N), np.zeros(N)
    for gi in (2, 3):
        Ag = rA[gi][0][c]
        A0g, K0g = rpar["A0"][gi][c], rpar["K0"][gi][c]
        Kig, p0g = rpar["Kinf"][gi][c], rpar["p0"][gi][c]
        Iq += 0.5 * Ag / rho * rp[gi][1][c]
        Ip += 0.5 * dot.d_of(Ag, A0g, K0g, m, n) * rq[gi][1][c]
        a = Ag / A0g
        Fbar += 0.5 * (p0g + Kig * (a**m - a**n))
    LA = -(0.5 * (CL[:, 0] + VL[:, 0]) + 0.5 * (CR[:, 0] - VR[:, 0]) + Fcons[:, 0]) / dx
    Lq = -(0.5 * (CL[:, 1] + VL[:, 1]) + 0.5 * (CR[:, 1] - VR[:, 1]) + Fcons[:, 1] + Iq) / dx
    Lpnc = -(0.5 * CL[:, 2] + 0.5 * CR[:, 2] + Ip) / dx
    Lpd = -(0.5 * VL[:, 2] - 0.5 * VR[:, 2]) / dx
    return LA, Lq, Lpnc, Lpd, Fbar


def imex_step(A, q, p, par, m, n, rho, dx, scales, eps, dt, bc, variant="z"):
    """One BPR(3,4,3) step of the partitioned scheme (paper eqs. (34) and (40)).

    A, q, p: the N vessel cells; par: per-cell (unpadded) arrays A0, K0, Kinf, tau, p0.
    Stage k (k = 2..5) with j < k:
      A^(k) = A^n + dt sum_j ae_kj L_A^(j),      q^(k) likewise,
      p^(k) (tau + dt ai_kk) = tau X - dt S + dt ai_kk F(A^(k)),
      X = p^n + dt sum_{j<=k} ai_kj L_pnc^(j) + dt sum_j ae_kj L_pd^(j),
      S = sum_j ai_kj (p^(j) - F(A^(j))),
    which is eq. (40) solved stage by stage (the implicit matrix is lower triangular).
    Stage 5 reuses L_pnc^(4) and F(A^(4)) since (A, q)^(5) = (A, q)^(4).
    """
    ae, ai = imex.A_EX, imex.A_IM
    ppar = {k: pad(v, bc) for k, v in par.items()}
    tau = par["tau"]
    An, qn, pn = (np.asarray(v, float).copy() for v in (A, q, p))
    LA, Lq, Lpnc, Lpd, rel = [], [], [], [], []
    Ak, qk, pk = An, qn, pn
    F4 = None
    for k in range(imex.STAGES):
        if k > 0:
            Ak = An + dt * sum(ae[k, j] * LA[j] for j in range(min(k, 3)))
            qk = qn + dt * sum(ae[k, j] * Lq[j] for j in range(min(k, 3)))
            if k < 4:
                _, _, Lpnc_k, _, Fk = residual(pad(Ak, bc), pad(qk, bc), pad(pk, bc), ppar, m, n,
                                               rho, dx, scales, eps, variant)
            else:
                Lpnc_k, Fk = Lpnc[3], F4
            X = pn + dt * sum(ae[k, j] * Lpd[j] for j in range(min(k, 3))) \
                + dt * (sum(ai[k, j] * Lpnc[j] for j in range(k)) + ai[k, k] * Lpnc_k)
            S = sum(ai[k, j] * rel[j] for j in range(k))
            pk = (tau * X - dt * S + dt * ai[k, k] * Fk) / (tau + dt * ai[k, k])
        if k < 3:
            la, lq, lpnc, lpd, Fk = residual(pad(Ak, bc), pad(qk, bc), pad(pk, bc), ppar, m, n,
                                             rho, dx, scales, eps, variant)
            LA.append(la); Lq.append(lq); Lpnc.append(lpnc); Lpd.append(lpd)
        elif k == 3:
            Lpnc.append(Lpnc_k)
            F4 = Fk
        rel.append(pk - Fk)
    return Ak, qk, pk
