"""A mesh chosen by the error it gives: refine the pulse mesh until the estimated pressure
error is small.

The network runs meshed by the pulse rule (network/mesh.py: N cells per wavelength of the
pulse's highest harmonic, each vessel's dx following its wave speed) at N = n_start,
2 n_start, 4 n_start, ... (every dx halved from one mesh to the next), each run the same
cycles.  The error of the run at N is estimated from its difference with the run at N/2
(Richardson extrapolation): at each recorded point (every vessel's inlet, midpoint and
outlet, and the probes)

    d = RMS over the last cycle of (P_N - P_N/2) / pulse pressure of P_N,
    e(N) ~ d / (2^p - 1),

with p the order observed over the last three meshes (log2 of the ratio of the median
differences) where that is below 1 (down to 0.5), else p = 1, and p = 1 while there are
only two meshes: the cautious side.  The orders observed on networks driven by tabulated,
piecewise-linear inflows (ADAN56) are 0.6 to 1.4 from one halving to the next, not the
scheme's: the kinks of the inflow limit them (docs/performance.md); a larger p would
promise more than such a run keeps.  The statistic the
target bounds is the median over the recorded points, as in benchmarks/accuracy.py; the
worst point is reported beside it.  The run that meets the target is the result; what
every mesh gave is in its summary under "mesh_by_accuracy".

Cost: the meshes before the last one together cost about as much as the last one again
(each doubling of N doubles the cells and, under multirate stepping, about doubles their
steps), so a run to an accuracy costs 1.3 to 2 times a run at the mesh it picks.
"""
from __future__ import annotations

import sys

import numpy as np

from ..network import Network, load_network
from .simulate import simulate

N_START = 7.5          # cells per wavelength of the coarsest mesh tried (ADAN56: ~1% error)
N_MAX = 240.0          # the finest (ADAN56: about 7,000 cells)
ORDER_MIN = 0.5        # the smallest order the estimate assumes (see the docstring)


def point_errors(P, P_ref) -> np.ndarray:
    """RMS over the samples of P - P_ref divided by the pulse pressure of P_ref, per point
    (rows: points, columns: samples of one cycle)."""
    P, P_ref = np.asarray(P, float), np.asarray(P_ref, float)
    pulse = np.ptp(P_ref, axis=1)
    rms = np.sqrt(np.mean((P - P_ref) ** 2, axis=1))
    return rms / np.where(pulse > 0, pulse, np.inf)


def parse_accuracy(text) -> float:
    """'0.5%' or '0.005' -> 0.005; a relative error in (0, 0.5]."""
    s = str(text).strip()
    try:
        val = float(s[:-1]) / 100.0 if s.endswith("%") else float(s)
    except ValueError:
        raise ValueError(f"accuracy must be a relative error such as 0.5% or 0.005, got "
                         f"{text!r}") from None
    if not (0.0 < val <= 0.5):
        raise ValueError(f"accuracy must be between 0 and 50%, got {text!r}")
    return val


def simulate_to_accuracy(network, target: float, *, n_start: float = N_START,
                         n_max: float = N_MAX, progress: bool = False, **kw):
    """Results of `network` at the coarsest pulse mesh of N = n_start 2^k cells per
    wavelength whose estimated median pressure error (module docstring) is at most `target`
    (a fraction: 0.005 for 0.5%), or at n_max when none is (the summary then says reached:
    false).  `kw` go to simulate (cycles, sample_rate, ...; not dx or cells_per_wavelength,
    not until_periodic: every mesh must run the same cycles for their last cycles to
    compare)."""
    if not isinstance(network, Network):
        network = load_network(network)
    if "dx" in kw or "cells_per_wavelength" in kw or kw.get("until_periodic"):
        raise ValueError("a mesh by accuracy chooses the mesh itself over runs of equal "
                         "cycles: give neither dx, cells_per_wavelength nor until_periodic")
    if not network.data["vessels"]:
        raise ValueError(f"{network.name}: a mesh by accuracy needs 1D vessels; this network "
                         f"is 0D only")
    if not (0.0 < target <= 0.5):
        raise ValueError(f"target must be a relative error in (0, 0.5], got {target!r}")
    if not (0.0 < n_start <= n_max):
        raise ValueError(f"need 0 < n_start <= n_max, got {n_start!r} and {n_max!r}")
    meshes, prev, d_prev, N = [], None, None, float(n_start)
    while True:
        res = simulate(network, cells_per_wavelength=N, progress=progress, **kw)
        s = res.summary
        row = {"cells_per_wavelength": N, "cells": s["cells"],
               "steps_per_cycle": s["steps_per_cycle"], "wall_s": s["wall_s"]}
        est = None
        if prev is not None:
            e = point_errors(prev.values("P"), res.values("P"))  # the coarser run against this one
            d = float(np.median(e))
            p = 1.0
            if d_prev is not None and d > 0:
                p = float(np.clip(np.log2(d_prev / d), ORDER_MIN, 1.0))
            f = 1.0 / (2.0 ** p - 1.0)
            est = d * f
            row.update(difference_median=d, difference_worst=float(np.max(e)), order=p,
                       estimated_error_median=est, estimated_error_worst=float(np.max(e)) * f)
            d_prev = d
        meshes.append(row)
        if progress:
            msg = (f"estimated error {100 * est:.3g}% (median)" if est is not None
                   else "the first mesh: no estimate yet")
            print(f"  mesh of {N:g} cells per wavelength ({s['cells']} cells): {msg}",
                  file=sys.stderr)
        reached = est is not None and est <= target
        if reached or 2.0 * N > n_max * (1 + 1e-9):
            break
        prev, N = res, 2.0 * N
    res.summary["mesh_by_accuracy"] = {
        "target": target, "statistic": "median over the recorded points of the RMS pressure "
        "error over the last cycle / pulse pressure (Richardson estimate from the run at "
        "half the cells per wavelength)",
        "reached": bool(reached), "cells_per_wavelength": N, "estimated_error": est,
        "meshes": meshes}
    return res
