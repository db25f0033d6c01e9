"""Where a network's error comes from: the pulse mesh refined in one group of vessels at a
time, and meshes weighted by the share of the flow each vessel carries.

    python benchmarks/error_sources.py [--network adan56] [--pulse 21] [--weighted 16 17]
                                       [--ref-dx 0.0025] [--cycles 12] [--threads 1]

The network is meshed by the pulse rule at N cells per wavelength (network/mesh.py), then
each group's vessels get twice their cells, one group at a time:

- trunk: the vessels that carry at least TRUNK of the inflow (on an open tree from one
  inlet: the outlets' conductance 1 / (R1 + R2) downstream of the vessel over the whole;
  on ADAN56 the 15 aortic segments), the path every site's pulse takes; and its short
  (at most SHORT cells: the segments between close branches, whose own steps set the
  base step) and long vessels apart;
- short: the other vessels of at most SHORT cells;
- rest: the others.

"weighted N'": every vessel at N'(1 + f) cells per wavelength, f its share of the flow.
Each run steps multirate (the product's default) and is compared with a single-rate run at
`--ref-dx` (benchmarks/accuracy.py's error: RMS of the last cycle's pressure minus the
reference's over its pulse pressure, median and worst over the probes, and per probe);
cell-steps per cycle give the cost.  JSON to benchmarks/output/error_sources.json (--out),
a table on stdout.
"""
import argparse
import copy
import json
import os
import sys
import tempfile
from pathlib import Path

import networkx as nx

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from accuracy import errors, run_one        # noqa: E402  (benchmarks/ is on sys.path)
from machine_info import cpu_model          # noqa: E402

TRUNK = 0.25      # share of the inflow a trunk vessel carries at least
SHORT = 3         # cells of a short vessel at most


def flow_shares(data: dict) -> dict:
    """{vessel id: the share of the outlets' conductance downstream of it} (an open tree)."""
    G = nx.DiGraph()
    for v in data["vessels"]:
        G.add_edge(v["from"], v["to"])
    cond = {}
    for o in data.get("outlets", []):
        R = float(o.get("R1", 0.0)) + float(o.get("R2", 0.0))
        if R > 0.0:
            cond[o["node"]] = cond.get(o["node"], 0.0) + 1.0 / R
    total = sum(cond.values())
    if not total:
        raise SystemExit("error_sources.py needs outlets with R1 + R2 > 0 (an open tree)")
    return {v["id"]: sum(cond.get(n, 0.0) for n in nx.descendants(G, v["to"]) | {v["to"]})
            / total for v in data["vessels"]}


def with_cells(net, cells: dict) -> dict:
    """The network's description with these cells per vessel (and no other mesh rule)."""
    data = copy.deepcopy(net.data)
    for v in data["vessels"]:
        v.pop("dx", None)
        v["ncells"] = int(cells[v["id"]])
    data.get("simulation", {}).pop("dx", None)
    return data


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--network", default="adan56")
    ap.add_argument("--pulse", type=float, default=21.0)
    ap.add_argument("--weighted", type=float, nargs="*", default=[16.0, 17.0])
    ap.add_argument("--ref-dx", type=float, default=0.0025)
    ap.add_argument("--cycles", type=int, default=12)
    ap.add_argument("--threads", type=int, default=1, help="0: the default threads")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "output" / "error_sources.json"))
    args = ap.parse_args()
    from vesselnet import backend
    backend.init("cpu", threads=1)
    import vesselnet as vn
    net = vn.load_network(args.network)
    share = flow_shares(net.data)

    def pulse_cells(N):
        vessels, _j, _n = net.pulse_meshed(N).build_parts()
        return {vid: v.ncells for vid, v in zip(net.vessel_ids, vessels)}
    base = pulse_cells(args.pulse)
    trunk = [k for k in base if share[k] >= TRUNK]
    groups = {"trunk": trunk,
              "trunk, short": [k for k in trunk if base[k] <= SHORT],
              "trunk, long": [k for k in trunk if base[k] > SHORT],
              "short": [k for k in base if base[k] <= SHORT and share[k] < TRUNK]}
    groups["rest"] = [k for k in base if k not in trunk + groups["short"]]
    meshes = [(f"pulse {args.pulse:g}", base, [])]
    for g, members in groups.items():
        meshes.append((f"{g} x2", {k: base[k] * (2 if k in members else 1) for k in base}, members))
    for Nw in args.weighted:         # each vessel at N'(1 + f) cells per wavelength
        cells = {k: pulse_cells(Nw * (1.0 + share[k]))[k] for k in base}
        meshes.append((f"weighted {Nw:g}", cells, []))
    report = {"cpu": cpu_model(), "cpus": os.cpu_count(), "network": args.network,
              "pulse": args.pulse, "cycles": args.cycles, "ref_dx_m": args.ref_dx,
              "trunk_share": TRUNK, "short_cells": SHORT, "groups": groups, "runs": []}
    with tempfile.TemporaryDirectory() as tmp:
        ref, _ = run_one(args.network, args.ref_dx, args.threads, args.cycles, tmp)
        for k, (label, cells, members) in enumerate(meshes):
            path = Path(tmp) / f"mesh{k}.json"
            path.write_text(json.dumps(with_cells(net, cells)))
            samples, info = run_one(str(path), "file:", args.threads, args.cycles, tmp,
                                    stepping="multi")
            e = errors(samples["P"], ref["P"])
            report["runs"].append({"mesh": label, "vessels_refined": members,
                                   "cells": info["cells"],
                                   "cell_steps_per_cycle": info["cell_steps_per_cycle"],
                                   "error": e, "probes": samples["names"]})
            print(f"{args.network} {label:18s} {info['cells']:5d} cells "
                  f"{info['cell_steps_per_cycle'] / 1e3:7.0f}k cell-steps/cycle  P error median "
                  f"{100 * e['median']:.3f}% worst {100 * e['worst']:.3f}%", flush=True)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=1))
    print(f"-> {args.out}")


if __name__ == "__main__":
    main()
