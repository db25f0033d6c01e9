"""Tube laws and wall-law mappings against closed forms and independent quadrature."""
import numpy as np
import pytest
from scipy import integrate

from vesselnet import tubelaw, wall

RHO = 1050.0


@pytest.mark.parametrize("kind", ["artery", "vein"])
def test_d_is_derivative_of_psi_and_c2_is_A_d_over_rho(kind):
    m, n = tubelaw.exponents(kind)
    A0, K = 3e-4, 2e4
    A = np.linspace(0.6, 1.6, 7) * A0
    h = 1e-6 * A0
    dpsi = (tubelaw.psi(A + h, A0, K, m, n) - tubelaw.psi(A - h, A0, K, m, n)) / (2 * h)
    d = tubelaw.d_coeff(A, A0, K, m, n)
    np.testing.assert_allclose(d, dpsi, rtol=1e-7)
    c = tubelaw.wave_speed(A, A0, K, m, n, RHO)
    np.testing.assert_allclose(c**2, A * d / RHO, rtol=1e-14)


def test_artery_invariant_closed_form_matches_quadrature():
    A0, K = 3e-4, 5e4
    m, n = tubelaw.ARTERY
    for A in (0.7 * A0, 1.3 * A0):
        closed = tubelaw.celerity_integral(A, A0, K, m, n, RHO)
        quad = integrate.quad(lambda a: tubelaw.wave_speed(a, A0, K, m, n, RHO) / a, A0, A,
                              epsabs=0, epsrel=1e-13)[0]
        assert closed == pytest.approx(quad, rel=1e-11)
        c, c0 = tubelaw.wave_speed(A, A0, K, m, n, RHO), tubelaw.wave_speed(A0, A0, K, m, n, RHO)
        assert closed == pytest.approx(4 * (c - c0), rel=1e-13)


def test_vein_invariant_quadrature_matches_scipy():
    A0, K = 1.2e-4, 8.0
    m, n = tubelaw.VEIN
    for A in (0.5 * A0, 1.7 * A0):
        ours = tubelaw.celerity_integral(A, A0, K, m, n, RHO)
        quad = integrate.quad(lambda a: tubelaw.wave_speed(a, A0, K, m, n, RHO) / a, A0, A,
                              epsabs=0, epsrel=1e-13)[0]
        assert ours == pytest.approx(quad, rel=1e-10)


def test_riemann_invariants_definition():
    A0, K = 3e-4, 5e4
    m, n = tubelaw.ARTERY
    A, u, p = 3.3e-4, 0.4, 1.2e4
    g1, g2, g3 = tubelaw.riemann_invariants(A, u, p, A0, K, m, n, RHO)
    I = tubelaw.celerity_integral(A, A0, K, m, n, RHO)
    assert g1 == pytest.approx(u - I) and g2 == pytest.approx(u + I)
    assert g3 == pytest.approx(p - K * (np.sqrt(A / A0) - 1.0))


@pytest.mark.parametrize("kind", ["artery", "vein"])
def test_area_from_pressure_inverts_the_law(kind):
    m, n = tubelaw.exponents(kind)
    A0, K, p0 = 2e-4, 30.0 if kind == "vein" else 4e4, 800.0
    A = np.array([0.8, 1.0, 1.4]) * A0
    p = tubelaw.F(A, A0, K, p0, m, n)
    np.testing.assert_allclose(tubelaw.area_from_pressure(p, A0, K, p0, m, n), A, rtol=1e-12)


def test_wall_factor():
    A0, h0 = np.pi * 0.01**2, 1e-3
    assert tubelaw.wall_factor(A0, h0, "artery") == pytest.approx(10.0)
    assert tubelaw.wall_factor(A0, h0, "vein") == pytest.approx(12 * 1000.0)


@pytest.mark.parametrize("m,n,msg", [(0.0, 0.0, "m must be > 0"), (0.5, 0.5, "n must lie in"),
                                     (0.5, -2.5, "n must lie in")])
def test_exponents_out_of_range(m, n, msg):
    with pytest.raises(ValueError, match=msg):
        tubelaw.check_exponents(m, n)


def test_sls_eta_tau_relation_and_springs():
    E0, Einf, eta = 1e6, 8e5, 5e5
    law = wall.sls(E0, Einf, eta=eta)
    assert float(law.tau_r) == pytest.approx((E0 - Einf) * eta / E0**2)   # eq. (16)
    assert float(law.eta) == pytest.approx(eta)
    E1 = 3e6
    law = wall.sls_from_springs(E0, E1, eta)
    assert float(law.Einf) == pytest.approx(E0 * E1 / (E0 + E1))
    assert float(law.tau_r) == pytest.approx(eta / (E0 + E1))
    # the two definitions of tau_r in eq. (16) agree
    assert float(law.tau_r) == pytest.approx((E0 - float(law.Einf)) * eta / E0**2)


def test_limits_of_the_mappings():
    el = wall.elastic(7e5)
    assert float(el.E0) == float(el.Einf) == 7e5 and float(el.tau_r) == 0
    mx = wall.maxwell(1e6, 2e4)
    assert float(mx.Einf) == 0 and float(mx.tau_r) == pytest.approx(2e4 / 1e6)
    kv = wall.kelvin_voigt(8e5, 5e4, ratio=625)
    assert float(kv.E0) == pytest.approx(5e8) and float(kv.Einf) == 8e5
    assert float(kv.eta) == pytest.approx(5e4)           # eta recovered exactly by eq. (16)
    assert float(kv.tau_r) == pytest.approx(1e-4, rel=2e-3)   # the paper's KV test: tau ~ eta/E0
    so = wall.second_order(1e6, 8e5, 5e5)
    assert float(so.Einf) == 8e5
    assert float(so.eta) == pytest.approx(((1e6 - 8e5) / 1e6) ** 2 * 5e5)


@pytest.mark.parametrize("call,msg", [
    (lambda: wall.elastic(-1.0), "E must be > 0"),
    (lambda: wall.sls(1e6, 2e6, 0.1), "Einf must not exceed E0"),
    (lambda: wall.sls(1e6, 5e5, -0.1), "tau_r must be >= 0"),
    (lambda: wall.sls(-1e6, 5e5, 0.1), "E0 must be > 0"),
    (lambda: wall.sls(1e6, -5e5, 0.1), "Einf must be >= 0"),
    (lambda: wall.maxwell(1e6, -3.0), "eta must be > 0"),
    (lambda: wall.kelvin_voigt(1e6, 1e4, ratio=0.5), "ratio"),
])
def test_bad_wall_parameters_name_the_parameter(call, msg):
    with pytest.raises(ValueError, match=msg):
        call()
