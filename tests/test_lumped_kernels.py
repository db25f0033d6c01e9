"""The lumped (0D) pass of the kernels: against its NumPy twin (model/lumped.py), and
blood conservation across the 1D-0D coupling (links, diode valves, RCRs draining into
compartments)."""
import json

import numpy as np
import pytest

import vesselnet as vn
from vesselnet.bundled import resolve_network
from vesselnet.kernels import layout as L
from vesselnet.model.lumped import LumpedModel
from vesselnet.units import MMHG

ML = 1e-6


def _regazzoni():
    return json.loads(resolve_network("regazzoni2020").read_text())


def _inertial(e):
    """Valve e (in place) as a one-way rl element with Rmin and Blanco's aortic-valve
    inertance and Bernoulli loss (the closed-loop ADAN86's heart: L = 0.06666e6 Pa s^2/m^3,
    B = 0.0019998e12 Pa s^2/m^6), in mmHg-mL units."""
    for key in ("Rmax", "law", "steepness"):
        e.pop(key, None)
    e.update(type="rl", R=e.pop("Rmin"), L=0.06666e6 * ML / MMHG,
             B=0.0019998e12 * ML ** 2 / MMHG, one_way=True, Q=0.0)


@pytest.mark.parametrize("law", ["smooth", "diode", "ideal", "inertial"])
def test_kernel_lumped_pass_equals_numpy_twin(law):
    """Regazzoni's loop inside the kernels beside an idle vessel (no flow in, closed end:
    the 1D part only sets a constant time step) equals the NumPy model stepped with the
    same time steps, to round-off, over one beat; with each valve law, and with the valves
    as one-way rl elements (inertia and Bernoulli loss)."""
    d = _regazzoni()
    d["lumped"]["closed"] = False
    for e in d["lumped"]["elements"]:
        if e["type"] == "valve" and law == "inertial":
            _inertial(e)
        elif e["type"] == "valve":
            e["law"] = law
    d["vessels"] = [{"id": "idle", "from": "a", "to": "b", "length": 0.05, "radius": 0.01,
                     "thickness": 1e-3, "wall": {"law": "elastic", "E": 4e5}, "ncells": 10}]
    d["inlets"] = [{"node": "a", "period": 0.8, "waveform": {"t": [0.0, 0.8], "q": [0.0, 0.0]}}]
    d["outlets"] = [{"node": "b", "type": "reflection", "Rt": 1.0}]
    net = vn.Network.from_dict(d)
    sol = net.build_solver()
    T = 0.8
    sol.run(T, land=True)             # equal steps that land on T
    n = sol.steps
    f = sol._dev.nodes_np(sol._dev.node_f)
    lp = net.validate()._validated["lumped"]
    model = LumpedModel(lp["compartments"], lp["elements"])
    y = model.initial_state()
    dt = T / n                       # the idle vessel keeps the CFL step constant: equal steps
    for i in range(n):
        y = model.step(i * dt, y, dt)
    names = [nd.name for nd in sol.nodes]
    ours = np.array([f[L.NF_PC, names.index(c.name)] for c in model.compartments])
    assert n > 100
    assert np.max(np.abs(ours - y[:model.nc]) / np.abs(y[:model.nc])) < 1e-10
    rl = [model.elements[k].name for k in model.rl]
    # the rl flows: element nodes come after the compartments of the same name
    q_ours = np.array([f[L.NF_PC, len(names) - 1 - names[::-1].index(nm)] for nm in rl])
    assert np.max(np.abs(q_ours - y[model.nc:])) < 1e-10 * np.max(np.abs(y[model.nc:]))


def tube_loop():
    """Regazzoni's loop with its systemic arterial compartment replaced by a 1D aorta: LV ->
    aortic valve (diode) -> aorta -> RCR draining into VEN_SYS."""
    d = _regazzoni()
    lp = d["lumped"]
    lp["compartments"] = [c for c in lp["compartments"] if c["id"] != "AR_SYS"]
    lp["elements"] = [e for e in lp["elements"] if e["id"] != "AR_SYS"]
    for e in lp["elements"]:
        if e["id"] == "AV":
            e.update(to="root", law="diode")
    d["vessels"] = [{"id": "aorta", "from": "root", "to": "out", "length": 0.3, "radius": 0.012,
                     "thickness": 1.5e-3, "wall": {"law": "elastic", "E": 4e5}, "ncells": 30}]
    R, C = 0.733 * MMHG / ML, 1.372 * ML / MMHG          # Regazzoni's R_AR_SYS, C_AR_SYS
    d["outlets"] = [{"node": "out", "type": "rcr", "R1": 0.05 * R, "R2": 0.95 * R, "C": C,
                     "to": "VEN_SYS"}]
    d["initial"] = {"p": 80 * MMHG}
    d["name"] = "tube_loop"
    return vn.Network.from_dict(d)


