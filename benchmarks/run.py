"""Benchmark suite: seconds per cardiac cycle of the bundled networks, elastic and SLS walls.

    python benchmarks/run.py [--json] [--quick] [--out benchmarks/output/run.json]

Each case runs in its own process (clean compile time and peak memory): the network is
built at the given mesh, the kernels are called once (compile_s: the first call, which is
a load from Taichi's offline cache when the kernels were compiled before; the cold figure
is measured once with the cache off), then the run goes through `measure_s` of simulated
time with the standard sample points recorded at 1 kHz, as `vesselnet run` does, and the
figures are scaled to one cardiac cycle; at one time step for every cell and (the
"multirate" entry) with every vessel at its own step, `vesselnet run`'s default, each the
faster of two runs, one after the other.  A trivial fused stencil kernel over the same
number of cells (three fields, a 3-point update, many steps per launch, on as many threads
as the case uses) is timed in the same process: `fraction_of_stencil` is the scheme's
cell-stage update rate over the stencil's cell update rate, i.e. how close to "what Taichi
can do at all" we are.

Ensembles: member-cycles per second of B members of a network in one batch, against one
member alone (default settings: every thread) and one member on one thread.
"""
import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NET = ROOT / "networks"
STAGES = 5          # Runge-Kutta stages per step of BPR(3,4,3), as in benchmarks/core.py

# name: (file, dx [m] or None for the file's mesh, simulated seconds to measure)
CASES = {
    "B2_carotid": ("boileau_b2_carotid.json", 0.04, None),
    "B2_carotid_fine": ("boileau_b2_carotid.json", None, None),
    "B4_bifurcation": ("boileau_b4_aortic_bifurcation.json", 0.02, None),
    "B4_bifurcation_fine": ("boileau_b4_aortic_bifurcation.json", None, None),
    "matthys37": ("matthys37.json", 0.01, None),
    "adan56_openbf_mesh": ("adan56.json", None, None),
    "adan56_coarse": ("adan56.json", 0.01, None),
    # the same tree driven by a heart in a closed loop (0.8 s beats): per beat against the above
    "adan56_closed_loop_coarse": ("adan56_closed_loop.json", 0.01, None),
    # the closed-loop ADAN86, arteries and veins in 1D (1 s beats): per simulated second
    # against the open ADAN56 above
    "adan86_closed_loop_coarse": ("adan86_closed_loop.json", 0.01, None),
    "pwdb116": ("pwdb116.json", 0.01, None),
}
QUICK = ("B2_carotid", "B4_bifurcation", "matthys37")


def machine():
    import taichi as ti
    from machine_info import cpu_model    # benchmarks/ is on sys.path when run as a script
    return {"cpu": cpu_model(), "cores": os.cpu_count(), "python": platform.python_version(),
            "taichi": ".".join(map(str, ti.__version__)), "platform": platform.platform()}


def stencil_rate(ncells, workers=1, steps=200):
    """Cell updates per second of a trivial fused 3-point stencil over three fields, many
    steps per launch on `workers` threads meeting at the scheme's barrier (kernels/workers.barrier)
    twice per step, as the scheme's fused kernels do."""
    import numpy as np
    import taichi as ti
    from vesselnet.kernels import workers as K

    @ti.kernel
    def stencil(a: ti.types.ndarray(dtype=ti.f64, ndim=2), b: ti.types.ndarray(dtype=ti.f64, ndim=2),
                sync: ti.types.ndarray(dtype=ti.i32, ndim=1), nsteps: ti.i32, nw: ti.i32):
        for wi in range(nw * K.CPU_CHUNK):
            if wi % K.CPU_CHUNK == 0:
                wk = wi // K.CPU_CHUNK
                wr = ti.Vector([wk, nw, 0, 0, 0, 0])
                n = a.shape[1] - 2
                lo = 1 + wk * n // nw
                hi = 1 + (wk + 1) * n // nw
                for _ in range(nsteps):
                    for i in range(lo, hi):
                        for v in ti.static(range(3)):
                            b[v, i] = a[v, i] + 0.25 * (a[v, i - 1] - 2.0 * a[v, i] + a[v, i + 1])
                    K.barrier(sync, wr)
                    for i in range(lo, hi):
                        for v in ti.static(range(3)):
                            a[v, i] = b[v, i]
                    K.barrier(sync, wr)

    a = ti.ndarray(ti.f64, shape=(3, ncells + 2))
    b = ti.ndarray(ti.f64, shape=(3, ncells + 2))
    sync = ti.ndarray(ti.i32, shape=(K.SYNC_STRIDE * (workers + 1),))
    a.from_numpy(np.random.rand(3, ncells + 2))
    best = 0.0
    for _ in range(3):
        sync.fill(0)
        ti.sync()
        t0 = time.perf_counter()
        stencil(a, b, sync, steps, workers)
        ti.sync()
        best = max(best, ncells * steps / (time.perf_counter() - t0))
    return best


