"""Ensembles: many variants of one network advanced together in the same kernels.

Each member is a copy of the network with its own parameters (scalings of stiffness,
radii, lengths, Windkessel R and C, heart period, stroke volume, relaxation time); the
members are laid side by side in one flat cell array, so one kernel launch advances all
of them (parallel over cells on large ensembles).  The time step is common to all members
(the smallest of their CFL limits) within a batch; members are grouped into batches by
their own CFL time step (within a factor dt_spread = 1.25 by default), so a stiff member
does not slow the others down.  Each member keeps its own inflow period.

Networks with a lumped part (a heart) run in lanes too: every member has its own 0D
states and parameters (only an ideal valve at a vessel end runs flat, see
Network.ideal_valve_at_vessel_end).

On the CPU, a batch of at least LANES members with the same cells per vessel runs in SIMD
lanes (Solver(lanes=LANES)): LANES members share each cell's arithmetic, padded with
copies of the last member to a multiple of LANES (their results are dropped).  In lanes
every member keeps its own time step and its numbers equal those of the member simulated
alone, bit for bit, whatever batch it is in; the grouping by time step then only serves
speed (a vector advances at its slowest member's pace), and the members of a batch are
packed in order of their time step.  Flat batches (lanes=0, or a GPU) share one time step.

multirate=True: every vessel steps with its own step (Solver's multirate) at the rates of
the base network's plan, the same for every member (solver/multirate.base_plan; the joins
it makes junctions are made so in every member), so a member's row does not depend on its
batch either; multirate lanes take one vector of LANES members per batch.

Per member the summary holds, at every probe, the systolic, diastolic and mean pressure
[mmHg] over its last cycle, the local pulse wave velocity PWV (Bramwell-Hill: the wave
speed of the tube law at the probe's mean area, instantaneous modulus) and the
foot-to-foot PWV_ff from the inlet (foot = the instant of the steepest pressure rise; NaN
where the probe's foot does not come after the inlet's within half a cycle;
only meaningful over long paths such as carotid-femoral) [m/s].

A member whose state turns non-physical or whose node fails does not take the others down:
its row gets status "failed" and the solver's message (vessel, position, time), and its
batch runs again without it (rows of the others: status "ok").
"""
from __future__ import annotations

import csv
import dataclasses
import io
import json
import time
from pathlib import Path

import numpy as np

from ..files import write_atomic
from ..model import tubelaw
from ..network import Network
from ..solver import SimulationError, Solver, hostio
from ..solver import multirate as MR
from ..solver.timestep import cfl_time_step, check_cfl
from ..solver.topology import apply_split, split_wall_jumps
from .progress import progress_bar
from .stats import cycle_change_mmHg, foot_time, heart_stats, pressure_stats
from .variants import SCALINGS, scaled

LANES = 8          # members per SIMD vector (one AVX-512 vector of doubles; docs/performance.md)


class EnsembleResults:
    """What simulate_ensemble returns: one summary row per member (dicts), the probes
    [(name, vessel, s)], the run's summary, and the last-cycle waveforms when recorded."""

    def __init__(self, rows, probes, summary, waveforms=None):
        self.rows = rows                  # one dict per member
        self.probes = probes              # [(name, vessel, s)]
        self.summary = summary
        self.waveforms = waveforms        # {member: {"t": ..., probe: P}} when recorded

    def save(self, out_dir) -> Path:
        """Write summary.csv, run.json (and waveforms.npz) into out_dir (atomically)."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        buf = io.StringIO()
        keys = list(dict.fromkeys(k for r in self.rows for k in r))   # failed rows: fewer
        w = csv.DictWriter(buf, fieldnames=keys, restval="nan")
        w.writeheader()
        for r in self.rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
        write_atomic(out / "summary.csv", buf.getvalue())
        write_atomic(out / "run.json", json.dumps(self.summary, indent=1))
        if self.waveforms:
            arrs = {}
            for m, wv in self.waveforms.items():
                for k, v in wv.items():
                    arrs[f"{m}/{k}"] = v
            b = io.BytesIO()
            np.savez_compressed(b, **arrs)
            write_atomic(out / "waveforms.npz", b.getvalue())
        return out


def _path_lengths(network: Network):
    """Distance [m] along the vessels from the inlet node to every node."""
    import networkx as nx          # only here: its import costs a tenth of a second
    G = nx.Graph()
    for v in network.data["vessels"]:
        G.add_edge(v["from"], v["to"], weight=float(v["length"]))
    return nx.single_source_dijkstra_path_length(G, _root_node(network))


def _root_node(network: Network):
    """The node the pulse starts from: the first inlet's, or (a heart-driven network) the
    first vessel's proximal node."""
    if network.data["inlets"]:
        return network.data["inlets"][0]["node"]
    return network.data["vessels"][0]["from"]


