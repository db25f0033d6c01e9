"""Workers of the fused kernels: CPU threads that meet at spin barriers inside one launch.

Fused kernels run many time steps in one launch on nw workers (CPU threads), each with its
own share of the cells and of the nodes, meeting at a spin barrier between the loops
that depend on each other (11 per step; 8 where each worker's cells are whole chains of
joined vessels, step.stage).  Taichi's CPU backend gives each thread one chunk
of at least CPU_CHUNK iterations of a top-level loop (its MakeCPUMultithreadedRangeFor
pass), so a loop over nw * CPU_CHUNK iterations whose first iteration of every chunk does
the work starts exactly nw workers on nw threads.  The caller must keep nw <= Taichi's
cpu_max_num_threads (else two workers share a thread and wait for each other for ever;
the solver also checks once per process with probe_workers) and zero `sync` before each
launch.
"""
import taichi as ti

from .layout import NLEVELS
from .types import iarr1

CPU_CHUNK = 512
SYNC_STRIDE = 16                               # i32s between counters: one cache line each
# the solver's partition part[row, worker]: PART_CELLS row: first cell of each worker (and
# the end), PART_NODES row: first node; row PART_LEVEL0 + lv: the first cell of each
# worker's share of the cells of multirate level lv (the cells are laid out by level;
# single rate: level 0 is every cell, the same shares as PART_CELLS); part[PART_WHOLE, 0]:
# 1 where every share holds whole chains of joined vessels (modes.whole_cuts), so that the
# cells a worker's passes read are its own
PART_CELLS, PART_NODES, PART_LEVEL0 = 0, 1, 2
PART_WHOLE = PART_LEVEL0 + NLEVELS
NPART = PART_WHOLE + 1
# a worker's range wr: its index, the number of workers, its cells c0 <= j < c1, its nodes,
# then its cells of each level (two entries each), then part[PART_WHOLE, 0]
WR_ID, WR_NW, WR_C0, WR_C1, WR_N0, WR_N1, WR_LEVEL0 = range(7)
WR_WHOLE = WR_LEVEL0 + 2 * NLEVELS


@ti.func
def worker_range(part: ti.template(), wk, nw):
    """wr = (wk, nw, c0, c1, n0, n1, then c0, c1 of each level, then the whole flag): worker
    wk of nw, its cells c0 <= j < c1 and nodes n0 <= nd < n1 (part: the partition made by
    the solver)."""
    return ti.Vector([wk, nw, part[PART_CELLS, wk], part[PART_CELLS, wk + 1], part[PART_NODES, wk],
                      part[PART_NODES, wk + 1]]
                     + [part[PART_LEVEL0 + lv // 2, wk + lv % 2] for lv in ti.static(range(2 * NLEVELS))]
                     + [part[PART_WHOLE, 0]])


@ti.func
def barrier(sync: ti.template(), wr):
    """Barrier of the nw workers: the count at sync[0] reaches nw times this worker's
    generation (kept at sync[(wk + 1) * SYNC_STRIDE]).  Atomic reads keep the compiler from
    hoisting the load out of the wait loop and order this worker's earlier writes."""
    wk = wr[WR_ID]
    nw = wr[WR_NW]
    if nw > 1:
        g = sync[(wk + 1) * SYNC_STRIDE] + 1
        sync[(wk + 1) * SYNC_STRIDE] = g
        ti.atomic_add(sync[0], 1)
        while ti.atomic_add(sync[0], 0) < g * nw:
            pass


@ti.kernel
def probe_workers(sync: iarr1, nw: ti.i32, max_spins: ti.i32):
    """Do nw workers of a fused kernel run at the same time?  Each one checks in, then waits
    (at most max_spins polls) for the others; sync[(wk + 1) * SYNC_STRIDE] = 1 for a worker
    that saw them all.  Run once per process before the first fused kernel on several
    threads, so that a Taichi that schedules the workers differently costs a slower run,
    not a hang."""
    for wi in range(nw * CPU_CHUNK):
        if wi % CPU_CHUNK == 0:
            wk = wi // CPU_CHUNK
            ti.atomic_add(sync[0], 1)
            spins = 0
            while ti.atomic_add(sync[0], 0) < nw and spins < max_spins:
                spins += 1
            if ti.atomic_add(sync[0], 0) >= nw:
                sync[(wk + 1) * SYNC_STRIDE] = 1
