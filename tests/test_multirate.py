"""Multirate time stepping (every vessel its own step) against single-rate stepping: volume
conserved to round-off on a closed loop, convergence to the single-rate solution with the
mesh, the same numbers on any number of workers and in parallel mode, and what it refuses."""
import numpy as np
import pytest

import vesselnet as vn
from vesselnet import Node, Vessel, tubelaw, wall
from vesselnet.bundled import network_names
from vesselnet.kernels import layout as L
from vesselnet.solver import multirate as MR

RHO = 1050.0


def ves(name, L=0.2, N=40, r=0.01, E=4e5, **kw):
    return Vessel(length=L, ncells=N, A0=np.pi * r * r, wall=wall.elastic(E), h0=1e-3, name=name,
                  rho=RHO, **kw)


def _pulse_area(v, amp=2000.0):
    b = v.build()
    x = (np.arange(b["ncells"]) + 0.5) / b["ncells"]
    return tubelaw.area_from_pressure(amp * np.exp(-((x - 0.5) / 0.1) ** 2), b["A0"], b["Kinf"],
                                      b["p0"], 0.5, 0.0)


def _loop(multirate, workers=None, mode="auto"):
    """Three vessels in a closed loop; the middle one short and finely meshed (its cells
    2.5x shorter: rate 1 against 2 for the others), a pressure pulse in the first."""
    a = ves("a", N=40)
    vs = [ves("a", N=40, A=_pulse_area(a)), ves("b", L=0.04, N=20, r=0.007),
          ves("c", N=40, r=0.006, E=8e5)]
    nodes = [Node("n1", "junction", [(0, -1), (1, 1), (2, 1)]),
             Node("n2", "junction", [(0, 1), (1, -1), (2, -1)])]
    return vn.Solver(vs, nodes=nodes, multirate=multirate, workers=workers, mode=mode)


def test_closed_loop_conserves_volume_to_round_off_with_mixed_rates():
    s = _loop(True)
    assert s.nmicro >= 2 and len(set(s.rates.values())) >= 2     # the nodes are mixed
    V0 = s.volume()
    s.run(0.5)
    assert abs(s.volume() - V0) / V0 < 1e-12
    single = _loop(False)
    single.run(0.5)
    # the same waves: pressures within a small fraction of the pulse
    for k in range(3):
        dp = np.max(np.abs(s.state(k)["p"] - single.state(k)["p"]))
        assert dp < 0.02 * 2000.0, (k, dp)


