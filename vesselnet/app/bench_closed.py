"""``vesselnet bench closed-loop``: the closed-loop figures.

  regazzoni2020        the pure 0D loop against the independent `circulation` package
                       (Regazzoni2020, the same parameters, forward Euler at dt = 2e-5 s):
                       RMS difference over the 10th beat of every pressure and volume,
                       relative to its range
  adan56_closed_loop   the ADAN56 tree in Regazzoni's loop, run until periodic (0.5 mmHg):
                       blood volume drift, beats, cardiac output, stroke volume, ejection
                       fraction, aortic root pressures, and the emergent aortic root flow
                       against ADAN56's published inflow (mean, peak, ejection time)
"""
from __future__ import annotations

import json
import logging

import numpy as np

from ..units import MMHG

PARTS = ("LA", "LV", "RA", "RV", "AR_SYS", "VEN_SYS", "AR_PUL", "VEN_PUL")
CIRC_DT, CIRC_DT_EVAL = 2e-5, 1e-3


def regazzoni(beats: int = 10) -> dict:
    """RMS differences (relative to the range) against the circulation package."""
    from ..run.simulate import simulate
    res = simulate("regazzoni2020", cycles=beats)
    try:
        from circulation.regazzoni2020 import Regazzoni2020
    except ImportError:
        return {"error": "the circulation package is not installed (pip install circulation)"}
    logging.getLogger("circulation").setLevel(logging.WARNING)
    T = res.summary["period_s"]
    import tempfile
    from pathlib import Path
    # the package writes its output files into a folder (results-regazzoni/ in the working
    # folder by default): a temporary one, gone after the comparison
    with tempfile.TemporaryDirectory(prefix="vesselnet-circulation-") as tmp:
        r = Regazzoni2020(outdir=Path(tmp)).solve(T=beats * T, dt=CIRC_DT, dt_eval=CIRC_DT_EVAL)
    # the package stores the state after step i, at time (i + 1) dt, under times_eval[k]
    t_ref = np.asarray(r["time"], float)
    t_ref = np.where(t_ref > 0, t_ref - CIRC_DT_EVAL + CIRC_DT, 0.0)
    t = res.t + (beats - 1) * T
    out = {"p_rms_rel": {}, "V_rms_rel": {}}
    for name in PARTS:
        for q, unit in (("p", MMHG), ("V", 1e-6)):
            key = f"{q}_{name}"
            if key not in r:
                continue
            ref = np.interp(t, t_ref, np.asarray(r[key], float))
            _, ours = res.lumped(name, q)
            out[f"{q}_rms_rel"][name] = float(np.sqrt(np.mean((ours / unit - ref) ** 2))
                                              / (ref.max() - ref.min()))
    return out


def inflow_shape(t, Q, period) -> dict:
    """Mean [mL/s], peak [mL/s] and ejection time [s] (flow above 1% of its peak) of an
    aortic root flow over one beat."""
    Q = np.asarray(Q) * 1e6
    dt = period / len(Q)
    return {"mean_mL_s": float(Q.mean()), "peak_mL_s": float(Q.max()),
            "ejection_s": float(np.sum(Q > 0.01 * Q.max()) * dt),
            "SV_mL": float(Q.sum() * dt)}


def adan56_closed_loop(*, dx=None, max_beats: int = 40, tol: float = 0.5) -> dict:
    from ..network import load_network
    from ..run.simulate import simulate
    net = load_network("adan56_closed_loop")
    res = simulate(net, cycles=max_beats, until_periodic=True, tol_mmHg=tol, dx=dx, progress=True)
    s = res.summary
    root = net.data["vessels"][0]["id"]
    _, P = res.probe(root, "P", 0.0)
    _, Q = res.probe(root, "Q", 0.0)
    lv = s["heart"]["LV"]
    ref = load_network("adan56")
    tr, qr, Tr = ref.inlet_waveform()
    ref_grid = np.linspace(0, Tr, 1000, endpoint=False)
    out = {"volume_drift": s["blood_volume_drift"], "beats": s["cycles"],
           "periodic": s["periodic"], "last_change_mmHg": s["change_mmHg"][-1],
           "CO_L_min": lv["CO_L_min"], "SV_mL": lv["SV_mL"], "EF": lv["EF"],
           "P_aorta_sys_mmHg": float(P.max() / MMHG), "P_aorta_dia_mmHg": float(P.min() / MMHG),
           "P_aorta_mean_mmHg": float(P.mean() / MMHG),
           "aortic_root_flow": inflow_shape(res.t, Q, s["period_s"]),
           "adan56_published_inflow": inflow_shape(ref_grid, np.interp(ref_grid, tr, qr, period=Tr), Tr),
           "cells": s["cells"], "wall_s_per_beat": s["wall_s_per_cycle"]}
    for v, ss, name in res.labels:
        if name in ("R radial", "R common carotid"):
            st = res.stats(v, ss)
            out[f"P_{name.replace(' ', '_')}_mmHg"] = [st["P_sys_mmHg"], st["P_dia_mmHg"]]
    return out


def main(*, as_json: bool = False, dx=None) -> dict:
    result = {"regazzoni2020": regazzoni(), "adan56_closed_loop": adan56_closed_loop(dx=dx)}
    if as_json:
        print(json.dumps(result, indent=1))
        return result
    r = result["regazzoni2020"]
    if "error" in r:
        print(f"regazzoni2020: {r['error']}")
    else:
        print("regazzoni2020 vs circulation (RMS over the 10th beat / range):")
        for q in ("p", "V"):
            print("  " + q + ": " + ", ".join(f"{k} {100 * v:.3f}%" for k, v in r[f"{q}_rms_rel"].items()))
    a = result["adan56_closed_loop"]
    print(f"adan56_closed_loop: {a['beats']} beats (periodic {a['periodic']}, last change "
          f"{a['last_change_mmHg']:.3g} mmHg), volume drift {a['volume_drift']:.2g}")
    print(f"  CO {a['CO_L_min']:.2f} L/min, SV {a['SV_mL']:.1f} mL, EF {a['EF']:.2f}; aortic root "
          f"{a['P_aorta_sys_mmHg']:.1f}/{a['P_aorta_dia_mmHg']:.1f} mmHg (mean "
          f"{a['P_aorta_mean_mmHg']:.1f})")
    f, g = a["aortic_root_flow"], a["adan56_published_inflow"]
    print(f"  aortic root flow: mean {f['mean_mL_s']:.1f} mL/s, peak {f['peak_mL_s']:.0f} mL/s, "
          f"ejection {f['ejection_s']:.3f} s; ADAN56's prescribed inflow: mean "
          f"{g['mean_mL_s']:.1f}, peak {g['peak_mL_s']:.0f}, ejection {g['ejection_s']:.3f} s")
    return result
