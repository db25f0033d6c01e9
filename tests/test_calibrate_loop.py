"""calibrate --healthy (run/calibrate_loop.py): what each parameter changes in a network,
that the fit lowers its cost on a small closed loop, and (slow) that the bundled healthy
variants meet every band of the normal-adult table."""
import json

import pytest

import vesselnet as vn
from vesselnet.bundled import resolve_network
from vesselnet.run.calibrate_loop import (BANDS, HEART_RATE, P_ARTERIAL_START, PARAMETERS,
                                          calibrate_healthy, pulmonary_parts, variant)
from vesselnet.run.haemodynamics import haemodynamics
from vesselnet.units import MMHG


def _load(name):
    return json.loads(resolve_network(name).read_text())


def _unit():
    return {k: 1.0 for k in PARAMETERS} | {"P_fill": 7.0}


def test_pulmonary_parts_are_found_by_resistance():
    """The pulmonary arterial compartments are those nearer the valve than LA in resistance:
    Regazzoni's AR_PUL; in the closed-loop ADAN86 the sinus, arteries, arterioles and
    capillaries (upstream of the capillary-venous resistance), not its veins."""
    els, art = pulmonary_parts(_load("adan56_closed_loop"))
    assert art == ["AR_PUL"] and {e["id"] for e in els} == {"AR_PUL", "VEN_PUL"}
    els, art = pulmonary_parts(_load("adan86_closed_loop"))
    assert art == ["PUL_ARTERIES", "PUL_ARTERIOLES", "PUL_CAPILLARIES", "PUL_SINUS"]
    assert "pul_pvn" in {e["id"] for e in els} and "MV" not in {e["id"] for e in els}


def test_each_parameter_changes_what_it_names():
    d0 = _load("adan86_closed_loop")
    base = variant(d0, _unit())
    T = 60.0 / HEART_RATE
    assert base["lumped"]["period"] == T
    c0 = {c["id"]: c for c in d0["lumped"]["compartments"]}
    cb = {c["id"]: c for c in base["lumped"]["compartments"]}
    assert cb["LV"]["TC"] == pytest.approx(c0["LV"]["TC"] * T / d0["lumped"]["period"])
    # the start: arteries at 80 mmHg, everything else at P_fill, chambers at V0 + P/EB
    arts = [v for v in base["vessels"] if v["kind"] == "artery"]
    assert all(v["p_init"] == P_ARTERIAL_START for v in arts)
    assert base["initial"]["p"] == 7.0 * MMHG
    assert cb["LV"]["V"] == pytest.approx(cb["LV"]["V0"] + 7.0 * MMHG / cb["LV"]["EB"])
    for key, f, check in (
            ("R_sys", 2.0, lambda d: d["outlets"][0]["R1"] / base["outlets"][0]["R1"]),
            ("C_sys", 2.0, lambda d: d["outlets"][0]["C"] / base["outlets"][0]["C"]),
            ("lv_EA", 2.0, lambda d: _c(d, "LV")["EA"] / cb["LV"]["EA"]),
            ("lv_V0", 2.0, lambda d: _c(d, "LV")["V0"] / cb["LV"]["V0"]),
            ("rv_EA", 2.0, lambda d: _c(d, "RV")["EA"] / cb["RV"]["EA"]),
            ("la_EB", 2.0, lambda d: _c(d, "LA")["EB"] / cb["LA"]["EB"]),
            ("C_pul", 2.0, lambda d: _c(d, "PUL_ARTERIES")["C"] / cb["PUL_ARTERIES"]["C"]),
            ("R_pul", 2.0, lambda d: _e(d, "pul_pcp")["R"] / _e(base, "pul_pcp")["R"])):
        assert check(variant(d0, _unit() | {key: f})) == pytest.approx(f), key
    # a longer contraction shortens relaxation, never the diastasis
    long = {c["id"]: c for c in variant(d0, _unit() | {"systole": 1.8})["lumped"]["compartments"]}
    assert long["LV"]["TC"] == pytest.approx(1.8 * cb["LV"]["TC"])
    assert long["LV"]["TR"] < cb["LV"]["TR"]
    assert long["LV"]["TC"] + long["LV"]["TR"] <= 0.65 * T + 1e-12
    assert variant(d0, _unit() | {"C_pul": 2.0})["lumped"]["compartments"] != base
    assert _c(variant(d0, _unit() | {"C_pul": 2.0}), "PUL_VEINS")["C"] == cb["PUL_VEINS"]["C"]


