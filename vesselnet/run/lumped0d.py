"""Runs of networks that are all 0D (no vessels): the lumped model of model/lumped.py
stepped on the host with the explicit BPR(3,4,3) tableau, sampled like a 1D run.

The time step is the file's simulation.dt (default DT_DEFAULT), shortened so that whole
steps land on every sample time.  Each beat, every compartment's pressure and volume and
every element's flow are recorded; the periodicity measure is the largest change of a
compartment pressure between two beats (mmHg), as for the 1D points.
"""
from __future__ import annotations

import math
import time

import numpy as np

from ..model.lumped import LumpedModel, stiffest_rate
from .progress import cycle_done, progress_bar
from .results import Results
from .stats import cycle_change_mmHg, heart_stats

DT_DEFAULT = 2.5e-4         # [s]: third-order steps; 0.08% of the pulse range from the
                            # circulation package at its dt = 2e-5 (tests/test_lumped.py)


def lumped_series_names(model: LumpedModel) -> list:
    """Names of the recorded series: "NAME:p" and "NAME:V" per compartment, "NAME:Q" per
    element."""
    return ([f"{c.name}:{q}" for c in model.compartments for q in ("p", "V")]
            + [f"{e.name}:Q" for e in model.elements])


def record(model: LumpedModel, t: float, y: np.ndarray) -> np.ndarray:
    """The recorded series at one time, in the order of lumped_series_names."""
    p, Q, _ = model.evaluate(t, y)
    pv = np.column_stack([p, y[:model.nc]]).ravel()
    return np.concatenate([pv, Q])


def simulate_lumped(network, *, cycles: int, until_periodic: bool, tol: float, fs: float,
                    progress: bool = False, on_cycle=None) -> Results:
    """Run a vessel-free network over `cycles` beats (module docstring)."""
    val = network.validate()._validated
    lp = val["lumped"]
    model = LumpedModel(lp["compartments"], lp["elements"])
    T = network.period
    ns = max(2, int(round(T * fs)))
    dt_max = float(network.data.get("simulation", {}).get("dt", DT_DEFAULT))
    per_sample = max(1, math.ceil((T / ns) / dt_max))
    dt = T / (ns * per_sample)
    rate, name = stiffest_rate(lp["compartments"], lp["elements"])
    if rate * dt > 2.0:
        raise ValueError(f"network {network.name!r}: simulation.dt = {dt:g} s is too long for "
                         f"lumped element {name!r} (it relaxes at {rate:.3g} 1/s; rate x dt = "
                         f"{rate * dt:.2f} > 2): give a dt below {2.0 / rate:.3g} s")
    names = lumped_series_names(model)
    pcols = [k for k, n in enumerate(names) if n.endswith(":p")]     # the periodicity measure
    y = model.initial_state()
    vol0 = model.volume(y)
    history, prev, converged, done, volumes = [], None, False, 0, []
    bar = progress_bar(cycles, progress, network.name)
    t_run = time.perf_counter()
    try:
        for c in range(cycles):
            if converged and until_periodic:
                break
            cur = np.empty((ns, len(names)))
            for i in range(ns):
                for j in range(per_sample):
                    t = c * T + (i * per_sample + j) * dt
                    y = model.step(t, y, dt)
                cur[i] = record(model, c * T + (i + 1) * per_sample * dt, y)
            if not np.all(np.isfinite(cur)):
                bad = names[int(np.flatnonzero(~np.all(np.isfinite(cur), axis=0))[0])]
                raise FloatingPointError(f"network {network.name!r}: {bad} became non-finite in "
                                         f"beat {c + 1} (t <= {(c + 1) * T:g} s); check the "
                                         f"lumped parameters or lower simulation.dt ({dt:g} s)")
            change = cycle_change_mmHg(cur[:, pcols], prev[:, pcols]) if prev is not None else None
            history.append(change)
            volumes.append(model.volume(y) * 1e6)
            prev, done = cur, c + 1
            if change is not None and change < tol:
                converged = True
            cycle_done(bar, on_cycle, c + 1, change)
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t_run
    lumped = {n: prev[:, k].copy() for k, n in enumerate(names)}
    vol = model.volume(y)
    summary = {"network": network.name, "cycles": done, "period_s": T, "periodic": converged,
               "tol_mmHg": tol, "change_mmHg": history, "steps": done * ns * per_sample,
               "steps_per_cycle": ns * per_sample, "dt_s": dt, "cells": 0, "vessels": 0,
               "wall_s": wall, "setup_s": 0.0, "wall_s_per_cycle": wall / max(done, 1),
               "sample_rate_hz": ns / T, "mode": "lumped (host)", "workers": 1,
               "heart": heart_stats(lumped, T),
               "blood_volume_mL": vol * 1e6,
               "blood_volume_drift": (vol - vol0) / vol0 if vol0 else 0.0,
               "blood_volume_mL_per_beat": volumes,
               "warnings": []}
    t_rel = np.arange(1, ns + 1) * (T / ns)
    empty = np.zeros((0, ns))
    return Results(t=t_rel, labels=[], A=empty, q=empty, p=empty, summary=summary,
                   network=network.to_dict(self_contained=True), lumped=lumped)
