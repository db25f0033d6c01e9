"""Cohort designs and sensitivity (SALib): a Sobol design of B4 swept and analysed finds
what linear theory says: the mean pressure is flow times resistance (stiffness plays no
part), the local pulse wave velocity is the wall's (sqrt of stiffness, no part for R)."""
import json

import pytest

from vesselnet.app.cli import main

pytest.importorskip("SALib", reason='designs need the optional extra: pip install "vesselnet[cohort]"')


@pytest.mark.slow
def test_sobol_design_sweep_analyze_on_b4(tmp_path, capsys):
    params = tmp_path / "params.json"
    params.write_text(json.dumps({"parameters": {"stiffness": [0.8, 1.2], "R": [0.8, 1.2]}}))
    variants = tmp_path / "design.csv"
    assert main(["design", "sobol", str(params), "-n", "128", "-o", str(variants)]) == 0
    assert len(variants.read_text().splitlines()) == 1 + 128 * (2 + 2)
    out = tmp_path / "sweep"
    assert main(["sweep", "boileau_b4_aortic_bifurcation", str(variants), "--out", str(out),
                 "--cycles", "4", "--dx", "0.04", "--quiet"]) == 0
    assert main(["analyze", str(out), "--design", str(tmp_path / "design.design.json")]) == 0
    from vesselnet.run.design import analyze
    res = analyze(out, tmp_path / "design.design.json")
    mean, pwv, sys_ = res["aorta_mid:P_mean_mmHg"], res["aorta_mid:PWV_m_s"], res["aorta_mid:P_sys_mmHg"]
    # additive outputs: the first-order indices sum to about 1
    for idx in (mean, pwv):
        assert sum(v["S1"] for v in idx.values()) == pytest.approx(1.0, abs=0.05)
    assert mean["R"]["S1"] > 0.95 and abs(mean["stiffness"]["S1"]) < 0.05
    assert pwv["stiffness"]["S1"] > 0.95 and abs(pwv["R"]["S1"]) < 0.05
    # the systolic pressure carries the pulse, whose size depends on the wall
    assert sys_["stiffness"]["ST"] > 10 * mean["stiffness"]["ST"]
    assert (out / "sensitivity.csv").exists() and (out / "sensitivity.png").exists()


@pytest.mark.parametrize("spec,msg", [
    ({"parameters": {"stifness": [0.8, 1.2]}}, "not a scaling"),
    ({"parameters": {"R": [1.2, 0.8]}}, "0 < low < high"),
    ({"params": {}}, '"parameters"'),
])
def test_bad_parameter_files_are_named(tmp_path, capsys, spec, msg):
    p = tmp_path / "p.json"
    p.write_text(json.dumps(spec))
    assert main(["design", "lhs", str(p), "-n", "4", "-o", str(tmp_path / "v.csv")]) == 2
    err = capsys.readouterr().err
    assert "p.json" in err and msg in err