def _shift_lump(nd, node_off: int):
    """A node of one member with its lumped references (compartment indices, an RCR's
    drain) shifted to the stacked node list."""
    if nd.lump is not None and "a" in nd.lump:
        lump = dict(nd.lump)
        for key in ("a", "b"):
            if key in lump:
                lump[key] += node_off
        nd = dataclasses.replace(nd, lump=lump)
    if nd.drain >= 0:
        nd = dataclasses.replace(nd, drain=nd.drain + node_off)
    return nd


def stack(parts):
    """Several networks' (vessels, joins, nodes) side by side for one Solver: vessel
    indices of joins and node ends shifted.  Returns (vessels, joins, nodes, offsets)."""
    vessels, joins, nodes, offsets = [], [], [], []
    for vs, js, ns in parts:
        off = len(vessels)
        offsets.append(off)
        vessels += vs
        joins += [(a + off, b + off) for a, b in js]
        node_off = len(nodes)
        nodes += [_shift_lump(dataclasses.replace(nd, ends=[(vi + off, side) for vi, side in nd.ends]),
                              node_off) for nd in ns]
    return vessels, joins, nodes, offsets


def plan(network: Network, variants: list, *, dx=None, cfl=None, mode: str = "auto",
         arch=None, dt_spread: float | None = 1.25, lanes="auto", multirate: bool = False
         ) -> dict:
    """The batches of an ensemble, decided once (in-process and distributed runs share it, so
    that their rows are the same): {"members", "parts", "groups": [(member indices, lanes)],
    "cfl", "dts", "multirate": the base network's plan (solver/multirate.base_plan) or
    None}.  See simulate_ensemble for dt_spread, lanes and multirate."""
    if not variants:
        raise ValueError("simulate_ensemble needs at least one variant")
    if cfl is not None:
        check_cfl(cfl)
    members = [scaled(network, v) for v in variants]
    parts = [m.build_parts(dx=dx, prefix=f"m{k}:") for k, m in enumerate(members)]
    built = [[v.build() for v in p[0]] for p in parts]
    # a one-cell vessel joined across a jump in the wall is coupled by a junction (as the
    # Solver does); decided per member, so that lanes only group members of one topology
    parts = [(p[0], *split_wall_jumps(b, p[1], p[2])) for p, b in zip(parts, built)]
    cfl_ = cfl if cfl is not None else network.run_cfl(parts[0][2])
    groups = [list(range(len(members)))]
    dts = np.array([cfl_time_step(b, cfl_, joins=p[1])
                    for p, b in zip(parts, built)])                    # own CFL step
    if dt_spread is not None and len(members) > 1:
        if not dt_spread >= 1.0:
            raise ValueError(f"dt_spread must be >= 1, got {dt_spread!r}")
        order = np.argsort(-dts)
        groups, cur = [], [int(order[0])]
        for k in order[1:]:
            if dts[cur[0]] / dts[k] <= dt_spread:
                cur.append(int(k))
            else:
                groups.append(sorted(cur))
                cur = [int(k)]
        groups.append(sorted(cur))
    if lanes == "auto":
        from .. import backend
        backend.init(arch)
        auto = (LANES if backend.current_arch() == "cpu" and mode != "parallel"
                and not network.ideal_valve_at_vessel_end() else 0)
    elif isinstance(lanes, (int, np.integer)) and (lanes == 0 or lanes >= 2):
        auto = int(lanes)
    else:
        raise ValueError(f"lanes must be 'auto', 0 or an integer >= 2, got {lanes!r}")
    if auto:
        # lanes need one mesh and topology: split each group by the members' cells per
        # vessel and joins
        mesh = [(tuple(v.ncells for v in p[0]), tuple(p[1])) for p in parts]
        groups = [[k for k in g if mesh[k] == key] for g in groups
                  for key in dict.fromkeys(mesh[k] for k in g)]
    out = []
    for g in groups:
        nl = auto if (lanes != "auto" or len(g) >= LANES) else 0
        if nl:          # vectors of members with similar time steps (results do not depend on it)
            g = sorted(g, key=lambda k: -dts[k])
        if nl and multirate:     # multirate lanes take one vector per batch (Solver)
            out += [(g[i:i + nl], nl) for i in range(0, len(g), nl)]
        else:
            out.append((g, nl))
    mr = None
    if multirate:
        vs, js, ns = network.build_parts(dx=dx)
        mr = MR.base_plan([v.build() for v in vs], js, ns, cfl_, 0.0)
    return {"members": members, "parts": parts, "groups": out, "cfl": cfl_, "dts": dts,
            "multirate": mr}


