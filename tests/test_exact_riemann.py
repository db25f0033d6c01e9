"""Exact Riemann solver: an independent table, jump relations, invariants, a hand solution."""
import numpy as np
import pytest

from vesselnet.reference import exact_riemann as er, paper

RHO = 1050.0
# Star states computed independently (../shared/notes/numerics.md, "Checked facts"), with
# 1 mmHg = 133.322 Pa there: A [mm^2], u [m/s], p [mmHg], left then right of the contact.
TABLE = {
    "RP2": (270.10965, 0.555077, 167.70102, 337.92362, 0.443685, 168.13912),
    "RP3": (180.74630, -0.717016, 15.36265, 181.59453, -0.713667, 15.38152),
    "RP4": (326.51342, 2.040969, 89.02744, 326.51342, 2.040969, 89.02744),
    "RP5": (25.28891, -0.076658, 0.28635, 29.61597, -0.065458, 0.29262),
}


def solved(name):
    return paper.rp_exact(name)


@pytest.mark.parametrize("name", sorted(TABLE))
def test_star_states_match_independent_solution(name):
    sol = solved(name)
    AL, uL, pL, AR, uR, pR = TABLE[name]
    mm = 133.322 / paper.MMHG
    assert sol.AL_star * 1e6 == pytest.approx(AL, rel=2e-6)
    assert sol.AR_star * 1e6 == pytest.approx(AR, rel=2e-6)
    assert sol.uL_star == pytest.approx(uL, rel=2e-5)
    assert sol.uR_star == pytest.approx(uR, rel=2e-5)
    assert sol.pL_star / paper.MMHG / mm == pytest.approx(pL, rel=2e-5, abs=2e-5)
    assert sol.pR_star / paper.MMHG / mm == pytest.approx(pR, rel=2e-5, abs=2e-5)


@pytest.mark.parametrize("name", sorted(TABLE))
def test_contact_conserves_mass_and_total_pressure(name):
    sol = solved(name)
    assert sol.AL_star * sol.uL_star == pytest.approx(sol.AR_star * sol.uR_star, rel=1e-11)
    HL = sol.pL_star + 0.5 * RHO * sol.uL_star**2
    HR = sol.pR_star + 0.5 * RHO * sol.uR_star**2
    assert HL == pytest.approx(HR, rel=1e-11)


def _phi_flux(s, A, u):
    return A * u * u + er.phi(s, A) / RHO


@pytest.mark.parametrize("name", sorted(TABLE))
def test_shocks_satisfy_rankine_hugoniot_and_fans_keep_the_invariant(name):
    sol = solved(name)
    ws = sol.wave_speeds()
    for side, s, Astar, ustar, sign in (("left", sol.left, sol.AL_star, sol.uL_star, -1),
                                        ("right", sol.right, sol.AR_star, sol.uR_star, +1)):
        a, b = ws[side]
        if Astar > s["A"]:           # shock: S [A] = [Au],  S [Au] = [Au^2 + Phi/rho]
            S = a
            assert S * (Astar - s["A"]) == pytest.approx(Astar * ustar - s["A"] * s["u"], rel=1e-10)
            assert S * (Astar * ustar - s["A"] * s["u"]) == pytest.approx(
                _phi_flux(s, Astar, ustar) - _phi_flux(s, s["A"], s["u"]), rel=1e-9)
        else:                        # rarefaction: u -(+) int c/A dA constant, and u -+ c = xi inside
            xis = np.linspace(a, b, 7)[1:-1]
            A, u, _ = sol.sample(xis)
            inv = u - sign * np.array([float(er.integral(s, s["A"], Ai, RHO)) for Ai in A])
            np.testing.assert_allclose(inv, s["u"], atol=1e-10)
            np.testing.assert_allclose(u + sign * er.celerity(s, A, RHO), xis, atol=1e-9)


def test_two_rarefactions_continuous_properties_by_hand():
    # identical arteries moving apart: u* = 0 by symmetry and, from u -+ 4c constant,
    # c* = c - (u_R - u_L)/8, so A* = A0 (c*/c0)^4
    A0, K = 3e-4, 4e4
    base = dict(A0=A0, K=K, p0=0.0, A=A0, m=0.5, n=0.0)
    sol = er.solve({**base, "u": -0.4}, {**base, "u": 0.4}, RHO)
    c0 = np.sqrt(K * 0.5 / RHO)
    c_star = c0 - 0.8 / 8
    assert sol.uL_star == pytest.approx(0.0, abs=1e-12)
    assert sol.AL_star == pytest.approx(A0 * (c_star / c0) ** 4, rel=1e-10)
    assert sol.AR_star == pytest.approx(sol.AL_star, rel=1e-12)
    A, u, p = sol.sample(np.array([-10.0, 0.0 - 1e-9, 10.0]))
    assert A[0] == A0 and u[0] == -0.4 and u[2] == 0.4


def test_nonphysical_and_transcritical_data_are_refused():
    good = dict(A0=3e-4, K=4e4, p0=0.0, A=3e-4, u=0.0, m=0.5, n=0.0)
    with pytest.raises(ValueError, match="A must be > 0"):
        er.solve({**good, "A": -1e-4}, good)
    with pytest.raises(ValueError, match="K must be > 0"):
        er.solve(good, {**good, "K": 0.0})
    with pytest.raises(ValueError, match="not subcritical"):
        er.solve({**good, "u": 10.0}, good)
    with pytest.raises(ValueError, match="exponent n"):
        er.solve({**good, "n": 1.0}, {**good, "n": 1.0})
    with pytest.raises(ValueError, match="rho must be > 0"):
        er.solve(good, good, rho=-1.0)
