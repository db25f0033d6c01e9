"""The svZeroDSolver export (network/svzerod_export.py) against svZeroDSolver itself: the
blocks' R, C and L against Poiseuille's and the thin wall's closed forms, and the
beat-averaged pressures and flows of a 1D run against the 0D model of the same tree run by
svzerod (SimVascular's solver, an independent implementation)."""
import json

import numpy as np
import pytest

import vesselnet as vn
from vesselnet.network.svzerod_export import (C_CGS, L_CGS, R_CGS, beat_means,
                                              network_to_svzerod)

svzerod = pytest.importorskip("svzerod")


def _tube(gamma=2.0):
    r, L, E, h, mu, rho = 0.005, 0.3, 4e5, 5e-4, 0.004, 1060.0
    d = {"format": "vesselnet-network", "version": 1, "name": "tube",
         "blood": {"rho": rho, "mu": mu},
         "vessels": [{"id": "t", "from": "a", "to": "b", "length": L, "radius": r, "thickness": h,
                      "wall": {"law": "elastic", "E": E}, "gamma": gamma, "ncells": 30}],
         "inlets": [{"node": "a", "type": "flow", "period": 1.0,
                     "waveform": {"t": [0.0, 0.2, 0.4], "q": [0.0, 5.0, 0.0], "q_unit": "mL/s"}}],
         "outlets": [{"node": "b", "type": "rcr", "R1": 1e8, "R2": 1e9, "C": 1e-9}]}
    return vn.Network.from_dict(d), (r, L, E, h, mu, rho)


def test_a_tube_is_poiseuille_resistance_thin_wall_compliance_and_blood_inertance():
    net, (r, L, E, h, mu, rho) = _tube(gamma=2.0)       # gamma = 2: the Poiseuille profile
    v = network_to_svzerod(net)["vessels"][0]["zero_d_element_values"]
    A = np.pi * r * r
    assert v["R_poiseuille"] == pytest.approx(8 * mu * L / (np.pi * r ** 4) * R_CGS, rel=1e-12)
    # thin wall, arterial law: dA/dp = 2 A r / (E h) at A0 (K = E h / r, m = 1/2, n = 0)
    assert v["C"] == pytest.approx(2 * A * r * L / (E * h) * C_CGS, rel=1e-12)
    assert v["L"] == pytest.approx(rho * L / A * L_CGS, rel=1e-12)


def test_conditions_and_junctions_of_a_bifurcation():
    net = vn.load_network("boileau_b4_aortic_bifurcation")
    cfg = network_to_svzerod(net, cycles=3)
    assert len(cfg["vessels"]) == 3 and len(cfg["junctions"]) == 1
    j = cfg["junctions"][0]
    assert j["junction_type"] == "NORMAL_JUNCTION" and j["inlet_vessels"] == [0]
    assert sorted(j["outlet_vessels"]) == [1, 2]
    kinds = sorted(b["bc_type"] for b in cfg["boundary_conditions"])
    assert kinds == ["FLOW", "RCR", "RCR"]
    flow = next(b for b in cfg["boundary_conditions"] if b["bc_type"] == "FLOW")["bc_values"]
    t, q, T = net.inlet_waveform()
    assert flow["t"][-1] == pytest.approx(T) and flow["Q"][0] == flow["Q"][-1]
    assert np.allclose(flow["Q"][:-1], q * 1e6)                     # mL/s
    json.dumps(cfg)                                                 # a JSON file as it is


def _worst(res, net, cfg):
    ids = net.vessel_ids
    m0 = beat_means(svzerod.simulate(cfg), ids)
    qin = abs(res.probe(ids[0], "Q", 0.0)[1].mean())
    dp, dq = [], []
    for v in ids:
        p1, q1 = res.probe(v, "P", 0.0)[1].mean(), res.probe(v, "Q", 0.0)[1].mean()
        dp.append(abs(p1 - m0[v][0]) / p1)
        dq.append(abs(q1 - m0[v][1]) / max(abs(q1), 0.01 * qin))
    return max(dp), max(dq)