def _tree(N, multirate):
    """A short, finely meshed vessel between two long ones, an inflow pulse and an RCR."""
    tt = np.linspace(0.0, 1.0, 2001)
    q = 2e-5 * np.exp(-((tt - 0.1) / 0.03) ** 2)
    vs = [ves("up", L=0.3, N=3 * N), ves("short", L=0.02, N=max(N // 2, 2), r=0.009),
          ves("down", L=0.3, N=3 * N, r=0.008)]
    nodes = [Node("in", "flow", [(0, -1)], wave_t=tt[:-1], wave_v=q[:-1], period=1.0),
             Node("j1", "junction", [(0, 1), (1, -1)]), Node("j2", "junction", [(1, 1), (2, -1)]),
             Node("out", "rcr", [(2, 1)], R1=2e7, R2=1e8, C=1e-9, p_out=0.0)]
    return vn.Solver(vs, nodes=nodes, multirate=multirate)


def _pressures(s, t):
    s.run(t)
    return np.concatenate([s.state(k)["p"] for k in range(3)])


def test_multirate_converges_to_single_rate_with_the_mesh():
    diffs, scales = [], []
    for N in (8, 16, 32):
        mr = _tree(N, True)
        assert mr.nmicro >= 2 and mr.rates['short'] == 1
        p_mr = _pressures(mr, 0.16)
        p_sr = _pressures(_tree(N, False), 0.16)
        diffs.append(np.sqrt(np.mean((p_mr - p_sr) ** 2)))
        scales.append(np.ptp(p_sr))
    rel = np.array(diffs) / np.array(scales)
    order = np.log2(rel[:-1] / rel[1:])
    assert rel[-1] < 2e-3, rel
    assert np.all(order > 1.5), (rel, order)


def test_multirate_numbers_do_not_depend_on_workers_or_mode():
    runs = []
    for kw in (dict(workers=1), dict(workers=2), dict(mode="parallel")):
        s = _loop(True, **kw)
        s.run(0.05)
        runs.append(np.concatenate([s.state(k)["p"] for k in range(3)]
                                   + [s.state(k)["q"] for k in range(3)]))
    assert np.array_equal(runs[0], runs[1])
    assert np.array_equal(runs[0], runs[2])


def test_uniform_rates_give_the_single_rate_solution(monkeypatch):
    """Every vessel at rate 2: one macro step is one single-rate step (to the round-off of
    the base times); the multirate machinery adds nothing of its own."""
    single = _loop(False)
    single.run(0.05)
    monkeypatch.setattr(MR, "choose_rates", lambda built, *a, **k: [2] * len(built))
    s = _loop(True)
    assert s.nmicro == 2
    s.run(0.05)
    assert s.steps == 2 * single.steps
    for k in range(3):
        np.testing.assert_allclose(s.state(k)["p"], single.state(k)["p"], rtol=0, atol=1e-9)


def test_rates_follow_each_vessels_own_step():
    built = [ves("long", N=10).build(), ves("short", L=0.01, N=10).build(),
             ves("mid", N=40).build()]
    rates = MR.choose_rates(built, [], 0.9, 0.0)
    # cells 2 cm, 1 mm and 5 mm: own steps 20x and 5x the shortest's
    assert rates == [16, 1, 4]
    assert MR.choose_rates(built, [(0, 1)], 0.9, 0.0)[:2] == [1, 1]   # a chain shares one


def test_multirate_refuses_what_it_does_not_cover():
    vs = [ves("a"), ves("b", L=0.02, N=20)]
    nodes = [Node("j", "junction", [(0, 1), (1, -1)])]
    with pytest.raises(ValueError, match="node_ghosts='linear'"):
        vn.Solver(vs, nodes=nodes, multirate=True, node_ghosts="copy")
    with pytest.raises(ValueError, match="one vector of members"):
        vn.Solver(vs * 16, nodes=[], multirate=True, members=16, lanes=8)


@pytest.mark.parametrize("name", ["adan56_closed_loop", "adan86_closed_loop"])
def test_closed_loop_with_a_heart_conserves_blood_to_round_off(name):
    """Closed loops: the vessels at the heart step with the base step (as the 0D part does),
    the others at their rates, among them beds and veins at the venous compartments
    (their mass difference put right after each macro step) and mixed junctions (some
    across joins, and joins between vessels of different rates solved as junctions);
    ADAN86 has 1D veins.  Its Windkessel pressures are those of single rate to 1% at 2 cm
    (measured 0.18% and 0.39%; at 4 cm, where ADAN86's 34 such joins sit between vessels of
    one or two cells, 2.3%, and at 1 cm 0.21%: the junctions' coupling is another
    discretisation than the joins' cells, converging to it)."""
    net = vn.load_network(name)
    mr = net.build_solver(dx=0.02, multirate=True)
    assert mr.nmicro >= 4
    pinned = MR.lumped_vessels(mr.nodes)
    assert pinned and all(mr.rates[mr.vessels[vi]["name"]] == 1 for vi in pinned)
    ni = mr._node_i_host
    slow = [k for k in range(mr.nnodes) if ni[L.NI_MR_LUMP, k] == 1]
    assert {mr.nodes[k].kind for k in slow} >= {"rcr"}
    V0 = mr.volume() + mr.lumped_volume()
    mr.run(0.3)
    assert abs(mr.volume() + mr.lumped_volume() - V0) / V0 < 1e-13
    sr = net.build_solver(dx=0.02, multirate=False)
    sr.run(0.3)
    p_sr = sr.windkessel_pressures()
    p_mr = mr.windkessel_pressures()[:len(p_sr)]     # multirate appends the joins it split
    assert np.max(np.abs(p_mr - p_sr)) < 0.01 * np.max(np.abs(p_sr))


def test_check_says_the_rates_that_run_uses(capsys):
    """`vesselnet check` describes the multirate layout from a single-rate solver; it names
    the counts of vessels per rate that the multirate solver then uses."""
    from vesselnet.app.cli import main
    net = vn.load_network("circle_of_willis")
    mr = net.build_solver(multirate=True)
    counts = {}
    for r in mr.rates.values():
        counts[r] = counts.get(r, 0) + 1
    assert len(counts) >= 2
    assert main(["check", "circle_of_willis"]) == 0
    out = capsys.readouterr().out
    line = next(ln for ln in out.splitlines() if ln.strip().startswith("multirate"))
    for r, n in counts.items():
        assert f"{n} at rate {r}" in line


def _short_between(ncells):
    """A 5 mm vessel of `ncells` cells between two 20 cm ones of 2 cm cells, at junctions."""
    vs = [ves("a", N=10), ves("s", L=0.005, N=ncells), ves("b", N=10)]
    nodes = [Node("in", "reflection", [(0, -1)], Rt=0.0), Node("j1", "junction", [(0, 1), (1, -1)]),
             Node("j2", "junction", [(1, 1), (2, -1)]), Node("out", "reflection", [(2, 1)], Rt=0.0)]
    return vn.Solver(vs, nodes=nodes, multirate=True)


def _fork(cells):
    """A 20 cm vessel of 2 cm cells into a junction with two 5 mm daughters of `cells`
    cells each (a list of two), closed by reflections."""
    vs = [ves("a", N=10), ves("s1", L=0.005, N=cells[0]), ves("s2", L=0.005, N=cells[1])]
    nodes = [Node("in", "reflection", [(0, -1)], Rt=0.0),
             Node("j", "junction", [(0, 1), (1, -1), (2, -1)]),
             Node("o1", "reflection", [(1, 1)], Rt=0.0), Node("o2", "reflection", [(2, 1)], Rt=0.0)]
    return vs, nodes


def test_rates_at_a_node_differ_by_four_but_by_two_where_two_one_cell_vessels_meet():
    """The long vessels' own steps are 4 (one short cell) or 8 (two) times the short one's;
    at a node the rates may differ by MR.NODE_RATIO = 4, by MR.SLOW_RATIO = 2 where two
    one-cell vessels meet (their states are flat, and reading them over four fast steps
    failed between two one-cell aortic segments of a closed loop); one one-cell vessel
    beside long ones takes 4.  Given rates that break either bound are refused."""
    assert _short_between(2).rates == {"a": 4, "s": 1, "b": 4}
    assert _short_between(1).rates == {"a": 4, "s": 1, "b": 4}
    vs, nodes = _fork([1, 1])
    assert vn.Solver(vs, nodes=nodes, multirate=True).rates == {"a": 2, "s1": 1, "s2": 1}
    with pytest.raises(ValueError, match="factor of 2 at most"):
        vn.Solver(vs, nodes=nodes, multirate=[4, 1, 1])
    vs, nodes = _fork([1, 2])
    assert vn.Solver(vs, nodes=nodes, multirate=[4, 1, 1]).rates["a"] == 4
    with pytest.raises(ValueError, match="factor of 4 at most"):
        vn.Solver(vs, nodes=nodes, multirate=[8, 2, 1])


def _joined_loop(multirate, junction=False, scale=1):
    """The loop of _loop with vessel a's outlet joined to a finely meshed vessel d (its
    cells 8x shorter) instead of meeting the junction itself; junction=True: that join
    given as a junction node (the file format's coupling "riemann"); scale: cells x scale."""
    a = ves("a", N=40 * scale)
    vs = [ves("a", N=40 * scale, A=_pulse_area(a)), ves("b", L=0.04, N=20 * scale, r=0.007),
          ves("c", N=40 * scale, r=0.006, E=8e5), ves("d", L=0.05, N=80 * scale)]
    nodes = [Node("n1", "junction", [(0, -1), (1, 1), (2, 1)]),
             Node("n2", "junction", [(3, 1), (1, -1), (2, -1)])]
    joins = [(0, 3)]
    if junction:
        nodes.append(Node("j", "junction", [(0, 1), (3, -1)]))
        joins = []
    return vn.Solver(vs, joins=joins, nodes=nodes, multirate=multirate)


def _p(s):
    return np.concatenate([s.state(k)["p"] for k in range(4)])


def test_a_join_between_different_rates_is_solved_as_a_junction():
    """Single rate keeps the join (one chain); multirate solves it as a junction, so the
    coarse vessel keeps its own rate.  Blood stays conserved to round-off; the pressures are
    those of the single-rate run with that junction to 0.5% of the pulse with the planned
    rates (measured 0.34%: vessels c and d, rates 4 and 1, meet at n2), to 0.2% with rates
    at most two apart at every node (measured 0.07%: the slow ends' histories are lines
    through their last two steps, extrapolated over up to four fast steps at a ratio of
    4); and the junction's answer converges to the join's with the mesh (31 Pa apart, then
    12 Pa with twice the cells: the two couplings are two discretisations of one problem)."""
    single, multi = _joined_loop(False), _joined_loop(True)
    assert single.joins == [(0, 3)] and multi.joins == []
    assert multi.rates == {"a": 4, "b": 2, "c": 4, "d": 1}
    assert any(nd.name == "join a - d" and nd.kind == "junction" for nd in multi.nodes)
    v0 = multi.volume()
    multi.run(0.05)
    assert abs(multi.volume() - v0) < 1e-12 * v0
    junction = _joined_loop(False, junction=True)
    junction.run(0.05)
    assert np.max(np.abs(_p(multi) - _p(junction))) < 0.005 * 2000.0
    by_two = _joined_loop([2, 2, 2, 1], junction=True)
    by_two.run(0.05)
    assert np.max(np.abs(_p(by_two) - _p(junction))) < 0.002 * 2000.0
    gaps = []
    for scale in (1, 2):
        join, jn = _joined_loop(False, scale=scale), _joined_loop(False, junction=True, scale=scale)
        join.run(0.05)
        jn.run(0.05)
        gaps.append(np.max(np.abs(_p(join) - _p(jn))))
    assert gaps[1] < gaps[0] / 2, gaps


def test_a_mixed_node_puts_its_imbalance_into_the_end_cell_that_holds_most_blood():
    """ADAN56's closed loop on the pulse mesh: at every node whose ends step at different
    rates, the sink cell (NI_SINK: the one that takes the mass imbalance where no slowest
    end shares it, and whose join ghosts are kept equal to it) holds at least as much blood
    (A0 dx) as the end cell of every other end not taken by another node, so that the
    correction moves the pressure least.  (The slowest end, the rule before, put the
    imbalance of aortic junctions into intercostal arteries with 1/50 of the aorta's area,
    and the loop blew up above CFL 1.1; with this rule it runs to CFL 1.4,
    docs/numerics.md.)"""
    net = vn.load_network("adan56_closed_loop").pulse_meshed(21)
    s = net.build_solver(multirate=True)
    ni = s._node_i_host

    def cell(end):                      # a one-cell vessel's two ends share its cell
        vi, side = end
        return vi, (s.vessels[vi]["ncells"] - 1 if side > 0 else 0)

    def volume(end):
        vi, c = cell(end)
        return float(s.vessels[vi]["A0"][c]) * s.vessels[vi]["dx"]
    sinks = {}
    for k, nd in enumerate(s.nodes):
        if ni[L.NI_SINK, k] >= 0:
            sinks[k] = nd.ends[int(ni[L.NI_SINK, k]) - int(ni[L.NI_END0, k])]
    assert len(sinks) >= 20
    taken = set()
    for k in sorted(sinks):
        free = [e for e in s.nodes[k].ends if cell(e) not in taken] or s.nodes[k].ends
        assert volume(sinks[k]) == max(volume(e) for e in free), s.nodes[k].name
        taken.add(cell(sinks[k]))
    # the aortic junctions' imbalance stays in the aorta
    aortic = [k for k in sinks if sum("aort" in s.vessels[vi]["name"]
                                      for vi, _ in s.nodes[k].ends) >= 2]
    assert len(aortic) >= 8
    assert all("aort" in s.vessels[sinks[k][0]]["name"] for k in aortic)


@pytest.mark.slow
def test_a_mixed_node_shares_its_imbalance_among_its_slowest_end_cells():
    """PWDB-116 on the pulse mesh at N = 60 (what --accuracy 0.25% picks for it): its celiac
    junction n31 joins a 3-cell vessel at rate 1 to two at rate 2.  With the whole imbalance
    in the end cell holding most blood (the fast vessel's) the correction and the next
    macro step's imbalance fed each other: an odd-even oscillation stopped the run at
    t = 0.044 s (CFL 0.9).  Shared out among the slowest ends' cells in proportion to their
    blood, the run goes on.  Every mixed node shares among its slowest ends (but those a
    join's ghosts repeat), or else puts it all into its sink."""
    net = vn.load_network("pwdb116").pulse_meshed(60)
    s = net.build_solver(multirate=True)
    ends, ni = s._dev.ends.to_numpy(), s._node_i_host
    rates = [s.rates[v["name"]] for v in s.vessels]
    mixed = [k for k in range(len(s.nodes)) if ni[L.NI_SINK, k] >= 0]
    assert mixed
    for k in mixed:
        e0 = int(ni[L.NI_END0, k])
        share = [int(ends[L.END_SHARE, e0 + i]) for i in range(len(s.nodes[k].ends))]
        slowest = max(rates[vi] for vi, _ in s.nodes[k].ends)
        assert sum(share) >= 1
        assert all(rates[vi] == slowest for (vi, _), sh in zip(s.nodes[k].ends, share) if sh) \
            or share == [int(e0 + i == ni[L.NI_SINK, k]) for i in range(len(share))]
    n31 = next(k for k, nd in enumerate(s.nodes) if nd.name == "n31")
    e0 = int(ni[L.NI_END0, n31])
    names = [s.vessels[vi]["name"] for vi, _ in s.nodes[n31].ends]
    assert names[0].startswith("Celiac Artery II")
    assert list(ends[L.END_SHARE, e0:e0 + 3]) == [0, 1, 1]
    s.run(0.06)                                   # past the failure at 0.044 s
    assert s.t == pytest.approx(0.06)


def test_a_split_join_between_two_rates_stays_stable():
    """Two arteries in series (stiffness 4e4 and 1.6e5 Pa) at dx = 5 cm: multirate steps them
    at rates 2 and 1 and makes their join a junction.  With the imbalance in the fast
    vessel's end cell (sharing it among all ends, tried) the join blew up at t = 0.40 s;
    into the slow one's it runs its cycle."""
    from test_mesh import _network
    s = _network().build_solver(dx=0.05, multirate=True)
    assert sorted(s.rates.values()) == [1, 2]
    s.run(0.9)
    assert s.t == pytest.approx(0.9)
    assert np.all(np.isfinite(s.state(0)["p"])) and np.all(np.isfinite(s.state(1)["p"]))


@pytest.mark.slow
@pytest.mark.parametrize("name", network_names())
def test_every_bundled_network_runs_multirate_on_coarse_and_fine_pulse_meshes(name):
    """Each bundled network of more than one vessel, multirate on the pulse mesh at 10, 45
    and 60 cells per wavelength (coarse: one-cell vessels everywhere; fine: what
    --accuracy picks for 0.25%) at CFL 1, the largest the scheme takes, runs a whole beat
    (the networks of ten vessels or more with their vessels at several rates).  Meshes
    found by running made the coupling at a node unstable twice (the test above, and the
    split join) and a join to a stiff stent once (test_time_steps.py);
    benchmarks/stability.py sweeps more meshes and CFL numbers."""
    nv = len(vn.load_network(name).vessel_ids)
    if nv < 2:
        pytest.skip("one vessel: a single rate")
    for N in (10.0, 45.0, 60.0):
        res = vn.simulate(name, cycles=1, cells_per_wavelength=N, cfl=1.0)
        mr = res.summary["multirate"]
        assert mr["on"], (name, N)
        assert nv < 10 or len(mr["vessels_per_rate"]) > 1, (name, N, mr)
        assert np.all(np.isfinite(res.values("P"))), (name, N)
