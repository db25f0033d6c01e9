"""Command line: ``vesselnet info`` and ``vesselnet riemann RPk``.

Exit codes: 0 success; 1 a run failed (non-physical state); 2 bad input or usage.
"""
from __future__ import annotations

import argparse
import json
import sys


def _info(args):
    import taichi as ti

    from . import __version__, backend
    arch = backend.init(args.arch)
    print(f"vesselnet {__version__}  (taichi {'.'.join(map(str, ti.__version__))}, arch {arch}, f64)")
    return 0


def _riemann(args):
    import numpy as np

    from . import backend, paper
    from .solver import Solver
    backend.init(args.arch)
    if args.problem not in paper.RP_DATA:
        raise ValueError(f"unknown Riemann problem {args.problem!r}; choose from {sorted(paper.RP_DATA)}")
    case = "" if args.problem == "RP1" else args.case
    s = Solver(paper.rp_vessel(args.problem, case, args.ncells), weno_eps=1e-14)
    info = s.run(paper.RP_DATA[args.problem]["t_end"])
    st = s.state()
    out = {"problem": args.problem, "case": case, "ncells": args.ncells, "steps": info.steps,
           "wall_s": info.wall_s}
    if args.problem != "RP1" and case == "a":
        Ae, ue, pe = paper.rp_exact_cell_averages(args.problem, args.ncells)
        out["L1"] = {"A": paper.relative_l1(st["A"], Ae), "u": paper.relative_l1(st["u"], ue),
                     "p": paper.relative_l1(st["p"], pe)}
    elif args.problem == "RP1":
        v = s.vessels[0]
        out["max_abs_u"] = float(np.max(np.abs(st["u"])))
        out["max_rel_dp"] = float(np.max(np.abs(st["p"] - v["p"]) / v["p"]))
    if args.json:
        print(json.dumps(out))
    else:
        print(f"{args.problem}{case}: Nx = {args.ncells}, {info.steps} steps, {info.wall_s:.2f} s")
        for k, v in out.items():
            if isinstance(v, dict):
                print(f"  {k}: " + ", ".join(f"{a} {b:.3e}" for a, b in v.items()))
            elif k.startswith("max"):
                print(f"  {k}: {v:.3e}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="vesselnet", description="1D blood flow with viscoelastic walls")
    ap.add_argument("--arch", choices=["cpu", "cuda"], default=None, help="Taichi backend (default cpu)")
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("info", help="versions and backend")
    p.set_defaults(func=_info)
    p = sub.add_parser("riemann", help="run a Riemann problem of the paper (Tables 2-3)")
    p.add_argument("problem", help="RP1 .. RP5")
    p.add_argument("--case", default="a", choices=["a", "b", "c"])
    p.add_argument("--ncells", type=int, default=100)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_riemann)
    args = ap.parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:
        print(f"vesselnet: error: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:      # SimulationError
        print(f"vesselnet: run failed: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
