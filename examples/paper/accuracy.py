"""Section 5.1 / Table 1 of Bertaglia & Pareschi: accuracy of the AP IMEX scheme.

Three regimes (SLS, KV, EL), Nx = 15, 45, 135, 405, relative L2 errors against the 3x
refined run (Nx = 1215 for the last one) at t = 0.25 s, and orders, for A, Au and p,
printed beside the paper's numbers.  A figure of the final states goes to
examples/paper/output/accuracy.png.

    python examples/paper/accuracy.py [--quick] [--json] [--weno z|js] [--out DIR]

--quick runs Nx = 15, 45, 135 only (refined to 405).  --json prints one JSON object:
{"SLS"|"KV"|"EL": {"A"|"Au"|"p": {"Nx": [...], "L2": [...], "order": [null, ...]}}}
"""
import argparse
import json
import math
import os
import sys
import time

import numpy as np

import vesselnet as vn
from vesselnet.reference import paper


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="Nx = 15, 45, 135 only")
    ap.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    ap.add_argument("--weno", default="z", choices=["z", "js"])
    ap.add_argument("--regimes", default="SLS,KV,EL")
    ap.add_argument("--nu", type=float, default=0.0, help="parabolic time-step constant (paper: 0.5)")
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "output"))
    args = ap.parse_args(argv)
    log = (lambda *a: print(*a, file=sys.stderr)) if args.json else print
    nxs = list(paper.ACCURACY_NX[:3] if args.quick else paper.ACCURACY_NX)
    regimes = args.regimes.split(",")
    result, finals = {}, {}
    for regime in regimes:
        sols = {}
        for N in nxs + [3 * nxs[-1]]:
            t0 = time.perf_counter()
            s = vn.Solver(paper.accuracy_vessel(regime, N), weno=args.weno, nu=args.nu)
            info = s.run(paper.ACCURACY_T_END)
            sols[N] = s.state()
            log(f"  {regime:3s} Nx = {N:5d}: {info.steps:6d} steps, {time.perf_counter() - t0:6.1f} s")
        finals[regime] = sols[nxs[-1]]
        result[regime] = {}
        for var, key in (("A", "A"), ("Au", "q"), ("p", "p")):
            l2 = [paper.relative_l2(sols[N][key], sols[3 * N][key]) for N in nxs]
            order = [None] + [math.log(l2[i - 1] / l2[i], 3) for i in range(1, len(l2))]
            result[regime][var] = {"Nx": nxs, "L2": l2, "order": order}
    # table beside the paper's
    lines = ["", f"Relative L2 errors at t = {paper.ACCURACY_T_END} s (vesselnet | paper Table 1)"]
    for regime in regimes:
        lines.append(f"{regime}:  E0bar = {paper.ACCURACY_REGIMES[regime][0]:.3g} Pa, "
                     f"tau_r = {paper.ACCURACY_REGIMES[regime][1]:g} s")
        lines.append(f"  {'var':3s} {'Nx':>5s} {'L2':>10s} {'order':>6s} | {'paper':>9s} {'order':>6s}  ratio")
        for var in ("A", "Au", "p"):
            r = result[regime][var]
            pv = paper.TABLE1[regime][var]
            for i, N in enumerate(r["Nx"]):
                o = "" if r["order"][i] is None else f"{r['order'][i]:.2f}"
                po = "" if i == 0 else f"{math.log(pv[i - 1] / pv[i], 3):.2f}"
                lines.append(f"  {var:3s} {N:5d} {r['L2'][i]:10.3e} {o:>6s} | {pv[i]:9.2e} {po:>6s}  "
                             f"{r['L2'][i] / pv[i]:.2f}")
    log("\n".join(lines))
    try:
        os.makedirs(args.out, exist_ok=True)
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axs = plt.subplots(2, 2, figsize=(10, 7))
        for regime in regimes:
            st = finals[regime]
            v0 = paper.accuracy_vessel(regime, len(st["x"])).build()
            for ax, (lab, y) in zip(axs.flat, (("Au [m^3/s]", st["q"]), ("u [m/s]", st["u"]),
                                               ("A/A0 [-]", st["A"] / v0["A0"]), ("p [Pa]", st["p"]))):
                ax.plot(st["x"], y, label=regime)
                ax.set_ylabel(lab)
                ax.set_xlabel("x [m]")
        axs[0, 0].legend()
        fig.suptitle(f"Accuracy test, t = {paper.ACCURACY_T_END} s, Nx = {nxs[-1]}")
        fig.tight_layout()
        path = os.path.join(args.out, "accuracy.png")
        fig.savefig(path, dpi=120)
        with open(os.path.join(args.out, "accuracy_table.txt"), "w") as f:
            f.write("\n".join(lines) + "\n")
        log(f"figure: {path}")
    except Exception as exc:  # figures are a convenience; never lose the numbers
        log(f"(figure not written: {exc})")
    if args.json:
        print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