def _from_results(res, net, tmp_path, cycles):
    from vesselnet.app.cli import main
    res.save(tmp_path / "r")
    out = tmp_path / "model.json"
    assert main(["export", str(tmp_path / "r"), "--svzerod", "-o", str(out), "--cycles",
                 str(cycles)]) == 0
    return json.loads(out.read_text())


def test_bifurcation_means_of_1d_and_0d_agree(tmp_path):
    net = vn.load_network("boileau_b4_aortic_bifurcation")
    res = vn.simulate(net, cycles=10, dx=0.01)
    dp, dq = _worst(res, net, _from_results(res, net, tmp_path, 10))
    assert dp < 0.005 and dq < 0.005


@pytest.mark.slow
def test_adan56_means_of_1d_and_0d_agree_within_3_percent(tmp_path):
    """Every one of the 77 vessels: beat-averaged inlet pressure and flow (a flow against
    the vessel's own mean, at least 1% of the inflow's)."""
    net = vn.load_network("adan56")
    res = vn.simulate(net, cycles=15, dx=0.01)
    dp, dq = _worst(res, net, _from_results(res, net, tmp_path, 15))
    assert dp < 0.015 and dq < 0.03
    # at A0 instead of the run's mean state the blocks are stiffer and narrower: further off
    dp0, dq0 = _worst(res, net, network_to_svzerod(net, cycles=15))
    assert dq0 > dq


def test_a_closed_loop_network_is_refused_with_one_line(capsys):
    from vesselnet.app.cli import main
    assert main(["export", "adan56_closed_loop", "--svzerod", "-o", "/dev/null"]) == 2
    err = capsys.readouterr().err.strip()
    assert "lumped part" in err and err.count("\n") == 0


@pytest.mark.slow
def test_closed_loop_tree_driven_by_its_recorded_root_flow_agrees_with_the_1d_loop(tmp_path):
    """A closed-loop results folder exports its arterial tree driven as the run drove it
    (the aortic valve's flow in, the Windkessels draining at the venous compartment's mean
    pressure): the beat means of the 0D tree against the 1D closed loop at every vessel."""
    net = vn.load_network("adan56_closed_loop")
    res = vn.simulate(net, cycles=40, until_periodic=True, tol_mmHg=0.2, dx=0.02)
    cfg = _from_results(res, net, tmp_path, 15)
    assert [b["bc_type"] for b in cfg["boundary_conditions"]].count("FLOW") == 1
    dp, dq = _worst(res, vn.Network.from_dict(res.network), cfg)
    assert dp < 0.01 and dq < 0.03


@pytest.mark.slow
def test_closed_loop_with_1d_veins_agrees_with_svzerod(tmp_path):
    """The closed-loop ADAN86 (115 arteries, 65 veins in 1D): its arterial tree driven by the
    aortic valve's recorded flow, its venous tree by the venules' recorded flows into the
    veins and draining at the right atrium's mean pressure.  Arteries: beat-mean pressure
    within 1.5%, flow within 3%; veins: flow within 3%, pressure within 0.5 mmHg (their
    means are 3-6 mmHg, and the 1D junctions keep total pressure, whose dynamic part at
    venous speeds is a few tenths of a mmHg; the 0D junctions keep static pressure)."""
    net = vn.load_network("adan86_closed_loop")
    res = vn.simulate(net, cycles=30, until_periodic=True, tol_mmHg=0.5, dx=0.01)
    cfg = _from_results(res, net, tmp_path, 40)     # the venous compliances need 40 beats
    kinds = {v["id"]: v["kind"] for v in res.network["vessels"]}
    assert [b["bc_type"] for b in cfg["boundary_conditions"]].count("FLOW") == 1 + 22
    ids = list(kinds)
    m0 = beat_means(svzerod.simulate(cfg), ids)
    qin = abs(res.probe(ids[0], "Q", 0.0)[1].mean())
    for v in ids:
        p1, q1 = res.probe(v, "P", 0.0)[1].mean(), res.probe(v, "Q", 0.0)[1].mean()
        assert abs(q1 - m0[v][1]) < 0.03 * max(abs(q1), 0.01 * qin), v
        if kinds[v] == "artery":
            assert abs(p1 - m0[v][0]) < 0.015 * p1, v
        else:
            assert abs(p1 - m0[v][0]) < 0.5 * 133.322, v
