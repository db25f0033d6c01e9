"""The ghost cells beyond vessel ends at nodes (kernels/ghosts.py): linear extrapolations
make the reconstruction at a node end exact for linear data, the error of a vessel between
an inflow and an outlet fall at second order instead of first, and keep states at rest."""
import numpy as np
import pytest

import vesselnet as vn
from vesselnet import Node, Vessel, wall
from vesselnet.reference import junction as refj

RHO = 1050.0


def _linear_vessel(name, N=12, r=0.008, slope=(0.15, 0.4, 0.3), side=+1):
    """A vessel whose A, q, p are linear along it (cell averages = centre values)."""
    L = 0.24
    x = (np.arange(N) + 0.5) / N
    A0 = np.pi * r * r
    A = A0 * (1.0 + slope[0] * (x - 0.5))
    q = 2e-5 * (1.0 + slope[1] * (x - 0.5))
    p = 9000.0 * (1.0 + slope[2] * (x - 0.5))
    return Vessel(length=L, ncells=N, A0=A0, A=A, q=q, p=p, wall=wall.elastic(4e5), h0=1e-3,
                  name=name, rho=RHO)


@pytest.mark.parametrize("ghosts", ["linear", "copy"])
def test_end_states_of_linear_profiles_are_the_lines_values_at_the_node(ghosts):
    """At a junction of three vessels with linear A, q, p: with linear ghosts the boundary-
    extrapolated state of each end is exactly the line's value at the end face (WENO3's two
    candidates coincide there), so the star states are the reference junction's of those
    values; copies give the end cell's values instead, and the star states differ."""
    vs = [_linear_vessel("p"), _linear_vessel("d1", r=0.006), _linear_vessel("d2", r=0.005,
                                                                             slope=(-0.1, 0.2, 0.1))]
    ends_at = [(0, 1), (1, -1), (2, -1)]
    s = vn.Solver(vs, nodes=[Node("j", "junction", ends_at)], node_ghosts=ghosts)
    es = s.end_states()
    ends = []
    for vi, side in ends_at:
        b = s.vessels[vi]
        c, inner = (-1, -2) if side > 0 else (0, 1)
        face = {k: b[k][c] + 0.5 * (b[k][c] - b[k][inner]) for k in ("A", "q", "p")}
        ends.append(dict(Ab=face["A"], ub=face["q"] / face["A"], pb=face["p"], s=side,
                         A0=b["A0"][c], K0=b["K0"][c], m=0.5, n=0.0, rho=RHO))
    ref = refj.junction(ends)
    got = [(es[0, k], es[1, k], es[2, k]) for k in range(3)]
    if ghosts == "linear":
        for (A, q, p), (gA, gq, gp) in zip(ref, got):
            assert gA == pytest.approx(A, rel=1e-12)
            assert gq == pytest.approx(q, rel=1e-9, abs=1e-12)
            assert gp == pytest.approx(p, rel=1e-11)
    else:
        assert max(abs(gp - p) / p for (_, _, p), (_, _, gp) in zip(ref, got)) > 1e-4


def _tube(n, ghosts):
    """A 30 cm artery between a smooth (Fourier) inflow and a resistance, n cells."""
    d = {"name": "tube", "blood": {"rho": 1060.0, "mu": 0.004},
         "vessels": [{"id": "v", "from": "a", "to": "b", "length": 0.3, "radius": 0.005,
                      "stiffness": {"K": 2e5}, "gamma": 9.0, "ncells": n}],
         "inlets": [{"node": "a", "type": "flow", "period": 1.0, "waveform": {
             "fourier": {"a0": 1e-5, "a": [0.0, 0.0], "b": [0.8e-5, 0.3e-5]}}}],
         "outlets": [{"node": "b", "type": "resistance", "R": 2e8}]}
    res = vn.simulate(vn.Network.from_dict(d), cycles=2, node_ghosts=ghosts)
    return np.array([res.probe("v", "P", s)[1] for s in (0.0, 0.5, 1.0)])


