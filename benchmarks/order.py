"""What limits the observed order of convergence on a network: the kinks of its inflow.

    python benchmarks/order.py [--network adan56] [--dx 0.02 0.01 0.005] [--ref-dx 0.0025]
                               [--cycles 12] [--harmonics 18] [--threads 0]

The network runs at every dx of `--dx` and at `--ref-dx` with three inflows: its own (the
file's samples joined by straight lines, as the solver reads them by default: the slope
jumps at every sample), the same samples read by `"interpolation": "pchip"` (a continuous
slope, the same steep upstroke; docs/network-format.md) and that inflow made smooth (its
Fourier series up to `--harmonics`, each harmonic k weighted by the Lanczos factor
sinc(k / (K + 1)) so that the truncation does not ring, resampled at 1 ms; the same mean
flow).  Each run is compared with the
reference of its own inflow (benchmarks/accuracy.py's error: RMS of the last cycle's
pressure minus the reference's over the reference's pulse pressure, median and worst over
the probes), and the observed order between successive meshes is log(e1 / e2) / log(dx1 /
dx2).  Single rate, so that only the mesh changes.

ADAN56 (docs/performance.md): with its own inflow the order is 1.3-1.7 at these meshes;
with the smooth one the errors are 2.4-8 times smaller and the order 1.8-2.9: the corners
of the piecewise-linear inflow and its steep upstroke, not the scheme, hold the order down
(a corner is smeared over a few cells wherever it travels).

JSON to benchmarks/output/order.json (--out), a table on stdout.
"""
import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from accuracy import errors, run_one        # noqa: E402  (benchmarks/ is on sys.path)
from machine_info import cpu_model          # noqa: E402

SAMPLES = 1000                              # the smooth inflow's samples per period


def pchip_inflow(data: dict) -> dict:
    """The network file's dict with every flow inlet's table read by pchip."""
    out = json.loads(json.dumps(data))
    for inlet in out["inlets"]:
        if inlet.get("type", "flow") == "flow" and "t" in inlet.get("waveform", {}):
            inlet["waveform"]["interpolation"] = "pchip"
    return out


def smooth_inflow(data: dict, harmonics: int) -> dict:
    """The network file's dict with every flow inlet's waveform replaced by its Lanczos-
    smoothed Fourier series up to `harmonics` (module docstring)."""
    out = json.loads(json.dumps(data))
    for inlet in out["inlets"]:
        wf = inlet.get("waveform", {})
        if inlet.get("type", "flow") != "flow" or "t" not in wf:
            continue
        T = float(inlet["period"]) * {"s": 1.0, "ms": 1e3}[wf.get("t_unit", "s")]
        t = np.asarray(wf["t"], float)
        q = np.asarray(wf["q"], float)
        fine = np.linspace(0.0, T, 8 * SAMPLES, endpoint=False)
        F = np.fft.rfft(np.interp(fine, t, q, period=T))
        k = np.arange(F.size)
        F *= np.where(k <= harmonics, np.sinc(k / (harmonics + 1.0)), 0.0)
        qs = np.fft.irfft(F, n=fine.size)[::8]
        ts = fine[::8]
        wf.update(t=ts.tolist() + [T], q=qs.tolist() + [float(qs[0])])   # units kept
        wf.pop("interpolation", None)
    return out


def orders(dxs, errs):
    """Observed order between successive meshes (median errors)."""
    return [float(np.log(e1 / e2) / np.log(d1 / d2))
            for d1, d2, e1, e2 in zip(dxs, dxs[1:], errs, errs[1:])]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--network", default="adan56")
    ap.add_argument("--dx", type=float, nargs="+", default=[0.02, 0.01, 0.005])
    ap.add_argument("--ref-dx", type=float, default=0.0025)
    ap.add_argument("--cycles", type=int, default=12)
    ap.add_argument("--harmonics", type=int, default=18)
    ap.add_argument("--threads", type=int, default=0, help="0: the default threads")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "output" / "order.json"))
    args = ap.parse_args()
    import vesselnet as vn
    net = vn.load_network(args.network)
    report = {"cpu": cpu_model(), "cpus": os.cpu_count(), "network": args.network,
              "cycles": args.cycles, "ref_dx_m": args.ref_dx, "harmonics": args.harmonics,
              "inflows": {}}
    dxs = sorted(args.dx, reverse=True)
    with tempfile.TemporaryDirectory() as tmp:
        sources = [("file", args.network)]
        for label, data in (("pchip", pchip_inflow(net.data)),
                            ("smooth", smooth_inflow(net.data, args.harmonics))):
            path = Path(tmp) / f"{Path(args.network).stem}_{label}.json"
            path.write_text(json.dumps(data))
            sources.append((label, str(path)))
        for label, source in sources:
            ref, _ = run_one(source, args.ref_dx, args.threads, args.cycles, tmp)
            rows = []
            for dx in dxs:
                samples, info = run_one(source, dx, args.threads, args.cycles, tmp)
                e = errors(samples["P"], ref["P"])
                rows.append({"dx_m": dx, "cells": info["cells"], "error": e})
                print(f"{args.network} {label:6s} inflow  dx {dx * 100:5.2f} cm  "
                      f"{info['cells']:5d} cells  P error median {100 * e['median']:.3f}% "
                      f"worst {100 * e['worst']:.3f}%", flush=True)
            o = orders(dxs, [r["error"]["median"] for r in rows])
            print(f"{args.network} {label:6s} inflow  observed orders "
                  + ", ".join(f"{x:.2f}" for x in o), flush=True)
            report["inflows"][label] = {"runs": rows, "orders_median": o}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(report, indent=1))
    print(f"-> {args.out}")


if __name__ == "__main__":
    main()
