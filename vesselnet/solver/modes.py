"""How a solver runs: the mode (fused, serial, parallel), its workers and their shares."""
from __future__ import annotations

import warnings

import numpy as np
import taichi as ti

from .. import backend
from ..kernels import entry as K
from ..kernels import layout as L
from ..kernels.layout import NLEVELS
from ..kernels.workers import (NPART, PART_CELLS, PART_LEVEL0, PART_NODES, PART_WHOLE,
                               SYNC_STRIDE)
from . import hostio
from .device import MAX_WORKERS
from .layout import NG

MODES = ("auto", "fused", "serial", "parallel")
# cells per fused worker: below this a second worker gains little and can lose more
# waiting for its thread at the start of a launch (measurements: docs/performance.md)
CELLS_PER_WORKER = 100
# polls a probed worker waits for the others before it gives up (about a second)
PROBE_SPINS = 200_000_000

_PROBED = {}


def concurrent_workers(n: int) -> int:
    """n if n fused workers run at the same time on this Taichi (probed once per process,
    see kernels/workers.py), else 1 with a warning."""
    if n <= 1:
        return 1
    if n not in _PROBED:
        sync = ti.ndarray(ti.i32, shape=(SYNC_STRIDE * (n + 1),))
        sync.fill(0)
        K.probe_workers(sync, n, PROBE_SPINS)
        flags = hostio.read(sync)[SYNC_STRIDE::SYNC_STRIDE][:n]
        _PROBED[n] = bool(np.all(flags == 1))
        if not _PROBED[n]:
            warnings.warn(f"Taichi did not run {n} fused workers at the same time; the fused "
                          f"kernels run on one thread (mode 'serial')")
    return n if _PROBED[n] else 1


