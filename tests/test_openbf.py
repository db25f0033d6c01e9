"""openBF models in vesselnet (network/openbf.py): the conversion against openBF's own
formulas (src/vessel.jl, written again here), every openBF model of ../shared imported and
run, the bundled networks that were transcribed from the same files equal to their import,
and what has no counterpart refused with one line naming the key."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

import vesselnet as vn
from vesselnet.app.cli import main
from vesselnet.network.errors import NetworkError

ROOT = Path(__file__).resolve().parents[1]
INFLOW = "0.0 0.0\n0.1 1.0e-4\n0.2 2.0e-4\n0.3 0.5e-4\n0.5 0.0\n0.8 0.0\n"

MODEL = """\
project_name: tee
blood:
  rho: 1050.0
  mu: 3.5e-3
solver:
  Ccfl: 0.8
  cycles: 7
  convergence tolerance: 2.0
network:
  - label: parent
    sn: 1
    tn: 2
    L: 0.1
    E: 400.0e3
    R0: 0.01
    Pext: 1000.0
    gamma profile: 9
  - label: left
    sn: 2
    tn: 3
    L: 0.08
    M: 20
    E: 600.0e3
    Rp: 0.006
    Rd: 0.005
    h0: 0.7e-3
    R1: 2.0e8
    Cc: 1.0e-9
  - label: right
    sn: 2
    tn: 4
    L: 0.08
    E: 600.0e3
    R0: 0.006
    Rt: 0.3
"""


def _openbf_h0(R):
    """openBF's wall thickness law (src/vessel.jl: ah, bh, ch, dh)."""
    return R * (0.2802 * math.exp(-5.053e2 * R) + 0.1324 * math.exp(-0.1114e2 * R))


def _model(tmp_path, text=MODEL, inflow=INFLOW, name="tee"):
    (tmp_path / f"{name}_inlet.dat").write_text(inflow)
    f = tmp_path / f"{name}.yaml"
    f.write_text(text)
    return f


def test_the_conversion_follows_openbfs_formulas(tmp_path):
    net = vn.load_network(_model(tmp_path))
    assert net.name == "tee" and net.data["blood"] == {"rho": 1050.0, "mu": 3.5e-3}
    assert net.data["simulation"] == {"cfl": 0.8, "cycles": 7, "periodic_tol_mmHg": 2.0}
    vessels, _, _ = net.build_parts()
    built = {v.name: v.build() for v in vessels}
    rho = 1050.0
    for vid, E, h0, Pext, M, L in (("parent", 400e3, _openbf_h0(0.01), 1000.0, 5, 0.1),
                                    ("right", 600e3, _openbf_h0(0.006), 0.0, 5, 0.08),
                                    ("left", 600e3, 0.7e-3, 0.0, 20, 0.08)):
        b = built[vid]
        # openBF's mesh: M cells, at least 5 and one per mm
        assert b["ncells"] == max(M, 5, math.ceil(L * 1e3))
        # openBF's tube law P = Pext + beta (sqrt(A/A0) - 1), beta = sqrt(pi/A0) h0 E/(1 - 1/4)
        beta = np.sqrt(np.pi / b["A0"]) * h0 * E / 0.75
        np.testing.assert_allclose(b["K0"], beta, rtol=1e-12)
        np.testing.assert_allclose(b["p0"], Pext, rtol=0, atol=0)
        A = 1.3 * b["A0"]
        ours = b["p0"] + vn.model.tubelaw.psi(A, b["A0"], b["K0"], b["m"], b["n"])
        np.testing.assert_allclose(ours, Pext + beta * (np.sqrt(1.3) - 1.0), rtol=1e-12)
    assert net.vessel("parent")["gamma"] == 9.0 and net.vessel("right")["gamma"] == 2.0
    # the tapered vessel: openBF's radii at its ends
    assert built["left"]["A0"][0] > built["left"]["A0"][-1]
    outs = {o["node"]: o for o in net.data["outlets"]}
    # RC terminal: R1 = rho c / A0 of the vessel's end, c = sqrt(1.5 gamma sqrt(A0)) with
    # openBF's gamma = beta / (3 rho R0 sqrt(pi)); R2 = R - R1
    R0 = 0.005
    A0 = math.pi * R0 ** 2
    beta = math.sqrt(math.pi / A0) * 0.7e-3 * 600e3 / 0.75
    c = math.sqrt(1.5 * beta / (3 * rho * R0 * math.sqrt(math.pi)) * math.sqrt(A0))
    assert outs["n3"]["type"] == "rcr" and outs["n3"]["C"] == 1e-9
    assert outs["n3"]["R1"] == pytest.approx(rho * c / A0, rel=1e-12)
    assert outs["n3"]["R1"] + outs["n3"]["R2"] == pytest.approx(2.0e8, rel=1e-12)
    assert outs["n4"] == {"node": "n4", "type": "reflection", "Rt": 0.3}
    t, q, period = net.inlet_waveform()
    assert period == 0.8 and q.max() == 2.0e-4 and net.data["inlets"][0]["node"] == "n1"


