"""Validation against the Boileau et al. 2015 benchmark (doi:10.1002/cnm.2732).

Runs the bundled networks networks/boileau_*.json to a periodic state and compares the
last cycle with the published 1-D finite-volume reference waveforms when they are present
(../shared/data_raw, or the folder given by --data / VESSELNET_DATA), with the error
measures of Boileau 2015 (section 3), as fractions:

  P_rms = RMS((P - Pref)/Pref)          P_max = max |P - Pref| / Pref
  P_sys = (max P - max Pref)/max Pref   P_dia = (min P - min Pref)/min Pref
  Q_*   the same with the differences divided by max |Qref|

Reference files hold t [s], P [kPa], Q [mL/s], dr [mm] (Boileau et al. 2015's data files); the window is
the file's last full cycle, aligned on the cycle start (the inflow has the same phase).
B1 has no reference file: its wave speed and peak pressure are compared with linear theory.
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from .. import bundled
from ..network import load_network
from ..run.simulate import simulate
from ..run.stats import pressure_stats
from ..solver import hostio
from ..units import ML_PER_S, MMHG

ROOT = Path(__file__).resolve().parents[2]      # a checkout: ../shared may lie beside it
FV = "data_raw/INSIGNEO_openBF/validation"
# site: (vessel, s, bundled reference (networks/reference/NAME.csv), the published file)
CASES = {
    "B2": {"network": "boileau_b2_carotid.json",
           "sites": {"midpoint": ("common_carotid", 0.5, "boileau2015_B2_midpoint",
                                  f"{FV}/cca/cca_ref/FV_carotid.dat")}},
    "B3": {"network": "boileau_b3_thoracic_aorta.json",
           "sites": {"midpoint": ("thoracic_aorta", 0.5, "boileau2015_B3_midpoint",
                                  f"{FV}/uta/uta_ref/FV_aorta.dat")}},
    "B4": {"network": "boileau_b4_aortic_bifurcation.json",
           "sites": {"aorta_mid": ("aorta", 0.5, "boileau2015_B4_aorta_mid",
                                   f"{FV}/ibif/ibif_ref/FV_aorta-bif.dat"),
                     "junction": ("aorta", 1.0, "boileau2015_B4_junction",
                                  f"{FV}/ibif/ibif_ref/FV_aorta_bif-bif.dat"),
                     "iliac_mid": ("iliac_1", 0.5, "boileau2015_B4_iliac_mid",
                                   f"{FV}/ibif/ibif_ref/FV_iliac-bif.dat")}},
}


# whole-body networks: periodic state and pressures at the published sites
NETWORK_CASES = {"B5": "matthys37.json", "B6": "adan56.json", "CoW": "circle_of_willis.json",
                 "PWDB": "pwdb116.json"}
# whole-body cases run at 1 cm cells unless --dx is given: ADAN56's systolic and diastolic
# pressures at this mesh are within 1% of a twice-refined run (benchmarks/adan_mesh.py)
WHOLE_BODY_DX = 0.01
# viscoelastic variants: damping and hysteresis against the elastic network
SLS_CASES = {"B2-SLS": ("boileau_b2_carotid_sls.json", "boileau_b2_carotid.json"),
             "B4-SLS": ("boileau_b4_aortic_bifurcation_sls.json", "boileau_b4_aortic_bifurcation.json"),
             "B6-SLS": ("adan56_sls.json", "adan56.json")}

# every case, in the order of the table
ALL_CASES = ("B1", "B2", "B3", "B4", "B2-SLS", "B4-SLS", "CoW", "B5", "PWDB", "B6", "B6-SLS")
assert set(ALL_CASES) == {"B1", *CASES, *NETWORK_CASES, *SLS_CASES}


def data_dir(explicit=None):
    """The folder holding the published data_raw/ (None when absent): --data, then
    VESSELNET_DATA, then ../shared beside a checkout or the working directory."""
    for cand in (explicit, os.environ.get("VESSELNET_DATA"), ROOT.parent / "shared",
                 Path.cwd().parent / "shared"):
        if cand and (Path(cand) / "data_raw").is_dir():
            return Path(cand)
    return None


def bundled_reference(name):
    """(t in [0, T), P [Pa], Q [m^3/s]) of a bundled reference cycle, or None."""
    path = bundled.reference_path(name)
    if not path.exists():
        return None
    d = np.loadtxt(path, delimiter=",")
    return d[:, 0], d[:, 1], d[:, 2]


def reference_cycle(path, period, with_start=False):
    """(t in [0, T), P [Pa], Q [m^3/s]) of the last full cycle of a published file (and
    that cycle's start in the file [s] with with_start=True)."""
    d = np.loadtxt(path)
    t = d[:, 0]
    dt = np.median(np.diff(t))
    slack = 1e-9                  # [s]: sample times of the files are rounded
    ncyc = int(np.floor((t[-1] + dt) / period + slack))
    t0 = (ncyc - 1) * period
    sel = (t >= t0 - slack) & (t < t0 + period - slack)
    cyc = (t[sel] - t0, d[sel, 1] * 1e3, d[sel, 2] * ML_PER_S)    # kPa -> Pa, mL/s -> m^3/s
    return (*cyc, t0) if with_start else cyc


def errors(t, P, Q, tr, Pr, Qr, period):
    """Boileau 2015 error measures of (P, Q)(t) against the reference, as fractions."""
    # our samples cover (0, T]; wrap them periodically onto the reference times
    tt = np.concatenate([t - period, t])
    Pi = np.interp(tr, tt, np.concatenate([P, P]))
    Qi = np.interp(tr, tt, np.concatenate([Q, Q]))
    qmax = np.max(np.abs(Qr))
    return {"P_rms": float(np.sqrt(np.mean(((Pi - Pr) / Pr) ** 2))),
            "P_max": float(np.max(np.abs(Pi - Pr) / Pr)),
            "P_sys": float((Pi.max() - Pr.max()) / Pr.max()),
            "P_dia": float((Pi.min() - Pr.min()) / Pr.min()),
            "Q_rms": float(np.sqrt(np.mean(((Qi - Qr) / qmax) ** 2))),
            "Q_max": float(np.max(np.abs(Qi - Qr)) / qmax),
            "Q_sys": float((Qi.max() - Qr.max()) / qmax),
            "Q_dia": float((Qi.min() - Qr.min()) / qmax)}


def run_case(name, *, data=None, cycles=None, dx=None, tol_mmHg=0.01, progress=False,
             figures=None):
    """Run one case to a periodic state; {site: {errors..., cycles, wall_s}} (errors only
    where the reference file is present, else a 'skipped' reason)."""
    if name == "B1":
        return {"analytic": run_b1(dx=dx)}
    if name in NETWORK_CASES:
        return run_network(NETWORK_CASES[name], dx=dx or WHOLE_BODY_DX, progress=progress)
    if name in SLS_CASES:
        return run_sls(*SLS_CASES[name], dx=dx or (WHOLE_BODY_DX if name == "B6-SLS" else None),
                       progress=progress)
    case = CASES[name]
    net = load_network(bundled.networks_dir() / case["network"])
    t0 = time.perf_counter()
    res = simulate(net, cycles=cycles or 30, until_periodic=True, tol_mmHg=tol_mmHg, dx=dx,
                   progress=progress)
    wall = time.perf_counter() - t0
    T = net.period
    out = {}
    # the published files only when asked for (--data or VESSELNET_DATA), else ours
    root = data_dir(data) if data or os.environ.get("VESSELNET_DATA") else None
    for site, (vessel, s, name, raw) in case["sites"].items():
        t, P = res.probe(vessel, "P", s)
        _, Q = res.probe(vessel, "Q", s)
        row = {"cycles": res.summary["cycles"], "wall_s": wall, **pressure_stats(P)}
        ref = (reference_cycle(root / raw, T) if root and (root / raw).exists()
               else bundled_reference(name))
        if ref is None:
            row["skipped"] = f"no reference waveform {name} (published data: --data DIR)"
        else:
            tr, Pr, Qr = ref
            row.update(errors(t, P, Q, tr, Pr, Qr, T))
            if figures:
                _figure(Path(figures) / f"{name}_{site}.png", f"{name} {site}", t, P, Q, tr, Pr, Qr)
        out[site] = row
    return out


def run_network(fname, *, dx=None, cycles=15, tol_mmHg=1.0, progress=False):
    """Run to a periodic state (change below tol_mmHg, at most `cycles`); per probe the
    systolic, diastolic and mean pressure."""
    net = load_network(bundled.networks_dir() / fname)
    t0 = time.perf_counter()
    res = simulate(net, cycles=cycles, until_periodic=True, tol_mmHg=tol_mmHg, dx=dx,
                   progress=progress)
    wall = time.perf_counter() - t0
    out = {}
    for v, s, n in res.labels:
        if n in ("inlet", "mid", "outlet"):
            continue
        st = res.stats(v, s)
        out[n] = {**st, "cycles": res.summary["cycles"], "periodic": res.summary["periodic"],
                  "change_mmHg": res.summary["change_mmHg"][-1], "wall_s": wall,
                  "cells": res.summary["cells"]}
    return out


def _loop_area(A, P):
    """Area of the (A, p) loop over one cycle (shoelace), relative to its bounding box."""
    a = 0.5 * abs(np.sum(A * np.roll(P, -1) - np.roll(A, -1) * P))
    return float(a / (np.ptp(A) * np.ptp(P)))


def run_sls(fname, elastic, *, dx=None, cycles=15, progress=False):
    """Viscoelastic variant against its elastic network: pulse pressure and hysteresis
    (relative area of the p-A loop) at every probe."""
    out = {}
    runs = {}
    for key, f in (("sls", fname), ("elastic", elastic)):
        net = load_network(bundled.networks_dir() / f)
        t0 = time.perf_counter()
        runs[key] = (simulate(net, cycles=cycles, until_periodic=True, tol_mmHg=0.1, dx=dx,
                              progress=progress), time.perf_counter() - t0)
    res, wall = runs["sls"]
    ref, _ = runs["elastic"]
    for v, s, n in res.labels:
        if n in ("inlet", "mid", "outlet"):
            continue
        _, P = res.probe(v, "P", s)
        _, A = res.probe(v, "A", s)
        _, Pe = ref.probe(v, "P", s)
        _, Ae = ref.probe(v, "A", s)
        out[n] = {"PP_sls_mmHg": float(np.ptp(P) / MMHG), "PP_elastic_mmHg": float(np.ptp(Pe) / MMHG),
                  "PP_change": float(np.ptp(P) / np.ptp(Pe) - 1.0),
                  "loop_sls": _loop_area(A, P), "loop_elastic": _loop_area(Ae, Pe),
                  "cycles": res.summary["cycles"], "wall_s": wall}
    return out


def run_b1(dx=None, t_end=1.5, xs=(2.5, 5.0, 7.5)):
    """B1 inviscid: wave speed from the arrival times of the pulse peak at the points xs
    [m], against c0 = sqrt(K m / rho) at A0; peak pressure against rho c0 Q / A0."""
    net = load_network(bundled.networks_dir() / "boileau_b1_pulse.json")
    t0 = time.perf_counter()
    solver = net.build_solver(dx=dx)
    import taichi as ti
    v = solver.vessels[0]
    xs = np.asarray(xs, float)
    pts = solver.sample_points([(0, x / v["length"]) for x in xs])
    times = np.arange(1, int(round(t_end * 1e3)) + 1) * 1e-3
    out = ti.ndarray(ti.f64, shape=(len(times), 3, len(xs)))
    solver.run_sampled(times, pts, out)
    P = hostio.read(out)[:, 2, :]
    # peak times by a parabola through the three samples around each maximum
    tpk, ppk = [], []
    for k in range(len(xs)):
        i = int(np.argmax(P[:, k]))
        y0, y1, y2 = P[i - 1:i + 2, k]
        d = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
        tpk.append(times[i] + d * 1e-3)
        ppk.append(y1 - 0.25 * (y0 - y2) * d)
    c_num = float(np.polyfit(tpk, xs, 1)[0])
    c0 = float(np.sqrt(v["K0"][0] * 0.5 / v["rho"]))
    p_lin = v["rho"] * c0 * 1e-6 / v["A0"][0]
    return {"c_num": c_num, "c_theory": c0, "c_err": (c_num - c0) / c0,
            "p_peak": [float(p) for p in ppk], "p_theory": float(p_lin),
            "p_err": float((ppk[0] - p_lin) / p_lin),
            "p_shape_loss": float((ppk[0] - ppk[-1]) / ppk[0]), "x": xs.tolist(),
            "cells": v["ncells"], "wall_s": time.perf_counter() - t0}


def _figure(path, title, t, P, Q, tr, Pr, Qr):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    ax[0].plot(tr, Pr / MMHG, "k", lw=2.5, alpha=0.4, label="Boileau 2015 FV")
    ax[0].plot(t, P / MMHG, "C0", label="vesselnet")
    ax[1].plot(tr, Qr * 1e6, "k", lw=2.5, alpha=0.4)
    ax[1].plot(t, Q * 1e6, "C0")
    ax[0].set(xlabel="t [s]", ylabel="P [mmHg]", title=title)
    ax[1].set(xlabel="t [s]", ylabel="Q [mL/s]")
    ax[0].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def table(results) -> str:
    lines = ["case site        P_rms%  P_max%  P_sys%  P_dia%  Q_rms%  Q_max%  Q_sys%  Q_dia% cycles wall_s"]
    for case, sites in results.items():
        for site, r in sites.items():
            if site == "analytic":
                lines.append(f"{case:4s} wave speed {r['c_num']:.4f} m/s vs {r['c_theory']:.4f} "
                             f"({100 * r['c_err']:+.3f}%), peak {r['p_peak'][0]:.3f} Pa vs "
                             f"{r['p_theory']:.3f} ({100 * r['p_err']:+.3f}%), shape loss "
                             f"{100 * r['p_shape_loss']:.2f}% from x = {r['x'][0]:g} to {r['x'][-1]:g} m, "
                             f"{r['cells']} cells, {r['wall_s']:.1f} s")
            elif "PP_change" in r:
                lines.append(f"{case:6s} {site:24s} pulse pressure {r['PP_sls_mmHg']:.2f} mmHg (SLS) vs "
                             f"{r['PP_elastic_mmHg']:.2f} (elastic), {100 * r['PP_change']:+.1f}%; p-A loop area "
                             f"{r['loop_sls']:.4f} vs {r['loop_elastic']:.4f}; {r['cycles']} cycles, "
                             f"{r['wall_s']:.1f} s")
            elif "P_mean_mmHg" in r and "P_rms" not in r and "skipped" not in r:
                lines.append(f"{case:6s} {site:24s} P {r['P_sys_mmHg']:6.1f}/{r['P_dia_mmHg']:5.1f} mmHg, "
                             f"mean {r['P_mean_mmHg']:5.1f}, Q {r['Q_mean_mLs']:7.2f} mL/s; "
                             f"{r['cycles']} cycles (last change {r['change_mmHg']:.3f} mmHg), "
                             f"{r['cells']} cells, {r['wall_s']:.0f} s")
            elif "skipped" in r:
                lines.append(f"{case:4s} {site:10s}  skipped: {r['skipped']}  "
                             f"(P {r['P_sys_mmHg']:.1f}/{r['P_dia_mmHg']:.1f} mmHg)")
            else:
                vals = " ".join(f"{100 * r[k]:7.3f}" for k in
                                ("P_rms", "P_max", "P_sys", "P_dia", "Q_rms", "Q_max", "Q_sys", "Q_dia"))
                lines.append(f"{case:4s} {site:10s} {vals} {r['cycles']:6d} {r['wall_s']:6.1f}")
    return "\n".join(lines)


def main(cases, *, data=None, as_json=False, out=None, dx=None, progress=True):
    cases = cases or list(ALL_CASES)
    known = list(ALL_CASES)
    for c in cases:
        if c not in known:
            raise ValueError(f"unknown case {c!r}; choose from {', '.join(known)}")
    out = Path(out) if out else Path("results") / "boileau"
    results = {c: run_case(c, data=data, dx=dx, progress=progress and not as_json, figures=out)
               for c in cases}
    out.mkdir(parents=True, exist_ok=True)
    from ..files import write_atomic
    write_atomic(out / "boileau.json", json.dumps(results, indent=1))
    write_atomic(out / "boileau.txt", table(results) + "\n")
    if as_json:
        print(json.dumps(results))
    else:
        print(table(results))
        print(f"table and figures in {out}/")
    return results
