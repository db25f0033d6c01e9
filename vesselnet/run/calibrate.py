"""Windkessel calibration: terminal resistances and compliances scaled until a network hits
measured pressures (and, with a prescribed inflow, a cardiac output).

Parameters: one factor a for every terminal resistance (R1, R2, R) and one factor b for
every terminal compliance C, so the split between outlets stays as in the source network;
a cardiac output target sets the inflow's stroke volume directly (the inflow is
prescribed, so its mean is known without a run).  Targets: systolic, diastolic or mean
pressure [mmHg] at probes.  With only mean-pressure targets only a moves.

Each round runs one ensemble (run/ensemble.py): the current (a, b) and one member per
parameter perturbed by the factor (1 + STEP); the finite-difference Jacobian of the
targets in log(a), log(b) gives a Levenberg-Marquardt step from the best point so far (at
most MAX_LOG_STEP in each log; a step that makes the errors worse is taken back and the
damping raised: with a heart the output moves with the load, and pure Gauss-Newton steps
can oscillate), until every target is met within tol_mmHg.
"""
from __future__ import annotations

import copy
import re

import numpy as np

from ..network import Network
from .cohort import simulate_ensemble
from .ensemble import LANES
from .simulate import cycles_asked
from .variants import scaled

STEP = 0.05             # relative perturbation of a parameter for the derivatives
MAX_LOG_STEP = 0.5      # largest change of log(a) or log(b) in one round
QUANTITIES = {"sys": "P_sys_mmHg", "dia": "P_dia_mmHg", "mean": "P_mean_mmHg"}


def parse_target(text: str) -> tuple:
    """'brachial: 120/80' -> ("brachial", {"sys": 120, "dia": 80}); 'aorta: mean 95' ->
    ("aorta", {"mean": 95}).  ValueError naming the text otherwise."""
    m = re.fullmatch(r"\s*(.+?)\s*:\s*(?:(\d+(?:\.\d*)?)\s*/\s*(\d+(?:\.\d*)?)|mean\s+(\d+(?:\.\d*)?))\s*",
                     text)
    if not m:
        raise ValueError(f"target {text!r}: write 'PROBE: SYS/DIA' or 'PROBE: mean P' (mmHg)")
    name = m.group(1)
    if m.group(4) is not None:
        return name, {"mean": float(m.group(4))}
    sys_, dia = float(m.group(2)), float(m.group(3))
    if not sys_ > dia:
        raise ValueError(f"target {text!r}: systolic {sys_} must exceed diastolic {dia} mmHg")
    return name, {"sys": sys_, "dia": dia}


def _with_probes(network: Network, targets: dict) -> Network:
    """The network with a probe for every target named by a vessel id (probe names stay)."""
    d = copy.deepcopy(network.data)
    probes = d.setdefault("probes", [])
    names = {p.get("name", p["vessel"]) for p in probes}
    ids = {v["id"] for v in d["vessels"]}
    for name in targets:
        if name in names:
            continue
        if name not in ids:
            raise ValueError(f"target {name!r}: no probe or vessel of that name (probes: "
                             f"{', '.join(sorted(names)) or 'none'}; or a vessel id such as "
                             f"{', '.join(sorted(ids)[:5])})")
        probes.append({"name": name, "vessel": name, "s": 0.5})
    return network.derived(d)


def _outputs(row: dict, targets: dict) -> np.ndarray:
    return np.array([row[f"{name}:{QUANTITIES[q]}"] for name, tq in targets.items() for q in tq])


