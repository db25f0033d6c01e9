"""Network engine against independent truths: a join equals one vessel, mass conservation
on a closed loop, linear reflection/transmission at a bifurcation, RCR steady state,
and the node solvers against a bracketed NumPy/SciPy reference."""
import numpy as np
import pytest

import vesselnet as vn
from vesselnet.kernels import nodes as KN
from vesselnet import backend, tubelaw, wall
from vesselnet import Node
from vesselnet.reference import junction as refj
from vesselnet import Vessel

RHO = 1050.0


def ves(name, L=0.2, N=40, r=0.01, E=4e5, **kw):
    return Vessel(length=L, ncells=N, A0=np.pi * r * r, wall=wall.elastic(E), h0=1e-3, name=name,
                  rho=RHO, **kw)


def pulse(t, period=10.0, Q=2e-6, t0=0.06, w=0.02):
    tt = np.linspace(0, period, 20001)
    return tt, Q * np.exp(-((tt - t0) / w) ** 2)


def test_two_joined_vessels_equal_one_vessel():
    t, q = pulse(None)
    inlet = dict(wave_t=t[:-1], wave_v=q[:-1], period=10.0)
    rcr = dict(R1=2e7, R2=1e8, C=1e-9, p_out=0.0)
    sls = wall.sls(6e5, 4e5, 0.01)
    one = vn.Solver([Vessel(length=0.3, ncells=60, A0=3e-4, wall=sls, h0=1e-3, name="one")],
                    nodes=[Node("in", "flow", [(0, -1)], **inlet), Node("out", "rcr", [(0, 1)], **rcr)])
    two = vn.Solver([Vessel(length=0.1, ncells=20, A0=3e-4, wall=sls, h0=1e-3, name="a"),
                     Vessel(length=0.2, ncells=40, A0=3e-4, wall=sls, h0=1e-3, name="b")],
                    joins=[(0, 1)],
                    nodes=[Node("in", "flow", [(0, -1)], **inlet), Node("out", "rcr", [(1, 1)], **rcr)])
    one.run(0.15)
    two.run(0.15)
    assert one.steps == two.steps
    s1 = one.state(0)
    sa, sb = two.state(0), two.state(1)
    for key in ("A", "q", "p"):
        joined = np.concatenate([sa[key], sb[key]])
        scale = np.max(np.abs(s1[key]))
        assert np.max(np.abs(joined - s1[key])) <= 1e-11 * scale     # round-off (dx differs in the last bit)
    assert np.max(np.abs(s1["q"])) > 1e-7          # a wave did pass


@pytest.mark.parametrize("cells", [(20, 1, 39), (20, 2, 38), (1, 1, 58)])
def test_chain_with_one_and_two_cell_vessels_equals_one_vessel(cells):
    """Joins through very short vessels (1 or 2 cells): the chain is still exactly one vessel."""
    t, q = pulse(None)
    inlet = dict(wave_t=t[:-1], wave_v=q[:-1], period=10.0)
    rcr = dict(R1=2e7, R2=1e8, C=1e-9, p_out=0.0)
    sls = wall.sls(6e5, 4e5, 0.01)
    dx = 0.005
    one = vn.Solver([Vessel(length=60 * dx, ncells=60, A0=3e-4, wall=sls, h0=1e-3, name="one")],
                    nodes=[Node("in", "flow", [(0, -1)], **inlet), Node("out", "rcr", [(0, 1)], **rcr)])
    parts = [Vessel(length=n * dx, ncells=n, A0=3e-4, wall=sls, h0=1e-3, name=f"v{k}")
             for k, n in enumerate(cells)]
    chain = vn.Solver(parts, joins=[(0, 1), (1, 2)],
                      nodes=[Node("in", "flow", [(0, -1)], **inlet), Node("out", "rcr", [(2, 1)], **rcr)])
    one.run(0.12)
    chain.run(0.12)
    assert one.steps == chain.steps
    for key in ("A", "q", "p"):
        joined = np.concatenate([chain.state(k)[key] for k in range(3)])
        assert np.max(np.abs(joined - one.state(0)[key])) <= 1e-11 * np.max(np.abs(one.state(0)[key]))


