"""WENO3 and DOT NumPy references against exact polynomials and eigen-decompositions."""
import numpy as np
import pytest

from vesselnet.model import weno
from vesselnet.reference import dot


def parabola_averages(a, b, c, centers, dx=1.0):
    """Cell averages of a + b x + c x^2 on cells [x - dx/2, x + dx/2]."""
    return a + b * centers + c * (centers**2 + dx**2 / 12.0)


@pytest.mark.parametrize("variant", ["z", "js"])
def test_linear_weights_reproduce_parabola(variant):
    # with a huge eps the nonlinear weights equal the linear ones: the parabola is exact
    a, b, c = 0.3, -1.1, 0.7
    vm, v0, vp = parabola_averages(a, b, c, np.array([-1.0, 0.0, 1.0]))
    P = lambda x: a + b * x + c * x**2
    dP = lambda x: b + 2 * c * x
    left, right = weno.faces(vm, v0, vp, 1.0, 1e30 if variant == "js" else 1e30, variant)
    assert left == pytest.approx(P(-0.5), abs=1e-13) and right == pytest.approx(P(0.5), abs=1e-13)
    for xi in (-weno.GAUSS2, weno.GAUSS2):
        val, slope = weno.gauss_point(vm, v0, vp, 1.0, 1e30, xi, variant)
        assert val == pytest.approx(P(xi), abs=1e-13)
        assert slope == pytest.approx(dP(xi), abs=1e-13)


@pytest.mark.parametrize("variant", ["z", "js"])
def test_constants_reproduced_exactly_for_any_eps(variant):
    for eps in (1e-14, 1e-6):
        left, right = weno.faces(2.5, 2.5, 2.5, 1.0, eps, variant)
        assert left == 2.5 and right == 2.5
        val, slope = weno.gauss_point(2.5, 2.5, 2.5, 1.0, eps, weno.GAUSS2, variant)
        assert val == 2.5 and slope == 0.0


@pytest.mark.parametrize("variant", ["z", "js"])
def test_third_order_on_smooth_monotone_data(variant):
    # away from critical points both weight formulas converge to the linear weights fast
    # enough for third order (WENO3 is known to lose an order at smooth extrema)
    errs = []
    for N in (20, 40, 80, 160):
        dx = 1.0 / N
        e = np.arange(N + 1) * dx
        avg = (np.exp(e[1:]) - np.exp(e[:-1])) / dx
        vm, v0, vp = avg[:-2], avg[1:-1], avg[2:]
        left, right = weno.faces(vm, v0, vp, 1.0, 1e-6, variant)
        val, slope = weno.gauss_point(vm, v0, vp, 1.0, 1e-6, weno.GAUSS2, variant)
        xc = (np.arange(1, N - 1) + 0.5) * dx
        err = max(np.max(np.abs(right - np.exp(xc + dx / 2))), np.max(np.abs(left - np.exp(xc - dx / 2))),
                  np.max(np.abs(val - np.exp(xc + weno.GAUSS2 * dx))))
        errs.append(err)
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 2.8), orders


def test_one_sided_stencil_at_a_jump():
    # a jump to the right of cell i: the right edge must come from the smooth left stencil
    left, right = weno.faces(1.0, 1.0, 5.0, 1.0, 1e-14, "z")
    assert right == pytest.approx(1.0, abs=1e-12) and left == pytest.approx(1.0, abs=1e-12)


def _state(A, u, p):
    return np.array([A, A * u, p])


@pytest.mark.parametrize("u", [0.3, -0.5, 9.0, -9.0])   # subcritical and supercritical
def test_absM_equals_eigen_decomposition(u):
    A, A0, K0, m, n, rho = 3.2e-4, 3e-4, 3e4, 0.5, 0.0, 1050.0
    M = dot.matrix_M(np.array([A]), np.array([A * u]), A0, K0, m, n, rho)[0]
    lam, R = np.linalg.eig(M)
    absM = (R @ np.diag(np.abs(lam)) @ np.linalg.inv(R)).real
    ours = dot.matrix_absM(np.array([A]), np.array([A * u]), A0, K0, m, n, rho)[0]
    np.testing.assert_allclose(ours, absM, rtol=1e-9, atol=1e-9 * np.abs(absM).max())
    c = np.sqrt(A * dot.d_of(A, A0, K0, m, n) / rho)
    np.testing.assert_allclose(np.sort(lam.real), np.sort([u - c, 0.0, u + c]), rtol=1e-10, atol=1e-12)


def test_fluctuations_path_consistency_and_conservative_rows():
    QL, QR = _state(3.1e-4, 0.4, 1.1e4), _state(2.7e-4, 0.2, 0.9e4)
    par = {"A0": np.array(3e-4), "K0": np.array(3e4)}
    Dm, Dp = dot.fluctuations(QL[None], QR[None], par, par, 0.5, 0.0, 1050.0)
    C, _ = dot.fluctuation_parts(QL[None], QR[None], par, par, 0.5, 0.0, 1050.0)
    np.testing.assert_allclose(Dm + Dp, C, rtol=1e-14)
    # the A row is conservative: D^- + D^+ = q_R - q_L
    assert (Dm + Dp)[0, 0] == pytest.approx(QR[1] - QL[1], rel=1e-14)


def test_rest_state_across_property_jump_gives_zero_fluctuations():
    QL, QR = _state(6.4e-4, 0.0, 1.0e4), _state(3.1e-4, 0.0, 1.0e4)
    parL = {"A0": np.array(6.27e-4), "K0": np.array(1e5)}
    parR = {"A0": np.array(3.13e-4), "K0": np.array(7e5)}
    Dm, Dp = dot.fluctuations(QL[None], QR[None], parL, parR, 0.5, 0.0, 1050.0)
    assert np.all(Dm == 0) and np.all(Dp == 0)
