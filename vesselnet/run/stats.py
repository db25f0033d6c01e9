"""Summary numbers of waveforms, computed one way for results, ensembles and benchmarks."""
from __future__ import annotations

import numpy as np

from ..units import MMHG


def pressure_stats(P) -> dict:
    """Systolic (max), diastolic (min) and mean of a pressure waveform P [Pa], in mmHg."""
    P = np.asarray(P)
    return {"P_sys_mmHg": float(P.max() / MMHG), "P_dia_mmHg": float(P.min() / MMHG),
            "P_mean_mmHg": float(P.mean() / MMHG)}


# pressures outside this band [mmHg] are not physiological: the run finishes, with a warning
PHYSIOLOGICAL_MMHG = (-50.0, 400.0)


def pressure_band_warnings(P, labels) -> list:
    """Messages for recorded points whose pressure P [Pa] (points x samples) leaves the
    physiological band; labels: (vessel, s, name) per point."""
    lo, hi = PHYSIOLOGICAL_MMHG
    out = []
    for k, (vessel, s, name) in enumerate(labels):
        pmin, pmax = float(np.min(P[k]) / MMHG), float(np.max(P[k]) / MMHG)
        if pmax > hi or pmin < lo:
            out.append(f"pressure at {vessel}@{s:g} ({name}) spans {pmin:.1f} to {pmax:.1f} mmHg, "
                       f"outside the physiological {lo:g} to {hi:g} mmHg: check the units of the "
                       f"inflow, resistances and stiffness")
    return out


def cycle_change_mmHg(P, P_prev) -> float:
    """The periodicity measure: the largest pressure change [mmHg] between two consecutive
    cycles sampled at the same times and points."""
    return float(np.max(np.abs(P - P_prev)) / MMHG)


def foot_time(t, P) -> float:
    """Time of the steepest pressure rise (the foot of the wave), refined by a parabola
    through the maximum of dP/dt."""
    dP = np.gradient(P, t)
    i = int(np.argmax(dP))
    if 0 < i < len(P) - 1:
        y0, y1, y2 = dP[i - 1:i + 2]
        den = y0 - 2 * y1 + y2
        d = 0.5 * (y0 - y2) / den if den != 0 else 0.0
        return t[i] + d * (t[1] - t[0])
    return t[i]


def heart_stats(lumped: dict, period: float) -> dict:
    """Cardiac figures of the last beat from the lumped series {"NAME:V": volumes [m^3],
    "NAME:p": pressures [Pa], ...}: for each ventricle (LV, RV) that is there, end-diastolic
    and end-systolic volume (the beat's largest and smallest volume) [mL], stroke volume
    [mL], ejection fraction and output [L/min] (stroke volume / period)."""
    out = {}
    for ch in ("LV", "RV"):
        V = lumped.get(f"{ch}:V")
        if V is None:
            continue
        edv, esv = float(np.max(V)), float(np.min(V))
        sv = edv - esv
        out[ch] = {"EDV_mL": edv * 1e6, "ESV_mL": esv * 1e6, "SV_mL": sv * 1e6,
                   "EF": sv / edv if edv > 0 else float("nan"),
                   "CO_L_min": sv / period * 60e3,
                   "P_max_mmHg": float(np.max(lumped[f"{ch}:p"]) / MMHG)}
    return out
