"""Ensembles: identical members equal a single run, scalings act as physics says, the
sweep command and its input errors."""
import re

import numpy as np
import pytest

import vesselnet as vn
from vesselnet.app.cli import main
from vesselnet.run.variants import scaled
from pathlib import Path

NET = Path(__file__).resolve().parents[1] / "networks" / "boileau_b2_carotid.json"


def test_identical_members_equal_a_single_run():
    net = vn.load_network(NET)
    ens = vn.simulate_ensemble(net, [{}, {}], cycles=3, dx=0.02, sample_rate=500)
    single = vn.simulate_ensemble(net, [{}], cycles=3, dx=0.02, sample_rate=500)
    a, b = ens.rows
    c = single.rows[0]
    for key in a:
        if key.endswith("mmHg") or key.endswith("m_s"):
            # NaN where a figure is not resolved (a foot-to-foot PWV over a short path)
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
            assert a[key] == pytest.approx(c[key], rel=1e-12, nan_ok=True), key


def test_scalings_change_pressure_and_wave_speed_as_expected():
    net = vn.load_network(NET)
    ens = vn.simulate_ensemble(net, [{"name": "base"}, {"name": "stiff", "stiffness": 1.44},
                                     {"name": "resistive", "R": 1.2}], cycles=6, dx=0.02,
                               sample_rate=1000)
    base, stiff, res = ens.rows
    # PWV ~ sqrt(stiffness): factor 1.2 (foot-to-foot over 6 cm: a few % tolerance)
    assert stiff["midpoint:PWV_m_s"] / base["midpoint:PWV_m_s"] == pytest.approx(1.2, rel=0.06)
    # mean pressure ~ Q (R1 + R2): 20% more resistance -> ~20% higher mean pressure
    assert res["midpoint:P_mean_mmHg"] / base["midpoint:P_mean_mmHg"] == pytest.approx(1.2, rel=0.03)
    assert 5.0 < base["midpoint:PWV_m_s"] < 12.0


def test_scaled_network_keeps_stroke_volume_when_period_changes():
    net = vn.load_network(NET)
    longer = scaled(net, {"period": 1.25})
    t0, q0, _ = net.inlet_waveform("in")
    t1, q1, _ = longer.inlet_waveform("in")
    assert longer.period == pytest.approx(1.25 * net.period)
    sv0 = np.trapezoid(np.append(q0, q0[0]), np.append(t0, net.period))
    sv1 = np.trapezoid(np.append(q1, q1[0]), np.append(t1, longer.period))
    assert sv1 == pytest.approx(sv0, rel=1e-12)


def test_sweep_command_and_bad_variants(tmp_path, capsys):
    var = tmp_path / "v.csv"
    var.write_text("name,stiffness,C\na,1,1\nb,1.1,0.9\n")
    # in this process: the Dask engine has its own tests (tests/test_cohort.py)
    rc = main(["sweep", str(NET), str(var), "--out", str(tmp_path / "out"), "--cycles", "2",
               "--dx", "0.03", "--workers", "0", "--quiet"])
    assert rc == 0
    lines = (tmp_path / "out" / "summary.csv").read_text().splitlines()
    assert len(lines) == 3 and "midpoint:P_sys_mmHg" in lines[0]
    var.write_text("name,stifness\na,1\n")
    rc = main(["sweep", str(NET), str(var), "--out", str(tmp_path / "o2")])
    err = capsys.readouterr().err
    assert rc == 2 and "unknown column(s) ['stifness']" in err
    var.write_text("stiffness\n-1\n")
    rc = main(["sweep", str(NET), str(var), "--out", str(tmp_path / "o2")])
    assert rc == 2 and "line 2, column stiffness: must be > 0" in capsys.readouterr().err


@pytest.mark.parametrize("workers", [1, 2])
def test_fast_sampled_path_equals_reference_path(workers):
    """In-kernel sampling with the scheme's own time step (fused: many steps per launch, on
    one or two threads) gives bitwise the state of the plain parallel step-by-step path over
    the same steps."""
    import taichi as ti
    from vesselnet import backend
    net = vn.load_network(Path(__file__).resolve().parents[1] / "networks" /
                          "boileau_b4_aortic_bifurcation_sls.json")
    fast = net.build_solver(dx=0.01, mode="fused", workers=min(workers, backend.cpu_threads()))
    ref = net.build_solver(dx=0.01, mode="parallel")
    pts = fast.sample_points([(0, 0.5), (1, 1.0)])
    times = np.arange(1, 201) * 1e-3
    out = ti.ndarray(ti.f64, shape=(len(times), 3, 2))
    fast.run_sampled(times, pts, out)
    ref.run(times[-1], land=True)
    assert fast.steps == ref.steps > 50
    for k in range(3):
        for key in ("A", "q", "p"):
            assert np.array_equal(fast.state(k)[key], ref.state(k)[key])
    assert np.array_equal(fast.windkessel_pressures(), ref.windkessel_pressures())


