"""Does every bundled network run on every mesh at the CFL numbers users take?

    python benchmarks/stability.py [--networks adan56 pwdb116 ...] [--pulse 10 20 30 60]
                                   [--cfl 0.9 1.0] [--cycles 1] [--single-rate]

Multirate stepping couples vessels of different rates at their nodes and puts each mixed
node's mass imbalance right after every macro step (kernels/multirate.py); twice a mesh
found by running (PWDB-116 at 60 cells per wavelength, a split join at dx = 5 cm) made
that correction unstable where single-rate stepping ran.  This sweep runs each network
(default: every bundled network with vessels) on the pulse mesh at each N of --pulse and
on the file's own mesh, at each CFL, for --cycles heart beats, multirate where it
applies (the default stepping, "auto") or single rate, and records whether it ran: a
failure keeps the solver's message (vessel, position and time, or the node and its
residual).  All runs share one process
(the kernels compile once).  JSON to benchmarks/output/stability.json (--out), one line
per run on stdout; the exit status is 1 when any run failed.
"""
import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from machine_info import cpu_model          # noqa: E402  (benchmarks/ is on sys.path)


def sweep_networks() -> list:
    """The bundled networks that have 1D vessels (a 0D-only model has no mesh)."""
    from vesselnet.bundled import network_names
    import vesselnet as vn
    return [n for n in network_names() if vn.load_network(n).vessel_ids]


def run_case(vn, name: str, pulse, cfl: float, cycles: int, multirate: bool) -> dict:
    """One run: {"ok", "error" (the failure's message) , "t_fail", cells, cell-steps}."""
    kw = {} if pulse is None else {"cells_per_wavelength": pulse}
    row = {"network": name, "mesh": "file" if pulse is None else f"pulse {pulse:g}",
           "cfl": cfl, "stepping": "multi" if multirate else "single"}
    t0 = time.perf_counter()
    try:
        res = vn.simulate(name, cycles=cycles, cfl=cfl, multirate="auto" if multirate else False,
                          until_periodic=False, **kw)
    except vn.SimulationError as exc:
        row.update(ok=False, error=str(exc), t_fail=exc.t)
    else:
        s = res.summary
        mr = s.get("multirate") or {}
        row.update(ok=True, cells=s["cells"], multirate=bool(mr.get("on")),
                   cell_steps_per_cycle=mr.get("cell_steps_per_cycle",
                                               s["cells"] * s["steps_per_cycle"]))
    row["wall_s"] = round(time.perf_counter() - t0, 2)
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--networks", nargs="+", default=None)
    ap.add_argument("--pulse", type=float, nargs="+", default=[10.0, 20.0, 30.0, 45.0, 60.0])
    ap.add_argument("--no-file-mesh", action="store_true", help="skip the files' own meshes")
    ap.add_argument("--cfl", type=float, nargs="+", default=[0.9, 1.0])
    ap.add_argument("--cycles", type=int, default=1)
    ap.add_argument("--single-rate", action="store_true")
    ap.add_argument("--threads", type=int, default=1, help="0: the default threads")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "output" / "stability.json"))
    args = ap.parse_args()
    from vesselnet import backend
    backend.init("cpu", threads=args.threads or None)
    import vesselnet as vn
    names = args.networks or sweep_networks()
    meshes = ([] if args.no_file_mesh else [None]) + list(args.pulse)
    report = {"cpu": cpu_model(), "cpus": os.cpu_count(), "cycles": args.cycles,
              "stepping": "single" if args.single_rate else "multi", "runs": []}
    for name in names:
        for pulse in meshes:
            for cfl in args.cfl:
                row = run_case(vn, name, pulse, cfl, args.cycles, not args.single_rate)
                report["runs"].append(row)
                what = "ok" if row["ok"] else "FAILED: " + row["error"].splitlines()[0]
                print(f"{name:32s} {row['mesh']:10s} CFL {cfl:<4g} {what} ({row['wall_s']} s)",
                      flush=True)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=1))
    failed = [r for r in report["runs"] if not r["ok"]]
    print(f"{len(report['runs']) - len(failed)} ran, {len(failed)} failed -> {args.out}")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
