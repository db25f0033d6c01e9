"""Random arterial trees on the pulse mesh: which ones does vesselnet fail to run?

    python benchmarks/random_networks.py [--seeds 1000 1040] [--pulse 10 25 45 60]
                                         [--cfl 0.9 1.0] [--stepping multi single]

benchmarks/stability.py runs the bundled networks; this runs trees nobody tuned: 2 to 20
vessels from one inlet, each 0.5 mm to 30 cm long (log-uniform), its radius 0.6-1.1 of its
parent's, half of them 0.5-3 times a typical arterial stiffness (4e5 Pa) and half
1e5-1e8 Pa (stents, calcified segments), 40% with viscoelastic (SLS) walls of
tau_r = 1e-4 to 3e-2 s; an RCR at every leaf; a half-sine-like inflow of peak mean speed
0.3-1.2 m/s into the root.  Tree `seed` is the same on every machine (Python's random
module).  Each tree runs one beat on the pulse mesh at each N, CFL and stepping; a
failure keeps the solver's message, a run that ends with pressures outside -60..600 mmHg
is reported as odd.  JSON to benchmarks/output/random_networks.json (--out), one line
per failure on stdout.
"""
import argparse
import json
import os
import random
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from machine_info import cpu_model          # noqa: E402  (benchmarks/ is on sys.path)

MMHG = 133.322


def tree(vn, seed: int):
    """Random tree number `seed` (see the module docstring) as a vesselnet Network."""
    rng = random.Random(seed)
    net = vn.Network(f"random_{seed}")
    nv = rng.randint(2, 20)
    open_ends = [("n0", rng.uniform(0.006, 0.015))]
    k, nid = 0, 1
    while k < nv and open_ends:
        node, r = open_ends.pop(0)
        children = 1 if (node == "n0" or rng.random() < 0.4) else 2
        for _ in range(children):
            if k >= nv:
                break
            rr = r * (rng.uniform(0.6, 1.0) if children == 2 else rng.uniform(0.8, 1.1))
            length = 10 ** rng.uniform(-3.3, -0.5)
            E = 10 ** rng.uniform(5.0, 8.0) if rng.random() < 0.5 else 4e5 * rng.uniform(0.5, 3)
            if rng.random() < 0.4:
                wall = {"law": "sls", "E0": E, "Einf": 0.7 * E,
                        "tau_r": 10 ** rng.uniform(-4, -1.5)}
            else:
                wall = {"law": "elastic", "E": E}
            to = f"n{nid}"
            nid += 1
            net.add_vessel(f"v{k}", node, to, length=length, radius=rr, thickness=0.1 * rr,
                           wall=wall)
            open_ends.append((to, rr))
            k += 1
    starts = {v["from"] for v in net.data["vessels"]}
    leaves = [v["to"] for v in net.data["vessels"] if v["to"] not in starts]
    for node in leaves:
        net.add_outlet(node, "rcr", R1=5e7, R2=1e9 * len(net.data["vessels"]) / 4, C=1e-9,
                       p_out=0.0)
    r0 = net.data["vessels"][0]["radius"]
    peak = np.pi * r0 ** 2 * rng.uniform(0.3, 1.2)                      # m^3/s
    net.add_inlet("n0", period=1.0, t=[0.0, 0.1, 0.3, 1.0], q=[0.0, peak, 0.0, 0.0])
    return net


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs=2, default=[1000, 1040], metavar=("FIRST", "END"))
    ap.add_argument("--pulse", type=float, nargs="+", default=[10.0, 25.0, 45.0, 60.0])
    ap.add_argument("--cfl", type=float, nargs="+", default=[0.9, 1.0])
    ap.add_argument("--stepping", nargs="+", default=["multi", "single"],
                    choices=["multi", "single"])
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "output" / "random_networks.json"))
    args = ap.parse_args()
    from vesselnet import backend
    backend.init("cpu", threads=1)
    import vesselnet as vn
    warnings.simplefilter("ignore")           # the plausibility warnings of random trees
    report = {"cpu": cpu_model(), "cpus": os.cpu_count(), "seeds": args.seeds, "runs": []}
    t0 = time.perf_counter()
    for seed in range(*args.seeds):
        net = tree(vn, seed)
        for N in args.pulse:
            for cfl in args.cfl:
                for stepping in args.stepping:
                    row = {"seed": seed, "vessels": len(net.vessel_ids), "pulse": N,
                           "cfl": cfl, "stepping": stepping}
                    try:
                        res = vn.simulate(net, cycles=1, cells_per_wavelength=N, cfl=cfl,
                                          multirate="auto" if stepping == "multi" else False)
                    except vn.SimulationError as exc:
                        row.update(ok=False, error=str(exc))
                    else:
                        P = res.values("P") / MMHG
                        odd = not (np.all(np.isfinite(P)) and P.min() > -60 and P.max() < 600)
                        row.update(ok=not odd, error=(f"pressures {P.min():.1f} to "
                                                      f"{P.max():.1f} mmHg" if odd else None))
                    report["runs"].append(row)
                    if not row["ok"]:
                        print(f"seed {seed} N {N:g} CFL {cfl:g} {stepping}: {row['error']}",
                              flush=True)
    report["wall_s"] = round(time.perf_counter() - t0, 1)
    failed = sum(not r["ok"] for r in report["runs"])
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=1))
    print(f"{len(report['runs']) - failed} ran, {failed} failed ({report['wall_s']} s) "
          f"-> {args.out}")


if __name__ == "__main__":
    main()
