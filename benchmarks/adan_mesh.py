"""ADAN56: coarsest mesh whose systolic and diastolic pressures at the 12 published sites
are within 1% of a twice-refined run, and seconds per cardiac cycle there.

    python benchmarks/adan_mesh.py [--dx 0.04 0.02 0.01 0.005] [--wall elastic|sls]

Each mesh runs to a periodic state (change < 0.1 mmHg between cycles, at most 20 cycles).
JSON to benchmarks/output/adan_mesh_<wall>.json.
"""
import argparse
import json
import time
from pathlib import Path

import vesselnet as vn

ROOT = Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dx", type=float, nargs="+", default=[0.04, 0.02, 0.01, 0.005])
    ap.add_argument("--wall", default="elastic", choices=["elastic", "sls"])
    args = ap.parse_args()
    fname = "adan56.json" if args.wall == "elastic" else "adan56_sls.json"
    net = vn.load_network(ROOT / "networks" / fname)
    runs = {}
    for dx in args.dx:
        t0 = time.perf_counter()
        res = vn.simulate(net, cycles=20, until_periodic=True, tol_mmHg=0.1, dx=dx)
        s = res.summary
        runs[dx] = {"cells": s["cells"], "cycles": s["cycles"], "steps_per_cycle": s["steps_per_cycle"],
                    "wall_s_per_cycle": s["wall_s_per_cycle"], "total_s": time.perf_counter() - t0,
                    "sites": {n: res.stats(v, ss) for v, ss, n in res.labels
                              if n not in ("inlet", "mid", "outlet")}}
        print(dx, {k: v for k, v in runs[dx].items() if k != "sites"}, flush=True)
    out = {"wall": args.wall, "runs": {str(k): v for k, v in runs.items()}, "comparison": {}}
    dxs = sorted(runs, reverse=True)
    for a, b in zip(dxs, dxs[1:]):
        worst = 0.0
        for site, st in runs[a]["sites"].items():
            ref = runs[b]["sites"][site]
            for key in ("P_sys_mmHg", "P_dia_mmHg"):
                worst = max(worst, abs(st[key] - ref[key]) / ref[key])
        out["comparison"][f"{a} vs {b}"] = worst
        print(f"dx {a} vs {b}: worst systolic/diastolic difference {100 * worst:.3f}%", flush=True)
    (ROOT / "benchmarks" / "output").mkdir(parents=True, exist_ok=True)
    (ROOT / "benchmarks" / "output" / f"adan_mesh_{args.wall}.json").write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
