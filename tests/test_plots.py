"""Figures: the network picture's layout and numbers, and the files the CLI writes."""
import json
from pathlib import Path

import numpy as np
import pytest

import vesselnet as vn
from vesselnet.app.cli import main
from vesselnet.app.netplot import layout, network_picture, vessel_values

ROOT = Path(__file__).resolve().parents[1]
PNG = b"\x89PNG\r\n\x1a\n"


DX = 0.01


@pytest.fixture(scope="module")
def b4():
    # a coarse mesh (1 cm): what these tests assert holds on any mesh
    return vn.simulate("boileau_b4_aortic_bifurcation", until_periodic=True, cycles=30,
                       tol_mmHg=0.01, dx=DX)


def test_tree_layout_puts_each_vessel_its_length_from_its_start_head_up_legs_down():
    net = json.loads((ROOT / "networks" / "adan56.json").read_text())
    pos = layout(net)
    for v in net["vessels"]:
        assert abs(pos[v["from"]][1] - pos[v["to"]][1]) == pytest.approx(float(v["length"]), abs=1e-12)
    end = {v["id"]: pos[v["to"]] for v in net["vessels"]}
    assert end["internal_carotid_R"][1] > 0 and end["radial_L"][1] > 0          # head, arms up
    assert end["femoral_R_I"][1] < 0 and end["thoracic_aorta_V"][1] < 0         # trunk, legs down
    assert end["radial_R"][0] < end["radial_L"][0]         # the body's right on the left
    assert end["femoral_R_I"][0] < end["femoral_L_I"][0]
    xs = [p[0] for p in pos.values()]
    assert len(set(np.round(xs, 12))) > 20            # the branches are spread out


def test_picture_values_are_the_midpoint_statistics_and_conserve_flow(b4, tmp_path):
    pp = network_picture(b4, tmp_path / "pp.png", "pulse_pressure")
    for vid, value in pp.items():
        _, P = b4.probe(vid, "P", 0.5)
        assert value == pytest.approx((P.max() - P.min()) / vn.units.MMHG, rel=1e-12)
    q = vessel_values(b4, "mean_flow")
    # periodic state: the mean flow into the bifurcation leaves through the two iliacs
    assert q["aorta"] == pytest.approx(q["iliac_1"] + q["iliac_2"], rel=1e-3)
    assert (tmp_path / "pp.png").read_bytes()[:8] == PNG
    with pytest.raises(ValueError, match="unknown quantity"):
        vessel_values(b4, "PWV_at_the_moon")


def test_run_writes_the_network_picture_and_plot_draws_other_quantities(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["run", "boileau_b4_aortic_bifurcation", "--cycles", "2", "--dx", "0.01", "--quiet",
                 "--out", str(out)]) == 0
    for name in ("network.png", "waveforms.png"):
        data = (out / name).read_bytes()
        assert data[:8] == PNG and len(data) > 10_000
    assert main(["plot", str(out), "--network", "--color", "mean_flow"]) == 0
    assert (out / "network_mean_flow.png").read_bytes()[:8] == PNG


def test_sweep_folder_figures(tmp_path):
    var = tmp_path / "v.csv"
    var.write_text("name,stiffness,R\na,1,1\nb,1.2,1\nc,1,1.2\nd,0.8,0.9\n")
    out = tmp_path / "sweep"
    # in this process (the Dask engine writes the same folder: tests/test_cohort.py)
    assert main(["sweep", "boileau_b4_aortic_bifurcation", str(var), "--out", str(out),
                 "--cycles", "2", "--dx", "0.02", "--workers", "0", "--quiet"]) == 0
    from vesselnet.app.ensplot import read_sweep
    sw = read_sweep(out)
    assert sw["params"] == ["stiffness", "R"] and len(sw["rows"]) == 4
    assert "P_sys_mmHg" in sw["outputs"] and sw["probes"]
    assert main(["plot", str(out)]) == 0
    for name in ("sweep_outputs.png", "sweep_scatter.png"):
        assert (out / name).read_bytes()[:8] == PNG


def test_local_pwv_agrees_with_the_ensemble_summary(b4):
    pwv = vessel_values(b4, "pwv")
    ens = vn.simulate_ensemble("boileau_b4_aortic_bifurcation", [{"name": "base"}], cycles=12,
                               dx=DX)
    row = ens.rows[0]
    assert pwv["aorta"] == pytest.approx(row["aorta_mid:PWV_m_s"], rel=0.01)
    assert pwv["iliac_1"] == pytest.approx(row["iliac_mid:PWV_m_s"], rel=0.01)
    assert all(3.0 < c < 15.0 for c in pwv.values())


@pytest.mark.slow     # every short `vesselnet run` of the fast tier goes through the helper too
def test_figure_helper_draws_the_same_files_as_the_run_itself_and_falls_back(b4, tmp_path,
                                                                              monkeypatch):
    from vesselnet.app.figure_worker import FigureHelper, run_figures
    here, helped = tmp_path / "here", tmp_path / "helped"
    b4.save(here)
    b4.save(helped)
    drawn = run_figures(b4, here)
    assert [p.name for p in drawn] == ["waveforms.png", "network.png"]
    assert FigureHelper().draw(b4, helped) == "helper"
    for p in drawn:                 # the same figure from the saved files, byte for byte
        assert (helped / p.name).read_bytes() == p.read_bytes()
    # a helper that cannot draw (its folder has no results): the figures are drawn here
    empty = tmp_path / "empty"
    empty.mkdir()
    helper = FigureHelper()
    assert helper.draw(b4, empty) == "here"
    assert (empty / "waveforms.png").read_bytes() == (here / "waveforms.png").read_bytes()
    idle = FigureHelper()           # a helper never asked to draw (a failed run) stops
    proc = idle.proc
    idle.close()
    assert proc.returncode is not None and idle.proc is None
    monkeypatch.setenv("VESSELNET_FIGURE_HELPER", "0")
    off = FigureHelper()
    assert off.proc is None and off.draw(b4, tmp_path / "here") == "here"


def test_only_short_runs_get_a_figure_helper():
    from vesselnet.app.figure_worker import HELPER_MAX_CELL_CYCLES, worth_a_helper
    b2 = vn.load_network("boileau_b2_carotid")               # 63 cells at its own mesh
    cells = b2.summary()["cells"]
    assert worth_a_helper(b2, 5) and cells * 5 <= HELPER_MAX_CELL_CYCLES
    n = HELPER_MAX_CELL_CYCLES // cells
    assert worth_a_helper(b2, n) and not worth_a_helper(b2, n + 1)
    adan = vn.load_network("adan56")                         # openBF's mesh, 8,859 cells
    assert not worth_a_helper(adan, 2)
    assert worth_a_helper(adan, 5, dx=0.02)                  # about 470 cells
