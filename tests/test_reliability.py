"""Reliability: a killed run resumes bit for bit from its checkpoint, Ctrl-C stops cleanly,
sizes are checked before anything is allocated, non-numbers and unit slips are named,
pressures out of physiology are reported, and the workers adapt to a busy machine."""
import json
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import vesselnet as vn
from vesselnet.network.errors import NetworkWarning
from vesselnet.run.checkpoint import read_checkpoint
from vesselnet.solver.modes import WorkerControl

ROOT = Path(__file__).resolve().parents[1]
B2 = json.loads((ROOT / "networks" / "boileau_b2_carotid.json").read_text())


def _cli(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "vesselnet", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def _arrays(d):
    with np.load(Path(d) / "results.npz") as z:
        return {k: z[k] for k in ("t", "P", "Q", "A")}


@pytest.mark.slow
def test_kill_and_resume_is_bit_identical(tmp_path):
    run = ["run", "adan56", "--dx", "0.02", "--cycles", "8", "--quiet"]
    whole = _cli(*run, "--out", str(tmp_path / "whole"))
    killed = _cli(*run, "--out", str(tmp_path / "killed"), "--checkpoint-every", "1")
    ck = tmp_path / "killed" / "checkpoint.npz"
    deadline = time.time() + 300
    while time.time() < deadline:
        if ck.exists():
            try:
                if read_checkpoint(ck)["meta"]["cycles_done"] >= 2:
                    break
            except ValueError:
                pass                   # never half-written (atomic), but be safe
        assert killed.poll() is None, killed.communicate()
        time.sleep(0.05)
    killed.send_signal(signal.SIGKILL)
    killed.wait()
    done = read_checkpoint(ck)["meta"]["cycles_done"]
    assert 2 <= done < 8 and not (tmp_path / "killed" / "results.npz").exists()
    resumed = _cli("run", "--resume", str(tmp_path / "killed"), "--quiet")
    out, err = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, err
    assert whole.wait(timeout=300) == 0, whole.communicate()
    a, b = _arrays(tmp_path / "whole"), _arrays(tmp_path / "killed")
    for k in a:
        assert np.array_equal(a[k], b[k]), k
    s = json.loads((tmp_path / "killed" / "summary.json").read_text())
    assert s["cycles"] == 8
    assert s["change_mmHg"] == json.loads((tmp_path / "whole" / "summary.json").read_text())["change_mmHg"]


def test_resume_in_python_continues_to_more_cycles(tmp_path):
    net = vn.load_network("boileau_b4_aortic_bifurcation")
    ck = tmp_path / "ck.npz"
    vn.simulate(net, cycles=3, checkpoint=ck, dx=0.01)
    more = vn.simulate(net, cycles=5, checkpoint=ck, resume=True, dx=0.01)
    whole = vn.simulate(net, cycles=5, dx=0.01)
    assert more.summary["cycles"] == 5
    assert np.array_equal(more.probe("aorta", "P", 0.5)[1], whole.probe("aorta", "P", 0.5)[1])
    assert more.summary["steps"] == whole.summary["steps"]
    with pytest.raises(ValueError, match="sample_rate"):
        vn.simulate(net, cycles=6, checkpoint=ck, resume=True, sample_rate=500, dx=0.01)


@pytest.mark.slow
def _ctrl_c_reaches_the_child():
    """In the child before it runs (a Ctrl-C from a terminal reaches a program with SIGINT
    at its default and unblocked): a pytest worker may hand its child SIGINT ignored or
    blocked, both of which outlive exec, and the child would never see the interrupt."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _sigint_state() -> str:
    """This process's blocked and ignored signal sets (Linux), for a failure message."""
    try:
        return " ".join(line.strip() for line in Path("/proc/self/status").read_text().splitlines()
                        if line.startswith(("SigBlk", "SigIgn")))
    except OSError:
        return "?"


def test_ctrl_c_stops_cleanly_and_keeps_the_checkpoint(tmp_path):
    p = _cli("run", "adan56", "--dx", "0.02", "--cycles", "50", "--quiet", "--checkpoint-every",
             "1", "--out", str(tmp_path / "r"), preexec_fn=_ctrl_c_reaches_the_child)
    ck = tmp_path / "r" / "checkpoint.npz"
    deadline = time.time() + 300
    while not ck.exists() and time.time() < deadline:
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 130, (p.returncode, _sigint_state(), err[-500:])
    assert "interrupted" in err and "--resume" in err and "Traceback" not in err
    assert read_checkpoint(ck)["meta"]["cycles_done"] >= 1


def test_a_billion_cells_fail_fast_naming_the_vessel(tmp_path):
    d = json.loads(json.dumps(B2))
    d["vessels"][0]["ncells"] = 10 ** 9
    f = tmp_path / "huge.json"
    f.write_text(json.dumps(d))
    t0 = time.perf_counter()
    p = _cli("check", str(f))
    out, err = p.communicate(timeout=60)
    assert time.perf_counter() - t0 < 5.0
    assert p.returncode == 2
    assert "vessel 'common_carotid'" in err and "1,000,000,000 cells" in err
    assert "VESSELNET_MAX_CELLS" in err and len(err.strip().splitlines()) == 1


def test_solver_checks_cells_before_allocating():
    v = vn.Vessel(length=1.0, ncells=10 ** 9, A0=3e-4, wall=vn.wall.elastic(4e5), h0=1e-3)
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="1,000,000,000 cells"):
        vn.Solver(v)
    assert time.perf_counter() - t0 < 1.0


