"""DOT (Dumbser-Osher-Toro) fluctuations of the path-conservative scheme (paper section 4.1).

At a face between states Q_L and Q_R, on the straight segment path
Q(s) = Q_L + s (Q_R - Q_L), the fluctuations are D+- = (C +- V)/2 with

    C = int_0^1 M(Q(s)) ds (Q_R - Q_L),     V = int_0^1 |M(Q(s))| ds (Q_R - Q_L),

M the system matrix of (A, Au, p) with the instantaneous modulus E0, integrated by
2-point Gauss-Legendre (exact for cubics along the path; the paper does not fix the rule,
and 3 points gave the same errors to three digits, 6% slower: docs/numerics.md).
|M| = a1 M + a2 M^2 with the eigenvalues u - c, 0, u + c, so no eigenvectors are needed.
The NumPy twin is vesselnet/reference/dot.py.
"""
import taichi as ti

from .lanemath import vsign
from .lanes import pack3, zero
from .tubelaw import alpha_inv_area, law_terms

GL_S = (0.5 - 0.5 / 3 ** 0.5, 0.5 + 0.5 / 3 ** 0.5)      # nodes on [0, 1]
GL_W = (0.5, 0.5)


@ti.func
def dot_parts(AL, qL, pL, AR, qR, pR, A0L, K0L, A0R, K0R, m, n, inv_rho, full: ti.template(),
              cfg: ti.template()):
    """C = sum w M dQ and V = sum w |M| dQ on the segment path (2-point Gauss-Legendre),
    as pack3 containers; inv_rho = 1/rho.

    With full = False only the p row of C (which needs A and q only) is computed.
    """
    dA = AR - AL
    dq = qR - qL
    dp = pR - pL
    C0, C1, C2 = zero(cfg), zero(cfg), zero(cfg)
    V0, V1, V2 = zero(cfg), zero(cfg), zero(cfg)
    for g in ti.static(range(len(GL_S))):
        s = GL_S[g]
        w = GL_W[g]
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
    return pack3(C0, C1, C2, cfg), pack3(V0, V1, V2, cfg)
