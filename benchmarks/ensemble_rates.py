"""Ensembles at one rate and multirate, side by side: member-cycles per second of
simulate_ensemble in SIMD lanes (one vector of LANES members), alternating, and how far
the members' rows move between the two.

    python benchmarks/ensemble_rates.py [--network adan56] [--pulse 21] [--members 8]
        [--cycles 3] [--rounds 3] [--threads 1 0]

The network is meshed by the pulse rule at N cells per wavelength (--pulse 0: its file's
mesh); the members keep its mesh (docs/cohorts.md), so that they share one vector.
The variants scale the stiffness and the peripheral resistance by 0.8-1.2.  Each thread
count (0: the default threads) runs in its own process (one ti.init per process; one
thread pinned to one CPU), the two modes alternating there; the rate is the ensemble's
own (its solver's wall time per member-cycle, setup and kernel loads excluded).  JSON to
benchmarks/output/ensemble_rates.json (--out), the ranges on stdout.
"""
import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

from machine_info import cpu_model          # noqa: E402  (benchmarks/ is on sys.path as a script)


def variants(n, seed=21):
    rng = np.random.default_rng(seed)
    return [{"name": f"v{k}", "stiffness": float(rng.uniform(0.8, 1.2)),
             "R": float(rng.uniform(0.8, 1.2))} for k in range(n)]


def child(args) -> dict:
    """The measurements of one thread count (run in its own process)."""
    if args.threads == 1 and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    from vesselnet import backend
    backend.init("cpu", threads=args.threads or None)
    import vesselnet as vn
    from vesselnet.run.ensemble import LANES
    net = vn.load_network(args.network)
    if args.pulse:
        net = net.pulse_meshed(args.pulse)     # the members keep its mesh (docs/cohorts.md)
    var = variants(args.members)
    kw = dict(cycles=args.cycles, dt_spread=None, lanes=LANES)
    vn.simulate_ensemble(net, var[:LANES], cycles=1, dt_spread=None, lanes=LANES)   # load kernels
    rates = {"single_rate": [], "multirate": []}
    rows = {}
    for _ in range(args.rounds):
        for mode in rates:
            res = vn.simulate_ensemble(net, var, multirate=mode == "multirate", **kw)
            rates[mode].append(res.summary["member_cycles_per_s"])
            rows[mode] = res.rows
    keys = [k for k in rows["multirate"][0] if k.endswith("_mmHg") and "change" not in k]
    rel = max(abs(a[k] - b[k]) / abs(b[k]) for a, b in zip(rows["multirate"], rows["single_rate"])
              for k in keys)
    cells = sum(v.ncells for v in net.build_parts()[0])
    return {"threads": args.threads, "cells": cells, "member_cycles_per_s": rates,
            "speedup": [m / s for m, s in zip(rates["multirate"], rates["single_rate"])],
            "rows_max_rel_difference": rel}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--network", default="adan56")
    ap.add_argument("--pulse", type=float, default=21.0,
                    help="cells per wavelength of the pulse mesh (0: the file's own mesh)")
    ap.add_argument("--members", type=int, default=8)
    ap.add_argument("--cycles", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 0])
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "output" / "ensemble_rates.json"))
    a = ap.parse_args()
    if a.child:
        a.threads = a.threads[0]
        print(json.dumps(child(a)))
        return
    out = {"network": a.network, "pulse_cells_per_wavelength": a.pulse, "members": a.members,
           "cycles": a.cycles, "rounds": a.rounds, "cpu": cpu_model(), "runs": []}
    for th in a.threads:
        cmd = [sys.executable, __file__, "--child", "--network", a.network, "--pulse", str(a.pulse),
               "--members", str(a.members), "--cycles", str(a.cycles), "--rounds", str(a.rounds),
               "--threads", str(th)]
        r = subprocess.run(cmd, capture_output=True, text=True, check=True)
        run = json.loads(r.stdout.strip().splitlines()[-1])
        out["runs"].append(run)
        s, m = run["member_cycles_per_s"]["single_rate"], run["member_cycles_per_s"]["multirate"]
        print(f"threads {th or 'default'}: one rate {min(s):.2f}-{max(s):.2f}, multirate "
              f"{min(m):.2f}-{max(m):.2f} member-cycles/s ({min(run['speedup']):.2f}-"
              f"{max(run['speedup']):.2f}x); rows differ by {100 * run['rows_max_rel_difference']:.3f}%")
    Path(a.out).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
