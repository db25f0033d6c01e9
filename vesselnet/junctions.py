"""Boundary nodes in Taichi: junctions, inflow, pressure inlet, RCR, resistance, reflection.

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

The NumPy twin is vesselnet/reference/junction.py.
"""
import taichi as ti

NODE_NONE, NODE_JUNCTION, NODE_FLOW, NODE_PRESSURE, NODE_RCR, NODE_RESIST, NODE_REFLECT = range(7)
# node_i rows
NI_TYPE, NI_NENDS, NI_END0, NI_WAVE0, NI_WAVEN, NI_STATIC, NI_ITERS = range(7)
NNI = 7
# node_f rows
NF_R1, NF_R2, NF_C, NF_POUT, NF_RT, NF_PERIOD, NF_PC, NF_F0, NF_RES = 0, 1, 2, 3, 4, 5, 6, 7, 10
NNF = 11
MAX_OUTER = 40
MAX_INNER = 40
TOL = 1e-14          # relative step of the per-end Newton on A (the last step is not applied)
TOL_MASS = 1e-13     # junction mass residual relative to sum A c

GL6_X = (-0.9324695142031521, -0.6612093864662645, -0.2386191860831969,
         0.2386191860831969, 0.6612093864662645, 0.9324695142031521)
GL6_W = (0.1713244923791704, 0.3607615730111039, 0.4679139345726910,
         0.4679139345726910, 0.3607615730111039, 0.1713244923791704)


@ti.func
def _g(a, m, n):
    am = 1.0
    an = 1.0
    if m == 0.5:
        am = ti.sqrt(a)
    else:
        am = a ** m
    if n != 0.0:
        an = a ** n
    return am, an


@ti.func
def celerity(A, A0, K0, m, n, rho):
    am, an = _g(A / A0, m, n)
    return ti.sqrt(K0 * (m * am - n * an) / rho)


@ti.func
def psi(A, A0, K, m, n):
    am, an = _g(A / A0, m, n)
    return K * (am - an)


@ti.func
def cint(Aa, Ab, A0, K0, m, n, rho):
    """int_{Aa}^{Ab} c(a)/a da: closed form when n = 0, else 6-point Gauss in ln a."""
    r = 0.0
    if n == 0.0:
        r = (2.0 / m) * (celerity(Ab, A0, K0, m, n, rho) - celerity(Aa, A0, K0, m, n, rho))
    else:
        la = ti.log(Aa)
        lb = ti.log(Ab)
        h = 0.5 * (lb - la)
        mid = 0.5 * (lb + la)
        gx = ti.Vector(GL6_X)
        gw = ti.Vector(GL6_W)
        for g in range(6):          # a loop, not unrolled: keeps the kernels small
            r += gw[g] * celerity(ti.exp(mid + h * gx[g]), A0, K0, m, n, rho)
        r *= h
    return r


@ti.func
def area_for_head(H, Ab, ub, G3, s, A0, K0, m, n, rho, static, A_init):
    """A with Gamma_3 + psi(A) (+ rho u(A)^2/2) = H and u(A) = ub - s int_{Ab}^{A} c/a."""
    A = A_init
    ok = 0
    for _ in range(MAX_INNER):
        if ok == 0:
            u = ub - s * cint(Ab, A, A0, K0, m, n, rho)
            c = celerity(A, A0, K0, m, n, rho)
            f = G3 + psi(A, A0, K0, m, n) - H
            df = rho * c * c / A
            if static == 0:
                f += 0.5 * rho * u * u
                df = rho * c / A * (c - s * u)
            step = f / df
            A_new = A - step
            if A_new <= 0.0:
                A_new = 0.5 * A
            if ti.abs(A_new - A) <= TOL * A:
                ok = 1
            A = A_new
    return A, ok


@ti.func
def area_for_flow(Q, Ab, ub, s, A0, K0, m, n, rho):
    """A with A u(A) = Q, u(A) = ub - s int_{Ab}^{A} c/a (scalar Newton from Ab)."""
    A = Ab
    ok = 0
    for _ in range(MAX_INNER):
        if ok == 0:
            u = ub - s * cint(Ab, A, A0, K0, m, n, rho)
            c = celerity(A, A0, K0, m, n, rho)
            h = A * u - Q
            dh = u - s * c
            A_new = A - h / dh
            if A_new <= 0.0:
                A_new = 0.5 * A
            if ti.abs(A_new - A) <= TOL * A:
                ok = 1
            A = A_new
    return A, ok


@ti.func
def area_for_rcr(PC, R1, Ab, ub, G3, s, A0, K0, m, n, rho):
    """A with R1 s A u(A) = Gamma_3 + psi(A) - PC (flow out of the vessel through R1)."""
    A = Ab
    ok = 0
    for _ in range(MAX_INNER):
        if ok == 0:
            u = ub - s * cint(Ab, A, A0, K0, m, n, rho)
            c = celerity(A, A0, K0, m, n, rho)
            h = R1 * s * A * u - (G3 + psi(A, A0, K0, m, n) - PC)
            dh = R1 * s * (u - s * c) - rho * c * c / A
            A_new = A - h / dh
            if A_new <= 0.0:
                A_new = 0.5 * A
            if ti.abs(A_new - A) <= TOL * A:
                ok = 1
            A = A_new
    return A, ok


@ti.func
def area_for_invariant(target, A0, K0, m, n, rho, A_init):
    """A with int_{A0}^{A} c/a = target (reflection outlet)."""
    A = A_init
    ok = 0
    for _ in range(MAX_INNER):
        if ok == 0:
            f = cint(A0, A, A0, K0, m, n, rho) - target
            df = celerity(A, A0, K0, m, n, rho) / A
            A_new = A - f / df
            if A_new <= 0.0:
                A_new = 0.5 * A
            if ti.abs(A_new - A) <= TOL * A:
                ok = 1
            A = A_new
    return A, ok