def test_a_vessel_between_nodes_converges_at_second_order_not_first():
    errs = {}
    for ghosts in ("linear", "copy"):
        ref = _tube(320, ghosts)
        pulse = np.ptp(ref, axis=1)
        errs[ghosts] = [np.max(np.sqrt(np.mean((_tube(n, ghosts) - ref) ** 2, axis=1)) / pulse)
                        for n in (10, 20, 40)]
    lin, cp = errs["linear"], errs["copy"]
    order = lambda e: np.log2(e[0] / e[2]) / 2
    assert order(lin) > 1.8, lin
    assert order(cp) < 1.6, cp                   # the copies: first order at the ends
    assert lin[0] < cp[0] / 5                    # 10 cells: several times more accurate


def test_a_tapered_network_at_rest_stays_at_rest():
    """Well-balancing at node ends: tapered vessels with varying thickness and p0 at a
    junction, a zero inflow and outlets at p0: nothing moves (the wall parameters' ghosts
    are extrapolated as the state's)."""
    def tapered(name, r0, r1, h0, h1):
        L, N = 0.15, 15
        x = (np.arange(N) + 0.5) / N
        A0 = np.pi * (r0 + (r1 - r0) * x) ** 2
        h = h0 + (h1 - h0) * x
        return Vessel(length=L, ncells=N, A0=A0, h0=h, wall=wall.elastic(5e5), p0=8000.0,
                      name=name, rho=RHO)
    vs = [tapered("p", 0.010, 0.007, 1.2e-3, 0.8e-3), tapered("d1", 0.006, 0.004, 7e-4, 5e-4),
          tapered("d2", 0.005, 0.0045, 6e-4, 6e-4)]
    nodes = [Node("in", "flow", [(0, -1)], wave_t=np.array([0.0]), wave_v=np.array([0.0]),
                  period=1.0),
             Node("j", "junction", [(0, 1), (1, -1), (2, -1)]),
             Node("o1", "resistance", [(1, 1)], R1=1e8, p_out=8000.0),
             Node("o2", "resistance", [(2, 1)], R1=1e8, p_out=8000.0)]
    _assert_stays_at_rest(vn.Solver(vs, nodes=nodes), p0=8000.0)


def _assert_stays_at_rest(s, p0=None):
    """After 0.2 s (over 100 steps) no flow and every area at A0 (and p at p0), to
    round-off: the node faces' A and A0 come from the kernels' and the host's WENO, in
    different orders of operations (1e-13 of A; copies: 1e-15); a flow scale is 1e-3."""
    s.run(0.2)
    assert s.steps > 100
    for k, b in enumerate(s.vessels):
        st = s.state(k)
        assert np.max(np.abs(st["q"])) < 1e-15
        np.testing.assert_allclose(st["A"], b["A0"], rtol=1e-12)
        if p0 is not None:
            np.testing.assert_allclose(st["p"], p0, rtol=1e-11)


def _soft_to_stiff_cell(E_stiff=1.91e7, inflow=0.8):
    """A soft artery joined (one law: an interior face) to a 5 mm vessel 55 times stiffer,
    one cell on the pulse mesh, at an RCR outlet."""
    net = vn.Network("stiff_end")
    net.add_vessel("soft", "in", "j", length=0.0755, radius=0.0035, thickness=3.5e-4,
                   wall={"law": "elastic", "E": 3.45e5})
    net.add_vessel("stiff", "j", "out", length=0.0052, radius=0.003, thickness=3e-4,
                   wall={"law": "elastic", "E": E_stiff})
    net.add_outlet("out", "rcr", R1=5e7, R2=2e9, C=1e-9, p_out=0.0)
    net.add_inlet("in", period=1.0, t=[0.0, 0.1, 0.3, 1.0],
                  q=[0.0, np.pi * 0.0035 ** 2 * inflow, 0.0, 0.0])
    return net


