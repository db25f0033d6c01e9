"""Windkessel calibration (run/calibrate.py, vesselnet calibrate)."""
import json

import numpy as np
import pytest

import vesselnet as vn
from vesselnet.run.calibrate import calibrate, parse_target
from vesselnet.run.variants import scaled

B2 = "boileau_b2_carotid"


@pytest.mark.slow
def test_resistances_scaled_by_1_3_are_brought_back():
    """The carotid of Boileau's B2 with every terminal resistance x 1.3: calibrating R and C
    to the original systolic/diastolic pressure at the midpoint gives back the original
    mean and pulse pressure within 1 mmHg, and R x 1/1.3."""
    net = vn.load_network(B2)
    vid = net.vessel_ids[0]
    st = vn.simulate(net, cycles=8).stats(vid, 0.5)
    targets = {vid: {"sys": st["P_sys_mmHg"], "dia": st["P_dia_mmHg"]}}
    cal, rep = calibrate(scaled(net, {"R": 1.3}), targets, cycles=8)
    got = vn.simulate(cal, cycles=8).stats(vid, 0.5)
    pulse = lambda s: s["P_sys_mmHg"] - s["P_dia_mmHg"]
    assert abs(got["P_mean_mmHg"] - st["P_mean_mmHg"]) < 1.0
    assert abs(pulse(got) - pulse(st)) < 1.0
    assert rep["factors"]["R"] == pytest.approx(1 / 1.3, rel=0.02)
    assert rep["rounds_needed"] <= 5
    assert "calibration" in cal.data["source"]


@pytest.mark.slow
def test_cardiac_output_target_sets_the_stroke_volume():
    net = vn.load_network(B2)
    t, q, T = net.inlet_waveform()
    co0 = np.trapezoid(np.append(q, q[0]), np.append(t, T)) / T * 6e4
    vid = net.vessel_ids[0]
    cal, rep = calibrate(net, {vid: {"mean": 90.0}}, co_L_min=1.2 * co0, cycles=6)
    assert rep["stroke_volume"] == pytest.approx(1.2)
    t2, q2, _ = cal.inlet_waveform()
    assert np.allclose(q2, 1.2 * q)
    assert set(rep["factors"]) == {"R"}                # a mean target moves R only


def test_bad_targets_are_named():
    with pytest.raises(ValueError, match="write 'PROBE: SYS/DIA'"):
        parse_target("brachial 120/80")
    with pytest.raises(ValueError, match="systolic 80.0 must exceed diastolic 120.0"):
        parse_target("brachial: 80/120")
    assert parse_target("R radial: 120/80") == ("R radial", {"sys": 120.0, "dia": 80.0})
    assert parse_target("aorta: mean 95") == ("aorta", {"mean": 95.0})
    with pytest.raises(ValueError, match="no probe or vessel of that name"):
        calibrate(vn.load_network(B2), {"nowhere": {"mean": 90.0}}, cycles=2)
    with pytest.raises(ValueError, match="needs a prescribed inflow"):
        calibrate(vn.load_network("adan56_closed_loop"), {"aortic_arch_I": {"mean": 90.0}},
                  co_L_min=5.0, cycles=1)


@pytest.mark.slow
def test_calibrate_command(tmp_path, capsys):
    from vesselnet.app.cli import main
    out = tmp_path / "cal.json"
    rc = main(["calibrate", B2, "--target", "common_carotid: 115/75", "--cycles", "6", "-o",
               str(out), "--quiet"])
    assert rc == 0
    rep = json.loads(out.with_suffix(".report.json").read_text())
    assert max(abs(e) for e in rep["rounds"][-1]["errors_mmHg"]) < 0.5
    assert vn.load_network(out).data["source"]["calibration"].startswith("vesselnet calibrate")


def test_calibrating_a_heart_driven_network():
    """With a heart the output follows the load, so R and C move the pressures together
    with the flow; the damped steps still meet the targets (a 1D aorta in Regazzoni's
    loop, tests/test_lumped_kernels.tube_loop)."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).parent))
    from test_lumped_kernels import tube_loop
    cal, rep = calibrate(tube_loop(), {"aorta": {"sys": 125.0, "dia": 80.0}}, cycles=8,
                         max_rounds=8)
    assert max(abs(e) for e in rep["rounds"][-1]["errors_mmHg"]) < 0.5
    got = vn.simulate(cal, cycles=8).stats("aorta", 0.5)
    assert abs(got["P_sys_mmHg"] - 125.0) < 1.0 and abs(got["P_dia_mmHg"] - 80.0) < 1.0