def run_group(network: Network, variants: list, members: dict, parts: dict, g: list, nl: int,
              *, cycles: int, sample_rate: float, cfl: float, mode: str, arch, waveforms: bool,
              progress: bool, multirate: dict | None = None) -> dict:
    """One batch of the plan: members g (global indices; variants, members and parts are
    indexed by them) in nl lanes; multirate: the plan's (its joins made junctions in every
    member, its rates).  Returns {"rows": {k: row}, "failed": {k: message}, "probes",
    "summary" (None when every member failed), "waveforms": {"m<k>": ...}}."""
    failed = {}
    if multirate:
        parts = {k: (parts[k][0], *apply_split([v.name for v in parts[k][0]], parts[k][1],
                                                  parts[k][2], multirate["split"])) for k in g}
    owner = {item.name: k for k in g for item in (*parts[k][0], *parts[k][2])}
    res, g = _run_isolating_failures(
        g, failed, owner, lambda gg: _run_batch(
            network, [variants[k] for k in gg], [members[k] for k in gg],
            [parts[k] for k in gg], cycles=cycles, sample_rate=sample_rate, cfl=cfl,
            mode=mode, arch=arch, waveforms=waveforms, progress=progress, lanes=nl,
            rates=multirate["rates"] if multirate else None))
    out = {"rows": {}, "failed": failed, "probes": None, "summary": None, "waveforms": {}}
    if res is None:
        return out
    out["probes"], out["summary"] = res.probes, res.summary
    for local, k in enumerate(g):
        row = dict(res.rows[local])
        row["member"] = k
        if row["name"] == f"m{local}":
            row["name"] = f"m{k}"
        out["rows"][k] = row
        if res.waveforms:
            out["waveforms"][f"m{k}"] = res.waveforms[f"m{local}"]
    return out


def failed_row(variants: list, k: int, msg: str) -> dict:
    """The summary row of member k that failed."""
    return {"member": k, "name": variants[k].get("name", f"m{k}"),
            **{s: float(variants[k].get(s, 1.0)) for s in SCALINGS},
            "status": "failed", "error": msg}


