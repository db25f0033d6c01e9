"""Multirate stepping in SIMD lanes and in ensembles: each lane's member gets the numbers of
its run alone at the same rates, bit for bit; an ensemble's members step at the rates of
the base network's plan, so a member's row does not depend on the batch it runs in, and
stays close to its single-rate row; rates given by hand are checked."""
from pathlib import Path

import numpy as np
import pytest
import taichi as ti

import vesselnet as vn
from vesselnet import Node, Vessel, wall
from vesselnet.run.ensemble import LANES, stack

RHO = 1050.0
NET = Path(__file__).resolve().parents[1] / "networks"
TIMES = (np.arange(30) + 1) * 4e-3


def member(k):
    """A small tree whose root is meshed finer than its branches (so it steps at rate 1 and
    they at 2: a mixed junction), with flow, RCR, resistance and
    reflection ends, a joined pair of one rate and an SLS branch; member k's walls and
    inflow differ."""
    f = 1.0 + 0.05 * k

    def ves(name, r, E, N, **kw):
        return Vessel(length=0.12, ncells=N, A0=np.pi * r * r, wall=kw.pop("w", None) or wall.elastic(E * f),
                      h0=1e-3, name=f"m{k}:{name}", rho=RHO, **kw)
    vs = [ves("root", 0.010, 4e5, 60), ves("d1", 0.007, 5e5, 10), ves("d2a", 0.006, 6e5, 10),
          ves("d2b", 0.006, 6e5, 10), ves("d3", 0.005, 0.0, 3, w=wall.sls(6e5 * f, 4e5, 0.01))]
    period = 0.8 * f
    t = np.linspace(0.0, period, 41)[:-1]
    q = 9e-5 * f * np.maximum(np.sin(np.pi * t / (0.35 * period)), 0.0) * (t < 0.35 * period)
    nodes = [Node(f"m{k}:in", "flow", [(0, -1)], wave_t=t, wave_v=q, period=period),
             Node(f"m{k}:j", "junction", [(0, 1), (1, -1), (2, -1), (4, -1)]),
             Node(f"m{k}:o1", "rcr", [(1, 1)], R1=1e8 * f, R2=1.2e9, C=8e-10 / f, p_out=500.0),
             Node(f"m{k}:o2", "resistance", [(3, 1)], R1=2e8 * f, p_out=800.0),
             Node(f"m{k}:o3", "reflection", [(4, 1)], Rt=0.3)]
    return vs, [(2, 3)], nodes


def _run(parts, lanes, rates=True):
    vessels, joins, nodes, off = stack(parts)
    s = vn.Solver(vessels, joins=joins, nodes=nodes, members=len(parts), lanes=lanes,
                  mode="fused", multirate=rates)
    points = [(off[k] + i, x) for k in range(len(parts)) for i in range(5) for x in (0.0, 0.5, 1.0)]
    pts = s.sample_points(points)
    out = ti.ndarray(ti.f64, shape=(len(TIMES), 3, len(points)))
    s.run_sampled(TIMES, pts, out)
    return s, out.to_numpy()


def test_each_lane_equals_its_member_alone_at_the_same_rates_bit_for_bit():
    lane, o = _run([member(k) for k in range(LANES)], LANES)
    rates = [lane.rates[v["name"]] for v in lane.vessels[:5]]
    assert rates[0] == 1 and max(rates) >= 2 and lane.nmicro == max(rates)   # mixed nodes
    assert np.all(np.isfinite(o)) and np.ptp(o[:, 2]) > 100.0                 # waves ran
    npm = o.shape[2] // LANES
    wk, ends = lane.windkessel_pressures(), lane.end_states()
    for k in range(LANES):
        alone, ok = _run([member(k)], 0, rates)
        assert np.array_equal(o[:, :, k * npm:(k + 1) * npm], ok), k
        for i in range(5):
            for key in ("A", "q", "p"):
                assert np.array_equal(lane.state(k * 5 + i)[key], alone.state(i)[key]), (k, i)
        nn, ne = len(alone.nodes), alone.nends
        assert np.array_equal(wk[k * nn:(k + 1) * nn], alone.windkessel_pressures())
        # a lane that has reached its end time idles (dt = 0) until the vector's last
        # member is there; its mixed junction's Newtons, solved at those idle base steps,
        # start the output refresh (end_states) from other guesses than the run alone's:
        # equal to the Newton's round-off there (2e-14 measured), bitwise for the last
        want = alone.end_states()
        np.testing.assert_allclose(ends[:, k * ne:(k + 1) * ne], want, rtol=1e-12, atol=0)
        if alone.steps == lane.steps:
            assert np.array_equal(ends[:, k * ne:(k + 1) * ne], want)
    # member 0's plan is what a run of it alone chooses
    assert list(_run([member(0)], 0)[0].rates.values()) == rates


