"""Summary numbers of waveforms, computed one way for results, ensembles and benchmarks."""
from __future__ import annotations

import numpy as np

from ..units import MMHG


def pressure_stats(P) -> dict:
    """Systolic (max), diastolic (min) and mean of a pressure waveform P [Pa], in mmHg."""
    P = np.asarray(P)
    return {"P_sys_mmHg": float(P.max() / MMHG), "P_dia_mmHg": float(P.min() / MMHG),
            "P_mean_mmHg": float(P.mean() / MMHG)}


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