def choose_mode(mode: str, workers, *, ncells: int, lanes: int):
    """(mode, workers) for the requested mode and workers (see Solver)."""
    if mode not in MODES:
        raise ValueError(f"mode must be 'auto', 'fused', 'serial' or 'parallel', got {mode!r}")
    on_cpu = backend.current_arch() == "cpu"
    if mode == "auto":
        mode = "fused" if on_cpu else "parallel"
    if mode in ("serial", "parallel") and workers not in (None, 1):
        raise ValueError(f"workers applies to mode 'fused' (or 'auto' on the CPU), "
                         f"not {mode!r}; got workers={workers!r}")
    if mode == "parallel":
        if lanes:
            raise ValueError("lanes run in the fused modes ('fused', 'serial', or 'auto' on "
                             "the CPU), not in mode 'parallel'")
        return mode, 1
    if mode == "serial":
        return mode, 1
    # a fused worker must have a thread of its own (see kernels/workers.py); the probe
    # (a kernel) runs only when more than one worker is wanted
    limit = min(backend.cpu_threads(), MAX_WORKERS) if on_cpu else 1
    if workers is None:
        workers = max(1, min(limit, ncells // CELLS_PER_WORKER))
    elif not (isinstance(workers, (int, np.integer)) and 1 <= workers <= limit):
        raise ValueError(f"workers must be an integer from 1 to {limit} (the CPU threads "
                         f"Taichi runs on), got {workers!r}")
    return mode, concurrent_workers(int(workers)) if workers > 1 else 1


def partition(nw: int, ncells: int, node_ends: list, levels=None, cost=None,
              allowed=None) -> np.ndarray:
    """Each fused worker's cells (row PART_CELLS: first cell of worker w, and the end) and
    nodes (row PART_NODES).  Cells and nodes are solved in different phases between
    barriers, so each is shared out on its own: cells by their cost (`cost`: the work of
    each position of the flat layout, None: 1 each), nodes by their number of vessel ends
    (the cost of a node solve grows with its ends).  node_ends: the ends of each node the
    kernels see.  levels: the first cell of each multirate level and the end
    (solver/multirate.level_starts; None: every cell at level 0); each level's cells are
    shared out on their own (rows PART_LEVEL0 + lv), since a base step may step some
    levels only.  allowed (whole_cuts): the positions where a share may start; with it
    every share holds whole chains of joined vessels and part[PART_WHOLE, 0] = 1 (the
    kernels then skip the barrier between a stage's two cell passes, kernels/step.py)."""
    part = np.zeros((NPART, MAX_WORKERS + 1), np.int32)
    if levels is None:
        levels = [0] + [ncells] * NLEVELS
    if allowed is not None and not all(allowed[c] for c in list(levels) + [0, ncells]):
        allowed = None                 # a level would start inside a chain: plain shares
    part[PART_CELLS, :nw + 1] = _split(0, ncells, nw, cost, allowed)
    for lv in range(NLEVELS):
        part[PART_LEVEL0 + lv, :nw + 1] = _split(levels[lv], levels[lv + 1], nw, cost, allowed)
    part[PART_WHOLE, 0] = int(allowed is not None)
    ends = np.concatenate([[0], np.cumsum(node_ends)])
    part[PART_NODES, :nw + 1] = [np.argmin(np.abs(ends - w * ends[-1] / nw))
                                 for w in range(nw + 1)]
    part[PART_NODES, nw] = len(node_ends)
    return part


def _split(a: int, b: int, nw: int, cost=None, allowed=None) -> list:
    """Bounds of nw consecutive shares of the positions a <= j < b, of equal count or, with
    `cost`, of about equal summed cost; with `allowed`, each inner bound is the allowed
    position nearest (in summed cost) to that bound."""
    if b <= a or (cost is None and allowed is None):
        return [a + w * (b - a) // nw for w in range(nw + 1)]
    c = np.ones(b - a) if cost is None else np.asarray(cost, float)[a:b]
    cum = np.concatenate([[0.0], np.cumsum(c)])
    if allowed is None:
        cuts = [a + int(np.searchsorted(cum, w * cum[-1] / nw)) for w in range(1, nw)]
        return [a] + cuts + [b]
    ok = np.flatnonzero(np.asarray(allowed)[a:b + 1])          # offsets from a; 0 and b - a
    cuts = [a + int(ok[np.argmin(np.abs(cum[ok] - w * cum[-1] / nw))]) for w in range(1, nw)]
    return [a] + list(np.maximum.accumulate(cuts)) + [b] if cuts else [a, b]


def whole_cuts(ncells: int, vessels: list, src: np.ndarray) -> np.ndarray:
    """allowed[c] for 0 <= c <= ncells: True where a worker's share of the flat layout may
    start at position c without parting a chain of joined vessels.  vessels: built, with
    their "offset" (solver/layout.py; a vessel's positions are its cells and NG ghost cells
    each side); a ghost that repeats a cell of another vessel (src, across a join) ties the
    two vessels.  The positions a cell pass reads at a cell (its stencil, through ghosts
    across joins) then lie in its worker's share."""
    spans = [(v["offset"] - NG, v["offset"] + v["ncells"] + NG) for v in vessels]
    label = np.arange(ncells)
    first = ncells + np.arange(len(spans))                     # one label per vessel
    parent = np.concatenate([np.arange(ncells), first])
    for i, (s0, s1) in enumerate(spans):
        label[s0:s1] = first[i]

    def root(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for g in np.flatnonzero(label[np.asarray(src)] != label):
        ra, rb = root(label[g]), root(label[src[g]])
        parent[max(ra, rb)] = min(ra, rb)
    labels, inverse = np.unique(label, return_inverse=True)
    unit = np.array([root(x) for x in labels])[inverse]
    lo = np.full(len(parent), ncells)
    hi = np.full(len(parent), -1)
    np.minimum.at(lo, unit, np.arange(ncells))
    np.maximum.at(hi, unit, np.arange(ncells))
    inside = np.zeros(ncells + 2, int)         # cuts lo < c <= hi part a unit
    used = hi >= 0
    np.add.at(inside, lo[used] + 1, 1)
    np.add.at(inside, hi[used] + 1, -1)
    return np.cumsum(inside)[:ncells + 1] == 0


def cell_costs(bf: np.ndarray) -> np.ndarray:
    """The work of each position of the flat layout: 0 for a ghost beyond a node end that the
    cell loops skip (bf = GHOST_SKIP; ADAN56 at N = 21 has about as many as cells), 1 for a
    position they compute (a cell, or a ghost across a join that repeats its cell's work)."""
    return np.where(bf[0] == L.GHOST_SKIP, 0.0, 1.0)


def cell_shares(bf: np.ndarray, vessels: list, src: np.ndarray) -> tuple:
    """(cost, allowed) of partition for the flat layout: cell_costs and whole_cuts."""
    return cell_costs(bf), whole_cuts(len(src), vessels, src)


class WorkerControl:
    """Picks the fused workers of every launch from the speed measured while running.

    Spinning workers wait for each other at every barrier, so when another process takes
    a core the partner is descheduled and two workers run slower than one.  The results
    do not depend on the workers (bit for bit), so the solver splits its runs into launches
    of about `target_s` seconds (long next to the up to ~15 ms a launch may wait for its
    threads to start: launches of 50 ms made ADAN56 30% slower) and this controller
    chooses each launch's workers: the
    count with the lowest recent cost per step, with short trial launches of the other
    count, rarer while they keep confirming the choice (1 in 2 up to 1 in MAX_INTERVAL
    launches), and at once when the current cost jumps (the machine became busy).

    A launch on several workers whose process got the CPU time of all of them
    (`cpu_s` >= SHARE x workers x wall seconds) had no core taken by another process, so
    it calls for no trial: then the trials come only every MAX_INTERVAL such launches
    (for what the process cannot see, such as a virtual machine's host slowing a CPU).
    On a quiet machine every trial of one worker is lost time, and a sampled run
    launches once per cardiac cycle, so a trial took a whole cycle (ADAN56 at N = 16 on
    2 CPUs: 0.22 s against 0.13) and a run of a few cycles spent a third of them on it.
    """
    FIRST_STEPS = 32         # steps of a launch whose cost is not known yet: it only sizes
                             # the next one (the up to ~15 ms its threads may take to start
                             # would weigh in a short launch as it never does in a long one)
    TRIAL = 0.25             # a trial launch is this fraction of target_s
    MAX_INTERVAL = 64        # launches between trials at most (also of those that had
                             # their cores)
    JUMP = 1.3               # a cost this much above its average triggers a trial
    SHARE = 0.8              # CPU seconds per worker and wall second of a launch that had
                             # every worker on a core (a busy core gives ~2/3, the ~15 ms
                             # a launch may wait for its threads ~0.9 on short launches)

    def __init__(self, counts, target_s: float = 1.0):
        self.counts = list(dict.fromkeys(counts))
        self.current = self.counts[0]
        self.cost = {n: None for n in self.counts}
        self.target_s = target_s
        self.interval = 2
        self.wait = 1            # launches until the next trial
        self.trials = 0
        self.launches = {n: 0 for n in self.counts}
        self.sizing = {n: None for n in self.counts}   # cost per step of a sizing launch
        self._sizing_launch = False
        self.held = 0            # launches since the last trial that had their cores

    def plan(self, cap: int):
        """(workers, max_steps, trial) of the next launch; cap: the most steps wanted."""
        others = [n for n in self.counts if n != self.current]
        trial = bool(others) and self.cost[self.current] is not None and self.wait <= 0
        nw = others[0] if trial else self.current
        est = next((c for c in (self.cost[nw], self.cost[self.current], self.sizing[nw])
                    if c is not None), None)
        self._sizing_launch = est is None and self.FIRST_STEPS < cap
        if est is None:
            steps = self.FIRST_STEPS
        else:
            # a trial, and the first measured launch of a count, are short ones
            short = trial or self.cost[nw] is None
            steps = int(self.target_s * (self.TRIAL if short else 1.0) / max(est, 1e-9))
        return nw, max(1, min(steps, cap)), trial

    def record(self, nw: int, steps: int, seconds: float, trial: bool,
               cpu_s: float | None = None) -> None:
        """The measured wall time of a launch of `steps` steps on nw workers, and the CPU
        seconds its process used meanwhile (None: not known)."""
        self.launches[nw] += 1
        if steps < 1:
            return
        per = seconds / steps
        if self._sizing_launch and steps >= self.FIRST_STEPS:
            self.sizing[nw] = per          # sizes the next launch, decides nothing
            return
        old = self.cost[nw]
        self.cost[nw] = per if old is None else 0.5 * (old + per)
        if trial:
            self.trials += 1
            best = min((n for n in self.counts if self.cost[n] is not None), key=self.cost.get)
            if best != self.current:
                self.current, self.interval = best, 2
            else:
                self.interval = min(2 * self.interval, self.MAX_INTERVAL)
            self.wait = self.interval
            self.held = 0
        elif cpu_s is not None and nw > 1 and cpu_s >= self.SHARE * nw * seconds:
            self.held += 1       # every worker had a core: nothing for a trial to find
            if self.held >= self.MAX_INTERVAL:
                self.wait = 0
        else:
            self.wait -= 1
            if old is not None and per > self.JUMP * old:
                self.wait = 0