@pytest.fixture(scope="module")
def loop():
    return vn.simulate(tube_loop(), cycles=12)


def test_coupled_loop_conserves_blood_and_becomes_periodic(loop):
    s = loop.summary
    assert abs(s["blood_volume_drift"]) < 1e-12
    assert s["change_mmHg"][-1] < 0.25 and s["change_mmHg"][-1] < s["change_mmHg"][3]
    lv, rv = s["heart"]["LV"], s["heart"]["RV"]
    assert abs(lv["SV_mL"] - rv["SV_mL"]) < 0.01 * lv["SV_mL"]      # the two sides balance
    _, Qav = loop.lumped("AV", "Q")
    _, Qin = loop.probe("aorta", "Q", 0.0)
    np.testing.assert_allclose(Qav, Qin, atol=1e-12)      # the valve's flow enters the aorta
    assert Qav.min() > -1e-7 and Qav.max() > 3e-4          # closed: no backflow; open: ejection
    # the aortic pressure follows the ventricle while the valve is open
    _, Plv = loop.lumped("LV", "p")
    _, Pao = loop.probe("aorta", "P", 0.0)
    open_ = Qav > 1e-5
    assert np.all(Plv[open_] > Pao[open_])
    assert 100 < Pao.max() / MMHG < 150 and 60 < Pao.min() / MMHG < 100


def test_coupled_loop_bit_for_bit_across_modes_and_workers():
    """The lumped pass runs on worker 0 between the node barriers (fused), or as its own
    serial loop (parallel mode): the numbers do not depend on it."""
    net = tube_loop()
    out = []
    for mode, workers in (("serial", None), ("fused", 2), ("parallel", None)):
        sol = net.build_solver(mode=mode, workers=workers)
        sol.run(0.5)
        f = sol._dev.nodes_np(sol._dev.node_f)
        out.append((f[L.NF_PC].copy(), sol.state("aorta")["p"], sol.steps))
    for other in out[1:]:
        assert other[2] == out[0][2]
        assert np.array_equal(other[0], out[0][0]) and np.array_equal(other[1], out[0][1])


@pytest.mark.slow
@pytest.mark.parametrize("name", ["adan56_closed_loop", "adan56_closed_loop_veins"])
def test_closed_loop_adan56_conserves_and_is_physiological(name):
    """20 beats of the bundled closed loops at dx = 1 cm: total blood volume (vessels plus
    compartments and capacitors) constant to 1e-9, the beat periodic to 0.5 mmHg, the
    aortic root pressure in the physiological band with no fitting (the parameters are
    the published ones: networks/tools/make_closed_loop.py)."""
    res = vn.simulate(name, cycles=20, until_periodic=True, tol_mmHg=0.5, dx=0.01)
    s = res.summary
    assert abs(s["blood_volume_drift"]) < 1e-9
    assert s["periodic"] and s["cycles"] < 20
    _, P = res.probe("aortic_arch_I", "P", 0.0)
    assert 100 < P.max() / MMHG < 150 and 60 < P.min() / MMHG < 95
    lv = s["heart"]["LV"]
    assert 3.5 < lv["CO_L_min"] < 6.5 and 0.4 < lv["EF"] < 0.7
    # the aortic valve's flow is the aortic root's (the coupled end)
    _, Qav = res.lumped("AV", "Q")
    _, Qroot = res.probe("aortic_arch_I", "Q", 0.0)
    np.testing.assert_allclose(Qav, Qroot, atol=1e-12)


