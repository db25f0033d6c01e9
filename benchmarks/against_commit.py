"""Seconds per cycle of this checkout against an earlier commit, alternating, in one run.

    python benchmarks/against_commit.py [--commit 31a932c] [--network adan56]
        [--old-dx 0.005] [--new-dx 0.01 | --new-pulse N] [--new-cfl 0.9 1.0]
        [--cycles 4] [--rounds 3] [--threads 1 0]

The earlier commit is checked out into a temporary git worktree and imported from there in
its own processes (one ti.init per process); runs alternate old, new, old, new... per
thread count (0: the default threads), so that a machine that drifts shifts both alike.
Each run reports the median wall seconds of its cycles after the first (the first
one compiles the sampling kernel).  A one-thread run is pinned to one CPU (Linux): unpinned,
the same build took 100 or 170 us per base step from one process to the next here.  The meshes are the ones each version needs for one error: pick them from
benchmarks/accuracy.py (errors against each version's own finest run); `--new-pulse N`
meshes this checkout's runs by the pulse rule (N cells per wavelength, network/mesh.py)
instead of one dx; `--new-cfl C ...` runs it at each of these CFL numbers (each round: old,
then new at each; default the network's own: 1 on open networks since 2026-12-18, 0.9
before; the old runs keep theirs).

JSON to benchmarks/output/against_commit.json (--out), the ranges on stdout.
With more than one thread each run also probes the host's placement of the two CPUs after
every cycle (benchmarks/cross_cpu.py, left out of the cycle times): `round_trip_us` per
run, and the ratios of the rounds whose old and new runs met the same state.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

from machine_info import cpu_model          # noqa: E402  (benchmarks/ is on sys.path as a script)

CHILD = """
import json, os, sys, time
if int(sys.argv[3]) == 1 and hasattr(os, "sched_setaffinity"):
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})      # one thread: one CPU
from vesselnet import backend
backend.init("cpu", threads=int(sys.argv[3]) or None)
import vesselnet as vn
probe = None
cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
if int(sys.argv[3]) != 1 and (cpus or 1) > 1:                # two workers: the host state
    sys.path.insert(0, sys.argv[6])
    from cross_cpu import round_trip_us
    round_trip_us(100)                                          # compiled before the run
    probe = round_trip_us
ends, trips, spent = [], [], [0.0]


def on_cycle(c, ch):          # the end of a cycle on a clock that leaves out the probes
    ends.append(time.perf_counter() - spent[0])
    if probe is not None:
        t0 = time.perf_counter()
        trips.append(probe())
        spent[0] += time.perf_counter() - t0


kind, val = sys.argv[2].split(":")
mesh = {"dx": float(val)} if kind == "dx" else {"cells_per_wavelength": float(val)}
if sys.argv[5] != "None":
    mesh["cfl"] = float(sys.argv[5])