def _loop_solver(**kw):
    x = (np.arange(40) + 0.5) / 40
    a = ves("a")
    b0 = a.build()
    A = tubelaw.area_from_pressure(2000 * np.exp(-((x - 0.5) / 0.1) ** 2), b0["A0"], b0["Kinf"],
                                   b0["p0"], 0.5, 0.0)
    vs = [ves("a", A=A), ves("b", r=0.007), ves("c", r=0.006, E=8e5)]
    nodes = [Node("n1", "junction", [(0, -1), (1, 1), (2, 1)]),
             Node("n2", "junction", [(0, 1), (1, -1), (2, -1)])]
    return vn.Solver(vs, nodes=nodes, **kw)


def test_closed_loop_conserves_volume_and_junction_fluxes():
    s = _loop_solver()
    V0 = s.volume()
    s.run(0.5)
    assert s.steps > 800
    assert abs(s.volume() - V0) / V0 < 1e-12
    es = s.end_states()
    for nd in s.nodes:
        cols = [s.end_index(vi, side) for vi, side in nd.ends]
        flux = sum(side * es[1, c] for (vi, side), c in zip(nd.ends, cols))
        qscale = sum(es[0, c] * tubelaw.wave_speed(es[0, c], s.vessels[vi]["A0"][0],
                                                   s.vessels[vi]["K0"][0], 0.5, 0.0, RHO)
                     for (vi, _), c in zip(nd.ends, cols))
        assert abs(flux) <= 2 * KN.TOL_MASS * qscale       # zero to the Newton tolerance
        assert np.max(np.abs(es[1, cols])) > 1e-6                      # flow does pass
        H = es[2, cols] + 0.5 * RHO * (es[1, cols] / es[0, cols]) ** 2
        assert np.ptp(H) < 1e-9 * np.max(np.abs(H))                  # common total pressure


def test_junction_star_states_match_reference():
    # uniform vessels: the boundary-extrapolated states are the cell values
    vs = [ves("p", q=2e-5, p=None, A=3.3e-4), ves("d1", r=0.007, q=1e-5, A=1.6e-4),
          ves("d2", r=0.006, E=8e5, q=-3e-6, A=1.2e-4)]
    s = vn.Solver(vs, nodes=[Node("j", "junction", [(0, 1), (1, -1), (2, -1)])])
    es = s.end_states()
    ends = []
    for (vi, side) in [(0, 1), (1, -1), (2, -1)]:
        v = s.vessels[vi]
        ends.append(dict(Ab=v["A"][0], ub=v["q"][0] / v["A"][0], pb=v["p"][0], s=side,
                         A0=v["A0"][0], K0=v["K0"][0], m=0.5, n=0.0, rho=RHO))
    ref = refj.junction(ends)
    for k, (A, q, p) in enumerate(ref):
        assert es[0, k] == pytest.approx(A, rel=1e-12)
        assert es[1, k] == pytest.approx(q, rel=1e-9, abs=1e-12)
        assert es[2, k] == pytest.approx(p, rel=1e-11)


def test_inlet_and_rcr_star_states_match_reference():
    v = ves("v", q=1e-5, A=3.2e-4)
    s = vn.Solver([v], nodes=[
        Node("in", "flow", [(0, -1)], wave_t=np.array([0.0]), wave_v=np.array([3e-5]), period=1.0),
        Node("out", "rcr", [(0, 1)], R1=1e7, R2=1e8, C=1e-9, P_C0=500.0)])
    es = s.end_states()
    b = s.vessels[0]
    e = dict(Ab=b["A"][0], ub=b["q"][0] / b["A"][0], pb=b["p"][0], A0=b["A0"][0], K0=b["K0"][0],
             m=0.5, n=0.0, rho=RHO)
    A, q, p = refj.flow_inlet(3e-5, dict(e, s=-1))
    assert (es[0, 0], es[1, 0], es[2, 0]) == pytest.approx((A, q, p), rel=1e-12)
    A, q, p = refj.rcr_outlet(500.0, 1e7, dict(e, s=1))
    assert (es[0, 1], es[1, 1], es[2, 1]) == pytest.approx((A, q, p), rel=1e-11)