def test_collapsing_vein_between_compartments_conserves_mass():
    """A vein whose transmural pressure goes negative (A < A0: the collapsing branch of the
    venous tube law, n = -3/2) between two compliances at 2 and 8 mmHg below its reference
    pressure of 10 mmHg: it runs, the pressures equalise, and mass is conserved."""
    d = {"version": 2, "name": "collapse",
         "vessels": [{"id": "vein", "from": "a", "to": "b", "length": 0.2, "radius": 0.006,
                      "thickness": 6e-4, "wall": {"law": "elastic", "E": 0.4e6}, "kind": "vein",
                      "p0": 10 * MMHG, "p_init": 5 * MMHG, "ncells": 40}],
         "inlets": [], "outlets": [],
         "lumped": {"units": "mmHg-mL", "period": 1.0, "closed": True,
                    "compartments": [{"id": "up", "type": "compliance", "C": 2.0, "p": 8.0},
                                     {"id": "down", "type": "compliance", "C": 2.0, "p": 2.0}],
                    "elements": [{"id": "in", "type": "link", "from": "up", "to": "a"},
                                 {"id": "out", "type": "link", "from": "b", "to": "down"},
                                 {"id": "back", "type": "resistor", "from": "down", "to": "up",
                                  "R": 5.0}]},
         "simulation": {"plausibility_warnings": False}}
    res = vn.simulate(vn.Network.from_dict(d), cycles=3)
    assert abs(res.summary["blood_volume_drift"]) < 1e-12
    _, A = res.probe("vein", "A", 0.5)
    A0 = np.pi * 0.006 ** 2
    assert np.all(A < A0)                           # collapsed all along (p < p0)
    _, pu = res.lumped("up", "p")
    _, pd = res.lumped("down", "p")
    assert abs(pu[-1] - pd[-1]) < 0.5 * MMHG        # equalising through the vein
    assert np.all(np.isfinite(A))


def test_bad_coupling_input_named():
    from vesselnet.network.errors import NetworkError
    net = tube_loop().to_dict()

    def bad(mutate, match):
        d = json.loads(json.dumps(net))
        mutate(d)
        with pytest.raises(NetworkError, match=match):
            vn.Network.from_dict(d).validate()
    av = next(k for k, e in enumerate(net["lumped"]["elements"]) if e["id"] == "AV")
    bad(lambda d: d["lumped"]["elements"][av].update(law="smooth"),
        r"\(AV\)\.law: a valve at a vessel end uses the 'diode' law")
    bad(lambda d: d["lumped"]["elements"].append({"id": "X", "type": "link", "from": "root",
                                                 "to": "RA"}),
        r"\(X\)\.from: the vessel end at node 'root' is already attached to element 'AV'")
    bad(lambda d: d["outlets"][0].update(to="nowhere"), r"\.to: unknown compartment 'nowhere'")
    bad(lambda d: d["lumped"]["elements"].append({"id": "Y", "type": "rl", "from": "VEN_SYS",
                                                 "to": "out", "R": 1, "L": 1}),
        r"\(Y\)\.to: node 'out' already has a outlet")
    bad(lambda d: d["lumped"]["elements"][av].update(B=1.0), r"\(AV\)\.B: only an rl element")
    bad(lambda d: d["lumped"]["elements"][av].update(type="rl", R=0.01, L=5e-4, B=-1.0),
        r"\(AV\)\.B: the Bernoulli loss must be >= 0, got -1\.0")
    bad(lambda d: d["lumped"]["elements"][av].update(type="rl", R=0.01, L=0.0),
        r"\(AV\)\.L: must be > 0, got 0\.0")


def test_ideal_aortic_valve_lets_nothing_back():
    d = tube_loop().to_dict()
    av = next(e for e in d["lumped"]["elements"] if e["id"] == "AV")
    av.update(law="ideal")
    av.pop("Rmax")
    res = vn.simulate(vn.Network.from_dict(d), cycles=4)
    _, Q = res.lumped("AV", "Q")
    assert Q.min() > -1e-15 and (abs(Q) < 1e-15).sum() > len(Q) // 3   # closed: Q* = 0 to round-off
    assert Q.max() > 3e-4
    assert abs(res.summary["blood_volume_drift"]) < 1e-12


