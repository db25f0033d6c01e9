"""Cohorts: simulate_ensemble runs the variants of a network in this process or, given a
Dask client, as tasks on its workers; sweep streams the results to a folder as they finish
and resumes.  The engine underneath, shared by both, is run/ensemble.py (which imports
nothing of this module).

The plan (run/ensemble.plan: members grouped by time step, lanes) is made once by the
client; a lane group is cut into chunks of whole vectors, and each chunk is one task that
rebuilds its members from the network description and their variants and runs them as
in-process batches do (run/ensemble.run_group).  In lanes every member's numbers equal its
solo run's, so the rows equal those of the in-process sweep bit for bit (only the `batch`
column, which records the task, differs); a flat group (fewer members than a vector) is one
task, as it is one batch in-process.

Engine: `dask.distributed` (the `cohort` extra).  make_client() starts a LocalCluster of
worker processes (one Taichi thread each by default: VESSELNET_THREADS) or connects to a
running scheduler (`dask-scheduler` + `dask-worker`, or dask-jobqueue on SLURM/PBS).  Workers
on one machine share Taichi's offline cache (~/.cache/taichi), so the kernels compile once
per machine.  A task whose worker dies is run again by Dask (`retries` more times after an
exception); a chunk's rows are written once, atomically, under its own name, so a retried
chunk is never counted twice.

Files of sweep(): DIR/chunks/cNNNNN.json (rows of one chunk, written as it finishes),
DIR/chunks/plan.json (the members of every chunk, keyed by member index, name and a hash of
the variant), and at the end DIR/summary.csv and DIR/run.json (EnsembleResults.save).
resume=True skips the chunks already on disk whose keys match the plan.
"""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from ..files import write_atomic
from ..network import Network, load_network
from ..solver.timestep import CFL_LUMPED
from .ensemble import LANES, EnsembleResults, assemble, plan, run_group
from .progress import progress_bar
from .variants import scaled

CHUNK = 2 * LANES           # fewest members per task (whole vectors of lanes)
MAX_CHUNK = 16 * LANES      # most members per task
TASKS_PER_WORKER = 2        # chunks per worker at least (balance against per-task setup)


