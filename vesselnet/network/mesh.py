"""A mesh that resolves the pulse: each vessel's cells sized by its own wave speed.

The pressure and flow pulses are sums of harmonics of the heart rate; the k-th travels
along vessel v with wavelength c_v T / k (c_v its wave speed at rest, T the period).  A
mesh with N cells per wavelength of the highest harmonic H that carries the pulse is

    dx_v = c_v T / (H N),     ncells_v = ceil(length_v / dx_v)  (at least 1),

so every vessel resolves the pulse alike: stiff peripheral arteries (c ~ 6-10 m/s) get
longer cells than the aorta (c ~ 4-5 m/s) and 1D veins (1-3 m/s) shorter ones, where one
dx everywhere over-resolves the first and under-resolves the last.  A cell is crossed by
the wave in dx_v / c_v = T / (H N), the same in every vessel: the vessels' own CFL steps
are then alike, except in vessels shorter than one such cell (multirate stepping gives
those their own steps).

H: the harmonics of the inlet waveforms (as the solver reads them: their samples joined
by straight lines over one period) that hold ENERGY of the pulse's energy (the mean
removed); a network without an inlet waveform (a heart model drives it) takes
H_DEFAULT.  N: CELLS_PER_WAVELENGTH by default.  A one-cell vessel of the trunk gets two
cells where that costs no shorter step (two_cells_where_free).  On ADAN56 and PWDB-116 (12
cycles, multirate, pressure at 12 sites against a run at dx = 2.5 mm; benchmarks/
accuracy.py --pulse, docs/performance.md) N = 16, 20, 25, 30 err 0.24 and 0.33, 0.20 and
0.22, 0.15 and 0.15, 0.14 and 0.12% (median site), where one dx of 1 cm errs 0.22% on one
and 0.16% on the other at more cell-steps.
"""
from __future__ import annotations

import numpy as np

from .errors import NetworkError

CELLS_PER_WAVELENGTH = 30.0   # N: cells per wavelength of the H-th harmonic (the default)
ENERGY = 0.999                # H: the harmonics that hold this fraction of the pulse's energy
H_DEFAULT = 18                # H without an inlet waveform (ADAN56's inflow: 18)
SPECTRUM_SAMPLES = 4096       # samples of one period for the inflow's spectrum
HARMONICS_WARN = 100          # more harmonics than this: a warning (a noisy waveform?); a
                              # single pulse over a long period (Boileau's B1) needs 60
MAX_HARMONIC = SPECTRUM_SAMPLES // 2 - 1
MIN_CELLS = 2                 # a one-cell vessel of the trunk gets these where it costs no
                              # shorter step (two_cells_where_free)
TRUNK_AREA = 0.1              # the trunk: lumen at least this fraction of the largest one


def pulse_harmonics(inflows: list, period: float) -> int:
    """H: the fewest harmonics that hold ENERGY of the energy of every inlet waveform
    (t [s], values) read linearly over `period` [s], the mean removed; H_DEFAULT without
    inlets; at least 1 (constant inlets) and at most MAX_HARMONIC (the samples' own limit)."""
    H = 0
    for t, v in inflows:
        ts = np.arange(SPECTRUM_SAMPLES) * (period / SPECTRUM_SAMPLES)
        y = np.interp(ts, np.asarray(t, float), np.asarray(v, float), period=period)
        power = np.abs(np.fft.rfft(y)[1:]) ** 2
        total = float(np.sum(power))
        if total > 0.0:           # a constant inflow has no pulse to resolve
            H = max(H, int(np.searchsorted(np.cumsum(power) / total, ENERGY)) + 1)
    if not inflows:
        return H_DEFAULT
    return min(max(H, 1), MAX_HARMONIC)


def at_rest(vessel) -> tuple:
    """(c, A) of a built solver Vessel (model/vessel.py), from one build: the smallest wave
    speed c = sqrt(K0 (m a^m - n a^n) / rho) at a = 1 over its cells [m/s] and its largest
    lumen A0 [m^2]."""
    b = vessel.build()
    c2 = np.asarray(b["K0"]) * (b["m"] - b["n"]) / b["rho"]
    return float(np.sqrt(np.min(c2))), float(np.max(b["A0"]))


def pulse_cells(length: float, c: float, period: float, harmonics: int,
                cells_per_wavelength: float) -> int:
    """Cells of a vessel of `length` [m] and wave speed c [m/s] at N cells per wavelength
    of harmonic H of a pulse of `period` [s]."""
    dx = c * period / (harmonics * cells_per_wavelength)
    n = length / dx - 1e-9
    if not (np.isfinite(n) and n < 2 ** 62):
        raise NetworkError(f"a vessel of {length:g} m with wave speed {c:g} m/s meshed at "
                           f"{cells_per_wavelength:g} cells per wavelength has too many cells")
    return max(1, int(np.ceil(n)))


def two_cells_where_free(lengths, speeds, areas, ncells) -> list:
    """The cells of pulse-meshed vessels (lengths [m], wave speeds [m/s], lumen areas at
    rest [m^2], their cells by pulse_cells) with a one-cell vessel of the trunk given
    MIN_CELLS (two) where its cells are still crossed by the wave in no less time than the
    mesh's quickest cell.  A one-cell vessel between two nodes has no neighbour to
    extrapolate with, so its reconstruction is the flat, first-order one (kernels/
    ghosts.py); on ADAN56 the aorta's chain of such segments, which every site's pulse
    crosses, doubled the error of the whole network (docs/numerics.md, Mesh).  Two cells
    give each end a neighbour; because the quickest cell keeps its transit, the network's
    shortest step stays what it was.  The trunk: lumen at least TRUNK_AREA of the largest
    (a vessel's share of the flow goes about as A^1.5): two cells cost a vessel four times
    its cell-steps (twice the cells at half the step), which narrow side branches do not
    pay back (PWDB-116: 26 of them given two cells cost 21% more cell-steps for 3% less
    error)."""
    quickest = min(length / n / c for length, c, n in zip(lengths, speeds, ncells))
    trunk = TRUNK_AREA * max(areas)
    return [MIN_CELLS if (n < MIN_CELLS and area >= trunk and length / MIN_CELLS / c >= quickest)
            else n for length, c, area, n in zip(lengths, speeds, areas, ncells)]


def describe(harmonics: int, cells_per_wavelength: float, period: float) -> dict:
    """The rule's numbers, for summaries and `vesselnet check`."""
    return {"rule": "pulse", "harmonics": int(harmonics),
            "cells_per_wavelength": float(cells_per_wavelength),
            "cell_transit_time_s": float(period / (harmonics * cells_per_wavelength))}
