"""Closed-loop calibration to a healthy adult at rest (`vesselnet calibrate NET --healthy`).

The network needs a heart (chambers LV, RV, LA, RA with the valve from RV filling a
pulmonary compartment) and RCR beds.  The fit moves twelve parameters, each a factor on
the source network's value searched in log space (bounded within 1/8 and 8), except the
filling pressure:

    systole        the ventricles' contraction time TC (a longer contraction shortens
                   relaxation, never the filling: SYSTOLE_MAX, MIN_RELAX)
    R_sys, C_sys   every bed's resistances (R1, R2) and its compliance C
    lv_EA, lv_EB, lv_V0   the left ventricle's active and passive elastance and its
                   unstressed volume
    rv_EA          the right ventricle's active elastance
    ra_EB, la_EB   the atria's passive elastance
    R_pul, C_pul   the pulmonary resistances (every element from the valve's compartment
                   to LA) and arterial compliances (the compartments nearer the valve than
                   LA in resistance)
    P_fill         the blood volume: the loop starts at rest with the arteries and their
                   beds' capacitors at 80 mmHg and every vein, compartment and chamber at
                   P_fill [mmHg], so that no first beat ejects into an empty aorta

to the centres of the bands of BANDS (the normal adult of issue 20, docs/haemodynamics.md:
cardiac output, brachial pressures, mean right and left atrial pressures, pulmonary
arterial pressures, LV end-diastolic volume, ejection fraction, ejection time), at a heart
rate of 75/min (the chambers' timings scale with the beat).  Each residual is
(value - centre) / half-width; a small weight on every log factor keeps the smallest
change that fits.  Levenberg-Marquardt with finite-difference derivatives, one closed-loop
run until periodic per evaluation (run/haemodynamics.py reads its last beat), the
Jacobian by finite differences once and then by Broyden's update after every step (again
by differences when a step fails to improve); it stops
when every figure lies within MARGIN of its band's half-width from the centre, or after
max_runs runs.
"""
from __future__ import annotations

import copy
import math

import numpy as np

from ..names import suffixed
from ..solver.errors import SimulationError
from ..units import MMHG
from .simulate import simulate

HEART_RATE = 75.0                 # beats per minute of the calibrated loop
BANDS = {                         # the normal adult (docs/haemodynamics.md)
    "CO_L_min": (5.0, 6.0), "P_brachial_sys_mmHg": (115.0, 125.0),
    "P_brachial_dia_mmHg": (75.0, 85.0), "P_RA_mean_mmHg": (2.0, 6.0),
    "P_PA_sys_mmHg": (20.0, 30.0), "P_PA_dia_mmHg": (8.0, 12.0),
    "P_LA_mean_mmHg": (6.0, 12.0), "LV_EDV_mL": (110.0, 150.0), "EF": (0.55, 0.65),
    "ejection_s": (0.25, 0.35),
}
# the arteries start at a diastolic pressure: a strong ventricle's first ejection into an
# empty aorta would drive a jet towards u = c, where a junction has no subsonic solution
P_ARTERIAL_START = 80.0 * MMHG
FAILED = 30.0                     # the residual of a figure a run could not give
# a longer contraction (for the ejection time) shortens a ventricle's relaxation first, so
# that contraction and relaxation together take at most SYSTOLE_MAX of a beat (the rest is
# diastasis, when it fills), down to MIN_RELAX of the beat; the contraction itself takes
# at most MAX_CONTRACTION (a valid chamber: TC + TR <= T)
SYSTOLE_MAX = 0.65
MIN_RELAX = 0.1
MAX_CONTRACTION = 0.85


# the figures fitted: the centres of the bands, each residual (value - centre) / half-width
FIT = ("CO_L_min", "P_brachial_sys_mmHg", "P_brachial_dia_mmHg", "P_RA_mean_mmHg",
       "P_PA_sys_mmHg", "P_PA_dia_mmHg", "P_LA_mean_mmHg", "LV_EDV_mL", "EF", "ejection_s")