def chunk_size(members: int, workers: int) -> int:
    """Members per task: about TASKS_PER_WORKER tasks per worker, in whole vectors, between
    CHUNK and MAX_CHUNK (each task rebuilds and uploads its members: fewer, larger tasks
    cost less, but every worker needs work)."""
    per = -(-members // max(1, TASKS_PER_WORKER * workers))
    per = -(-per // LANES) * LANES
    return int(min(MAX_CHUNK, max(CHUNK, per)))


def _dask():
    try:
        import distributed
    except ImportError:
        raise ImportError("sweeps on Dask need the cohort extra: pip install "
                          "\"vesselnet[cohort]\" (dask[distributed])") from None
    return distributed


def make_client(*, workers: int | None = None, threads_per_worker: int = 1,
                scheduler: str | None = None):
    """A dask.distributed Client: on the running scheduler at `scheduler` (an address such as
    tcp://host:8786), else on a new LocalCluster of `workers` processes (default: the CPUs /
    threads_per_worker), each running the kernels on threads_per_worker threads."""
    distributed = _dask()
    if scheduler:
        return distributed.Client(scheduler)
    ncpu = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    n = workers if workers else max(1, ncpu // max(1, threads_per_worker))
    cluster = distributed.LocalCluster(
        n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
        env={"VESSELNET_THREADS": str(int(threads_per_worker))}, silence_logs=40)
    return distributed.Client(cluster)


def close_client(client) -> None:
    """Close a client, and the LocalCluster under it when make_client started one."""
    cluster = getattr(client, "cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()


def simulate_ensemble(network, variants: list, *, cycles: int = 10, sample_rate: float = 1000.0,
                      dx: float | None = None, cfl: float | None = None, mode: str = "auto",
                      arch: str | None = None, waveforms: bool = False, progress: bool = False,
                      dt_spread: float | None = 1.25, lanes="auto", multirate: bool = False,
                      client=None) -> EnsembleResults:
    """Run the variants of `network` (a Network or a path) together; see the module doc.

    variants : list of dicts {scaling: factor, "name": optional label}.
    dt_spread : members are grouped by their own CFL time step so that within a group
        the largest is at most dt_spread times the smallest; each group is one batch (so
        a stiff member does not slow the whole ensemble down).  None: one batch.
    lanes : members per SIMD vector ("auto": LANES on the CPU for batches of at least LANES
        members of one mesh, else 0 = none; an integer >= 2 forces it, 0 turns it off).
    multirate : every vessel with its own time step (Solver's multirate), at the rates of
        the base network's plan for every member (so a member's numbers do not depend on
        its batch); in SIMD lanes one vector of LANES members per batch.  False (default):
        one time step per member, the smallest.
    client : a dask.distributed Client: the batches run as tasks on its workers
        (run/cohort.py), with the same rows as in-process.
    Returns EnsembleResults with one summary row per member (in the order of variants)."""
    if not isinstance(network, Network):
        network = load_network(network)
    pl = plan(network, variants, dx=dx, cfl=cfl, mode=mode, arch=arch, dt_spread=dt_spread,
              lanes=lanes, multirate=multirate)
    opts = dict(cycles=cycles, sample_rate=sample_rate, cfl=pl["cfl"], mode=mode, arch=arch,
                waveforms=waveforms, multirate=pl["multirate"])
    if client is not None:
        outs = run_plan(client, network, variants, pl, dx=dx, progress=progress, **opts)
    else:
        members = dict(enumerate(pl["members"]))
        parts = dict(enumerate(pl["parts"]))
        outs = [run_group(network, variants, members, parts, g, nl, progress=progress, **opts)
                for g, nl in pl["groups"]]
    return assemble(variants, outs, cycles)


def _warm(data: dict, path, dx) -> float:
    """Load the ensemble kernels in this worker (a tiny lane batch); returns its seconds."""
    import time
    t0 = time.perf_counter()
    net = Network.from_dict(data, path=path)
    simulate_ensemble(net, [{}] * LANES, cycles=1, dx=dx, sample_rate=100.0)
    return time.perf_counter() - t0


def warm_workers(client, network: Network, dx=None) -> dict:
    """Every worker loads the kernels once (from Taichi's offline cache, or compiles them
    the first time on a machine), so that the sweep's first tasks do not wait for it;
    returns {worker: seconds}."""
    return client.run(_warm, network.to_dict(self_contained=True), network.path, dx)


def member_key(k: int, variant: dict) -> str:
    """The key of member k: its index, name and a hash of its variant's parameters."""
    blob = json.dumps({key: variant[key] for key in sorted(variant)}, sort_keys=True)
    return f"{k}:{variant.get('name', f'm{k}')}:{hashlib.sha1(blob.encode()).hexdigest()[:12]}"


def chunks(pl: dict, size: int = CHUNK) -> list:
    """[(members, lanes)] tasks of a plan: lane groups cut into whole vectors (size rounded
    down to a multiple of the lanes), flat groups whole."""
    out = []
    for g, nl in pl["groups"]:
        if nl:
            step = max(nl, size - size % nl)
            out += [(g[i:i + step], nl) for i in range(0, len(g), step)]
        else:
            out.append((g, nl))
    return out


def _task(data: dict, path, variants: dict, g: list, nl: int, dx, opts: dict) -> dict:
    """One chunk on a worker: rebuild members g (global indices) and run them."""
    network = Network.from_dict(data, path=path)
    members = {k: scaled(network, variants[k]) for k in g}
    parts = {k: members[k].build_parts(dx=dx, prefix=f"m{k}:") for k in g}
    return run_group(network, variants, members, parts, g, nl, progress=False, **opts)


def run_plan(client, network: Network, variants: list, pl: dict, *, dx=None,
             progress: bool = False, size: int = CHUNK, done: dict | None = None,
             on_chunk=None, retries: int = 2, **opts) -> list:
    """Run the chunks of plan `pl` on the client's workers; returns their run_group outputs
    in chunk order.  done: {chunk index: output} already there (skipped); on_chunk(i, out)
    is called as each chunk finishes (in the order they finish)."""
    distributed = _dask()
    tasks = chunks(pl, size)
    done = dict(done or {})
    data = network.to_dict(self_contained=True)     # the workers need none of the user's files
    bar = progress_bar(len(variants), progress, f"{len(variants)} members")
    if bar is not None:
        bar.unit = "member"
        bar.update(sum(len(tasks[i][0]) for i in done))
    futures = {}
    for i, (g, nl) in enumerate(tasks):
        if i in done:
            continue
        sub = {k: variants[k] for k in g}
        fut = client.submit(_task, data, network.path, sub, g, nl, dx, opts, retries=retries,
                            pure=False, key=f"vesselnet-chunk-{i}-{os.getpid()}-{id(pl)}")
        futures[fut] = i
    try:
        for fut in distributed.as_completed(futures):
            i = futures[fut]
            out = fut.result()
            done[i] = out
            if on_chunk is not None:
                on_chunk(i, out)
            if bar is not None:
                bar.update(len(tasks[i][0]))
    finally:
        if bar is not None:
            bar.close()
    return [done[i] for i in range(len(tasks))]


def _jsonable(out: dict) -> dict:
    """A run_group output as JSON (rows and summary; waveforms as lists)."""
    wf = {m: {k: [float(x) for x in v] for k, v in w.items()} for m, w in out["waveforms"].items()}
    return {"rows": {str(k): r for k, r in out["rows"].items()},
            "failed": {str(k): m for k, m in out["failed"].items()},
            "probes": out["probes"], "summary": out["summary"], "waveforms": wf}


def _from_json(d: dict) -> dict:
    import numpy as np
    return {"rows": {int(k): r for k, r in d["rows"].items()},
            "failed": {int(k): m for k, m in d["failed"].items()},
            "probes": [tuple(p) for p in d["probes"]] if d["probes"] else None,
            "summary": d["summary"],
            "waveforms": {m: {k: np.asarray(v) for k, v in w.items()}
                          for m, w in d["waveforms"].items()}}


def sweep(network: Network, variants: list, out_dir, *, client=None, **kw):
    """A sweep on Dask that streams its rows to out_dir (module docstring); returns the
    EnsembleResults, also saved in out_dir.  Without a client: on a new LocalCluster.
    kw: cycles, dx, sample_rate, waveforms, lanes, multirate, resume, progress, size
    (members per task; default chunk_size), arch, retries, cfl (None: the network's)."""
    if client is not None:
        return _sweep_on(client, network, variants, out_dir, **kw)
    client = make_client()
    try:
        return _sweep_on(client, network, variants, out_dir, **kw)
    finally:
        close_client(client)


def _sweep_on(client, network: Network, variants: list, out_dir, *, cycles: int = 10,
              dx=None, sample_rate: float = 1000.0, waveforms: bool = False, lanes="auto",
              multirate: bool = False, resume: bool = False, progress: bool = False,
              size: int | None = None, arch=None, retries: int = 2, cfl=None):
    out = Path(out_dir)
    cdir = out / "chunks"
    cdir.mkdir(parents=True, exist_ok=True)
    mpath = cdir / "plan.json"
    before = (json.loads(mpath.read_text()).get("options", {}) if resume and mpath.exists()
              else None)
    if size is None and before is not None:
        size = before.get("size")      # the sweep's own chunks, whatever the workers now
    if size is None:
        size = chunk_size(len(variants), len(client.scheduler_info()["workers"]) or 1)
    # a sweep whose plan names no CFL number ran at the default of its day, 0.9 everywhere
    # before open networks took 1 (solver/timestep.default_cfl): it resumes at that
    legacy = cfl is None and before is not None and "cfl" not in before
    pl = plan(network, variants, dx=dx, cfl=CFL_LUMPED if legacy else cfl, mode="auto",
              arch=arch, lanes=lanes, multirate=multirate)
    tasks = chunks(pl, size)
    keys = [[member_key(k, variants[k]) for k in g] for g, _ in tasks]
    manifest = {"network": hashlib.sha1(json.dumps(network.to_dict(), sort_keys=True)
                                        .encode()).hexdigest(),
                "options": {"cycles": cycles, "dx": dx, "sample_rate": sample_rate,
                            "waveforms": waveforms, "lanes": lanes, "size": size},
                "chunks": keys}
    if multirate:         # only then: a sweep started before the option resumes as it was
        manifest["options"]["multirate"] = True
    if cfl is not None or (not legacy and pl["cfl"] != CFL_LUMPED):   # likewise
        manifest["options"]["cfl"] = pl["cfl"]
    done = {}
    if resume and mpath.exists():
        old = json.loads(mpath.read_text())
        if old != manifest:
            raise ValueError(f"{out}: --resume needs the same network, variants and options as "
                             f"the sweep that started there (its chunks/plan.json differs)")
        for i in range(len(tasks)):
            f = cdir / f"c{i:05d}.json"
            if f.exists():
                d = json.loads(f.read_text())
                if d["keys"] == keys[i]:
                    done[i] = _from_json(d["out"])
    elif not resume:
        for f in cdir.glob("c*.json"):
            f.unlink()
    write_atomic(mpath, json.dumps(manifest))

    def save_chunk(i, o):
        write_atomic(cdir / f"c{i:05d}.json", json.dumps({"keys": keys[i], "out": _jsonable(o)}))

    outs = run_plan(client, network, variants, pl, dx=dx, progress=progress, size=size,
                    done=done, on_chunk=save_chunk, retries=retries, cycles=cycles,
                    sample_rate=sample_rate, cfl=pl["cfl"], mode="auto", arch=arch,
                    waveforms=waveforms, multirate=pl["multirate"])
    res = assemble(variants, outs, cycles)
    res.summary.update(engine="dask", chunks=len(tasks), resumed_chunks=len(done))
    res.save(out)
    return res
