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
