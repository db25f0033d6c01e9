"""The BPR(3,4,3) IMEX Runge-Kutta tableau (Boscarino, Pareschi, Russo 2017), paper appendix.

Explicit tableau (A, Au and the numerical dissipation of p) and implicit tableau (the
p transport term E0 G(A) dq/dx and the relaxation -(p - F(A))/tau_r).  Five rows: the
first stage is the old state (a_11 = 0, type CK), explicit rows 4 and 5 coincide and the
implicit row 5 equals b (globally stiffly accurate), so the new solution is stage 5.
"""
import numpy as np

A_EX = np.array([
    [0, 0, 0, 0, 0],
    [1, 0, 0, 0, 0],
    [4 / 9, 2 / 9, 0, 0, 0],
    [1 / 4, 0, 3 / 4, 0, 0],
    [1 / 4, 0, 3 / 4, 0, 0],
], dtype=float)
B_EX = np.array([1 / 4, 0, 3 / 4, 0, 0], dtype=float)
C_EX = A_EX.sum(axis=1)

A_IM = np.array([
    [0, 0, 0, 0, 0],
    [1 / 2, 1 / 2, 0, 0, 0],
    [5 / 18, -1 / 9, 1 / 2, 0, 0],
    [1 / 2, 0, 0, 1 / 2, 0],
    [1 / 4, 0, 3 / 4, -1 / 2, 1 / 2],
], dtype=float)
B_IM = np.array([1 / 4, 0, 3 / 4, -1 / 2, 1 / 2], dtype=float)
C_IM = A_IM.sum(axis=1)

STAGES = 5
# Stages whose explicit residual is ever used (a_ex[k, j] != 0 for some k): 1, 2, 3.
EXPLICIT_USED = [j for j in range(STAGES) if np.any(A_EX[:, j] != 0)]
assert EXPLICIT_USED == [0, 1, 2]
assert np.allclose(A_EX[4], A_EX[3]) and np.allclose(A_IM[4], B_IM) and np.allclose(A_EX[4], B_EX)
