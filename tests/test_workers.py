"""Fused kernels on several CPU threads (workers meeting at in-kernel barriers) give the
one-thread result bit for bit, on a network with every node type."""
from pathlib import Path

import numpy as np
import pytest
import taichi as ti

import vesselnet as vn
from vesselnet import backend

NET = Path(__file__).resolve().parents[1] / "networks"


def _run(net, workers):
    s = net.build_solver(dx=0.04, mode="fused", workers=workers)
    pts = s.sample_points([(i, 0.5) for i in range(0, len(s.vessels), 5)])
    times = (np.arange(60) + 1) * 1e-3
    out = ti.ndarray(ti.f64, shape=(len(times), 3, pts[0].shape[0]))
    s.run_sampled(times, pts, out)          # advance_interp: in-kernel sampling
    s.run(s.t + 0.02)                       # advance_fused: the plain many-steps kernel
    return s, out.to_numpy()


def test_two_workers_equal_one_worker_bit_for_bit():
    backend.init()
    if backend.cpu_threads() < 2 or backend.current_arch() != "cpu":
        pytest.skip("needs two CPU threads")
    net = vn.load_network(NET / "matthys37.json")    # junctions, inflow, RCR outlets
    (s1, o1), (s2, o2) = _run(net, 1), _run(net, 2)
    assert s2.workers == 2 and s1.workers == 1
    assert s1.steps == s2.steps > 50
    assert np.array_equal(o1, o2)
    for i in range(len(s1.vessels)):
        a, b = s1.state(i), s2.state(i)
        assert all(np.array_equal(a[k], b[k]) for k in ("A", "q", "p"))
    assert np.array_equal(s1.windkessel_pressures(), s2.windkessel_pressures())
    assert np.array_equal(s1.end_states(), s2.end_states())


def test_probe_sees_concurrent_workers_and_catches_a_shared_thread():
    """The once-per-process probe: every worker sees the others on this Taichi; with more
    workers than threads (two workers in one thread's chunk) the probe reports it instead
    of hanging."""
    from vesselnet.kernels import workers as K
    backend.init()
    if backend.cpu_threads() < 2 or backend.current_arch() != "cpu":
        pytest.skip("needs two CPU threads")
    n = backend.cpu_threads()
    for nw, all_together in ((n, True), (n + 1, False)):
        sync = ti.ndarray(ti.i32, shape=(K.SYNC_STRIDE * (nw + 1),))
        sync.fill(0)
        K.probe_workers(sync, nw, 2_000_000)
        flags = sync.to_numpy()[K.SYNC_STRIDE::K.SYNC_STRIDE][:nw]
        assert bool((flags == 1).all()) == all_together, (nw, flags)


def test_workers_reports_the_controllers_choice_not_its_last_trial():
    backend.init()
    if backend.cpu_threads() < 2 or backend.current_arch() != "cpu":
        pytest.skip("needs two CPU threads")
    s = vn.load_network(NET / "adan56.json").build_solver(dx=0.01)   # 931 cells: 2 by default
    ctl = s._control
    assert ctl is not None and s.workers == ctl.current == 2
    plan = ctl.plan
    ctl.plan = lambda cap: (1, min(cap, 20), True)       # every launch a trial of one worker
    ctl.record = lambda nw, steps, seconds, trial: None  # ... that decides nothing
    s.run(s.t + 0.005)
    assert s._part_nw == 1 and s.workers == 2             # ran on 1, the choice is still 2
    ctl.plan = plan


