"""Sweeps on Dask distributed (run/cohort.py): rows equal to the in-process sweep bit for
bit, a killed worker loses and duplicates nothing, a killed client resumes to the same
table."""
import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import vesselnet as vn

distributed = pytest.importorskip("distributed")

B4 = "boileau_b4_aortic_bifurcation"


def variants(n):
    rng = np.random.default_rng(14)
    return [{"name": f"v{k}", "stiffness": float(rng.uniform(0.8, 1.2)),
             "R": float(rng.uniform(0.8, 1.2))} for k in range(n)]


def same_rows(a, b):
    """Rows equal in every result field (the batch column records which task ran it)."""
    assert len(a) == len(b)
    for ra, rb in zip(a, b):
        ka = {k: v for k, v in ra.items() if k != "batch"}
        kb = {k: v for k, v in rb.items() if k != "batch"}
        assert ka.keys() == kb.keys()
        for k in ka:
            va, vb = ka[k], kb[k]
            if isinstance(va, float) and np.isnan(va):
                assert np.isnan(vb), k
            else:
                assert va == vb, (ra["name"], k, va, vb)


@pytest.fixture(scope="module")
def client():
    from vesselnet.run.cohort import make_client
    c = make_client(workers=2)
    yield c
    cluster = c.cluster
    c.close()
    cluster.close()


@pytest.mark.slow
def test_dask_sweep_rows_equal_in_process_bit_for_bit(client, tmp_path):
    net = vn.load_network(B4)
    var = variants(32)                  # four lane vectors: several tasks per worker
    kw = dict(cycles=2, dx=0.02)
    ref = vn.simulate_ensemble(net, var, **kw)
    from vesselnet.run.cohort import sweep
    res = sweep(net, var, tmp_path / "sw", client=client, size=8, **kw)
    same_rows(ref.rows, res.rows)
    assert res.summary["chunks"] >= 4                   # it really ran as several tasks
    assert (tmp_path / "sw" / "summary.csv").exists()
    assert len(list((tmp_path / "sw" / "chunks").glob("c*.json"))) == res.summary["chunks"]


@pytest.mark.slow
def test_dask_multirate_sweep_rows_equal_in_process_bit_for_bit(client, tmp_path):
    """Multirate on Dask: the workers rebuild the members and make the plan's joins
    junctions themselves (the stented aorta's joins, between rates 1 and 2); the rows are the
    in-process ones, and a resumed sweep needs the option again."""
    net = vn.load_network("thoracic_aorta_stented")
    var = variants(16)
    kw = dict(cycles=2, multirate=True)
    ref = vn.simulate_ensemble(net, var, **kw)
    from vesselnet.run.cohort import sweep
    res = sweep(net, var, tmp_path / "sw", client=client, size=8, **kw)
    same_rows(ref.rows, res.rows)
    assert res.summary["multirate"] and res.summary["chunks"] == 2
    with pytest.raises(ValueError, match="same network, variants and options"):
        sweep(net, var, tmp_path / "sw", client=client, size=8, cycles=2, resume=True)


@pytest.mark.slow
def test_killed_worker_loses_and_duplicates_nothing(client, tmp_path):
    """SIGKILL one worker process while the sweep runs: Dask runs its task again on a
    restarted worker; every member's row is there exactly once, equal to in-process."""
    net = vn.load_network(B4)
    var = variants(48)
    kw = dict(cycles=3, dx=0.02)
    from vesselnet.run.cohort import sweep
    pids = list(client.run(os.getpid).values())
    chunks = tmp_path / "sw" / "chunks"
    killed = []

    def killer():               # as soon as the first chunk is written, while others run
        t0 = time.time()
        while time.time() - t0 < 120 and not list(chunks.glob("c*.json")):
            time.sleep(0.05)
        os.kill(pids[0], signal.SIGKILL)
        killed.append(len(list(chunks.glob("c*.json"))))
    th = threading.Thread(target=killer)
    th.start()
    res = sweep(net, var, tmp_path / "sw", client=client, size=8, **kw)
    th.join()
    assert killed and killed[0] < res.summary["chunks"]      # killed mid-run
    names = [r["name"] for r in res.rows]
    assert sorted(names) == sorted(v["name"] for v in var) and len(set(names)) == len(var)
    assert all(r["status"] == "ok" for r in res.rows)
    same_rows(vn.simulate_ensemble(net, var, **kw).rows, res.rows)