def calibrate(network: Network, targets: dict, *, co_L_min: float | None = None,
              cycles: int | None = None, dx=None, tol_mmHg: float = 0.5, max_rounds: int = 10,
              progress: bool = False, on_round=None) -> tuple:
    """(calibrated Network, report) for targets {probe: {"sys"|"dia"|"mean": mmHg}} (see the
    module docstring).  The report lists every round's factors and errors."""
    if not targets:
        raise ValueError("calibrate needs at least one pressure target")
    net = _with_probes(network, targets)
    cycles = cycles_asked(net, cycles or None)
    sv = 1.0
    if co_L_min is not None:
        flow_inlets = [n for n in net.data["inlets"] if n.get("type", "flow") == "flow"]
        if not flow_inlets:
            raise ValueError("a cardiac output target needs a prescribed inflow (this network "
                             "has none: its output is the heart's)")
        t, q, T = net.inlet_waveform(flow_inlets[0]["node"])
        co0 = float(np.trapezoid(np.append(q, q[0]), np.append(t, T)) / T * 6e4)     # L/min
        sv = co_L_min / co0
    want = np.array([v for tq in targets.values() for v in tq.values()])
    use_C = any(q != "mean" for tq in targets.values() for q in tq)
    names = ["R", "C"] if use_C else ["R"]
    theta = np.zeros(len(names))             # log factors
    report = {"targets": targets, "rounds": [], "co_L_min": co_L_min, "stroke_volume": sv}
    best = None                              # (|err|, theta, err, J) of the best point so far
    lam = 1e-3                               # Levenberg-Marquardt damping
    for rnd in range(1, max_rounds + 1):
        base = {"name": "base", "stroke_volume": sv, **{n: float(np.exp(x)) for n, x in zip(names, theta)}}
        variants = [base] + [dict(base, name=f"d{n}", **{n: base[n] * (1 + STEP)}) for n in names]
        # in lanes each member's numbers are its solo run's (but with an ideal valve at a
        # vessel end, which runs flat)
        ens = simulate_ensemble(net, variants, cycles=cycles, dx=dx, progress=progress,
                                lanes=0 if net.ideal_valve_at_vessel_end() else LANES)
        rows = ens.rows
        if any(r["status"] != "ok" for r in rows):
            bad = next(r for r in rows if r["status"] != "ok")
            raise ValueError(f"calibration round {rnd}: a run failed ({bad['error']})")
        y = _outputs(rows[0], targets)
        err = y - want
        J = np.column_stack([(_outputs(r, targets) - y) / np.log1p(STEP) for r in rows[1:]])
        report["rounds"].append({"round": rnd, **{n: base[n] for n in names},
                                 "outputs_mmHg": y.tolist(), "errors_mmHg": err.tolist(),
                                 "periodic_change_mmHg": rows[0]["change_mmHg"]})
        if on_round is not None:
            on_round(rnd, base, err)
        norm = float(np.linalg.norm(err))
        if best is None or norm < best[0]:
            best = (norm, theta.copy(), err, J)
            lam = max(lam / 3.0, 1e-6)
        else:                                # worse: back to the best point, more damping
            lam *= 10.0
        if np.max(np.abs(best[2])) < tol_mmHg:
            theta = best[1]
            break
        _, th0, e0, J0 = best
        JtJ = J0.T @ J0
        step = np.linalg.solve(JtJ + lam * np.diag(np.diag(JtJ) + 1e-12), -J0.T @ e0)
        theta = th0 + np.clip(step, -MAX_LOG_STEP, MAX_LOG_STEP)
    else:
        raise ValueError(f"calibration did not meet the targets within {tol_mmHg} mmHg in "
                         f"{max_rounds} rounds (best errors {np.round(best[2], 2).tolist()} mmHg)")
    factors = {n: float(np.exp(x)) for n, x in zip(names, theta)}
    out = scaled(network, {**factors, "stroke_volume": sv})
    d = out.data
    src = d.get("source")
    note = (f"vesselnet calibrate: terminal resistances x {factors['R']:.6g}"
            + (f", compliances x {factors['C']:.6g}" if "C" in factors else "")
            + (f", inflow stroke volume x {sv:.6g} (cardiac output {co_L_min} L/min)"
               if co_L_min is not None else "")
            + f" to meet {targets} within {tol_mmHg} mmHg in {len(report['rounds'])} ensemble rounds")
    d["source"] = {"calibration": note, **(src if isinstance(src, dict) else
                                          {"original": src} if src else {})}
    report.update(factors=factors, rounds_needed=len(report["rounds"]), note=note)
    return network.derived(d), report