def test_members_are_grouped_by_their_own_time_step():
    net = vn.load_network(NET)
    ens = vn.simulate_ensemble(net, [{"name": "a"}, {"name": "stiff", "stiffness": 4.0},
                                     {"name": "b", "R": 1.1}], cycles=2, dx=0.02,
                               sample_rate=500)
    assert ens.summary["batches"] == 2
    a, stiff, b = ens.rows
    assert a["batch"] == b["batch"] != stiff["batch"]
    assert [r["name"] for r in ens.rows] == ["a", "stiff", "b"]
    # a member batched with a similar one gives what it gives alone, up to the slightly
    # smaller common time step (third order: differences ~1e-5)
    one = vn.simulate_ensemble(net, [{"name": "a"}], cycles=2, dx=0.02, sample_rate=500)
    assert a["midpoint:P_sys_mmHg"] == pytest.approx(one.rows[0]["midpoint:P_sys_mmHg"], rel=1e-4)
    # the soft members' batch runs at their own (larger) time step
    assert max(ens.summary["dt_s"]) > 1.5 * min(ens.summary["dt_s"])


def test_a_member_that_blows_up_is_reported_and_the_others_still_run(tmp_path):
    """A member whose state turns non-physical (an inflow 200x too large) fails alone: its
    row says so with the solver's message, the others are what they are without it."""
    net = vn.load_network(NET)
    variants = [{"name": "a"}, {"name": "bad", "stroke_volume": 200.0}, {"name": "b", "R": 1.1}]
    ens = vn.simulate_ensemble(net, variants, cycles=2, dx=0.02, sample_rate=500)
    a, bad, b = ens.rows
    assert ens.summary["failed"] == 1
    assert bad["status"] == "failed" and re.search(
        r"(non-physical state in vessel|node) 'm1:", bad["error"])
    assert a["status"] == b["status"] == "ok"
    alone = vn.simulate_ensemble(net, [variants[0], variants[2]], cycles=2, dx=0.02,
                                 sample_rate=500, dt_spread=None)
    for key in ("midpoint:P_sys_mmHg", "midpoint:P_dia_mmHg"):
        assert a[key] == alone.rows[0][key] and b[key] == alone.rows[1][key]
    out = ens.save(tmp_path / "sweep")
    import csv
    with open(out / "summary.csv", newline="") as fh:
        row = list(csv.DictReader(fh))[1]
    assert row["status"] == "failed" and row["midpoint:P_sys_mmHg"] == "nan"
    assert row["error"] == bad["error"]


def test_sweep_cfl_option_scales_the_steps_and_is_checked(tmp_path, capsys):
    """vesselnet sweep --cfl C (in this process): 0.6 takes 1 / 0.6 times the steps of the
    default (1: no 0D part) and the summary records it; a value out of (0, 1] is refused in one line
    before anything runs."""
    import json
    var = tmp_path / "v.csv"
    var.write_text("name,stiffness\na,1\nb,1.2\n")

    def sweep(out, *extra):
        rc = main(["sweep", str(NET), str(var), "--out", str(tmp_path / out), "--cycles", "1",
                   "--dx", "0.02", "--workers", "0", "--quiet", *extra])
        return rc, (json.loads((tmp_path / out / "run.json").read_text()) if rc == 0 else None)

    (rc0, base), (rc1, slow) = sweep("a"), sweep("b", "--cfl", "0.6")
    assert rc0 == rc1 == 0 and base["cfl"] == 1.0 and slow["cfl"] == 0.6
    assert abs(slow["steps"] / base["steps"] - 1 / 0.6) < 0.03
    capsys.readouterr()
    rc, _ = sweep("c", "--cfl", "1.5")
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "--cfl must be in (0, 1], got 1.5" in err[0]
    assert not (tmp_path / "c").exists()
    with pytest.raises(ValueError, match="cfl must be in"):
        vn.simulate_ensemble(vn.load_network(NET), [{}], cycles=1, cfl=0.0)