def assemble(variants: list, outs: list, cycles: int) -> EnsembleResults:
    """EnsembleResults from the run_group outputs of every batch (in plan order)."""
    rows, wf, batches, probes, failed = [None] * len(variants), {}, [], None, {}
    for o in outs:
        failed.update(o["failed"])
        if o["summary"] is None:
            continue
        probes = o["probes"]
        for k, row in o["rows"].items():
            rows[k] = dict(row, batch=len(batches))
        wf.update(o["waveforms"])
        batches.append(o["summary"])
    for k, msg in failed.items():
        rows[k] = failed_row(variants, k, msg)
    if not batches:
        raise SimulationError(f"every member failed; member 0: {failed[min(failed)]}")
    wall = sum(p["wall_s"] for p in batches)
    mc = sum(p["member_cycles"] for p in batches)
    summary = {"members": len(variants), "batches": len(batches),
               "cells": int(sum(p["cells"] for p in batches)),
               "steps": int(sum(p["steps"] for p in batches)), "wall_s": wall,
               "setup_s": sum(p["setup_s"] for p in batches), "cycles": cycles,
               "member_cycles": mc, "member_cycles_per_s": mc / wall if wall > 0 else None,
               "dt_s": [p["dt_s"] for p in batches], "cfl": batches[0].get("cfl"),
               "mode": [p["mode"] for p in batches],
               "lanes": [p["lanes"] for p in batches],
               "multirate": any(p.get("multirate") for p in batches),
               "failed": len(failed)}
    return EnsembleResults(rows, probes, summary, wf or None)


def _run_isolating_failures(group, failed, owner, run):
    """run(group) for a batch of members; when a member's state blows up or one of its
    nodes fails (a SimulationError naming its vessels or node; owner: name -> member), that
    member is recorded in `failed` (member -> message) and the batch runs again without it.
    Returns (result, members that ran), or (None, []) when every member failed."""
    group = list(group)
    while group:
        try:
            return run(group), group
        except SimulationError as exc:
            names = ([exc.node] if exc.node else []) + exc.vessels
            bad = {owner[n] for n in names if n in owner} & set(group)
            if not bad:
                raise
            for k in bad:
                failed[k] = str(exc)
            group = [k for k in group if k not in bad]
    return None, []


