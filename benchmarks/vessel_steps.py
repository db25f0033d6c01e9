"""The time step each vessel would take on its own, over a periodic cycle: what one global
step costs, and what per-vessel time steps (issue 21) could save.

    python benchmarks/vessel_steps.py [NETWORK] [--dx 0.04 0.02 0.01] [--cycles 6]

For each mesh the network runs `cycles` cycles; over the last one, every `every` steps,
each vessel's own CFL step (solver/timestep.vessel_time_steps on the current state) is
taken, and its minimum over the cycle kept.  Reported per mesh: the global step's steps
per cycle (the run's), the vessels that set it, and the cell-steps per cycle of three
schemes against one global step: every vessel at its own step (an upper bound of any
local time stepping), and steps in powers of two of the global one (dt_v = 2^k dt, the
usual multirate layout).  Then the same network runs `cycles` cycles multirate (what
`vesselnet run` does by default): its base steps and macro steps per cycle, each vessel's
steps per cycle and the cell-steps it took against one global step.
JSON to benchmarks/output/vessel_steps_<network>.json.
"""
import argparse
import json
from pathlib import Path

import numpy as np

import vesselnet as vn
from vesselnet.names import slug
from vesselnet.solver.timestep import vessel_time_steps

ROOT = Path(__file__).resolve().parents[1]


def one_mesh(name: str, dx: float, cycles: int, every: int = 20) -> dict:
    net = vn.load_network(name)
    mr = vn.simulate(net, cycles=cycles, dx=dx, multirate=True).summary
    sol = net.build_solver(dx=dx)
    T = net.period
    sol.run((cycles - 1) * T)
    steps0, t0 = sol.steps, sol.t
    own = np.full(len(sol.vessels), np.inf)
    while sol.t < t0 + T - 1e-12:
        sol.step(every)
        built = []
        for k, v in enumerate(sol.vessels):
            s = sol.state(k)
            built.append(dict(v, A=s["A"], q=s["q"]))
        own = np.minimum(own, vessel_time_steps(built, sol.cfl, sol.nu, sol.joins))
    steps = (sol.steps - steps0) * T / (sol.t - t0)
    dt_global = T / steps
    cells = np.array([v["ncells"] for v in sol.vessels], float)
    own_steps = T / own
    k = np.floor(np.log2(np.maximum(own / own.min(), 1.0)))
    p2_steps = steps / 2.0 ** k
    names = [v["name"] for v in sol.vessels]
    order = np.argsort(own)
    return {
        "dx_m": dx, "cells": int(cells.sum()), "steps_per_cycle": round(steps),
        "dt_global_s": dt_global,
        "pace_setters": [{"vessel": names[i], "cells": int(cells[i]),
                          "length_m": float(sol.vessels[i]["length"]),
                          "own_dt_s": float(own[i])} for i in order[:5]],
        "cell_steps_per_cycle": float(cells.sum() * steps),
        "ratio_own_step": float(np.sum(cells * own_steps) / (cells.sum() * steps)),
        "ratio_powers_of_two": float(np.sum(cells * p2_steps) / (cells.sum() * steps)),
        "levels": {int(lv): int(np.sum(k == lv)) for lv in np.unique(k)},
        "multirate": {"base_steps_per_cycle": mr["steps_per_cycle"],
                      "macro_steps_per_cycle": mr["steps_per_cycle"]
                      / mr["multirate"]["base_steps_per_macro_step"],
                      "vessels_per_rate": mr["multirate"]["vessels_per_rate"],
                      "cell_steps_per_cycle": mr["multirate"]["cell_steps_per_cycle"],
                      "ratio_to_global_step": mr["multirate"]["cell_steps_per_cycle"]
                      / float(cells.sum() * steps),
                      "steps_per_cycle": mr["multirate"]["steps_per_cycle"]},
        "per_vessel": {names[i]: {"cells": int(cells[i]), "own_dt_s": float(own[i]),
                                  "own_steps_per_cycle": float(own_steps[i]),
                                  "level": int(k[i])} for i in range(len(names))},
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("network", nargs="?", default="adan56")
    ap.add_argument("--dx", type=float, nargs="+", default=[0.04, 0.02, 0.01])
    ap.add_argument("--cycles", type=int, default=4)
    args = ap.parse_args()
    out = {"network": args.network, "meshes": {}}
    for dx in args.dx:
        r = one_mesh(args.network, dx, args.cycles)
        out["meshes"][str(dx)] = r
        lead = ", ".join(f"{p['vessel']} ({1e3 * p['length_m']:.1f} mm, {p['cells']} cells)"
                         for p in r["pace_setters"][:3])
        print(f"{args.network} dx {dx}: {r['cells']} cells, {r['steps_per_cycle']} steps/cycle "
              f"(set by {lead}); cell-steps with every vessel at its own step "
              f"{r['ratio_own_step']:.2f}, in powers of two {r['ratio_powers_of_two']:.2f} "
              f"of one global step; levels {r['levels']}; multirate run: "
              f"{r['multirate']['base_steps_per_cycle']:.0f} base / "
              f"{r['multirate']['macro_steps_per_cycle']:.0f} macro steps per cycle, rates "
              f"{r['multirate']['vessels_per_rate']}, cell-steps "
              f"{r['multirate']['ratio_to_global_step']:.2f}", flush=True)
    path = ROOT / "benchmarks" / "output" / f"vessel_steps_{slug(args.network)}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=1))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