def test_cells_are_shared_out_by_the_work_they_need():
    """The ghosts beyond node ends cost nothing (the cell loops skip them): each worker gets
    an equal share of the positions that compute, within one, at every level."""
    from vesselnet.kernels import layout as L
    from vesselnet.solver.modes import cell_costs, partition
    rng = np.random.default_rng(3)
    bf = np.full((2, 400), -1, np.int32)
    bf[:, rng.choice(400, 170, replace=False)] = L.GHOST_SKIP
    bf[:, :60] = L.GHOST_SKIP                    # a run of skipped ghosts at the start
    cost = cell_costs(bf)
    levels = [0, 150, 400] + [400] * (L.NLEVELS - 2)
    for nw in (2, 3):
        part = partition(nw, 400, [3, 1, 2], levels, cost)
        for row, (a, b) in [(0, (0, 400))] + [(2 + lv, (levels[lv], levels[lv + 1]))
                                               for lv in range(2)]:
            cuts = part[row, :nw + 1]
            assert cuts[0] == a and cuts[-1] == b and np.all(np.diff(cuts) >= 0)
            shares = [cost[cuts[w]:cuts[w + 1]].sum() for w in range(nw)]
            assert max(shares) - min(shares) <= 1.0, (row, shares)
            assert sum(shares) == cost[a:b].sum()
        # by count the same split would be far off: the skipped run sits in one share
    by_count = partition(2, 400, [3, 1, 2], levels)
    assert abs(cost[:by_count[0, 1]].sum() - cost[by_count[0, 1]:].sum()) > 20


def test_shares_hold_whole_chains_of_joined_vessels():
    """A worker's share never parts a chain of joined vessels (the kernels then skip the
    barrier between a stage's two cell passes): checked against the chains networkx finds
    from the solver's joins, on ADAN56's multirate layout, for 2 and 3 workers."""
    import networkx as nx
    from vesselnet.kernels import layout as L
    from vesselnet.kernels.workers import PART_LEVEL0, PART_WHOLE
    from vesselnet.solver import hostio
    from vesselnet.solver.layout import NG
    from vesselnet.solver import multirate as MR
    from vesselnet.solver.modes import cell_costs, partition, whole_cuts
    backend.init()
    s = vn.load_network(NET / "adan56.json").pulse_meshed(16).build_solver(multirate=True)
    assert len(s.joins) > 5
    g = nx.Graph()
    g.add_nodes_from(range(len(s.vessels)))
    g.add_edges_from((a, b) for a, b, *_ in s.joins)
    spans = [(v["offset"] - NG, v["offset"] + v["ncells"] + NG) for v in s.vessels]
    ncells = len(s._src)
    allowed = whole_cuts(ncells, s.vessels, s._src)
    chained = [c for c in nx.connected_components(g) if len(c) > 1]
    assert chained
    for c in range(ncells + 1):
        parted = any(a < c < b for a, b in spans) or any(
            len({spans[v][0] < c for v in chain}) > 1 for chain in chained)
        assert allowed[c] == (not parted), c
    cost = cell_costs(hostio.read(s._dev.bf))
    levels = MR.level_starts(s.vessels, [s.rates[v["name"]] for v in s.vessels], ncells)
    assert s.nmicro > 1 and len(set(levels)) > 2
    biggest = max(sum(cost[spans[v][0]:spans[v][1]].sum() for v in chain)
                  for chain in nx.connected_components(g))
    for nw in (2, 3):
        part = partition(nw, ncells, [1] * 4, levels, cost, allowed)
        assert part[PART_WHOLE, 0] == 1
        for lv in range(L.NLEVELS):
            cuts = part[PART_LEVEL0 + lv, :nw + 1]
            assert cuts[0] == levels[lv] and cuts[-1] == levels[lv + 1]
            assert np.all(np.diff(cuts) >= 0) and all(allowed[c] for c in cuts)
            shares = [cost[cuts[w]:cuts[w + 1]].sum() for w in range(nw)]
            # each cut is the allowed one nearest to the equal share's: within a chain
            assert max(shares) - min(shares) <= 2 * biggest, (lv, shares)
    # a level starting inside a chain: plain shares, and the kernels keep the barrier
    inside = [c for c in range(1, ncells) if not allowed[c]][0]
    bad = [0, inside] + [ncells] * (L.NLEVELS - 1)
    assert partition(2, ncells, [1] * 4, bad, cost, allowed)[PART_WHOLE, 0] == 0