# the parameters: log factors on the source's values (P_fill: the filling pressure [mmHg])
PARAMETERS = ("systole", "R_sys", "C_sys", "lv_EA", "lv_EB", "lv_V0", "rv_EA", "ra_EB",
              "la_EB", "R_pul", "C_pul", "P_fill")
REGULARISE = 0.05      # weight of log(factor) in the fit: the smallest change that fits
FD_STEP = 0.05         # log step of the finite differences (P_fill: 0.5 mmHg)
MAX_LOG_STEP = 0.4     # largest change of a log factor (P_fill: 2 mmHg) in one step
LOG_BOUND = math.log(8.0)   # every factor within 1/8 and 8 of the source's
VEIN_LIMIT = 12.0      # [mmHg] the highest mean distal pressure of a 1D vein (widen_veins)
VEIN_FLOOR = 0.5       # [mmHg] the lowest pressure of a 1D vein: below it, a residual of
                       # (VEIN_FLOOR - lowest) / 1 mmHg joins the fit
FILL = PARAMETERS.index("P_fill")       # the one unknown in mmHg, not a log factor
REG = np.where(np.arange(len(PARAMETERS)) == FILL, 0.0, REGULARISE)
MARGIN = 0.7           # the fit stops when every figure is this far inside its band (a
                       # fraction of the half-width), so that a finer mesh keeps it inside


def _comps(d):
    return {c["id"]: c for c in d["lumped"]["compartments"]}


def pulmonary_parts(d) -> tuple:
    """(the pulmonary elements: those between compartments on the way from the valve out
    of RV to LA; the pulmonary arterial compartments: those nearer the valve than LA in
    resistance, i.e. whose least resistance from the valve's compartment is under half of
    LA's)."""
    import networkx as nx
    els = d["lumped"]["elements"]
    comps = _comps(d)
    start = next(e["to"] for e in els if e.get("from") == "RV")
    heart = {"LA", "LV", "RA", "RV"}
    G = nx.DiGraph()
    path = []
    for e in els:
        if e["from"] in comps and e["to"] in comps and e["from"] not in heart:
            G.add_edge(e["from"], e["to"], R=float(e.get("R", 0.0)))
    reach = nx.single_source_dijkstra_path_length(G, start, weight="R")
    for e in els:
        if e["from"] in reach and e["from"] not in heart and e["to"] in comps:
            path.append(e)
    half = 0.5 * reach["LA"]
    return path, sorted(c for c, r in reach.items() if c not in heart and r < half)


def check_heart(d: dict) -> None:
    """ValueError naming what is missing unless network d is a closed loop this fit can
    tune: chambers LV, RV, LA, RA, a valve from RV into a compartment, RCR beds."""
    name = d.get("name", "network")
    comps = {c["id"]: c for c in (d.get("lumped") or {}).get("compartments", [])}
    missing = [c for c in ("LV", "RV", "LA", "RA") if comps.get(c, {}).get("type") != "chamber"]
    if missing:
        raise ValueError(f"{name}: calibrate --healthy needs a heart: no chamber "
                         f"{', '.join(missing)} in its lumped section")
    if not any(e.get("from") == "RV" and e.get("to") in comps
               for e in d["lumped"].get("elements", [])):
        raise ValueError(f"{name}: calibrate --healthy needs a valve from RV into a pulmonary "
                         f"compartment")
    if not any(o.get("type") == "rcr" for o in d.get("outlets", [])):
        raise ValueError(f"{name}: calibrate --healthy needs RCR beds (outlets of type rcr)")


