"""DOT (Dumbser-Osher-Toro) path-conservative fluctuations for the augmented system, NumPy.

Q = (A, q = Au, p).  Quasi-linear matrix M(Q) = dF/dQ + B with F = (q, q^2/A, 0) and the
non-conservative products B: (A/rho) dp/dx in momentum and d(A) dq/dx in the p equation,
d = E0 G(A) = K0 (m alpha^m - n alpha^n)/A.  Eigenvalues u - c, 0, u + c with c^2 = A d/rho;
|M| in closed form as a polynomial in M (no eigenvectors, see matrix_absM).

The straight segment path Psi(s) = QL + s (QR - QL) is integrated with 2-point
Gauss-Legendre; the wall parameters (A0, K0) move along the same linear path.  We return
the two parts of the fluctuations separately,

    C = sum_j w_j M(Psi_j) dQ,      V = sum_j w_j |M(Psi_j)| dQ,
    D^- = (C - V)/2,                D^+ = (C + V)/2,

because the IMEX partition treats the p row of C (which depends on A and q only) implicitly
and the p row of V (numerical dissipation) explicitly.
"""
import numpy as np

GL_S = np.array([0.5 - 0.5 / np.sqrt(3), 0.5 + 0.5 / np.sqrt(3)])    # nodes on [0, 1]
GL_W = np.array([0.5, 0.5])


def d_of(A, A0, K0, m, n):
    a = A / A0
    return K0 * (m * a**m - n * a**n) / A


def matrix_M(A, q, A0, K0, m, n, rho):
    """M(Q), shape (..., 3, 3)."""
    A = np.asarray(A, float)
    u = q / A
    d = d_of(A, A0, K0, m, n)
    M = np.zeros(A.shape + (3, 3))
    M[..., 0, 1] = 1.0
    M[..., 1, 0] = -u * u
    M[..., 1, 1] = 2 * u
    M[..., 1, 2] = A / rho
    M[..., 2, 1] = d
    return M


def matrix_absM(A, q, A0, K0, m, n, rho):
    """|M| = a1 M + a2 M^2 with P(lambda) = a1 lambda + a2 lambda^2 interpolating |lambda| at
    the eigenvalues u - c, 0, u + c: a1 = (s1 l3 - s3 l1)/(l3 - l1), a2 = (s3 - s1)/(l3 - l1),
    s = sign(l).  Valid in any flow regime; for |u| < c it is M (M - u I)/c."""
    M = matrix_M(A, q, A0, K0, m, n, rho)
    u = q / A
    c = np.sqrt(A * d_of(A, A0, K0, m, n) / rho)
    l1, l3 = u - c, u + c
    s1, s3 = np.sign(l1), np.sign(l3)
    a1 = (s1 * l3 - s3 * l1) / (l3 - l1)
    a2 = (s3 - s1) / (l3 - l1)
    return a1[..., None, None] * M + a2[..., None, None] * (M @ M)


def fluctuation_parts(QL, QR, parL, parR, m, n, rho):
    """C and V at an interface.  QL, QR: (..., 3); parL, parR: dicts with A0, K0 (arrays)."""
    QL = np.asarray(QL, float)
    QR = np.asarray(QR, float)
    dQ = QR - QL
    C = np.zeros_like(QL)
    V = np.zeros_like(QL)
    for s, w in zip(GL_S, GL_W):
        Q = QL + s * dQ
        A0 = parL["A0"] + s * (parR["A0"] - parL["A0"])
        K0 = parL["K0"] + s * (parR["K0"] - parL["K0"])
        M = matrix_M(Q[..., 0], Q[..., 1], A0, K0, m, n, rho)
        aM = matrix_absM(Q[..., 0], Q[..., 1], A0, K0, m, n, rho)
        C += w * np.einsum("...ij,...j->...i", M, dQ)
        V += w * np.einsum("...ij,...j->...i", aM, dQ)
    return C, V


def fluctuations(QL, QR, parL, parR, m, n, rho):
    """(D^-, D^+) of the DOT solver."""
    C, V = fluctuation_parts(QL, QR, parL, parR, m, n, rho)
    return 0.5 * (C - V), 0.5 * (C + V)
