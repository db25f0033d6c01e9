"""The scheme against independent truth: exact relaxation, wall-law limits, the AP
property, the paper's well-balancing, accuracy orders and Riemann problems."""
import math

import numpy as np
import pytest

import vesselnet as vn
from vesselnet import tubelaw, wall
from vesselnet.reference import paper


def uniform_vessel(law, p_init, n=8, A0=3e-4, h0=1e-3):
    return vn.Vessel(length=0.1, ncells=n, A0=A0, wall=law, h0=h0, p0=1000.0, A=1.1 * A0, q=0.0,
                     p=p_init, bc="periodic", name="uniform")


@pytest.mark.parametrize("law", [wall.sls(1e6, 6e5, 0.01), wall.maxwell(1e6, 2e4)])
def test_relaxation_of_a_uniform_state_converges_at_third_order_in_time(law):
    # uniform A, no flow: p_t = -(p - F(A))/tau_r, so p - F = (p(0) - F) exp(-t/tau_r).
    # Maxwell (Einf = 0): F = p0, the wall forgets its stress completely.  Halving the time
    # step (through the CFL number) must cut the error 8-fold: the implicit part is 3rd order.
    tau = float(law.tau_r)
    errs = []
    for cfl in (0.8, 0.4, 0.2):
        s = vn.Solver(uniform_vessel(law, p_init=9000.0), cfl=cfl)
        b = s.vessels[0]
        F = float(tubelaw.F(b["A"][0], b["A0"][0], b["Kinf"][0], b["p0"][0], b["m"], b["n"]))
        s.run(2 * tau)
        st = s.state()
        np.testing.assert_array_equal(st["q"], 0.0)
        np.testing.assert_allclose(st["p"], st["p"][0], rtol=1e-14)
        exact = F + (9000.0 - F) * math.exp(-2.0)
        errs.append(abs(st["p"][0] - exact) / abs(9000.0 - F))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 2.7), (errs, orders)
    assert errs[-1] < 1e-6


def test_sls_with_vanishing_relaxation_time_tends_to_elastic_with_einf():
    # hyperbolic limit (tau_r -> 0, eta -> 0): both discretise the same elastic PDE, so their
    # difference is discretisation error and falls at third order with refinement
    def run(N, law_fn):
        v = paper.accuracy_vessel("SLS", N)
        v.wall = law_fn()
        if law_fn is elastic:
            v.K0 = v.Kinf
        s = vn.Solver(v)
        s.run(0.1)
        return s.state()

    sls = lambda: wall.sls(1e6, 8e5, 1e-10)
    elastic = lambda: wall.elastic(8e5)
    diffs = []
    for N in (45, 135):
        a, b = run(N, sls), run(N, elastic)
        diffs.append(np.sqrt(np.sum((a["p"] - b["p"]) ** 2) / np.sum(b["p"] ** 2)))
    assert diffs[1] < diffs[0] / 9, diffs


def test_time_steps_do_not_grow_as_tau_goes_to_zero():
    # AP property: at fixed E0 and Einf the step count is independent of tau_r
    counts, states = [], []
    for tau in (1e-4, 1e-6, 1e-8, 1e-10):
        v = paper.accuracy_vessel("KV", 45)
        v.wall = wall.sls(5e8, 8e5, tau)
        s = vn.Solver(v)
        info = s.run(0.05)
        counts.append(info.steps)
        states.append(s.state())
        assert np.all(np.isfinite(s.state()["p"]))
    assert len(set(counts)) == 1, counts
    # and the solution converges as tau -> 0 (relaxed towards the elastic Einf law)
    d = [np.max(np.abs(states[k]["p"] - states[-1]["p"])) for k in range(3)]
    assert d[0] > d[1] > d[2]


def test_rp1_blood_at_rest_is_preserved():
    s = vn.Solver(paper.rp_vessel("RP1", "", 100), weno_eps=1e-14)
    info = s.run(0.1)
    v, st = s.vessels[0], s.state()
    assert abs(info.steps - 1040) <= 2        # the paper: 1040 time iterations
    l2 = lambda a, b: np.sqrt(np.sum((a - b) ** 2) / np.sum(b ** 2))
    c = tubelaw.wave_speed(v["A"], v["A0"], v["K0"], v["m"], v["n"], v["rho"])
    assert l2(st["A"], v["A"]) <= 1e-14
    assert l2(st["p"], v["p"]) <= 1e-14
    assert np.sqrt(np.sum(st["q"] ** 2) / np.sum((v["A"] * c) ** 2)) <= 1e-14


# the Kelvin-Voigt regime is stiff (the longest of the three): in the full tier
@pytest.mark.parametrize("regime", ["SLS", pytest.param("KV", marks=pytest.mark.slow), "EL"])
def test_third_order_accuracy(regime):
    sols = {}
    for N in (45, 135, 405):
        s = vn.Solver(paper.accuracy_vessel(regime, N))
        s.run(paper.ACCURACY_T_END)
        sols[N] = s.state()
    for key in ("A", "q", "p"):
        e45 = paper.relative_l2(sols[45][key], sols[135][key])
        e135 = paper.relative_l2(sols[135][key], sols[405][key])
        order = math.log(e45 / e135, 3)
        assert order >= 2.7, (key, e45, e135, order)


@pytest.mark.parametrize("name", ["RP2", "RP3", "RP4", "RP5"])
def test_riemann_problems_converge_to_exact_elastic_solution(name):
    errs = []
    for N in (100, 400):
        s = vn.Solver(paper.rp_vessel(name, "a", N), weno_eps=1e-14)
        s.run(paper.RP_DATA[name]["t_end"])
        st = s.state()
        Ae, ue, pe = paper.rp_exact_cell_averages(name, N)
        errs.append([paper.relative_l1(st["A"], Ae), paper.relative_l1(st["u"], ue),
                     paper.relative_l1(st["p"], pe)])
    errs = np.array(errs)
    assert np.all(errs[1] < errs[0]), errs
    assert np.all(errs[1] < 0.02), errs


@pytest.mark.parametrize("case", ["b", "c"])
def test_viscoelastic_riemann_cases_run_and_damp(case):
    # cases (b), (c): finite, mass conserved inside the domain (waves have not reached the
    # ends), and the wall viscosity smooths the solution (smaller total variation of u)
    tv = {}
    for c in ("a", case):
        s = vn.Solver(paper.rp_vessel("RP4", c, 200), weno_eps=1e-14)
        A0sum = np.sum(s.state()["A"])
        s.run(paper.RP_DATA["RP4"]["t_end"])
        st = s.state()
        assert np.all(np.isfinite(st["p"]))
        assert np.sum(st["A"]) == pytest.approx(A0sum, rel=1e-12)
        tv[c] = np.sum(np.abs(np.diff(st["u"])))
    assert tv[case] < tv["a"]