def test_an_imported_model_runs_and_the_command_writes_a_self_contained_file(tmp_path,
                                                                            monkeypatch):
    f = _model(tmp_path)
    monkeypatch.chdir(tmp_path)
    assert main(["import", "openbf", str(f)]) == 0
    assert main(["import", "openbf", str(f)]) == 2                   # no silent overwrite
    assert main(["import", "openbf", str(f), "--force"]) == 0
    data = json.loads(Path("tee.json").read_text())
    assert all("file" not in i["waveform"] for i in data["inlets"])  # the samples are inside
    (tmp_path / "tee_inlet.dat").unlink()
    res = vn.simulate(vn.load_network("tee.json"), cycles=2, dx=0.02)
    st = res.stats("parent", 0.5)
    assert 0 < st["Q_mean_mLs"] and st["P_sys_mmHg"] > st["P_dia_mmHg"]


@pytest.mark.parametrize("edit, what", [
    (lambda t: t.replace("    gamma profile: 9", "    visco-elastic: true"), "visco-elastic"),
    (lambda t: t.replace("    gamma profile: 9", "    phi: 0.2"), ".phi: 0.2"),
    (lambda t: t.replace("    Rt: 0.3", "    R1: 1e8\n    R2: 1e9\n    Cc: 1e-9\n"
                         "    inlet_impedance_matching: true"), "inlet_impedance_matching"),
    (lambda t: t.replace("    gamma profile: 9", "    colour: red"), "(parent).colour: not an"),
    (lambda t: t.replace("project_name: tee", "project_name: tee\nwhatever: 1"), "whatever:"),
    (lambda t: t.replace("label: right", "label: ../right"), ".label: '../right'"),
    (lambda t: t.replace("    E: 400.0e3\n", ""), "E is missing"),
    (lambda t: t.replace("L: 0.1", "L: ten"), ".L: 'ten' is not a number"),
    (lambda t: t.replace("R1: 2.0e8", "R1: 1.0e3"), "below the characteristic impedance"),
    (lambda t: t.replace("    Rt: 0.3", "    R2: 1e9"), "needs R1 and Cc"),
    (lambda t: t.replace("network:", "network: [1, 2"), "invalid YAML"),
    (lambda t: t.replace("sn: 1\n", "sn: 5\n", 1), "no vessel starts at node 1"),
    (lambda t: t.replace("project_name: tee", "project_name: tee\ninlet_file: ../x.dat"),
     "leaves the folder"),
])
def test_what_has_no_counterpart_is_refused_with_one_line(tmp_path, edit, what):
    f = _model(tmp_path, edit(MODEL))
    (tmp_path.parent / "x.dat").write_text(INFLOW)
    with pytest.raises(NetworkError) as exc:
        vn.load_network(f)
    msg = str(exc.value)
    assert what in msg and "\n" not in msg and msg.startswith(str(f)), msg


