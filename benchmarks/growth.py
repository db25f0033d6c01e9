"""How the cost grows with the number of cells and with the batch size.

    python benchmarks/growth.py [--quick]

Cells: one long SLS vessel (the paper's accuracy case, periodic) of 1k .. 1M cells.
Batch: B independent copies of a 200-cell vessel, B = 1 .. 1024.  For each point the
time per step (serial, fused and parallel modes, see core.py; batches of 8 and more also fused
in 8 SIMD lanes, Solver(lanes=8)) and the cell-stage update rate; JSON to
benchmarks/output/growth.json and the two plots to docs/growth_cells.png and
docs/growth_batch.png.
"""
import argparse
import json
from pathlib import Path


from core import MODES, time_solver   # noqa: E402  (benchmarks/ is on sys.path when run as a script)
from vesselnet.reference import paper

ROOT = Path(__file__).resolve().parents[1]
STAGES = 5          # Runge-Kutta stages per step of BPR(3,4,3), as in benchmarks/core.py
LABELS = {"serial": "serial: 1 thread, many steps per launch",
          "fused": "fused: every thread, many steps per launch",
          "parallel": "parallel: 7 launches per step",
          "lanes": "fused in 8 SIMD lanes (members per vector)"}
LANES = 8


def time_per_step(vessels, mode):
    """Seconds per step (benchmarks/core.py's timer), with fewer steps on big meshes; mode
    'lanes': fused, the vessels as members packed LANES per vector."""
    cells = sum(v.ncells for v in vessels)
    steps = max(4, min(200, int(2e6 / cells)))
    kw = dict(members=len(vessels), lanes=LANES) if mode == "lanes" else {}
    r = time_solver(vessels, "fused" if mode == "lanes" else mode, steps, **kw)
    return r["us_per_step"] * 1e-6


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--plot-only", action="store_true", help="redraw from benchmarks/output/growth.json")
    ap.add_argument("--only", choices=("cells", "batch"),
                    help="measure one curve, keep the other from benchmarks/output/growth.json")
    args = ap.parse_args()
    if args.plot_only:
        out = json.loads((ROOT / "benchmarks" / "output" / "growth.json").read_text())
        for row in out["cells"]:
            for mode in MODES:
                row[f"{mode}_cell_stage_per_s"] = row["cells"] * STAGES / row[f"{mode}_s_per_step"]
        plot(out)
        return
    cells = [1000, 10000, 100000] if args.quick else [1000, 3000, 10000, 30000, 100000, 300000, 1000000]
    batches = [1, 4, 8, 16, 64] if args.quick else [1, 4, 8, 16, 64, 256, 1024]
    out = {"cells": [], "batch": []}
    saved = ROOT / "benchmarks" / "output" / "growth.json"
    if args.only:
        if not saved.exists():
            raise SystemExit(f"--only keeps the other curve from {saved}: run without --only first")
        out.update({k: v for k, v in json.loads(saved.read_text()).items() if k != args.only})
        cells = cells if args.only == "cells" else []
        batches = batches if args.only == "batch" else []
    for n in cells:
        row = {"cells": n}
        for mode in MODES:
            tps = time_per_step([paper.accuracy_vessel("SLS", n)], mode)
            row[f"{mode}_s_per_step"] = tps
            row[f"{mode}_cell_stage_per_s"] = n * STAGES / tps
        out["cells"].append(row)
        print(row, flush=True)
    for b in batches:
        row = {"members": b, "cells": 200 * b}
        for mode in MODES + (("lanes",) if b % LANES == 0 else ()):
            tps = time_per_step([paper.accuracy_vessel("SLS", 200) for _ in range(b)], mode)
            row[f"{mode}_s_per_step"] = tps
            row[f"{mode}_member_steps_per_s"] = b / tps
        out["batch"].append(row)
        print(row, flush=True)
    (ROOT / "benchmarks" / "output").mkdir(parents=True, exist_ok=True)
    (ROOT / "benchmarks" / "output" / "growth.json").write_text(json.dumps(out, indent=1))
    plot(out)


def plot(out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    for key, xkey, ylab, fname in (("cells", "cells", "cell-stage updates / s", "growth_cells.png"),
                                   ("batch", "members", "member steps / s", "growth_batch.png")):
        fig, ax = plt.subplots(figsize=(5.5, 4))
        x = [r[xkey] for r in out[key]]
        for mode in MODES + (("lanes",) if key == "batch" else ()):
            col = f"{mode}_cell_stage_per_s" if key == "cells" else f"{mode}_member_steps_per_s"
            pts = [(xx, r[col]) for xx, r in zip(x, out[key]) if col in r]
            ax.loglog(*zip(*pts), "o-", label=LABELS[mode])
        ax.set(xlabel="cells" if key == "cells" else "members (200 cells each)", ylabel=ylab,
               title=f"vesselnet, {'one vessel' if key == 'cells' else 'batch of vessels'} (2-core CPU)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(ROOT / "docs" / fname, dpi=110)
        plt.close(fig)
    print("written benchmarks/output/growth.json, docs/growth_cells.png, docs/growth_batch.png")


if __name__ == "__main__":
    main()
