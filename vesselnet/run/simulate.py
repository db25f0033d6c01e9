"""Time loop over cardiac cycles: run N cycles or until periodic, sample waveforms.

Every cycle the state at the sample points (each vessel's inlet, midpoint and outlet, and
the probes) is recorded at `sample_rate` samples per second; the largest change of
pressure between consecutive cycles over all points is the periodicity measure (mmHg).
The last cycle is returned as a :class:`vesselnet.results.Results`.
"""
from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np

from ..kernels.layout import V_A, V_P, V_Q
from ..limits import check_steps
from ..network import Network, load_network
from ..solver import hostio
from ..solver.multirate import per_rate
from .checkpoint import check_resumable, read_checkpoint, write_checkpoint
from .haemodynamics import haemodynamics
from .progress import cycle_done, progress_bar
from .results import Results
from .stats import cycle_change_mmHg, heart_stats, pressure_band_warnings


class RunWarning(UserWarning):
    """A run that finished with something to look at (pressures out of physiology)."""

STANDARD_POINTS = (("inlet", 0.0), ("mid", 0.5), ("outlet", 1.0))


def _warn_stiff_lumped(network, dt: float) -> None:
    """A warning when the lumped part is too stiff for the 1D time step (the 0D states take
    the scheme's explicit tableau and do not shorten its step)."""
    from ..model.lumped import stiffest_rate
    lp = network.validate()._validated["lumped"]
    rate, name = stiffest_rate(lp["compartments"], lp["elements"])
    if rate * dt > 2.0:
        warnings.warn(f"network {network.name!r}: lumped element {name!r} relaxes at {rate:.3g} "
                      f"1/s, too fast for the 1D time step {dt:.3g} s (rate x dt = {rate * dt:.2f} "
                      f"> 2: the explicit 0D update may oscillate or blow up); refine the mesh "
                      f"(--dx) or raise that element's resistance", RunWarning, stacklevel=3)


def cycles_asked(network: Network, cycles: int | None = None) -> int:
    """The cycles of a run: `cycles`, else the file's simulation.cycles, else 10."""
    return int(cycles if cycles is not None else
               network.data.get("simulation", {}).get("cycles", 10))


def time_step_report(solver, period: float, own: dict | None = None) -> dict:
    """Which vessel sets the one global time step, and the steps per cycle each vessel would
    need on its own (at rest, at the solver's CFL number; `own`: Solver.vessel_time_steps()
    when already at hand): how much a step of each vessel's own would save."""
    own = solver.vessel_time_steps() if own is None else own
    slowest = min(own, key=own.get)
    v = solver.vessels[list(own).index(slowest)]
    return {"limited_by": slowest, "limited_by_length_m": float(v["length"]),
            "limited_by_cells": int(v["ncells"]), "dt_at_rest_s": own[slowest],
            "steps_per_cycle_own": {k: int(np.ceil(period / d)) for k, d in own.items()}}


def _multirate_report(solver, base_steps_per_cycle: float) -> dict:
    """How the vessels shared the time steps: off, or the base steps per macro step, the
    vessels at each rate (a rate r vessel steps once every r base steps), each vessel's
    steps per cycle and the cell-steps per cycle (against one global step for all)."""
    if not solver.multirate:
        return {"on": False}
    cells = {v["name"]: int(v["ncells"]) for v in solver.vessels}
    steps = {k: base_steps_per_cycle / r for k, r in solver.rates.items()}
    cell_steps = sum(cells[k] * n for k, n in steps.items())
    return {"on": True, "base_steps_per_macro_step": solver.nmicro,
            "vessels_per_rate": {str(r): n for r, n in per_rate(solver.rates.values()).items()},
            "steps_per_cycle": steps, "cell_steps_per_cycle": cell_steps,
            "cell_steps_fraction_of_single_rate": cell_steps / (sum(cells.values())
                                                                 * base_steps_per_cycle)}


def _mesh_report(network, dx) -> dict:
    """How the vessels were meshed: one dx, the pulse rule (its numbers, network/mesh.py),
    or the cells the file gives."""
    if dx is not None:
        return {"rule": "dx", "dx_m": float(dx)}
    rule = network.validate()._validated["mesh"]
    return dict(rule) if rule is not None else {"rule": "file"}