res = vn.simulate(sys.argv[1], cycles=int(sys.argv[4]), **mesh, on_cycle=on_cycle)
s = res.summary
per = sorted(b - a for a, b in zip(ends[:-1], ends[1:]))   # cycles after the first
ok = [t for t in trips if t is not None]
print(json.dumps({"wall_s_per_cycle": per[len(per) // 2], "fastest_cycle_s": per[0],
                  "steps_per_cycle": s["steps_per_cycle"], "cells": s["cells"],
                  "workers": s["workers"], "threads": backend.cpu_threads(),
                  "round_trip_us": sorted(ok)[len(ok) // 2] if ok else None,
                  "round_trips_us": trips}))
"""


def run(src: Path, network, mesh, threads, cycles, cfl=None) -> dict:
    """One run in its own process; mesh 'dx:D' or 'pulse:N'; cfl None: the network's."""
    env = dict(os.environ, PYTHONPATH=str(src))
    out = subprocess.run([sys.executable, "-c", CHILD, network, mesh, str(threads), str(cycles),
                          str(cfl), str(ROOT / "benchmarks")],
                         check=True, capture_output=True, text=True, env=env, cwd=str(src))
    return json.loads(out.stdout.strip().splitlines()[-1])


# the host's two placements of the CPUs as the probe sees them on the CI kind of machine
# (benchmarks/cross_cpu.py; AMD EPYC, 2 vCPUs): round trips of 0.05-0.07 us (near) or
# 0.4-0.5 us (far); probes above FAR_MAX_US are blips of either state (one CPU held up
# for a moment: two workers ran at the near state's speed after half of them) and count
# for neither
NEAR_MAX_US, FAR_MAX_US = 0.2, 0.55


def state(run: dict):
    """The host's placement of the two CPUs during a run, from the probes after its
    cycles: 'near' or 'far' where all of them but at most one that count say so, else
    'mixed' (the state changed within the run); None on one thread."""
    trips = [t for t in run.get("round_trips_us") or [] if t is not None and t < FAR_MAX_US]
    if not trips:
        return None
    near = sum(t < NEAR_MAX_US for t in trips)
    far = len(trips) - near
    if near > far and far <= 1:
        return "near"
    if far > near and near <= 1:
        return "far"
    return "mixed"


def by_state(old: list, new: list) -> dict:
    """Median ratio old / new over the rounds whose two runs each met one host state, the
    same (near or far)."""
    out = {}
    for st in ("near", "far"):
        r = sorted(o["wall_s_per_cycle"] / n["wall_s_per_cycle"] for o, n in zip(old, new)
                   if state(o) == st and state(n) == st)
        if r:
            out[st] = {"rounds": len(r), "median_ratio": r[len(r) // 2], "range": [r[0], r[-1]]}
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--commit", default="31a932c")
    ap.add_argument("--network", default="adan56")
    ap.add_argument("--old-dx", type=float, default=0.005)
    ap.add_argument("--new-dx", type=float, default=0.01)
    ap.add_argument("--new-pulse", type=float, default=None, metavar="N",
                    help="mesh the new runs by the pulse rule, N cells per wavelength")
    ap.add_argument("--new-cfl", type=float, nargs="+", default=[None], metavar="C",
                    help="CFL numbers of the new runs (default: the network's own)")
    ap.add_argument("--cycles", type=int, default=6)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 0])
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "output" / "against_commit.json"))
    args = ap.parse_args()
    report = {"cpu": cpu_model(), "cpus": os.cpu_count(), "network": args.network, "cycles": args.cycles,
              "old": {"commit": args.commit, "dx_m": args.old_dx},
              "new": {"commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                                               capture_output=True, text=True).stdout.strip(),
                      "dx_m": None if args.new_pulse else args.new_dx,
                      "cells_per_wavelength": args.new_pulse, "cfl": args.new_cfl},
              "runs": {}}
    new_mesh = f"pulse:{args.new_pulse!r}" if args.new_pulse else f"dx:{args.new_dx!r}"
    new_name = (f"{args.new_pulse:g} cells per wavelength" if args.new_pulse
                else f"{args.new_dx * 1e3:g} mm")
    with tempfile.TemporaryDirectory() as tmp:
        old_src = Path(tmp) / "old"
        subprocess.run(["git", "worktree", "add", "--detach", str(old_src), args.commit], cwd=ROOT,
                       check=True, capture_output=True)
        try:
            for th in args.threads:
                key = "default" if th == 0 else str(th)
                news = [("new" if c is None else f"new_cfl_{c:g}", c) for c in args.new_cfl]
                rows = report["runs"][key] = {"old": [], **{k: [] for k, _c in news}}
                for _ in range(args.rounds):
                    rows["old"].append(run(old_src, args.network, f"dx:{args.old_dx!r}", th,
                                           args.cycles))
                    for k, c in news:
                        rows[k].append(run(ROOT, args.network, new_mesh, th, args.cycles, c))
                o = [r["wall_s_per_cycle"] for r in rows["old"]]
                for k, c in news:
                    n = [r["wall_s_per_cycle"] for r in rows[k]]
                    rows[f"ratio_range_{k}"] = [min(o) / max(n), max(o) / min(n)]
                    rows[f"ratio_by_host_state_{k}"] = by_state(rows["old"], rows[k])
                    at = "" if c is None else f", CFL {c:g}"
                    print(f"{key} thread(s): old {args.commit} at {args.old_dx * 1e3:g} mm "
                          f"{min(o):.3f}-{max(o):.3f} s/cycle, new at {new_name}{at} "
                          f"{min(n):.3f}-{max(n):.3f} s/cycle: {min(o) / max(n):.2f}-"
                          f"{max(o) / min(n):.2f}x (medians "
                          f"{sorted(o)[len(o) // 2] / sorted(n)[len(n) // 2]:.2f}x)", flush=True)
                    for st, v in rows[f"ratio_by_host_state_{k}"].items():
                        print(f"  rounds with both runs in host state '{st}': {v['rounds']}, "
                              f"{v['range'][0]:.2f}-{v['range'][1]:.2f}x (median "
                              f"{v['median_ratio']:.2f}x)", flush=True)
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(old_src)], cwd=ROOT,
                           capture_output=True)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=1))
    print(f"-> {args.out}")


if __name__ == "__main__":
    main()
