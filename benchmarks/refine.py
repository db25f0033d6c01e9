"""A mesh by accuracy (vesselnet run --accuracy) against the error a much finer run shows.

    python benchmarks/refine.py [--networks adan56 pwdb116] [--targets 0.01 0.005 0.0025]
                                [--ref-dx 0.0025] [--cycles 12]

For each network: one single-rate reference run at dx = --ref-dx; then, for each target,
vesselnet.run.refine.simulate_to_accuracy (the pulse mesh, cells per wavelength doubled
until the Richardson estimate of the median pressure error is at most the target), and
the error its result really has: the median over every recorded point (each vessel's
inlet, midpoint and outlet, and the probes) of the RMS over the last cycle of P - P_ref
over the pulse pressure of P_ref, the statistic the estimate is of.  Each run in its own
process (one ti.init per process).  JSON to benchmarks/output/refine.json, a table on stdout.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))               # this checkout's vesselnet, as in the child runs

from machine_info import cpu_model          # noqa: E402  (benchmarks/ is on sys.path as a script)
from vesselnet.run.refine import point_errors  # noqa: E402


def one(network: str, target: str, cycles: int, out: str) -> None:
    """In a child process: the reference run (target 'ref:DX') or a run to an accuracy;
    every recorded point's pressure over the last cycle, and the summary, to `out`."""
    import vesselnet as vn
    from vesselnet.run.refine import simulate_to_accuracy
    if target.startswith("ref:"):
        res = vn.simulate(network, cycles=cycles, dx=float(target[4:]), multirate=False)
    else:
        res = simulate_to_accuracy(network, float(target), cycles=cycles)
    np.save(out + ".npy", res.values("P"))
    s = res.summary
    Path(out + ".json").write_text(json.dumps({
        "cells": s["cells"], "wall_s": s["wall_s"],
        "mesh_by_accuracy": s.get("mesh_by_accuracy")}))


def run_one(network, target, cycles, tmp):
    out = str(Path(tmp) / f"{network}_{target.replace(':', '_')}")
    subprocess.run([sys.executable, __file__, "--one", network, target, str(cycles), out],
                   check=True)
    return np.load(out + ".npy"), json.loads(Path(out + ".json").read_text())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--one", nargs=4, help=argparse.SUPPRESS)
    ap.add_argument("--networks", nargs="+", default=["adan56", "pwdb116"])
    ap.add_argument("--targets", type=float, nargs="+", default=[0.01, 0.005, 0.0025])
    ap.add_argument("--ref-dx", type=float, default=0.0025)
    ap.add_argument("--cycles", type=int, default=12)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "output" / "refine.json"))
    args = ap.parse_args()
    if args.one:
        net, target, cycles, out = args.one
        one(net, target, int(cycles), out)
        return
    report = {"cpu": cpu_model(), "cpus": os.cpu_count(), "cycles": args.cycles,
              "ref_dx_m": args.ref_dx, "networks": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for network in args.networks:
            ref, _ = run_one(network, f"ref:{args.ref_dx!r}", args.cycles, tmp)
            rows = report["networks"][network] = []
            for target in args.targets:
                P, info = run_one(network, repr(target), args.cycles, tmp)
                acc = info["mesh_by_accuracy"]
                true = float(np.median(point_errors(P, ref)))
                runs_s = sum(m["wall_s"] for m in acc["meshes"])
                rows.append({"target": target, "cells_per_wavelength": acc["cells_per_wavelength"],
                             "cells": info["cells"], "estimated_error": acc["estimated_error"],
                             "error_against_reference": true, "reached": acc["reached"],
                             "wall_s_all_meshes": runs_s, "wall_s_last": acc["meshes"][-1]["wall_s"]})
                print(f"{network:<10} target {100 * target:5.2f}%  N = {acc['cells_per_wavelength']:5g} "
                      f"({info['cells']} cells)  estimate {100 * acc['estimated_error']:.3f}%  "
                      f"against dx = {args.ref_dx * 1e3:g} mm {100 * true:.3f}%  "
                      f"runs {runs_s:.1f} s, the last {acc['meshes'][-1]['wall_s']:.1f} s", flush=True)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=1))
    print(f"-> {args.out}")


if __name__ == "__main__":
    main()