@pytest.mark.slow
def test_resume_after_killing_the_client_finishes_only_the_rest(tmp_path):
    """Kill the sweep's client process (SIGKILL) once some chunks are written; --resume
    runs only the missing chunks and the final table equals an uninterrupted sweep's."""
    csv = tmp_path / "var.csv"
    var = variants(48)
    csv.write_text("name,stiffness,R\n" + "".join(f"{v['name']},{v['stiffness']!r},{v['R']!r}\n"
                                                    for v in var))
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    # a busy machine can let every chunk land before the kill (this test's own poll
    # starved of CPU): then once more with longer chunks, so that it is interrupted
    for cycles in ("3", "12"):
        out = tmp_path / f"sw{cycles}"
        cmd = [sys.executable, "-m", "vesselnet", "sweep", B4, str(csv), "--out", str(out),
               "--cycles", cycles, "--dx", "0.02", "--workers", "2", "--quiet"]
        p = subprocess.Popen(cmd, env=env, start_new_session=True)
        chunks = out / "chunks"
        t0 = time.time()
        while time.time() - t0 < 120:
            if len(list(chunks.glob("c*.json"))) >= 1:
                break
            time.sleep(0.2)
        os.killpg(p.pid, signal.SIGKILL)               # the client and its cluster
        p.wait()
        n_before = len(list(chunks.glob("c*.json")))
        assert n_before >= 1
        plan = json.loads((chunks / "plan.json").read_text())
        if n_before < len(plan["chunks"]):
            break
    assert n_before < len(plan["chunks"])              # it was interrupted
    # resumed on one worker: the chunks stay those of the plan on disk
    resume = [c if c != "2" or cmd[i - 1] != "--workers" else "1" for i, c in enumerate(cmd)]
    r = subprocess.run(resume + ["--resume"], env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    run = json.loads((out / "run.json").read_text())
    assert run["resumed_chunks"] == n_before
    got = (out / "summary.csv").read_text()
    ref_dir = tmp_path / "ref"
    r2 = subprocess.run(cmd[:cmd.index("--out") + 1] + [str(ref_dir)] + cmd[cmd.index("--out") + 2:],
                        env=env, capture_output=True, text=True, timeout=300)
    assert r2.returncode == 0, r2.stderr
    strip = lambda text: [",".join(c for i, c in enumerate(line.split(","))
                                   if i != line_batch(text)) for line in text.splitlines()]
    assert strip(got) == strip((ref_dir / "summary.csv").read_text())


def line_batch(text):
    return text.splitlines()[0].split(",").index("batch")


@pytest.mark.slow
def test_a_sweep_whose_plan_names_no_cfl_resumes_at_the_default_it_ran_at(client, tmp_path):
    """Sweeps started before open networks took CFL 1 name the number in their plan only
    where it was given; one that names none ran at 0.9 and resumes at 0.9 (its rows equal
    an in-process ensemble at 0.9), where a new sweep without --cfl records its 1."""
    import json
    net = vn.load_network(B4)
    var = variants(16)
    kw = dict(cycles=2, dx=0.02)
    from vesselnet.run.cohort import sweep
    new = sweep(net, var, tmp_path / "new", client=client, size=8, **kw)
    plan_new = json.loads((tmp_path / "new" / "chunks" / "plan.json").read_text())
    assert plan_new["options"]["cfl"] == 1.0 and new.summary["cfl"] == 1.0
    sweep(net, var, tmp_path / "sw", client=client, size=8, cfl=0.9, **kw)
    plan = tmp_path / "sw" / "chunks" / "plan.json"
    m = json.loads(plan.read_text())
    del m["options"]["cfl"]                        # as a plan made before 2026-12-18
    plan.write_text(json.dumps(m))
    (tmp_path / "sw" / "chunks" / "c00001.json").unlink()
    res = sweep(net, var, tmp_path / "sw", client=client, size=8, resume=True, **kw)
    assert res.summary["resumed_chunks"] == 1 and res.summary["cfl"] == 0.9
    same_rows(vn.simulate_ensemble(net, var, cfl=0.9, **kw).rows, res.rows)
