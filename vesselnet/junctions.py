"""Boundary nodes: the equations, and the constants of the node arrays and their Newton.

Each node couples the ends of the vessels that meet there.  For vessel end i with sign
s_i (+1: the vessel ends at the node, -1: it starts there) and boundary-extrapolated state
(A_b, u_b, p_b), the star state (A*, u*, p*) obeys (paper section 4.4, Riemann invariants)

    u* + s I(A*) = u_b + s I(A_b)             outgoing invariant (Gamma_2 at an outlet end,
                                              Gamma_1 at an inlet end), I = int c/A dA with E0
    p* = Gamma_3 + psi_E0(A*),  Gamma_3 = p_b - psi_E0(A_b)      viscoelastic invariant

and one condition per node: prescribed flow, prescribed pressure, the RCR relation
A*u* = (p* - P_C)/R1, or, at a junction, mass sum_i s_i A_i* u_i* = 0 and a common total
pressure H = p* + rho u*^2/2 (or static pressure p*).  Junctions are solved with one
unknown H: for each vessel a scalar Newton gives A_i(H), and the mass residual
g(H) = sum s_i A_i u_i has the derivative -sum A_i/(rho c_i) (subcritical), so the outer
Newton is monotone and safe for any number of vessels.  Every Newton has a fixed maximum
number of iterations; a node that does not converge sets the status and its residual.

This module holds the constants; the one Newton routine that serves every node type is
kernels._loop_nodes, with the tube law of tubelaw_ti.py.  The NumPy twin is vesselnet/reference/junction.py.
"""
NODE_NONE, NODE_JUNCTION, NODE_FLOW, NODE_PRESSURE, NODE_RCR, NODE_RESIST, NODE_REFLECT = range(7)
# node_i rows
NI_TYPE, NI_NENDS, NI_END0, NI_WAVE0, NI_WAVEN, NI_STATIC = range(6)
NNI = 6
# node_f rows
NF_R1, NF_R2, NF_C, NF_POUT, NF_RT, NF_PERIOD, NF_PC, NF_F0, NF_RES, NF_FAIL = 0, 1, 2, 3, 4, 5, 6, 7, 10, 11
NNF = 12
MAX_OUTER = 40
MAX_INNER = 40
TOL = 1e-14          # relative step of the per-end Newton on A (the last step is not applied)
TOL_MASS = 1e-13     # junction mass residual relative to sum A c