def test_a_one_cell_vessel_joined_across_a_wall_jump_is_coupled_by_a_junction():
    """Joined, its ghosts beyond the outlet were extrapolated from its cell and the soft
    vessel's last one, across the 55-fold jump in stiffness (and so were its wall
    parameters: K0 at the outlet face nearly twice the cell's): single rate on the pulse
    mesh it blew up (N = 10: A < 0 at t = 0.25 s; N = 20: the RCR found no star state at
    t = 1.46 s).  Coupled by a junction it keeps copies of its cell beyond both ends, as a
    one-cell vessel between two nodes does, and runs two beats with pressures between those
    of the inflow and the outlet.  (Random trees found it: benchmarks/random_networks.py,
    seeds 1021, 1025, 1036.)  Where the same vessel has two cells the join stays a join."""
    for N in (10.0, 20.0):
        s = _soft_to_stiff_cell().pulse_meshed(N).build_solver(multirate=False)
        assert [v["ncells"] for v in s.vessels][1] == 1 and s.joins == []
        junction = [nd for nd in s.nodes if nd.kind == "junction"]
        assert len(junction) == 1 and sorted(junction[0].ends) == [(0, 1), (1, -1)]
        res = vn.simulate(_soft_to_stiff_cell(), cycles=2, cells_per_wavelength=N,
                          multirate=False)
        P = res.values("P") / 133.322
        assert np.all(np.isfinite(P)) and 10.0 < P.min() and P.max() < 70.0, (N, P.min(), P.max())
    s = _soft_to_stiff_cell().build_solver(dx=0.002, multirate=False)
    assert s.vessels[1]["ncells"] == 3 and s.joins == [(0, 1)]


def test_a_one_cell_vessel_joined_on_both_sides_across_a_wall_jump():
    """A one-cell vessel in a chain of joins, 120 times softer than the next vessel (the
    shape of random tree 1075, which failed single rate at N = 10 while its last join was a
    join): the join across the jump becomes a junction, the smooth one stays a join, and the
    beat runs with pressures between those of the inflow and the outlet."""
    net = vn.Network("chain_jump")
    net.add_vessel("soft", "in", "j1", length=0.08, radius=0.0035, thickness=3.5e-4,
                   wall={"law": "elastic", "E": 4e5})
    net.add_vessel("short", "j1", "j2", length=0.006, radius=0.0034, thickness=3.4e-4,
                   wall={"law": "elastic", "E": 4e5})
    net.add_vessel("stiff", "j2", "out", length=0.05, radius=0.003, thickness=3e-4,
                   wall={"law": "elastic", "E": 4.8e7})
    net.add_outlet("out", "rcr", R1=5e7, R2=2e9, C=1e-9, p_out=0.0)
    net.add_inlet("in", period=1.0, t=[0.0, 0.1, 0.3, 1.0],
                  q=[0.0, np.pi * 0.0035 ** 2 * 0.8, 0.0, 0.0])
    s = net.pulse_meshed(10.0).build_solver(multirate=False)
    assert s.vessels[1]["ncells"] == 1 and s.joins == [(0, 1)]
    assert [sorted(nd.ends) for nd in s.nodes if nd.kind == "junction"] == [[(1, 1), (2, -1)]]
    res = vn.simulate(net, cycles=1, cells_per_wavelength=10.0, multirate=False)
    P = res.values("P") / 133.322
    assert np.all(np.isfinite(P)) and -5.0 < P.min() and P.max() < 80.0, (P.min(), P.max())


def test_a_one_cell_vessel_joined_to_a_softer_one_stays_at_rest():
    """Coupled by a junction, with copies of its cell beyond both ends (its state's ghosts
    and its wall parameters' alike): at rest (no inflow, the outlet at p0) nothing moves."""
    net = _soft_to_stiff_cell(inflow=0.0)
    net.data["outlets"] = [{"node": "out", "type": "resistance", "R": 1e8, "p_out": 0.0}]
    _assert_stays_at_rest(vn.Network.from_dict(net.data).pulse_meshed(10.0)
                          .build_solver(multirate=False))