def _run_batch(network, variants, members, parts, *, cycles, sample_rate, cfl, mode, arch,
               waveforms, progress, lanes=0, rates=None):
    """One batch: the members side by side in one solver, one common time step; with
    lanes, padded with copies of the last member to a multiple of `lanes` (same names: a
    failure of a copy is one of that member, whose lane comes first).  rates: every
    member's vessels step at these multirate rates (None: one rate)."""
    pad = (-len(parts)) % lanes if lanes else 0
    vessels, joins, nodes, offsets = stack(list(parts) + [parts[-1]] * pad)
    t0 = time.perf_counter()
    solver = Solver(vessels, joins=joins, nodes=nodes, cfl=cfl, mode=mode, arch=arch,
                    members=len(parts) + pad, lanes=lanes,
                    multirate=list(rates) * (len(parts) + pad) if rates else False)
    setup = time.perf_counter() - t0
    ids = network.vessel_ids
    probes = [(p.get("name", f"probe{i}"), p["vessel"], float(p["s"]))
              for i, p in enumerate(network.data.get("probes", []))]
    if not probes:
        probes = [(f"{vid}@0.5", vid, 0.5) for vid in ids[:3]]
    root = _root_node(network)
    inlet_vessel = next(i for i, v in enumerate(network.data["vessels"]) if v["from"] == root)
    points = []
    for k in range(len(members)):
        points.append((offsets[k] + inlet_vessel, 0.0))
        for _, vid, s in probes:
            points.append((offsets[k] + ids.index(vid), s))
    npp = len(probes) + 1
    periods = np.array([m.period for m in members])
    Tmax = float(periods.max())
    t_end = cycles * Tmax
    window = min(2 * Tmax, t_end)
    ns = int(round(window * sample_rate))
    times = t_end - window + (np.arange(ns) + 1) * (window / ns)
    # a heart: each member's left ventricle (V, p) for its stroke volume and output
    hearts = [f"m{k}:LV" for k in range(len(members))] if solver.nlump else []
    lv_ends, lv_names, _ = solver.lumped_points(hearts) if hearts else ([], [], [])
    lv_col = {name: len(points) + j for j, name in enumerate(lv_names)}
    pts = solver.sample_points(points, lv_ends)
    out = solver.new_output(ns, len(points) + len(lv_ends))
    bar = progress_bar(int(np.ceil(t_end / Tmax)), progress, f"{len(members)} members")
    t_run = time.perf_counter()
    # warm-up cycles through the same in-kernel sampled path as the recorded window (one
    # dummy sample at the end of each cycle, for the progress bar): one kernel to compile
    warm_pts = solver.sample_points(points[:1])
    warm_out = solver.new_output(1, 1)
    c = 0
    while (c + 1) * Tmax <= t_end - window + 1e-12 * Tmax:     # whole cycles, to round-off
        c += 1
        solver.run_sampled([c * Tmax], warm_pts, warm_out)
        if bar:
            bar.update(1)
    solver.run_sampled(times, pts, out)
    if bar:
        bar.update(bar.total - bar.n)
        bar.close()
    wall = time.perf_counter() - t_run
    data = hostio.read(out)
    dist = [_path_lengths(m) for m in members]
    rows, wf = [], {}
    for k, (net, var) in enumerate(zip(members, variants)):
        T = periods[k]
        n_last = int(round(T / (window / ns)))
        P = data[:, 2, k * npp:(k + 1) * npp]
        last = P[-n_last:]
        prev = P[-2 * n_last:-n_last] if 2 * n_last <= ns else None
        tt = times[-n_last:]
        row = {"member": k, "name": var.get("name", f"m{k}")}
        row.update({s: float(var.get(s, 1.0)) for s in SCALINGS})
        row["status"] = "ok"
        row["change_mmHg"] = cycle_change_mmHg(last, prev) if prev is not None else float("nan")
        t_in = foot_time(tt, last[:, 0])
        for j, (pname, vid, s) in enumerate(probes):
            Pj = last[:, j + 1]
            row.update({f"{pname}:{key}": val for key, val in pressure_stats(Pj).items()})
            vdata = next(v for v in net.data["vessels"] if v["id"] == vid)
            L = dist[k][vdata["from"]] + s * float(vdata["length"])
            delay = (foot_time(tt, Pj) - t_in) % T
            # foot-to-foot from the inlet (meaningful over long paths, e.g. carotid-femoral);
            # a foot found up to half a cycle *before* the inlet's (delay wrapped past T/2)
            # means the path is too short to resolve the transit time: NaN, not a tiny PWV
            ok = L > 0 and 0 < delay < 0.5 * T
            row[f"{pname}:PWV_ff_m_s"] = float(L / delay) if ok else float("nan")
            # local (Bramwell-Hill) wave speed at the probe's mean area, instantaneous modulus
            sv = solver.vessels[offsets[k] + ids.index(vid)]
            i = min(int(s * sv["ncells"]), sv["ncells"] - 1)
            A_mean = float(np.mean(data[-n_last:, 0, k * npp + j + 1]))
            c_loc = tubelaw.wave_speed(A_mean, sv["A0"][i], sv["K0"][i], sv["m"], sv["n"], sv["rho"])
            row[f"{pname}:PWV_m_s"] = float(c_loc)
        if f"m{k}:LV" in lv_col:
            V = data[-n_last:, 0, lv_col[f"m{k}:LV"]]
            Plv = data[-n_last:, 2, lv_col[f"m{k}:LV"]]
            h = heart_stats({"LV:V": V, "LV:p": Plv}, T)["LV"]
            row.update({f"LV:{key}": val for key, val in h.items()})
        rows.append(row)
        if waveforms:
            wf[f"m{k}"] = {"t": tt - tt[0], **{pname: last[:, j + 1] for j, (pname, _, _) in
                                                enumerate(probes)}}
    summary = {"members": len(members), "cells": solver.ncells_total, "steps": solver.steps,
               "dt_s": solver.dt, "cfl": solver.cfl, "wall_s": wall, "setup_s": setup, "cycles": cycles,
               "member_cycles": float(np.sum(t_end / periods)),
               "member_cycles_per_s": float(np.sum(t_end / periods)) / wall if wall > 0 else None,
               "mode": solver.mode, "lanes": lanes, "multirate": solver.multirate}
    return EnsembleResults(rows, probes, summary, wf or None)
