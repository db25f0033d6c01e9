"""Benchmark of the scheme on single vessels and batches of independent vessels.

Times the BPR(3,4,3) scheme on one long vessel (~10k cells) and on a batch of 64
independent vessels (64 x 160 cells) in the three kernel modes (serial: many steps per
launch on one thread; fused: the same on every thread; parallel: seven launches per step), plus the launch overheads of
this machine (empty kernel, one parallel loop), and writes JSON:

    python benchmarks/core.py [--steps N] [--out benchmarks/output/core.json]

"cell_stage_updates_per_s" counts 5 IMEX stages per step and vessel cells only.
"""
import argparse
import json
import os
import platform
import time

import numpy as np
import taichi as ti

import vesselnet as vn
from vesselnet import backend
from vesselnet.reference import paper

# serial: fused kernel on one thread; fused: on every thread (workers); parallel: 7 launches/step
MODES = ("serial", "fused", "parallel")


def launch_overheads(n=2000, reps=2000):
    arr = ti.ndarray(ti.f64, shape=(n,))

    @ti.kernel
    def empty():
        pass

    @ti.kernel
    def one_loop(a: ti.types.ndarray(dtype=ti.f64, ndim=1)):
        for i in range(a.shape[0]):
            a[i] = a[i] * 0.5 + 1.0

    @ti.kernel
    def one_serial_loop(a: ti.types.ndarray(dtype=ti.f64, ndim=1)):
        ti.loop_config(serialize=True)
        for i in range(a.shape[0]):
            a[i] = a[i] * 0.5 + 1.0

    out = {}
    for name, fn, args in (("empty_kernel_us", empty, ()), ("parallel_loop_2000_us", one_loop, (arr,)),
                           ("serial_loop_2000_us", one_serial_loop, (arr,))):
        fn(*args)
        ti.sync()
        t0 = time.perf_counter()
        for _ in range(reps):
            fn(*args)
        ti.sync()
        out[name] = (time.perf_counter() - t0) / reps * 1e6
    return out


def time_solver(vessels, mode, steps, repeats=3, **solver_kw):
    """Seconds for `steps` steps, the best of `repeats` runs (one launch each in the fused
    modes: the best run leaves out the occasional ms-long wait for the OS to give a second
    thread a core of its own at the start of a launch)."""
    s = vn.Solver(vessels, mode=mode, **solver_kw)
    workers = s.workers
    t0 = time.perf_counter()
    s.run(3 * s.dt)                       # compile (or load from the offline cache) + warm-up
    compile_s = time.perf_counter() - t0
    wall, nsteps = float("inf"), 0
    for _ in range(repeats):
        # `steps` more steps: t_end far enough, chunk limits the count in the fused modes
        t_start, n0 = s.t, s.steps
        t0 = time.perf_counter()
        s.run(t_start + steps * s.dt * 0.999, chunk=steps)
        w = time.perf_counter() - t0
        if w / (s.steps - n0) < wall / max(nsteps, 1) or nsteps == 0:
            wall, nsteps = w, s.steps - n0
    cells = sum(v["ncells"] for v in s.vessels)
    return {"mode": mode, "workers": workers, "cells": cells, "cells_with_ghosts": s.ncells_total, "steps": nsteps,
            "stages": 5, "wall_s": wall, "first_call_s": compile_s,
            "us_per_step": wall / nsteps * 1e6,
            "cell_stage_updates_per_s": cells * nsteps * 5 / wall}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "output", "core.json"))
    args = ap.parse_args(argv)
    arch = backend.init()
    result = {"machine": {"platform": platform.platform(), "cpus": os.cpu_count(), "arch": arch,
                          "taichi": ".".join(map(str, ti.__version__)), "numpy": np.__version__},
              "overheads": launch_overheads(), "cases": {}}
    long_vessel = paper.accuracy_vessel("SLS", 10000)
    batch = [paper.accuracy_vessel(r, 160) for r in ("SLS", "EL") * 32]
    for name, vessels in (("one_vessel_10k", long_vessel), ("batch_64x160", batch)):
        for mode in MODES:
            r = time_solver(vessels, mode, args.steps)
            result["cases"][f"{name}_{mode}"] = r
            print(f"{name:15s} {mode:8s} {r['cells']:6d} cells {r['steps']:4d} steps "
                  f"{r['us_per_step']:9.1f} us/step {r['cell_stage_updates_per_s']:.3e} cell-stage/s")
    for k, v in result["overheads"].items():
        print(f"{k:24s} {v:8.1f} us")
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    tmp = args.out + ".tmp"
    with open(tmp, "w") as f:
        json.dump(result, f, indent=2)
    os.replace(tmp, args.out)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