def sls_variant(data):
    """Every elastic wall turned into an SLS wall (E0 = 1.4286 E, Einf = E, tau_r = 0.02 s)."""
    for v in data["vessels"]:
        w = v.get("wall") or {"law": "elastic", "E": 1.0}
        if w["law"] == "elastic":
            E = w["E"]
            v["wall"] = {"law": "sls", "E0": 1.4286 * E, "Einf": E, "tau_r": 0.02}
        elif w["law"] == "sls":
            pass
    return data


def one_case(name, wall, rates="both"):
    import numpy as np
    import taichi as ti

    import vesselnet as vn
    from vesselnet import backend
    fname, dx, measure = CASES[name]
    backend.init("cpu")
    data = json.loads((NET / fname).read_text())
    if wall == "sls":
        data = sls_variant(data)
    net = vn.Network.from_dict(data, path=NET / fname)
    T = net.period
    measure = measure or T

    def sampled(solver):
        """(first-call s, wall s and steps of `measure` s sampled at 1 kHz) of a solver."""
        points = [(i, s) for i in range(len(solver.vessels)) for s in (0.0, 0.5, 1.0)]
        pts = solver.sample_points(points)
        ns = int(round(measure * 1000))
        out = ti.ndarray(ti.f64, shape=(ns, 3, len(points)))
        t0 = time.perf_counter()
        solver.run_sampled([1e-6], pts, ti.ndarray(ti.f64, shape=(1, 3, len(points))))
        first = time.perf_counter() - t0
        t_start, steps0 = solver.t, solver.steps
        times = t_start + (np.arange(ns) + 1) * (measure / ns)
        t0 = time.perf_counter()
        solver.run_sampled(times, pts, out)
        return first, time.perf_counter() - t0, solver.steps - steps0
    solver = net.build_solver(dx=dx)
    compile_s, wall_s, steps = sampled(solver)
    multirate = None
    if rates == "both":
        # the same mesh with every vessel at its own step (vesselnet run's default); then the
        # one-rate run again: each figure the faster of two (the first also warms the machine)
        mr = net.build_solver(dx=dx, multirate=True)
        _first, mr_wall, mr_steps = sampled(mr)
        wall_s = min(wall_s, sampled(net.build_solver(dx=dx))[1])
        mr_wall = min(mr_wall, sampled(net.build_solver(dx=dx, multirate=True))[1])
        multirate = {"wall_s_per_cycle": mr_wall * T / measure,
                     "base_steps_per_cycle": mr_steps * T / measure,
                     "rates": sorted(set(mr.rates.values()))}
    cells = solver.ncells_total
    real_cells = int(sum(v["ncells"] for v in solver.vessels))
    rate = real_cells * steps * STAGES / wall_s
    st = stencil_rate(cells, solver.workers)
    return {"cells": real_cells, "cells_with_ghosts": cells, "vessels": len(solver.vessels),
            "mode": solver.mode, "workers": solver.workers, "period_s": T,
            "steps_per_cycle": steps * T / measure, "stages": STAGES,
            "wall_s_per_cycle": wall_s * T / measure, "measured_s": measure,
            "cell_stage_updates_per_s": rate, "compile_s": compile_s,
            "stencil_updates_per_s": st, "fraction_of_stencil": rate / st,
            "multirate": multirate,
            "peak_mem_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}


def one_ensemble(fname, members, dx, measure, mode="auto", lanes=0):
    import taichi as ti

    import vesselnet as vn
    from vesselnet import backend
    backend.init("cpu")
    from vesselnet.run.ensemble import stack
    net = vn.load_network(NET / fname)
    vessels, joins, nodes, offsets = stack([net.build_parts(dx=dx, prefix=f"m{k}:")
                                            for k in range(members)])
    solver = vn.Solver(vessels, joins=joins, nodes=nodes, mode=mode, members=members, lanes=lanes)
    # in-kernel sampled path (advance_interp), as the ensembles run: one inlet sample per member
    pts = solver.sample_points([(offsets[k], 0.0) for k in range(members)])
    out = ti.ndarray(ti.f64, shape=(1, 3, members))
    t0 = time.perf_counter()
    solver.run_sampled([1e-6], pts, out)
    compile_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    solver.run_sampled([solver.t + measure], pts, out)
    wall = time.perf_counter() - t0
    T = net.period
    return {"members": members, "cells": solver.ncells_total, "mode": solver.mode,
            "workers": solver.workers, "lanes": lanes, "first_call_s": compile_s,
            "member_cycles_per_s": members * (measure / T) / wall,
            "peak_mem_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}


def _sub(args, threads=None):
    env = dict(os.environ)
    if threads is not None:
        env["VESSELNET_THREADS"] = str(threads)
    r = subprocess.run([sys.executable, __file__, *args], capture_output=True, text=True, env=env)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(args)} failed:\n{r.stderr[-2000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


# a CPU-bound process (what a busy machine looks like) that ends when this one does, also
# when this one is killed before it can stop it (a hog left behind skews every later timing)
BUSY_LOOP = "import os\nparent = os.getppid()\nwhile os.getppid() == parent: pass"


def busy_machine(case="adan56_openbf_mesh", rounds=3):
    """s per cycle of `case` with the default threads and with one thread, alone and with
    one CPU-bound process beside it; alternating rounds, ranges and medians."""
    runs = {"alone_default": [], "alone_1_thread": [], "busy_default": [], "busy_1_thread": []}
    for r in range(rounds):
        for busy in (False, True):
            hog = subprocess.Popen([sys.executable, "-c", BUSY_LOOP]) if busy else None
            try:
                order = (None, 1) if r % 2 == 0 else (1, None)
                for threads in order:
                    c = _sub(["--one", case, "elastic", "single"], threads=threads)
                    key = f"{'busy' if busy else 'alone'}_{'default' if threads is None else '1_thread'}"
                    runs[key].append(c["wall_s_per_cycle"])
            finally:
                if hog is not None:
                    hog.kill()
                    hog.wait()
    med = {k: sorted(v)[len(v) // 2] for k, v in runs.items()}
    return {"case": case, "s_per_cycle": runs, "median": med,
            "busy_speed_vs_1_thread": med["busy_1_thread"] / med["busy_default"],
            "alone_speed_vs_1_thread": med["alone_1_thread"] / med["alone_default"]}


def cold_compile_s():
    """First call with Taichi's offline cache off (a true compile), B4 network."""
    env = dict(os.environ, TI_OFFLINE_CACHE="0")
    r = subprocess.run([sys.executable, __file__, "--one", "B4_bifurcation", "elastic", "single"],
                       capture_output=True, text=True, env=env)
    return json.loads(r.stdout.strip().splitlines()[-1])["compile_s"] if r.returncode == 0 else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--quick", action="store_true", help=f"only {', '.join(QUICK)}; small ensemble")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "output" / "run.json"))
    ap.add_argument("--one", nargs="+", metavar="CASE WALL [single]", help=argparse.SUPPRESS)
    ap.add_argument("--busy", action="store_true",
                    help="only the busy-machine case: ADAN56 at openBF's mesh, default threads "
                         "and one thread, alone and beside a CPU-bound process")
    ap.add_argument("--ensemble", nargs=6, metavar=("FILE", "B", "DX", "T", "MODE", "LANES"),
                    help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one_case(*args.one)))
        return
    if args.ensemble:
        f, b, dx, t, mode, lanes = args.ensemble
        print(json.dumps(one_ensemble(f, int(b), float(dx), float(t), mode, int(lanes))))
        return
    import vesselnet  # noqa: F401  (fail early if not installed)
    if args.busy:
        b = busy_machine()
        print(json.dumps(b) if args.json else
              "\n".join([f"{k:16s} {' '.join(f'{x:.2f}' for x in v)} s/cycle"
                          for k, v in b["s_per_cycle"].items()]
                         + [f"busy: default at {b['busy_speed_vs_1_thread']:.2f}x one thread; "
                            f"alone: {b['alone_speed_vs_1_thread']:.2f}x"]))
        return
    names = QUICK if args.quick else tuple(CASES)
    result = {"machine": machine(), "cases": {}, "ensembles": {}}
    for name in names:
        for wall in ("elastic", "sls"):
            key = f"{name}_{wall}"
            result["cases"][key] = _sub(["--one", name, wall])
            if not args.json:
                c = result["cases"][key]
                print(f"{key:32s} {c['cells']:6d} cells  {c['steps_per_cycle']:8.0f} steps/cycle  "
                      f"{c['wall_s_per_cycle']:9.4f} s/cycle (multirate "
                      f"{c['multirate']['wall_s_per_cycle']:.4f})  {c['cell_stage_updates_per_s']:.3g} "
                      f"cell-stage/s ({100 * c['fraction_of_stencil']:.1f}% of stencil)  compile "
                      f"{c['compile_s']:.2f} s  {c['peak_mem_mb']:.0f} MB", flush=True)
    for wall in ("elastic", "sls"):
        a, b = f"adan56_closed_loop_coarse_{wall}", f"adan56_coarse_{wall}"
        if a in result["cases"] and b in result["cases"]:
            result["cases"][a]["per_beat_vs_open_loop"] = (result["cases"][a]["wall_s_per_cycle"]
                                                           / result["cases"][b]["wall_s_per_cycle"])
    for wall in ("elastic", "sls"):
        a, b = f"adan86_closed_loop_coarse_{wall}", f"adan56_coarse_{wall}"
        if a in result["cases"] and b in result["cases"]:
            per_s = {k: result["cases"][k]["wall_s_per_cycle"] / result["cases"][k]["period_s"]
                     for k in (a, b)}
            result["cases"][a]["per_simulated_s_vs_open_adan56"] = per_s[a] / per_s[b]
    result["stencil_updates_per_s"] = max(c["stencil_updates_per_s"] for c in result["cases"].values())
    members = 16 if args.quick else 256
    # one member alone as a user runs it (default mode: fused on every thread), and on one thread
    single = _sub(["--ensemble", "matthys37.json", "1", "0.02", "1.0", "auto", "0"])
    single1 = _sub(["--ensemble", "matthys37.json", "1", "0.02", "1.0", "serial", "0"])
    window = "0.05" if not args.quick else "0.1"
    # the ensemble as simulate_ensemble runs it (8 members per SIMD vector), and flat
    batch = _sub(["--ensemble", "matthys37.json", str(members), "0.02", window, "auto", "8"])
    flat = _sub(["--ensemble", "matthys37.json", str(members), "0.02", window, "auto", "0"])
    result["ensembles"]["matthys37"] = {
        "members": members, "member_cycles_per_s": batch["member_cycles_per_s"],
        "lanes": batch["lanes"], "flat_member_cycles_per_s": flat["member_cycles_per_s"],
        "lanes_speedup": batch["member_cycles_per_s"] / flat["member_cycles_per_s"],
        "single_member_cycles_per_s": single["member_cycles_per_s"],
        "ratio": batch["member_cycles_per_s"] / single["member_cycles_per_s"],
        "single_member_one_thread_cycles_per_s": single1["member_cycles_per_s"],
        "ratio_to_one_thread": batch["member_cycles_per_s"] / single1["member_cycles_per_s"],
        "cells": batch["cells"], "mode": batch["mode"], "workers": batch["workers"],
        "single_workers": single["workers"], "peak_mem_mb": batch["peak_mem_mb"],
        "flat_peak_mem_mb": flat["peak_mem_mb"]}
    result["cold_compile_s"] = cold_compile_s()
    if not args.quick:
        result["busy_machine"] = busy_machine()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=1))
    if args.json:
        print(json.dumps(result))
    else:
        e = result["ensembles"]["matthys37"]
        print(f"ensemble matthys37: {members} members {e['member_cycles_per_s']:.3f} member-cycles/s vs "
              f"{e['single_member_cycles_per_s']:.3f} alone (x{e['ratio']:.2f}; "
              f"{e['single_member_one_thread_cycles_per_s']:.3f} alone on one thread: "
              f"x{e['ratio_to_one_thread']:.2f}), {e['peak_mem_mb']:.0f} MB; in {e['lanes']} lanes: "
              f"x{e['lanes_speedup']:.2f} over the flat batch ({e['flat_member_cycles_per_s']:.3f})")
        print(f"cold compile (B4, offline cache off): {result['cold_compile_s']} s")
        print(f"written {args.out}")


if __name__ == "__main__":
    main()