def variant(d0: dict, x: dict) -> dict:
    """The source network d0 with parameters x (factors on the source's values; P_fill an
    absolute pressure [mmHg]) and the heart rate HEART_RATE."""
    d = copy.deepcopy(d0)
    lp = d["lumped"]
    unit = MMHG if lp.get("units") == "mmHg-mL" else 1.0     # Pa per unit of pressure
    comps = _comps(d)
    T0 = float(lp["period"])
    T = 60.0 / HEART_RATE
    lp["period"] = T
    for c in comps.values():
        if c["type"] == "chamber":
            for key in ("tC", "TC", "TR"):
                c[key] *= T / T0
    for cid in ("LV", "RV"):
        c = comps[cid]
        c["TC"] = min(c["TC"] * x["systole"], MAX_CONTRACTION * T)
        c["TR"] = max(MIN_RELAX * T, min(c["TR"], SYSTOLE_MAX * T - c["TC"]))
    comps["LV"]["EA"] *= x["lv_EA"]
    comps["LV"]["EB"] *= x["lv_EB"]
    comps["LV"]["V0"] = comps["LV"].get("V0", 0.0) * x["lv_V0"]
    comps["RV"]["EA"] *= x["rv_EA"]
    comps["RA"]["EB"] *= x["ra_EB"]
    comps["LA"]["EB"] *= x["la_EB"]
    for o in d["outlets"]:
        if o["type"] == "rcr":
            o["R1"] *= x["R_sys"]
            o["R2"] *= x["R_sys"]
            o["C"] *= x["C_sys"]
    elements, arterial = pulmonary_parts(d)
    for e in elements:
        if e["type"] in ("resistor", "rl") and not e.get("one_way"):
            e["R"] *= x["R_pul"]
    for cid in arterial:
        comps[cid]["C"] *= x["C_pul"]
    # at rest: the arteries (and their beds' capacitors) at P_ARTERIAL_START, every other
    # part at P_fill
    P = x["P_fill"] * MMHG
    d.setdefault("initial", {})["p"] = P
    for v in d["vessels"]:
        v.pop("p_init", None)
        if v.get("kind", "artery") == "artery":
            v["p_init"] = P_ARTERIAL_START
    for c in comps.values():
        if c["type"] == "compliance":
            c.pop("V", None)
            c["p"] = P / unit
        else:
            c["V"] = c.get("V0", 0.0) + (P / unit) / c["EB"]
    for e in lp["elements"]:
        if e["type"] == "rl":
            e["Q"] = 0.0
    return d


def _in_bands(rep: dict) -> dict:
    out = {}
    for k, (lo, hi) in BANDS.items():
        v = rep[k]["value"]
        out[k] = v is not None and lo <= v <= hi
    return out


def _residuals(rep: dict) -> np.ndarray:
    out = []
    for k in FIT:
        lo, hi = BANDS[k]
        v = rep[k]["value"]
        out.append(FAILED if v is None else (v - 0.5 * (lo + hi)) / (0.5 * (hi - lo)))
    return np.array(out)


def _vein_floor_residual(res, d: dict) -> float:
    """How far [mmHg] the lowest pressure of the 1D veins (each vein's ends and midpoint
    over the last beat) falls below VEIN_FLOOR; 0 above it or without 1D veins."""
    T = float(res.summary.get("period_s") or d["lumped"]["period"])
    lowest = np.inf
    for v in d["vessels"]:
        if v.get("kind") == "vein":
            for s in (0.0, 0.5, 1.0):
                t, P = res.probe(v["id"], "P", s)
                lowest = min(lowest, float(np.min(P[t >= t[-1] - T + 1e-9])) / MMHG)
    return max(0.0, VEIN_FLOOR - lowest) if np.isfinite(lowest) else 0.0


def _to_x(z: np.ndarray) -> dict:
    """Parameters from the fit's unknowns (log factors; P_fill in mmHg)."""
    return {k: (float(v) if k == "P_fill" else math.exp(float(v))) for k, v in zip(PARAMETERS, z)}