def test_bifurcation_reflection_matches_linear_theory():
    # long vessels, small Gaussian flow pulse, non-reflecting outlets
    Lp, Ld = 1.0, 1.0
    par = ves("parent", L=Lp, N=200, r=0.01, E=4e5)
    d1 = ves("d1", L=Ld, N=200, r=0.006, E=6e5)
    d2 = ves("d2", L=Ld, N=200, r=0.005, E=8e5)
    t, q = pulse(None, Q=1e-7, t0=0.08, w=0.02)
    nodes = [Node("in", "flow", [(0, -1)], wave_t=t[:-1], wave_v=q[:-1], period=10.0),
             Node("j", "junction", [(0, 1), (1, -1), (2, -1)]),
             Node("o1", "reflection", [(1, 1)], Rt=0.0), Node("o2", "reflection", [(2, 1)], Rt=0.0)]
    s = vn.Solver([par, d1, d2], nodes=nodes)
    Y = []
    for v in s.vessels:
        c = tubelaw.wave_speed(v["A0"][0], v["A0"][0], v["K0"][0], 0.5, 0.0, RHO)
        Y.append(v["A0"][0] / (RHO * c))
    R = (Y[0] - Y[1] - Y[2]) / (Y[0] + Y[1] + Y[2])
    T = 1 + R
    pts = s.sample_points([(0, 0.5), (1, 0.5), (2, 0.5)])
    import taichi as ti
    times = np.arange(1, 1201) * 1e-3
    out = ti.ndarray(ti.f64, shape=(len(times), 3, 3))
    s.run_sampled(times, pts, out)
    P = out.to_numpy()[:, 2, :]
    c0 = tubelaw.wave_speed(s.vessels[0]["A0"][0], s.vessels[0]["A0"][0], s.vessels[0]["K0"][0],
                            0.5, 0.0, RHO)
    t_split = 0.08 + (Lp / 2 + Lp) / c0 - 0.05          # between incident and reflected peaks
    inc = P[times < t_split, 0].max()
    refl = P[times > t_split, 0].min() if R < 0 else P[times > t_split, 0].max()
    assert inc > 0
    assert refl / inc == pytest.approx(R, abs=0.02 * abs(R) + 2e-3)
    assert P[:, 1].max() / inc == pytest.approx(T, rel=0.02)
    assert P[:, 2].max() / inc == pytest.approx(T, rel=0.02)


def test_rcr_steady_state_under_constant_inflow():
    Q, R1, R2, C, pout = 1e-5, 1e7, 1e8, 1e-9, 1000.0
    s = vn.Solver([ves("v")], nodes=[
        Node("in", "flow", [(0, -1)], wave_t=np.array([0.0]), wave_v=np.array([Q]), period=1.0),
        Node("out", "rcr", [(0, 1)], R1=R1, R2=R2, C=C, p_out=pout)])
    s.run(8.0)
    A, q, p = s.end_states()[:, 1]
    target = pout + Q * (R1 + R2)
    assert p == pytest.approx(target, rel=1e-3)
    assert q == pytest.approx(Q, rel=1e-3)
    assert s.windkessel_pressures()[1] == pytest.approx(pout + Q * R2, rel=1e-3)


@pytest.mark.parametrize("workers", [1, 2])
def test_junction_failure_is_reported_with_node_and_vessels(workers):
    s = _loop_solver(mode="fused", workers=min(workers, backend.cpu_threads()))
    # make the first junction impossible: an end with a huge incoming velocity (supercritical)
    st = s.state(0)
    q = st["q"].copy()
    q[0] = 50.0 * st["A"][0]
    s.set_state(0, q=q)
    with pytest.raises(vn.SimulationError, match=r"junction node 'n1' \(vessels a, b, c\)"):
        s.run(0.01)
