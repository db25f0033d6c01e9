"""The BPR(3,4,3) tableau as compile-time constants of the kernels (paper appendix, eq. (57)).

AE, AI: the explicit and implicit matrices (vesselnet/model/imex.py), CE the explicit
stage times.  ce_at and ae_at look entries up for a stage index known only at run time
(the node solve is compiled once for all stages).
"""
import taichi as ti

from ..model import imex

AE = [[float(v) for v in row] for row in imex.A_EX]
CE = [float(v) for v in imex.C_EX]
AI = [[float(v) for v in row] for row in imex.A_IM]
NEXPLICIT = len(imex.EXPLICIT_USED)     # stages whose explicit residual is used: 1, 2, 3
AE_ROW_FINAL = 4                        # the explicit row of stage 5 = the new solution (b)


@ti.func
def ce_at(k):
    """CE[k] for a run-time stage index."""
    r = 0.0
    for kk in ti.static(range(len(CE))):
        if k == kk:
            r = CE[kk]
    return r


@ti.func
def ae_at(k, j):
    """AE[k][j] for run-time indices (stages 0..2 of the explicit tableau)."""
    r = 0.0
    for kk in ti.static(range(3)):
        for jj in ti.static(range(kk)):
            if ti.static(AE[kk][jj] != 0.0):
                if k == kk and j == jj:
                    r = AE[kk][jj]
    return r
