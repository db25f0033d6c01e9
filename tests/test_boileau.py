"""Boileau et al. 2015 benchmark: parameter conversions, B1 against linear theory, and
B2/B4 against the published 1-D finite-volume reference (skipped when ../shared is absent)."""
from pathlib import Path

import numpy as np
import pytest

import vesselnet as vn
from vesselnet import tubelaw
from vesselnet.app import bench

NET = Path(__file__).resolve().parents[1] / "networks"
# published values (Boileau 2015 tables): id -> (rho, r_d [m], h [m], E [Pa], p_d [Pa])
PUBLISHED = {
    "boileau_b1_pulse.json": {"vessel": (1050.0, 0.01, 1.5e-3, 4.0e5, 0.0)},
    "boileau_b2_carotid.json": {"common_carotid": (1060.0, 3e-3, 3e-4, 7e5, 10933.0)},
    "boileau_b3_thoracic_aorta.json": {"thoracic_aorta": (1060.0, 12e-3, 1.2e-3, 4e5, 9460.0)},
    "boileau_b4_aortic_bifurcation.json": {"aorta": (1060.0, 8.6e-3, 1.032e-3, 5e5, 9460.0),
                                           "iliac_1": (1060.0, 6e-3, 0.72e-3, 7e5, 9460.0),
                                           "iliac_2": (1060.0, 6e-3, 0.72e-3, 7e5, 9460.0)},
}


@pytest.mark.parametrize("fname", sorted(PUBLISHED))
def test_pressure_area_law_and_wave_speed_match_the_source(fname):
    solver = vn.load_network(NET / fname).build_solver()
    for v in solver.vessels:
        rho, rd, h, E, pd = PUBLISHED[fname][v["name"]]
        Ad = np.pi * rd ** 2
        beta = 4.0 / 3.0 * np.sqrt(np.pi) * E * h / Ad
        for ratio in (0.8, 1.0, 1.3):
            A = ratio * Ad
            p_src = pd + beta * (np.sqrt(A) - np.sqrt(Ad))
            p_ours = tubelaw.F(A, v["A0"][0], v["Kinf"][0], v["p0"][0], v["m"], v["n"])
            assert p_ours - pd == pytest.approx(p_src - pd, rel=1e-8)   # beta stored to 10 digits
        c_src = np.sqrt(beta * np.sqrt(Ad) / (2 * rho))          # c^2 = A/rho dp/dA at A_d
        c_ours = tubelaw.wave_speed(Ad, v["A0"][0], v["K0"][0], v["m"], v["n"], v["rho"])
        assert c_ours == pytest.approx(c_src, rel=1e-9)
        assert v["rho"] == rho


@pytest.mark.slow
def test_b1_wave_speed_and_peak_pressure_match_linear_theory():
    r = bench.run_b1(t_end=0.8, xs=(1.0, 2.0, 3.0))
    assert abs(r["c_err"]) < 0.01
    assert abs(r["p_err"]) < 0.02
    assert r["p_shape_loss"] < 0.01          # the inviscid pulse keeps its shape


needs_data = pytest.mark.skipif(bench.data_dir() is None, reason="../shared/data_raw not present")


@pytest.mark.parametrize("case", ["B2", pytest.param("B4", marks=pytest.mark.slow)])
def test_against_boileau_finite_volume_reference(case, tmp_path):
    """Against the reference cycles that ship with vesselnet (networks/reference/)."""
    res = bench.run_case(case, figures=tmp_path)
    for site, r in res.items():
        assert "skipped" not in r, r
        assert r["P_rms"] <= 0.005, (site, r)
        assert abs(r["P_sys"]) <= 0.005 and abs(r["P_dia"]) <= 0.005, (site, r)
        assert r["Q_rms"] <= 0.01, (site, r)
        assert r["cycles"] <= 30
    assert len(list(tmp_path.glob("*.png"))) == len(res)


@needs_data
@pytest.mark.parametrize("case", ["B2", "B4"])
def test_bundled_references_are_the_published_cycles(case):
    """networks/reference/*.csv hold the published files' last cycle in SI units."""
    root = bench.data_dir()
    for site, (_vessel, _s, name, raw) in bench.CASES[case]["sites"].items():
        t, P, Q = bench.bundled_reference(name)
        tr, Pr, Qr = bench.reference_cycle(root / raw, 1.1)
        assert len(t) == len(tr) == 1100
        np.testing.assert_allclose(t, tr, atol=1e-9)
        np.testing.assert_allclose(P, Pr, rtol=1e-7)
        np.testing.assert_allclose(Q, Qr, rtol=1e-7, atol=1e-7 * np.max(np.abs(Qr)))


OPENBF = {"adan56.json": "boileau2015/adan56/adan56.yaml",
          "circle_of_willis.json": "alastruey2007/circle_of_willis.yaml",
          "matthys37.json": "matthys2007/invitro_model.yaml",
          "pwdb116.json": "Charlton2019/config.yml"}


def _openbf_h0(R):
    return R * (0.2802 * np.exp(-505.3 * R) + 0.1324 * np.exp(-11.14 * R))


@needs_data
@pytest.mark.parametrize("fname", sorted(OPENBF))
def test_openbf_conversions_keep_stiffness_and_wave_speed(fname):
    yaml = pytest.importorskip("yaml")
    src = yaml.safe_load(open(bench.data_dir() / "data_raw/INSIGNEO_openBF/models" / OPENBF[fname]))
    rho = float(src["blood"]["rho"])
    by_label = {str(v["label"]).strip(): v for v in src["network"]}
    solver = vn.load_network(NET / fname).build_solver(dx=0.01)
    assert len(solver.vessels) == len(by_label)
    for v in solver.vessels:
        s = by_label[v["name"]]
        R0 = float(s.get("Rp", s.get("R0")))
        h0 = float(s["h0"]) if "h0" in s else _openbf_h0(R0)
        # openBF: P = Pext + beta (sqrt(A/A0) - 1), beta = sqrt(pi/A0) h0 E / (1 - 1/4) at A0
        beta = h0 * float(s["E"]) / (R0 * 0.75)
        A0 = np.pi * R0 ** 2
        # our first cell average is slightly inside the taper: compare the extrapolated value
        assert v["p0"][0] == pytest.approx(float(s.get("Pext", 0.0)))
        A = 1.2 * v["A0"][0]
        p_ours = tubelaw.F(A, v["A0"][0], v["Kinf"][0], v["p0"][0], 0.5, 0.0) - v["p0"][0]
        K_here = beta if "Rd" not in s or s["Rd"] == s.get("Rp") else None
        if K_here is not None:
            assert p_ours == pytest.approx(beta * (np.sqrt(1.2) - 1), rel=1e-6)
            assert v["A0"][0] == pytest.approx(A0, rel=1e-9)
        c_ours = tubelaw.wave_speed(v["A0"][0], v["A0"][0], v["K0"][0], 0.5, 0.0, v["rho"])
        K_src = (float(s["h0"]) if "h0" in s else _openbf_h0(np.sqrt(v["A0"][0] / np.pi))) \
            * float(s["E"]) / (np.sqrt(v["A0"][0] / np.pi) * 0.75)
        # tapered vessels: thickness interpolated linearly between the law's end values
        assert c_ours == pytest.approx(np.sqrt(K_src / (2 * rho)), rel=2e-3)
        assert v["rho"] == rho