def test_nan_and_infinity_are_named(tmp_path):
    for field, value, text in (("length", "NaN", "NaN"), ("radius", "Infinity", "inf")):
        s = json.dumps(B2).replace(f'"{field}": {B2["vessels"][0][field]}', f'"{field}": {value}', 1)
        f = tmp_path / "nan.json"
        f.write_text(s)
        with pytest.raises(vn.NetworkError) as exc:
            vn.load_network(f)
        msg = str(exc.value)
        assert f"nan.json: vessels[0] (common_carotid).{field}:" in msg and text in msg


def test_unit_slips_are_warned():
    d = json.loads(json.dumps(B2))
    d["vessels"][0]["radius"] = 3.0                      # mm typed as m
    d["inlets"][0]["waveform"]["scale"] = 1000.0         # the flow of mL/s read as m^3/s
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        vn.Network.from_dict(d)
    msgs = [str(x.message) for x in w if issubclass(x.category, NetworkWarning)]
    assert any("vessel 'common_carotid': radius = 3 m" in m and "mm typed as m" in m for m in msgs)
    assert any("peak inflow" in m and "over 1 L/s" in m for m in msgs)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        vn.Network.from_dict(B2)                         # the published network: no warning
    assert not [x for x in w if issubclass(x.category, NetworkWarning)]


def test_pressures_out_of_physiology_are_reported(tmp_path):
    d = json.loads(json.dumps(B2))
    d["inlets"][0]["waveform"]["scale"] = 10.0           # 10x the inflow: ~900 mmHg
    f = tmp_path / "strong.json"
    f.write_text(json.dumps(d))
    p = _cli("run", str(f), "--cycles", "1", "--quiet", "--out", str(tmp_path / "o"))
    out, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    summ = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summ["warnings"] and "outside the physiological" in summ["warnings"][0]
    assert "outside the physiological" in err and "warning" in out
    assert "None" not in out and "one cycle only" in out


def _drive(ctl, cost, launches, share=None):
    """Run a WorkerControl on simulated launches: cost[nw] seconds per step (or cost(i) of
    launch i giving that dict); share[nw]: the CPU time of a launch per worker and wall
    second (None: not reported).  Returns (seconds spent per count, [(nw, trial)])."""
    spent, seen = {1: 0.0, 2: 0.0}, []
    for i in range(launches):
        nw, steps, trial = ctl.plan(10 ** 9)
        sec = steps * (cost(i) if callable(cost) else cost)[nw]
        spent[nw] += sec
        ctl.record(nw, steps, sec, trial, None if share is None else share[nw] * nw * sec)
        seen.append((nw, trial))
    return spent, seen