# ------------------------------------------------------------------ the published models
def _models(shared):
    base = Path(shared) / "data_raw"
    files = sorted((base / "INSIGNEO_openBF" / "models").rglob("*.y*ml"))
    files += sorted((base / "alemelis_openBF-hub" / "models").rglob("*.csv"))
    return files


def test_every_openbf_model_of_the_shared_data_imports(shared_dir, tmp_path):
    files = _models(shared_dir)
    assert len(files) == 13
    for k, f in enumerate(files):
        out = tmp_path / f"{k}_{f.stem}.json"
        assert main(["import", "openbf", str(f), "-o", str(out)]) == 0, f
        net = vn.load_network(out)
        assert net.summary()["vessels"] >= 1 and net.data["outlets"]


@pytest.mark.slow
def test_every_openbf_model_of_the_shared_data_runs(shared_dir):
    for f in _models(shared_dir):
        res = vn.simulate(vn.load_network(f), cycles=1, dx=0.02)
        assert res.summary["cycles"] == 1 and not res.summary["warnings"], f


@pytest.mark.parametrize("yaml_file, bundled, skip", [
    ("boileau2015/adan56/adan56.yaml", "adan56", ()),
    ("alastruey2007/circle_of_willis.yaml", "circle_of_willis", ()),
    ("matthys2007/invitro_model.yaml", "matthys37", ()),
    # the bundled PWDB network took gamma = 9 where the file gives none (openBF's default: 2)
    ("Charlton2019/config.yml", "pwdb116", ("gamma",)),
])
def test_the_bundled_transcriptions_equal_their_import(shared_dir, yaml_file, bundled, skip):
    got = vn.load_network(Path(shared_dir) / "data_raw/INSIGNEO_openBF/models" / yaml_file)
    ref = vn.load_network(bundled)
    assert got.data["blood"] == ref.data["blood"]
    gv = {v["id"]: v for v in got.data["vessels"]}
    assert set(gv) == set(ref.vessel_ids)
    for r in ref.data["vessels"]:
        g = gv[r["id"]]
        for key in ("from", "to", "wall", "poisson"):
            assert g[key] == r[key], (r["id"], key)
        for key in ("length", "radius", "radius_distal", "thickness", "thickness_distal", "p0",
                    "gamma"):
            if key in skip or key not in r:
                continue
            assert g[key] == pytest.approx(r[key], rel=1e-5), (r["id"], key)
    go = {o["node"]: o for o in got.data["outlets"]}
    for r in ref.data["outlets"]:
        g = go[r["node"]]
        assert g["type"] == r["type"]
        for key in ("R1", "R2", "C", "R", "p_out"):
            if key in r:
                assert g[key] == pytest.approx(r[key], rel=1e-5, abs=1e-9), (r["node"], key)
    (gt, gq, gT), (rt, rq, rT) = got.inlet_waveform(), ref.inlet_waveform()
    assert gT == rT and np.allclose(gt, rt, rtol=0, atol=1e-12)
    assert np.allclose(gq, rq, rtol=1e-9, atol=0)


def test_mutated_openbf_models_load_or_fail_with_one_line(tmp_path):
    """Seeded mutations of the model above (values retyped, keys dropped, odd numbers):
    each loads or fails with one line; no other exception."""
    import random

    import yaml
    rng = random.Random(20261217)
    base = yaml.safe_load(MODEL)
    odd = [None, True, "x", [], {}, 0, -1.0, 1e308, float("nan"), "1e-3", 0.5, 7]
    ok = rejected = 0
    for k in range(200):
        d = json.loads(json.dumps(base))
        for _ in range(rng.choice([1, 1, 2])):
            net = d.get("network") if isinstance(d.get("network"), list) else []
            target = rng.choice([x for x in (d, d.get("blood"), d.get("solver"), *net)
                                 if isinstance(x, dict) and x])
            key = rng.choice(list(target))
            if rng.random() < 0.3:
                del target[key]
            else:
                target[key] = rng.choice(odd)
        f = _model(tmp_path, yaml.safe_dump(d), name=f"m{k}")
        try:
            vn.load_network(f)
            ok += 1
        except ValueError as exc:               # NetworkError, or the build's ValueError
            assert str(exc) and "\n" not in str(exc), str(exc)
            rejected += 1
    assert ok + rejected == 200 and rejected > 50


