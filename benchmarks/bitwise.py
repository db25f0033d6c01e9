"""Bit-for-bit guard for refactoring: SHA-256 checksums of the probe arrays of fixed runs.

Run it on two checkouts (before and after a change) and compare the printed JSON:

    python benchmarks/bitwise.py > before.json        # on the old commit
    python benchmarks/bitwise.py > after.json         # on the new one
    diff before.json after.json                       # empty: the same numbers, bit for bit

Runs: Boileau B4 (2 cycles), B2 with the SLS wall (2 cycles), ADAN56 at dx = 1 cm (1 cycle),
each in the default mode and in serial mode, and an 8-member B4 ensemble in SIMD lanes
(2 cycles). The checksum covers the raw bytes of t, A, Q, P of every recorded point (and the
ensemble's summary rows), so any change in the last bit shows.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
NETWORKS = os.path.join(HERE, "..", "networks")

RUNS = (("B4", "boileau_b4_aortic_bifurcation.json", 2, None),
        ("B2-SLS", "boileau_b2_carotid_sls.json", 2, None),
        ("ADAN56-dx1cm", "adan56.json", 1, 0.01))


def _digest(arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a, dtype=np.float64)
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


INPUTS = {"stiffness", "radius", "length", "R", "C", "period", "stroke_volume", "tau_r",
          "contractility", "aortic_valve_R", "venous_C"}


def run_checksums(modes=("auto", "serial"), ensemble=True) -> dict:
    import vesselnet as vn
    out = {}
    for name, fname, cycles, dx in RUNS:
        net = vn.load_network(os.path.join(NETWORKS, fname))
        for mode in modes:
            res = vn.simulate(net, cycles=cycles, dx=dx, mode=mode)
            arrs = [res.t] + [res._data[k] for k in ("A", "Q", "P")]
            out[f"{name}/{mode}"] = _digest(arrs)
    if ensemble:
        net = vn.load_network(os.path.join(NETWORKS, "boileau_b4_aortic_bifurcation.json"))
        variants = [{"name": f"v{k}", "stiffness": 0.8 + 0.05 * k, "R": 1.1 - 0.03 * k}
                    for k in range(8)]
        ens = vn.simulate_ensemble(net, variants, cycles=2, waveforms=True)
        # the rows' outputs (not the variants' input scalings, whose list grows)
        rows = [[float(v) for k, v in sorted(r.items()) if isinstance(v, float) and k not in INPUTS]
                for r in ens.rows]
        wf = [np.asarray(w[p]) for m, w in sorted(ens.waveforms.items()) for p in sorted(w)]
        out["B4-ensemble8/lanes"] = _digest([np.array(r) for r in rows] + wf)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="default mode only, no ensemble")
    a = ap.parse_args(argv)
    res = run_checksums(modes=("auto",) if a.quick else ("auto", "serial"), ensemble=not a.quick)
    json.dump(res, sys.stdout, indent=1, sort_keys=True)
    print()


if __name__ == "__main__":
    main()