def test_inertial_aortic_valve_at_the_aorta_decelerates_and_shuts():
    """The aortic valve as a one-way rl element at the aortic root (its flow is the vessel
    end's): the aorta receives exactly the valve's flow, blood is conserved, the flow never
    runs backwards and is exactly 0 over diastole; while it flows after the ventricle has
    fallen below the aorta, it decelerates (L dQ/dt = p_LV - p_ao - (R + B|Q|) Q < 0)."""
    d = tube_loop().to_dict()
    av = next(e for e in d["lumped"]["elements"] if e["id"] == "AV")
    _inertial(av)
    res = vn.simulate(vn.Network.from_dict(d), cycles=4)
    assert abs(res.summary["blood_volume_drift"]) < 1e-12
    t, Q = res.lumped("AV", "Q")
    _, Qin = res.probe("aorta", "Q", 0.0)
    np.testing.assert_allclose(Q, Qin, rtol=0, atol=1e-12 * abs(Q).max())
    # the recorded flow is the vessel end's star flow: the state to Newton round-off
    assert Q.min() > -1e-15 and (abs(Q) < 1e-15).sum() > len(Q) // 3 and Q.max() > 3e-4
    _, Plv = res.lumped("LV", "p")
    _, Pao = res.probe("aorta", "P", 0.0)
    adverse = (Q > 1e-6) & (Plv < Pao - 0.5 * MMHG)
    assert adverse.sum() > 3                       # inertia carries flow against the gradient
    dQ = np.gradient(Q, t)
    assert np.all(dQ[adverse] < 0.0)


def test_closed_loop_resumes_bit_for_bit(tmp_path):
    """A checkpoint holds the 0D states too: 2 beats, then resumed to 4, equals 4 at once."""
    net = tube_loop()
    full = vn.simulate(net, cycles=4)
    ck = tmp_path / "checkpoint.npz"
    vn.simulate(net, cycles=2, checkpoint=ck)
    res = vn.simulate(net, cycles=4, checkpoint=ck, resume=True)
    for name in ("LV:p", "AV:Q", "VEN_SYS:V", "RA:V"):
        assert np.array_equal(res.lumped(*name.split(":"))[1], full.lumped(*name.split(":"))[1])
    assert np.array_equal(res.probe("aorta", "P", 0.5)[1], full.probe("aorta", "P", 0.5)[1])
    assert res.summary["blood_volume_mL_per_beat"] == full.summary["blood_volume_mL_per_beat"]


@pytest.mark.parametrize("valve", ["diode", "inertial"])
def test_heart_members_in_lanes_equal_each_member_alone(valve):
    """8 members of a heart-driven network in one SIMD vector: the lumped pass runs on lane
    vectors (each member its own 0D states, parameters, time and time step), and every
    member's row equals its run alone, bit for bit; with the aortic valve a diode, and a
    one-way rl element (its flow the vessel end's)."""
    net = tube_loop()
    if valve == "inertial":
        d = net.to_dict()
        _inertial(next(e for e in d["lumped"]["elements"] if e["id"] == "AV"))
        net = vn.Network.from_dict(d)
    var = [{"name": f"v{k}", "contractility": 0.9 + 0.05 * k, "R": 1.0 + 0.02 * k} for k in range(8)]
    lane = vn.simulate_ensemble(net, var, cycles=2, lanes=8)
    assert lane.summary["lanes"] == [8]
    for k in (0, 5):
        alone = vn.simulate_ensemble(net, [var[k]], cycles=2, lanes=0).rows[0]
        for key, val in lane.rows[k].items():
            if key in ("member", "name", "batch") or not isinstance(val, float):
                continue
            assert val == alone[key] or (np.isnan(val) and np.isnan(alone[key])), key


def test_ensemble_varies_the_heart_per_member():
    """simulate_ensemble on a heart-driven network: each member its own 0D states and
    parameters (contractility = EA of the LV, an aortic stenosis = Rmin of AV, the heart
    period); the base member agrees with the network run alone (a flat batch shares one
    time step, so to the scheme's accuracy, not bit for bit) and the others move as
    physiology says: a stronger ventricle ejects more, a stenosis opens a pressure gradient
    across the valve and lowers the output, a slower heart lowers the output."""
    net = tube_loop()
    ens = vn.simulate_ensemble(net, [{"name": "base"}, {"contractility": 1.3},
                                     {"aortic_valve_R": 50.0}, {"period": 1.25}], cycles=8,
                               lanes=0)
    base, strong, sten, slow = ens.rows
    solo = vn.simulate(net, cycles=8).summary["heart"]["LV"]
    assert all(r["status"] == "ok" for r in ens.rows)
    assert abs(base["LV:SV_mL"] - solo["SV_mL"]) < 0.005 * solo["SV_mL"]
    assert strong["LV:SV_mL"] > base["LV:SV_mL"] + 1.0
    assert strong["aorta@0.5:P_sys_mmHg"] > base["aorta@0.5:P_sys_mmHg"] + 2.0
    gradient = lambda r: r["LV:P_max_mmHg"] - r["aorta@0.5:P_sys_mmHg"]
    assert gradient(sten) > gradient(base) + 20.0 and sten["LV:CO_L_min"] < base["LV:CO_L_min"]
    assert slow["LV:CO_L_min"] < base["LV:CO_L_min"]
    with pytest.raises(ValueError, match="contractility scales LV.EA of a lumped part"):
        vn.simulate_ensemble("boileau_b4_aortic_bifurcation", [{"contractility": 1.2}], cycles=1)