def _c(d, cid):
    return next(c for c in d["lumped"]["compartments"] if c["id"] == cid)


def _e(d, eid):
    return next(e for e in d["lumped"]["elements"] if e["id"] == eid)


def test_the_fit_moves_a_small_loop_towards_a_healthy_adult():
    """Regazzoni's loop with a 1D aorta (tests/test_lumped_kernels.tube_loop; the aorta's
    midpoint is the brachial site),
    forty runs: the cost (squared distances from the band centres) falls by more than half, and the
    network written is the best run's."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).parent))
    from test_lumped_kernels import tube_loop
    loop = tube_loop().to_dict()
    loop["vessels"][0]["id"] = "brachial_aorta"      # its midpoint stands in for the arm
    loop["probes"] = []
    d, rep = calibrate_healthy(loop, max_runs=40, max_beats=12, tol_mmHg=1.0)
    costs = [r["cost"] for r in rep["runs"] if "cost" in r]
    assert min(costs) < 0.5 * costs[0]
    assert d["name"] == "tube_loop_healthy" and d["source"]["calibration"]["runs"] <= 40
    assert rep["met"] >= [r["met"] for r in rep["runs"] if "met" in r][0]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["adan56_closed_loop_healthy", "adan86_closed_loop_healthy"])
def test_healthy_variants_meet_every_band(name):
    """The bundled calibrated loops, run until periodic (0.5 mmHg) at their calibration
    mesh: every figure of the normal-adult table inside its band, blood volume constant to
    1e-9, every 1D vein (its ends and midpoint over the last beat) between 0 and 15 mmHg."""
    d = _load(name)
    dx = d["source"]["calibration"]["dx_m"]
    res = vn.simulate(vn.Network.from_dict(d), cycles=30, until_periodic=True, tol_mmHg=0.5, dx=dx)
    assert res.summary["periodic"] and abs(res.summary["blood_volume_drift"]) < 1e-9
    rep = haemodynamics(res)
    for k, (lo, hi) in BANDS.items():
        assert lo <= rep[k]["value"] <= hi, (k, rep[k]["value"])
    T = res.summary["period_s"]
    for v in d["vessels"]:
        if v.get("kind") == "vein":
            for s in (0.0, 0.5, 1.0):
                t, P = res.probe(v["id"], "P", s)
                P = P[t >= t[-1] - T + 1e-9] / MMHG
                assert 0.0 < P.min() and P.max() < 15.0, (v["id"], s)


def test_calibrate_healthy_from_the_command_line(tmp_path, monkeypatch, capsys):
    """`vesselnet calibrate NET --healthy --runs 2` writes the network (which loads and
    runs) and its report beside it, exits 1 while figures are out of their bands, and
    refuses the Windkessel calibration's targets with one line."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).parent))
    from test_lumped_kernels import tube_loop
    from vesselnet.app.cli import main
    loop = tube_loop().to_dict()
    loop["vessels"][0]["id"] = "brachial_aorta"
    loop["probes"] = []
    (tmp_path / "loop.json").write_text(json.dumps(loop))
    monkeypatch.chdir(tmp_path)
    assert main(["calibrate", "loop.json", "--healthy", "--runs", "2", "--quiet"]) == 1
    out = tmp_path / "tube_loop_healthy.json"
    rep = json.loads(out.with_suffix(".report.json").read_text())
    assert len(rep["runs"]) == 2 and set(rep["figures"]) >= set(BANDS)
    assert vn.Network.from_dict(json.loads(out.read_text())).validate() is not None
    capsys.readouterr()
    assert main(["calibrate", "loop.json", "--healthy", "--target", "aorta: 120/80"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--healthy fits its own targets" in err and err.count("\n") == 0
    assert main(["calibrate", "boileau_b2_carotid", "--healthy"]) == 2
    err = capsys.readouterr().err.strip()
    assert "needs a heart: no chamber LV, RV, LA, RA" in err and err.count("\n") == 0


def test_a_long_name_stays_a_valid_name():
    """The calibrated network of a 100-character name is named within the name rule."""
    from vesselnet.names import is_name, suffixed
    assert is_name(suffixed("a" * 100, "_healthy")) and suffixed("net", "_healthy") == "net_healthy"
    assert suffixed("a" * 94 + " b", "_tree") == "a" * 94 + "_tree"   # no space at the cut