def test_worker_control_follows_the_machine():
    """The controller on simulated costs: two workers twice as fast (idle machine) are kept,
    with rare short trials of one; two workers three times slower (a busy core) are left
    after the first trial; a machine that becomes busy is noticed."""
    idle = WorkerControl([2, 1])
    spent, _ = _drive(idle, {1: 2e-4, 2: 1e-4}, 400)
    assert idle.current == 2 and spent[1] / (spent[1] + spent[2]) < 0.03
    busy = WorkerControl([2, 1])
    spent, _ = _drive(busy, {1: 2e-4, 2: 6e-4}, 400)
    assert busy.current == 1 and spent[2] / (spent[1] + spent[2]) < 0.03
    _drive(idle, {1: 2e-4, 2: 6e-4}, 20)                 # the idle machine gets busy
    assert idle.current == 1


def test_worker_control_is_not_misled_by_the_thread_start_of_its_first_short_launch():
    """Two workers twice as fast per step, but each launch of two waits 15 ms for its second
    thread (as the OS may make it): the first launch, 32 steps to size the next, would make
    two workers look slower than one; the controller keeps two from the start and spends
    only its short trials on one."""
    ctl = WorkerControl([2, 1])
    spent = {1: 0.0, 2: 0.0}
    for _ in range(6):
        nw, steps, trial = ctl.plan(10 ** 9)
        sec = steps * {1: 2e-4, 2: 1e-4}[nw] + (0.015 if nw == 2 else 0.0)
        spent[nw] += sec
        ctl.record(nw, steps, sec, trial)
        if not trial:
            assert nw == 2
    assert ctl.current == 2 and ctl.trials >= 1
    assert spent[1] / (spent[1] + spent[2]) < 0.2


def test_worker_control_makes_no_trial_while_its_workers_have_their_cores():
    """Launches whose process got the CPU time of all its workers (a quiet machine) call for
    no trial of one worker until MAX_INTERVAL of them have run, even when a launch is
    slower than the last (a virtual CPU slowed by its host: one worker would be slower
    still); a launch with a third of its CPU time missing (another process on a core, two
    workers three times slower) is followed by a trial, and the controller moves to one."""
    quiet = WorkerControl([2, 1])
    jumpy = {1: 2e-4, 2: 1e-4}, {1: 2e-4, 2: 1.6e-4}        # mode changes of the host
    _, seen = _drive(quiet, lambda i: jumpy[(i // 5) % 2], 1 + WorkerControl.MAX_INTERVAL,
                     {1: 1.0, 2: 0.99})                         # the first only sizes
    assert all(nw == 2 and not trial for nw, trial in seen)
    _, seen = _drive(quiet, {1: 2e-4, 2: 1e-4}, 3, {1: 1.0, 2: 0.99})
    assert seen[0] == (1, True) and quiet.current == 2       # the rare check, confirming
    _drive(quiet, {1: 2e-4, 2: 6e-4}, 4, {1: 1.0, 2: 0.66})  # another process takes a core
    assert quiet.current == 1


def test_sampling_in_many_short_launches_equals_one_long_launch(monkeypatch):
    import vesselnet.solver.solver as S
    net = vn.load_network("boileau_b4_aortic_bifurcation")
    one = vn.simulate(net, cycles=2, mode="fused", dx=0.01)
    monkeypatch.setattr(S, "INTERP_CAP", 7)              # a launch every 7 steps
    many = vn.simulate(net, cycles=2, mode="fused", dx=0.01)
    for q in ("P", "Q", "A"):
        assert np.array_equal(one._data[q], many._data[q])