def test_closed_loop_built_from_python_equals_the_file_form():
    """Network.set_lumped / add_compartment / add_element build the same network as the
    JSON form (tube_loop), and it runs to the same numbers bit for bit."""
    ref = tube_loop()
    d = ref.to_dict()
    net = vn.Network(name="tube_loop")
    for v in d["vessels"]:
        net.add_vessel(v["id"], v["from"], v["to"], **{k: x for k, x in v.items()
                                                         if k not in ("id", "from", "to")})
    o = d["outlets"][0]
    net.add_outlet(o["node"], "rcr", R1=o["R1"], R2=o["R2"], C=o["C"], to=o["to"])
    lp = d["lumped"]
    net.set_lumped(units=lp["units"], period=lp["period"], closed=lp["closed"])
    for c in lp["compartments"]:
        net.add_compartment(c["id"], c["type"], **{k: x for k, x in c.items() if k not in ("id", "type")})
    for e in lp["elements"]:
        net.add_element(e["id"], e["type"], e["from"], e["to"],
                        **{k: x for k, x in e.items() if k not in ("id", "type", "from", "to")})
    net.data["initial"] = d["initial"]
    a = vn.simulate(net, cycles=2)
    b = vn.simulate(ref, cycles=2)
    assert np.array_equal(a.lumped("LV", "p")[1], b.lumped("LV", "p")[1])
    assert np.array_equal(a.probe("aorta", "P", 0.5)[1], b.probe("aorta", "P", 0.5)[1])


def test_results_folder_of_a_heart_run_shows_the_heart(tmp_path):
    """vesselnet run and view on a heart-driven network: heart.png (PV loops) is written and
    the results page carries it and the left ventricle's figures."""
    from vesselnet.app.cli import main
    net = tube_loop()
    path = tmp_path / "loop.json"
    net.save(path)
    out = tmp_path / "res"
    assert main(["run", str(path), "--cycles", "2", "--quiet", "--out", str(out)]) == 0
    assert (out / "heart.png").stat().st_size > 10_000
    summ = json.loads((out / "summary.json").read_text())
    assert summ["heart"]["LV"]["SV_mL"] > 40 and len(summ["blood_volume_mL_per_beat"]) == 2
    assert main(["view", str(out)]) == 0
    page = (out / "index.html").read_text()
    assert 'id="heart"' in page and "stroke volume [mL]" in page


def test_only_an_ideal_valve_at_a_vessel_end_keeps_an_ensemble_out_of_lanes():
    """An ideal valve between two compartments runs in lanes (each row its member's run
    alone, bit for bit); one at a vessel end (a switch between two star-state laws) runs
    flat."""
    var = [{"name": f"v{k}", "contractility": 0.9 + 0.05 * k} for k in range(8)]
    d = tube_loop().to_dict()
    mv = next(e for e in d["lumped"]["elements"] if e["id"] == "MV")     # LA -> LV
    mv.update(law="ideal")
    mv.pop("Rmax")
    net = vn.Network.from_dict(d)
    assert not net.ideal_valve_at_vessel_end()
    lane = vn.simulate_ensemble(net, var, cycles=1)
    assert lane.summary["lanes"] == [8]
    alone = vn.simulate_ensemble(net, [var[7]], cycles=1, lanes=0).rows[0]
    for key, val in lane.rows[7].items():
        if key in ("member", "name", "batch") or not isinstance(val, float):
            continue
        assert val == alone[key] or (np.isnan(val) and np.isnan(alone[key])), key
    d = tube_loop().to_dict()
    av = next(e for e in d["lumped"]["elements"] if e["id"] == "AV")     # LV -> aorta
    av.update(law="ideal")
    av.pop("Rmax")
    net = vn.Network.from_dict(d)
    assert net.ideal_valve_at_vessel_end()
    assert vn.simulate_ensemble(net, var[:8], cycles=1).summary["lanes"] == [0]