def _fit(d0: dict, *, dx, max_runs: int, max_beats: int, tol_mmHg: float, start, on_run,
         runs: list) -> tuple:
    """(parameters, report) of the Levenberg-Marquardt fit (module docstring) of network
    d0's log factors, appending every run to `runs`."""
    from ..network import Network
    limit = len(runs) + max_runs
    x0 = {k: 1.0 for k in PARAMETERS}
    x0["P_fill"] = 7.0
    x0.update(start or {})
    z = np.array([x0[k] if k == "P_fill" else math.log(x0[k]) for k in PARAMETERS])
    scale = np.where(np.arange(len(PARAMETERS)) == FILL, 0.25, 1.0)

    def evaluate(zz):
        x = _to_x(zz)
        d = variant(d0, x)
        try:
            res = simulate(Network.from_dict(d), cycles=max_beats,
                           until_periodic=True, tol_mmHg=tol_mmHg, dx=dx)
        except SimulationError as exc:
            runs.append({"parameters": x, "failed": str(exc)})
            if on_run is not None:
                on_run(len(runs), x, None, str(exc))
            return None, None
        rep = res.summary["haemodynamics"]          # simulate's report of the last beat
        r = np.append(_residuals(rep), _vein_floor_residual(res, d))
        met = _in_bands(rep)
        runs.append({"parameters": x, "met": sum(met.values()), "cost": float(r @ r),
                     "periodic": res.summary["periodic"],
                     "figures": {k: rep[k]["value"] for k in FIT}})
        if on_run is not None:
            on_run(len(runs), x, rep, met)
        return r, rep

    def cost(r, zz):
        return float(r @ r + (REG * zz) @ (REG * zz))

    r, rep = evaluate(z)
    if r is None:
        raise SimulationError(f"the start point fails: {runs[-1]['failed']}")
    best = (cost(r, z), z.copy(), r, rep)
    mu = 1.0
    J, fresh = None, True
    while len(runs) < limit and not np.all(np.abs(best[2]) <= MARGIN):
        _c, z, r, rep = best
        if J is None:
            # finite-difference Jacobian (a failed column is left at 0 this round)
            J = np.zeros((len(FIT) + 1, len(PARAMETERS)))
            for j in range(len(PARAMETERS)):
                h = 0.5 if j == FILL else FD_STEP
                zj = z.copy()
                zj[j] += h
                rj, repj = evaluate(zj)
                if rj is not None:
                    J[:, j] = (rj - r) / h
                    if cost(rj, zj) < best[0]:
                        best = (cost(rj, zj), zj.copy(), rj, repj)
                if len(runs) >= limit:
                    break
            _c, z, r, rep = best
            fresh = True
        else:
            fresh = False
        improved = False
        for _try in range(3):
            if len(runs) >= limit:
                break
            A = J.T @ J + np.diag(REG ** 2) + mu * np.diag(1.0 / scale ** 2) * 1e-2
            g = J.T @ r + REG ** 2 * z
            step = -np.linalg.solve(A, g)
            step *= min(1.0, MAX_LOG_STEP / max(np.max(np.abs(step * scale)), 1e-12))
            zn = np.clip(z + step, -LOG_BOUND, LOG_BOUND)
            zn[FILL] = max(1.0, z[FILL] + step[FILL])
            rn, repn = evaluate(zn)
            if rn is not None:
                # Broyden's update: the Jacobian learns from every step it takes
                sv = zn - z
                J += np.outer(rn - r - J @ sv, sv) / (sv @ sv)
            if rn is not None and cost(rn, zn) < best[0]:
                best = (cost(rn, zn), zn.copy(), rn, repn)
                mu = max(mu / 3.0, 1e-3)
                improved = True
                break
            mu *= 4.0
        if not improved:
            if fresh:
                break                    # a fresh Jacobian found no better point
            J = None                     # the updated one is worn out: differences again
    _c, z, r, rep = best
    return _to_x(z), rep


