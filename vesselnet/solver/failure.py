"""What went wrong in a failed step: the node or cell, its member (lane) and the time."""
from __future__ import annotations

import numpy as np

from ..kernels import layout as L
from ..kernels import nodes as KN
from ..kernels.timestep import HUGE
from ..model import tubelaw
from . import hostio
from .errors import SimulationError
from .layout import locate


def diagnose(dev, vessels: list, nodes: list, ints: np.ndarray) -> SimulationError:
    """The SimulationError for a failed run (ints: the kernels' integers after it)."""
    badt = hostio.read(dev.scal)[L.S_BADT]          # per pack (and lane)
    t = float(np.max(badt))
    sh = dev.sh
    if ints[L.I_STATUS] == L.STATUS_NODE or 0 <= ints[L.I_BADNODE] < dev.nnodes:
        # a failed node is the cause of whatever else went wrong in that step
        k = int(ints[L.I_BADNODE])
        node_f = dev.nodes_np(dev.node_f)
        if sh is not None:                # the first member (lane) of the pack that failed
            p, j = divmod(k, sh.nn)
            lanes = [ln for ln in range(sh.L) if node_f[L.NF_FAIL, (p * sh.L + ln) * sh.nn + j]]
            lane = lanes[0] if lanes else 0
            k, t = (p * sh.L + lane) * sh.nn + j, float(badt[p, lane])
        nd = nodes[k]
        res = float(node_f[L.NF_RES, k])
        names = [vessels[vi]["name"] for vi, _ in nd.ends]
        why = (f"relative mass residual {res:.3g} after {KN.MAX_OUTER} Newton iterations"
               if nd.kind == "junction" else
               f"no star state found in {KN.MAX_INNER} Newton iterations (the boundary "
               f"condition has no solution with A > 0 near this state)")
        return SimulationError(
            f"{nd.kind} node {nd.name!r} (vessels {', '.join(names)}) did not converge at "
            f"t = {t:.6g} s: {why}{_speeds(dev, vessels, nd, ints)}", vessels=names, node=nd.name,
            t=t)
    cell = int(ints[L.I_BADCELL])
    # the new (rejected) state: the step that failed still ended with the parity flip, so
    # it is the current slot
    st = dev.cells_np(dev.st)[int(ints[L.I_PAR])]
    if sh is not None:                    # the first member (lane) of the pack that failed
        p, c = divmod(cell, sh.nc)
        cand = [(p * sh.L + ln) * sh.nc + c for ln in range(sh.L)]
        bad = [x for x in cand if not (st[L.V_A, x] > 0 and np.all(np.abs(st[:, x]) < HUGE))]
        cell = (bad or cand)[0]
        t = float(badt[p, cand.index(cell)])
    else:                                 # multirate: the cell's own step, r base steps
        r = float(hostio.read(dev.par)[L.P_RATE, cell])
        t += (r - 1.0) * float(hostio.read(dev.scal)[L.S_DT, 0])
    v, i = locate(vessels, cell)
    A, q, p = st[:, cell]
    return SimulationError(
        f"non-physical state in vessel {v['name']!r} at cell {i} (x = {v['x'][i]:.6g} m) "
        f"at t = {t:.6g} s: A = {A:.6g} m^2, q = {q:.6g} m^3/s, p = {p:.6g} Pa "
        f"(A <= 0 or NaN)", vessels=[v["name"]], t=t)


CHOKE = 0.5          # |u|/c at a node's end cells above which the message says what it means


def _speeds(dev, vessels: list, nd, ints: np.ndarray) -> str:
    """'; |u|/c in its end cells: ...' at the start of the step in which the node failed
    ('' where that state is not finite; in lanes, the failing member's cells, the same
    numbers as its run alone): a flow near the wave speed is where the Riemann invariants
    of the node have no star state (it chokes)."""
    # the state the failed step started from (the step still ended with the parity flip)
    st = dev.cells_np(dev.st)[1 - int(ints[L.I_PAR])]
    parts, worst = [], 0.0
    for vi, side in nd.ends:
        v = vessels[vi]
        i = v["ncells"] - 1 if side > 0 else 0
        A, q = st[L.V_A, v["offset"] + i], st[L.V_Q, v["offset"] + i]
        c = tubelaw.wave_speed(A, v["A0"][i], v["K0"][i], v["m"], v["n"], v["rho"])
        mach = abs(q / A) / c if A > 0 and np.isfinite(q) and np.isfinite(c) and c > 0 else np.nan
        if not np.isfinite(mach):
            return ""
        worst = max(worst, mach)
        parts.append(f"{v['name']} {mach:.2f}")
    hint = (" (from about 0.5 the flow at the node itself can reach its wave speed, where "
            "it outruns its pressure waves and the node has no star state: less inflow, or "
            "wider or stiffer vessels there)" if worst > CHOKE else "")
    return f"; |u|/c in its end cells: {', '.join(parts)}{hint}"
