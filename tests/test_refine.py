"""The mesh chosen by accuracy (vesselnet/run/refine.py): its estimate against the error a
much finer run shows, the rule that stops it, and the command line."""
import numpy as np
import pytest

import vesselnet as vn
from vesselnet.run.refine import parse_accuracy, simulate_to_accuracy

NET = "boileau_b3_thoracic_aorta"      # one tapered aorta, 3 cycles run in a second


def _rms_over_pulse(P, ref):
    return np.array([np.sqrt(np.mean((a - b) ** 2)) / (b.max() - b.min()) for a, b in zip(P, ref)])


def test_the_estimate_is_the_difference_with_the_coarser_mesh_and_bounds_the_true_error():
    res = simulate_to_accuracy(NET, 0.003, cycles=3)
    acc = res.summary["mesh_by_accuracy"]
    # 7.5 cells per wavelength has no estimate, 15 estimates 0.36%; 30 is the first mesh
    # whose estimate meets 0.3%
    assert [m["cells_per_wavelength"] for m in acc["meshes"]] == [7.5, 15.0, 30.0]
    assert acc["reached"] and acc["cells_per_wavelength"] == 30.0
    assert acc["estimated_error"] <= 0.003
    assert res.summary["cells"] == acc["meshes"][-1]["cells"]
    # the estimate, recomputed from two plain runs (p = 1: the order observed over three
    # meshes is capped at 1, e = d / (2 - 1))
    assert acc["meshes"][-1]["order"] == 1.0
    coarse = vn.simulate(NET, cycles=3, cells_per_wavelength=15)
    fine = vn.simulate(NET, cycles=3, cells_per_wavelength=30)
    assert np.array_equal(fine.values("P"), res.values("P"))          # the result is that run
    d = np.median(_rms_over_pulse(coarse.values("P"), fine.values("P")))
    assert acc["estimated_error"] == pytest.approx(d, rel=1e-12)
    # against a run 8 times finer the error is below the estimate (the cautious side) but
    # of its size (an estimate, not a loose bound)
    ref = vn.simulate(NET, cycles=3, cells_per_wavelength=240)
    true = np.median(_rms_over_pulse(res.values("P"), ref.values("P")))
    assert acc["estimated_error"] / 3 < true <= acc["estimated_error"]


def test_an_unreachable_target_stops_at_the_finest_mesh_and_says_so():
    res = simulate_to_accuracy(NET, 1e-6, cycles=2, n_start=7.5, n_max=30)
    acc = res.summary["mesh_by_accuracy"]
    assert [m["cells_per_wavelength"] for m in acc["meshes"]] == [7.5, 15.0, 30.0]
    assert not acc["reached"] and acc["estimated_error"] > 1e-6
    # three meshes: the order is observed (between 0.5 and 1, the cautious side)
    assert 0.5 <= acc["meshes"][-1]["order"] <= 1.0


@pytest.mark.parametrize("text, value", [("0.5%", 0.005), ("0.005", 0.005), (" 2 % ", 0.02),
                                         ("2%", 0.02)])
def test_parse_accuracy(text, value):
    assert parse_accuracy(text) == pytest.approx(value)


@pytest.mark.parametrize("text", ["abc", "0%", "-1%", "60%", "nan"])
def test_bad_accuracy_is_refused(text):
    with pytest.raises(ValueError, match="accuracy must be"):
        parse_accuracy(text)


def test_cli_accuracy_runs_and_refuses_dx(tmp_path, capsys):
    from vesselnet.app.cli import main
    out = tmp_path / "r"
    assert main(["run", NET, "--accuracy", "0.3%", "--cycles", "2", "--quiet", "--out",
                 str(out)]) == 0
    text = capsys.readouterr().out
    assert "mesh by accuracy: 30 cells per wavelength" in text
    assert (out / "summary.json").exists()
    assert main(["run", NET, "--accuracy", "0.3%", "--dx", "0.01", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "--accuracy" in err and "--dx" in err and len(err.strip().splitlines()) == 1
    assert main(["run", NET, "--accuracy", "0.3%", "--cells-per-wavelength", "20", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "--cells-per-wavelength" in err and len(err.strip().splitlines()) == 1
    with pytest.raises(ValueError, match="cells_per_wavelength"):
        simulate_to_accuracy(NET, 0.01, cycles=1, cells_per_wavelength=20)