def widen_veins(d0: dict, res, limit_mmHg: float = VEIN_LIMIT) -> tuple:
    """(d0 with wider 1D veins, {vein: radius factor}): every vein whose mean pressure at
    its distal end (its inlet) exceeds limit_mmHg in the run `res` gets a lumen wide enough
    (Poiseuille: the drop along it scales as r^-4) that its own mean drop brings the distal
    end down to the limit; its thickness scales with it (the same wall law K).  The veins
    of a reduced venous network stand for the parallel veins it leaves out (the paired
    deep veins and the superficial veins of a forearm), which carry the same return at a
    few mmHg."""
    out = {}
    for v in d0["vessels"]:
        if v.get("kind") != "vein":
            continue
        p_in = float(np.mean(res.probe(v["id"], "P", 0.0)[1])) / MMHG
        if p_in <= limit_mmHg:
            continue
        p_out = float(np.mean(res.probe(v["id"], "P", 1.0)[1])) / MMHG
        out[v["id"]] = round(((p_in - p_out) / max(limit_mmHg - p_out, 0.5)) ** 0.25, 4)
    return scale_veins(d0, out), out


def scale_veins(d0: dict, factors: dict) -> dict:
    """d0 with each vessel of `factors` ({id: f}) f times wider, radius and wall thickness
    (the same wall law K)."""
    d = copy.deepcopy(d0)
    for v in d["vessels"]:
        f = factors.get(v["id"], 1.0)
        for key in ("radius", "radius_distal", "thickness", "thickness_distal"):
            if key in v:
                v[key] *= f
    return d


def calibrate_healthy(network, *, dx=None, max_runs: int = 120, max_beats: int = 30,
                      tol_mmHg: float = 0.5, start: dict | None = None, on_run=None) -> tuple:
    """(the calibrated network dict, a report {runs, parameters, veins_widened, report,
    met, of}): the fit of the module docstring; with 1D veins, then a run of the fitted
    loop, widen_veins where a vein's distal pressure exceeds VEIN_LIMIT, and the fit again
    from the parameters found (at most twice).  `start`: parameters to begin from (default:
    the source's, P_fill 7 mmHg)."""
    from ..network import Network
    d0 = network.to_dict() if isinstance(network, Network) else copy.deepcopy(network)
    check_heart(d0)
    runs, widened = [], {}
    for _round in range(3):
        x, rep = _fit(d0, dx=dx, max_runs=max_runs - len(runs), max_beats=max_beats,
                      tol_mmHg=tol_mmHg, start=start, on_run=on_run, runs=runs)
        if not any(v.get("kind") == "vein" for v in d0["vessels"]) or len(runs) >= max_runs:
            break
        try:
            res = simulate(Network.from_dict(variant(d0, x)), cycles=max_beats,
                           until_periodic=True, tol_mmHg=tol_mmHg, dx=dx)
        except SimulationError:
            break
        d0, more = widen_veins(d0, res)
        if not more:
            break
        for k, f in more.items():
            widened[k] = round(widened.get(k, 1.0) * f, 4)
        start = x
    d = variant(d0, x)
    d["name"] = suffixed(d0.get("name", "network"), "_healthy")
    d.setdefault("source", {})
    if isinstance(d["source"], dict):
        d["source"]["calibration"] = {
            "tool": "vesselnet calibrate --healthy (vesselnet/run/calibrate_loop.py)",
            "heart_rate_per_min": HEART_RATE, "dx_m": dx, "runs": len(runs),
            "parameters": {k: round(v, 6) for k, v in x.items()},
            "parameters_meaning": "factors on the source network's values; P_fill the "
                                  "pressure [mmHg] the veins, compartments and chambers start "
                                  "at (the arteries at 80 mmHg)",
            "veins_widened": widened,
            "targets": {k: list(v) for k, v in BANDS.items()}}
    met = _in_bands(rep)
    return d, {"runs": runs, "parameters": x, "veins_widened": widened, "report": rep,
               "met": sum(met.values()), "of": len(BANDS)}