def test_multirate_lanes_and_given_rates_refuse_what_they_do_not_cover():
    vessels, joins, nodes, _ = stack([member(k) for k in range(2 * LANES)])
    with pytest.raises(ValueError, match="one vector of members"):
        vn.Solver(vessels, joins=joins, nodes=nodes, members=2 * LANES, lanes=LANES,
                  multirate=True)
    vs, js, ns = member(0)
    cases = [([1, 2, 4, 4], "4 rates given for 5 vessels"),
             ([1, 2, 3, 3, 2], "rate 3 is not a power of two"),
             ([1, 2, 2, 4, 2], "are joined but have rates 2 and 4"),
             ([1, 8, 2, 2, 2], "may differ by a factor of 4 at most")]
    for rates, msg in cases:
        with pytest.raises(ValueError, match=msg):
            vn.Solver(vs, joins=js, nodes=ns, multirate=rates)
    # a join between vessels of different rates: a run alone makes it a junction, lanes
    # need the ensemble to do so in every member first
    net = vn.load_network(NET / "thoracic_aorta_stented.json")
    parts = [net.build_parts(prefix=f"m{k}:") for k in range(LANES)]
    vessels, joins, nodes, _ = stack(parts)
    alone = vn.Solver(*parts[0][:1], joins=parts[0][1], nodes=parts[0][2], multirate=True)
    assert len(alone.nodes) > len(parts[0][2])
    with pytest.raises(ValueError, match="must be made junctions first"):
        vn.Solver(vessels, joins=joins, nodes=nodes, members=LANES, lanes=LANES, multirate=True)


def test_ensemble_members_step_at_the_base_plan_whatever_their_batch():
    """The stented thoracic aorta (joins between vessels of rates 1 and 2, made junctions in
    every member), 9 members in vectors of 8: a member's row is the same, bit for bit, when
    the variants come in the reverse order (other batches, other lanes) and when it runs
    alone without lanes, and within 1% of its single-rate row (simulate differs by 0.47%
    at the upstream probe: the junctions that replace the stent's joins)."""
    net = vn.load_network(NET / "thoracic_aorta_stented.json")
    variants = [{"name": f"v{k}", "stiffness": 1.0 + 0.03 * k, "R": 1.0 - 0.02 * k}
                for k in range(LANES + 1)]
    kw = dict(cycles=2, sample_rate=400, dt_spread=None)
    mr = vn.simulate_ensemble(net, variants, multirate=True, lanes=LANES, **kw)
    back = vn.simulate_ensemble(net, variants[::-1], multirate=True, lanes=LANES, **kw)
    one = vn.simulate_ensemble(net, variants, lanes=LANES, **kw)
    assert mr.summary["multirate"] and not one.summary["multirate"]
    assert mr.summary["lanes"] == [LANES, LANES]
    keys = [key for key in mr.rows[0] if key.endswith("_mmHg") and "change" not in key]
    assert len(keys) >= 6
    for k in range(len(variants)):
        a, b, c = mr.rows[k], back.rows[len(variants) - 1 - k], one.rows[k]
        assert a["name"] == b["name"] == c["name"] and a["status"] == "ok"
        for key in keys:
            assert a[key] == b[key], (k, key)
            assert abs(a[key] - c[key]) < 1e-2 * abs(c[key]), (k, key, a[key], c[key])
    for k in (0, LANES):
        alone = vn.simulate_ensemble(net, [variants[k]], multirate=True, lanes=0, **kw).rows[0]
        assert all(alone[key] == mr.rows[k][key] for key in keys), k


def test_sweep_command_runs_multirate(tmp_path, capsys):
    """vesselnet sweep --multirate (in this process): the summary says so and the rows are
    those of simulate_ensemble(multirate=True)."""
    from vesselnet.app.cli import main
    net = NET / "thoracic_aorta_stented.json"
    var = tmp_path / "v.csv"
    var.write_text("name,stiffness\na,1\nb,1.1\n")
    rc = main(["sweep", str(net), str(var), "--out", str(tmp_path / "out"), "--cycles", "2",
               "--workers", "0", "--multirate", "--quiet"])
    assert rc == 0 and "multirate" in capsys.readouterr().out
    header, *rows = (tmp_path / "out" / "summary.csv").read_text().splitlines()
    col = header.split(",").index("U:P_sys_mmHg")
    want = vn.simulate_ensemble(net, [{"name": "a"}, {"name": "b", "stiffness": 1.1}], cycles=2,
                                multirate=True)
    assert [float(r.split(",")[col]) for r in rows] == pytest.approx(
        [r["U:P_sys_mmHg"] for r in want.rows], abs=1e-4)         # the CSV's 4 decimals