@pytest.mark.parametrize("bundled", ["adan56", "circle_of_willis", "boileau_b2_carotid",
                                     "boileau_b4_aortic_bifurcation", "pwdb116"])
def test_export_then_import_gives_the_same_model(bundled, tmp_path):
    """Ours -> openBF -> ours: the same lumen, stiffness and reference pressure in every
    cell (built at one mesh), outlets and inflow (openBF's own mesh rule aside)."""
    ref = vn.load_network(bundled)
    assert main(["export", bundled, "--openbf", "--out", str(tmp_path)]) == 0
    got = vn.load_network(tmp_path / f"{ref.name}.yaml")
    rb = {v.name: v.build() for v in ref.build_parts(dx=0.01)[0]}
    gb = {v.name: v.build() for v in got.build_parts(dx=0.01)[0]}
    assert rb.keys() == gb.keys()
    for vid, r in rb.items():
        g = gb[vid]
        # 1e-7: where a tapered vessel's wall follows openBF's h0 law, the bundled file
        # holds it to 8 digits and the openBF file names the law (recomputed in full)
        for key in ("A0", "K0", "Kinf", "p0"):
            np.testing.assert_allclose(g[key], r[key], rtol=1e-7, err_msg=f"{vid}.{key}")
        assert got.vessel(vid)["gamma"] == ref.vessel(vid)["gamma"]
    ro = sorted((o["type"], o.get("R1"), o.get("R2"), o.get("C"), o.get("Rt"))
                for o in ref.data["outlets"])
    go = sorted((o["type"], o.get("R1"), o.get("R2"), o.get("C"), o.get("Rt"))
                for o in got.data["outlets"])
    assert ro == go
    (gt, gq, gT), (rt, rq, rT) = got.inlet_waveform(), ref.inlet_waveform()
    assert gT == pytest.approx(rT, rel=1e-12)
    np.testing.assert_allclose(gq, rq, rtol=1e-10)


@pytest.mark.parametrize("bundled, what", [("regazzoni2020", "lumped (0D) part"),
                                           ("matthys37", "resistance outlet"),
                                           ("adan56_sls", "viscoelastic wall"),
                                           ("adan56_closed_loop_veins", "lumped (0D) part")])
def test_export_refuses_what_openbf_cannot_run(bundled, what, tmp_path, capsys):
    assert main(["export", bundled, "--openbf", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert what in err and err.count("\n") == 0, err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("bundled", ["boileau_b2_carotid", "boileau_b4_aortic_bifurcation"])
def test_export_then_import_gives_the_same_pressures(bundled, tmp_path):
    """Boileau's B2 and B4 through openBF's format and back run to the same pressures (to
    1e-6 of the pulse, same mesh): the import's formulas are the export's inverse."""
    ref = vn.load_network(bundled)
    assert main(["export", bundled, "--openbf", "--out", str(tmp_path)]) == 0
    got = vn.load_network(tmp_path / f"{ref.name}.yaml")
    # the export's Ccfl is openBF's default for openBF's scheme, which the import keeps
    assert got.run_cfl() == 0.9 and ref.run_cfl() == 1.0
    a = vn.simulate(ref, cycles=2, dx=0.004, cfl=0.9)
    b = vn.simulate(got, cycles=2, dx=0.004)
    for vid in ref.vessel_ids:
        pa, pb = a.probe(vid, "P", 0.5)[1], b.probe(vid, "P", 0.5)[1]
        assert np.max(np.abs(pa - pb)) < 1e-6 * np.ptp(pa), vid