def simulate(network, *, cycles: int | None = None, until_periodic: bool = False,
             tol_mmHg: float | None = None, sample_rate: float | None = None,
             snapshots: bool = False, cfl: float | None = None, dx: float | None = None,
             arch: str | None = None, mode: str = "auto", progress: bool = False,
             on_cycle=None, exact_sampling: bool = False, checkpoint=None,
             checkpoint_every: int = 1, resume: bool = False,
             node_ghosts: str = "linear", multirate="auto",
             cells_per_wavelength: float | None = None) -> Results:
    """Simulate `network` (a Network, a path to a JSON file, or a bundled network's name)
    over cardiac cycles.

    cycles : number of cycles (default: the file's simulation.cycles, else 10); with
        until_periodic=True, the maximum number of cycles.
    until_periodic : stop as soon as the largest pressure change between two consecutive
        cycles at every sample point is below tol_mmHg (default 1 mmHg... or the file's
        simulation.periodic_tol_mmHg).
    sample_rate : samples per second of the recorded waveforms (default 1000 Hz).
    snapshots : also record every cell of every vessel (space-time pictures).
    dx : override the mesh size [m] of every vessel.
    cells_per_wavelength : mesh every vessel by the pulse rule with this many cells per
        wavelength of the pulse's highest harmonic (network/mesh.py; the file's own mesh set
        aside).  A vessel without a mesh of its own (ncells, dx, simulation.dx) gets the
        pulse rule anyway, at the file's simulation.cells_per_wavelength or 30.
    progress : show a progress bar over cycles (stderr).
    on_cycle(cycle, change_mmHg) : called after each cycle.
    exact_sampling : land the time steps on every sample time (dt <= 1/sample_rate) instead
        of interpolating the samples linearly in time between the scheme's own steps.
    checkpoint : a file (checkpoint.npz) that gets the whole state of the run every
        `checkpoint_every` cycles, atomically (see run/checkpoint.py); with resume=True a
        run whose checkpoint exists continues from it, bit for bit as if never stopped.
    multirate : every vessel with its own time step (Solver's multirate): 'auto' (the
        default) where it applies (linear node ghosts), True, or False (one time step for
        every cell, the smallest).
    """
    if not isinstance(network, Network):
        network = load_network(network)
    if cells_per_wavelength is not None:
        if dx is not None:
            raise ValueError("give dx (one mesh size) or cells_per_wavelength (the pulse "
                             "mesh), not both")
        network = network.pulse_meshed(cells_per_wavelength)
    sim = network.data.get("simulation", {})
    cycles = cycles_asked(network, cycles)
    if cycles < 1:
        raise ValueError(f"cycles must be >= 1, got {cycles}")
    if not (isinstance(checkpoint_every, (int, np.integer)) and checkpoint_every >= 1):
        raise ValueError(f"checkpoint_every must be an integer >= 1, got {checkpoint_every!r}")
    tol = float(tol_mmHg if tol_mmHg is not None else sim.get("periodic_tol_mmHg", 1.0))
    fs = float(sample_rate if sample_rate is not None else sim.get("sample_rate", 1000.0))
    if not fs > 0:
        raise ValueError(f"sample_rate must be > 0, got {fs}")
    T = network.period
    if not network.data["vessels"]:
        if checkpoint is not None and resume:
            raise ValueError("a 0D network runs in seconds; it has no checkpoints to resume")
        from .lumped0d import simulate_lumped
        return simulate_lumped(network, cycles=cycles, until_periodic=until_periodic, tol=tol,
                               fs=fs, progress=progress, on_cycle=on_cycle)
    record = network.to_dict(self_contained=True)    # what results and checkpoints keep
    ns = max(2, int(round(T * fs)))
    options = {"sample_rate": fs, "snapshots": bool(snapshots), "cfl": cfl, "dx": dx,
               "mode": mode, "exact_sampling": bool(exact_sampling)}
    if multirate == "auto":
        multirate = node_ghosts == "linear"
    multirate = bool(multirate)
    options["multirate"] = multirate

    t_setup = time.perf_counter()
    solver = network.build_solver(cfl=cfl, dx=dx, arch=arch, mode=mode, node_ghosts=node_ghosts,
                                  multirate=multirate)
    options["cfl"] = solver.cfl      # the CFL number it runs at: given, the file's or the default
    steps_report = time_step_report(solver, T)
    check_steps(T / solver.base_dt,
                f"vessel {steps_report['limited_by']!r} ({steps_report['limited_by_length_m']:.3g} "
                f"m, {steps_report['limited_by_cells']} cell(s)) sets it")
    ids = [v["name"] for v in solver.vessels]
    points, labels = [], []
    for vi, vid in enumerate(ids):
        for lab, s in STANDARD_POINTS:
            points.append((vi, s))
            labels.append((vid, s, lab))
    for k, pr in enumerate(network.data.get("probes", [])):
        vi = ids.index(pr["vessel"])
        points.append((vi, float(pr["s"])))
        labels.append((pr["vessel"], float(pr["s"]), pr.get("name", f"probe{k}")))
    nprobe = len(points)
    if snapshots:
        for vi, v in enumerate(solver.vessels):
            for i in range(v["ncells"]):
                points.append((vi, (i + 0.5) / v["ncells"]))
    lumped_ends, lumped_names, lumped_kinds = (solver.lumped_points() if solver.nlump
                                               else ([], [], []))
    if solver.nlump:
        _warn_stiff_lumped(network, solver.base_dt)    # the 0D part's step
    pts = solver.sample_points(points, lumped_ends)
    out = solver.new_output(ns, len(points) + len(lumped_ends))
    vol0 = solver.volume() + solver.lumped_volume()
    setup_s = time.perf_counter() - t_setup

    history, prev, converged, done, volumes = [], None, False, 0, []
    steps0, wall0 = solver.steps, 0.0
    if resume and checkpoint is not None and Path(checkpoint).exists():
        ck = read_checkpoint(checkpoint)
        check_resumable(ck, record, options, Path(checkpoint))
        solver.load_state(ck["state"])
        m = ck["meta"]
        history, converged, done = list(m["history"]), bool(m["converged"]), int(m["cycles_done"])
        volumes, vol0 = list(m.get("volumes_mL", [])), float(m.get("volume0_m3", vol0))
        steps0, wall0 = solver.steps - int(m["steps"]), float(m["wall_s"])
        prev = ck["prev"]
    bar = progress_bar(cycles, progress, network.name)
    if bar is not None and done:
        bar.update(done)
    t_run = time.perf_counter()
    try:
        for c in range(done, cycles):
            if converged and until_periodic:
                break
            times = c * T + (np.arange(ns) + 1) * (T / ns)
            solver.run_sampled(times, pts, out, exact=exact_sampling)
            cur = hostio.read(out)
            change = (cycle_change_mmHg(cur[:, V_P, :nprobe], prev[:, V_P, :nprobe])
                      if prev is not None else None)
            history.append(change)
            if solver.nlump:
                volumes.append((solver.volume() + solver.lumped_volume()) * 1e6)
            prev = cur
            done = c + 1
            if change is not None and change < tol:
                converged = True
            if checkpoint is not None and (done % checkpoint_every == 0 or done == cycles):
                write_checkpoint(checkpoint, solver.save_state(), prev, {
                    "network": record, "options": options, "cycles_done": done,
                    "cycles_asked": cycles, "until_periodic": bool(until_periodic),
                    "tol_mmHg": tol, "checkpoint_every": int(checkpoint_every),
                    "history": history, "converged": converged, "volumes_mL": volumes,
                    "volume0_m3": vol0, "steps": solver.steps - steps0,
                    "wall_s": wall0 + time.perf_counter() - t_run, "period_s": T})
            cycle_done(bar, on_cycle, c + 1, change)
    finally:
        if bar is not None:
            bar.close()
    wall = wall0 + time.perf_counter() - t_run
    t_rel = np.arange(1, ns + 1) * (T / ns)
    summary = {
        "network": network.name,
        "cycles": done, "period_s": T, "periodic": converged, "tol_mmHg": tol,
        "change_mmHg": history,
        "steps": solver.steps - steps0,
        "steps_per_cycle": (solver.steps - steps0) / max(done, 1),
        "dt_s": solver.base_dt,
        "cfl": solver.cfl,
        "time_step": steps_report,
        "cells": int(sum(v["ncells"] for v in solver.vessels)),
        "mesh": _mesh_report(network, dx),
        "vessels": len(solver.vessels),
        "wall_s": wall, "setup_s": setup_s,
        "wall_s_per_cycle": wall / max(done, 1),
        "sample_rate_hz": ns / T,
        "mode": solver.mode,
        "workers": solver.workers,
        "multirate": _multirate_report(solver, (solver.steps - steps0) / max(done, 1)),
    }
    lumped = {}
    if solver.nlump:
        for j, (name, kind) in enumerate(zip(lumped_names, lumped_kinds)):
            col = prev[:, :, len(points) + j]
            if kind == "compartment":
                lumped[f"{name}:p"] = col[:, V_P].copy()
                lumped[f"{name}:V"] = col[:, V_A].copy()
            else:
                lumped[f"{name}:Q"] = col[:, V_Q].copy()
        vol = solver.volume() + solver.lumped_volume()
        summary.update(heart=heart_stats(lumped, T), blood_volume_mL=vol * 1e6,
                       blood_volume_drift=(vol - vol0) / vol0,
                       blood_volume_mL_per_beat=volumes)
    summary["warnings"] = pressure_band_warnings(prev[:, V_P, :nprobe].T, labels)
    for msg in summary["warnings"]:
        warnings.warn(msg, RunWarning, stacklevel=2)
    snap = None
    if snapshots:
        snap = {}
        k = nprobe
        for v in solver.vessels:
            sl = slice(k, k + v["ncells"])
            snap[v["name"]] = {"x": v["x"].copy(), "A": prev[:, V_A, sl].copy(),
                               "q": prev[:, V_Q, sl].copy(), "p": prev[:, V_P, sl].copy()}
            k += v["ncells"]
    res = Results(t=t_rel, labels=labels, A=prev[:, V_A, :nprobe].T.copy(),
                  q=prev[:, V_Q, :nprobe].T.copy(), p=prev[:, V_P, :nprobe].T.copy(),
                  summary=summary, network=record, snapshots=snap,
                  A0={v["name"]: v["A0"].copy() for v in solver.vessels}, lumped=lumped)
    summary["haemodynamics"] = haemodynamics(res)
    return res
