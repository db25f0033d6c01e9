"""Section 5.2 of Bertaglia & Pareschi: five Riemann problems (Tables 2 and 3).

RP1: blood at rest across a jump of A0, E0, Einf, p0 (well-balancing), errors at t = 0.1 s.
RP2-RP5: cases (a) elastic, (b) and (c) viscoelastic, Nx = 100, plotted against the exact
elastic solution (examples/paper/output/RPk.png); case (a) L1 errors against the exact
solution for Nx = 100, 400, 1600.  WENO eps = 1e-14 as in the paper.

    python examples/paper/riemann.py [--quick] [--json] [--out DIR]

--quick stops the L1 study at Nx = 400.  --json prints one JSON object:
{"RP1": {"L2": {"A": x, "Au": x, "p": x}},
 "RP2".."RP5": {"a": {"L1": {"100"|"400"|"1600": {"A": x, "u": x, "p": x}}}}}

Error measures: RP1 relative L2 of A and p against the initial (rest) state; for Au, whose
rest value is 0, the L2 norm of Au divided by that of A c (the flow-rate scale of a wave).
RP2-RP5 relative L1 = sum |v - v_exact| / sum |v_exact| over cells, with exact cell averages.
"""
import argparse
import json
import os
import sys
import time

import numpy as np

import vesselnet as vn
from vesselnet import tubelaw
from vesselnet.reference import paper

EPS = 1e-14


def run(name, case, ncells):
    s = vn.Solver(paper.rp_vessel(name, case, ncells), weno_eps=EPS)
    info = s.run(paper.RP_DATA[name]["t_end"])
    return s, info


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "output"))
    args = ap.parse_args(argv)
    log = (lambda *a: print(*a, file=sys.stderr)) if args.json else print
    result = {}
    # --- RP1: well-balancing
    s, info = run("RP1", "", 100)
    v = s.vessels[0]
    st = s.state()
    c = tubelaw.wave_speed(v["A"], v["A0"], v["K0"], v["m"], v["n"], v["rho"])
    l2 = lambda a, b: float(np.sqrt(np.sum((a - b) ** 2) / np.sum(b ** 2)))
    rp1 = {"A": l2(st["A"], v["A"]), "Au": float(np.sqrt(np.sum(st["q"] ** 2) / np.sum((v["A"] * c) ** 2))),
           "p": l2(st["p"], v["p"])}
    result["RP1"] = {"L2": rp1, "steps": info.steps}
    log(f"RP1 (blood at rest, t = 0.1 s, {info.steps} steps): relative L2 errors "
        f"A {rp1['A']:.3e}, Au {rp1['Au']:.3e}, p {rp1['p']:.3e}   (paper: 1.84e-17, 3.41e-17, 8.57e-17)")
    # --- RP2..RP5
    nxs = [100, 400] if args.quick else [100, 400, 1600]
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        os.makedirs(args.out, exist_ok=True)
    except Exception as exc:
        plt = None
        log(f"(figures not written: {exc})")
    for name in ("RP2", "RP3", "RP4", "RP5"):
        d = paper.RP_DATA[name]
        entry = {"a": {"L1": {}}}
        for N in nxs:
            t0 = time.perf_counter()
            s, info = run(name, "a", N)
            st = s.state()
            Ae, ue, pe = paper.rp_exact_cell_averages(name, N)
            err = {"A": paper.relative_l1(st["A"], Ae), "u": paper.relative_l1(st["u"], ue),
                   "p": paper.relative_l1(st["p"], pe)}
            entry["a"]["L1"][str(N)] = err
            log(f"{name}(a) Nx = {N:5d}: L1 A {err['A']:.3e}  u {err['u']:.3e}  p {err['p']:.3e}"
                f"   ({info.steps} steps, {time.perf_counter() - t0:.1f} s)")
        result[name] = entry
        if plt is not None:
            fig, axs = plt.subplots(2, 2, figsize=(10, 7))
            sol = paper.rp_exact(name)
            xf = np.linspace(0, d["L"], 2001)
            Ax, ux, px = sol.sample((xf - d["x0"]) / d["t_end"])
            A0x = np.where(xf < d["x0"], d["A0"][0], d["A0"][1]) * 1e-6
            for case, style in (("a", "o"), ("b", "s"), ("c", "^")):
                s, _ = run(name, case, 100)
                st = s.state()
                A0c = s.vessels[0]["A0"]
                for ax, y in zip(axs.flat, (st["q"] * 1e6, st["u"], st["A"] / A0c, st["p"] / paper.MMHG)):
                    ax.plot(st["x"], y, style, ms=3, mfc="none", label=f"case ({case})")
            for ax, y, lab in zip(axs.flat, (Ax * ux * 1e6, ux, Ax / A0x, px / paper.MMHG),
                                  ("Au [ml/s]", "u [m/s]", "A/A0 [-]", "p [mmHg]")):
                ax.plot(xf, y, "k-", lw=1, label="exact (elastic)")
                ax.set_ylabel(lab)
                ax.set_xlabel("x [m]")
            axs[0, 0].legend(fontsize=8)
            fig.suptitle(f"{name}, t = {d['t_end']} s, Nx = 100")
            fig.tight_layout()
            fig.savefig(os.path.join(args.out, f"{name}.png"), dpi=110)
            plt.close(fig)
    if plt is not None:
        log(f"figures in {args.out}")
    if args.json:
        print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
