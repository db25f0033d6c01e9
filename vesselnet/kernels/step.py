"""One BPR(3,4,3) time step: stages of node solves and cell passes, in fused or parallel form.

Per step, for each of the three explicit stages: node star states, the full residual
loop and the implicit-p loop (the last also does stage 4's p, stage 5, the Windkessels and
the next time step).  Fused kernels run it on workers with barriers between the loops;
parallel mode runs each loop as its own launch.
"""
import taichi as ti

from .layout import I_MICRO, I_NCELL, I_NMICRO, I_PAR, NLEVELS
from .lumped import lumped_after_nodes, lumped_stage, lumped_update
from .multirate import reflux
from .nodes import solve_nodes, update_windkessels
from .stages import cell_pass
from .timestep import begin_step, end_step
from .workers import WR_ID, WR_LEVEL0, WR_N0, WR_N1, WR_WHOLE, barrier


@ti.func
def stage(st: ti.template(), res: ti.template(), par: ti.template(), src: ti.template(),
          bf: ti.template(), bs: ti.template(), node_f: ti.template(), node_i: ti.template(),
          ends: ti.template(), eb: ti.template(), scal: ti.template(), ints: ti.template(),
          k: ti.template(), cfg: ti.template(),
          fused: ti.template(), sync: ti.template(), wr):
    """Stage k's residual loop and the implicit p that follows (k = 0, 1, 2); the last
    one also completes the step (stage 4 p, stage 5, Windkessels, time).  fused: k is a
    run-time value and the cells are worker wr's (see worker_range), with a barrier at the
    end and one between the loops unless the worker's cells are whole chains of joined
    vessels (the p pass reads the full pass's A, q of its cell's stencil only); else k is a
    Python int, the loops are top-level parallel loops over all cells and wr is unused.
    No vector crosses from a kernel's serial part into its loops (Taichi's LLVM vectors
    cannot), so the parallel kernels get plain cell bounds."""
    b = ints[I_PAR]
    if ti.static(fused):
        _level_passes(st, res, par, src, bf, bs, scal, ints, k, True, b, cfg, wr)
        if wr[WR_WHOLE] == 0:
            # the p pass reads the new A, q of a cell's stencil, which are the worker's own
            # where its cells are whole chains of joined vessels (modes.whole_cuts)
            barrier(sync, wr)
        _level_passes(st, res, par, src, bf, bs, scal, ints, k, False, b, cfg, wr)
    else:
        cell_pass(st, res, par, src, bf, bs, scal, ints, 0, ints[I_NCELL], k, True, b, cfg)
        cell_pass(st, res, par, src, bf, bs, scal, ints, 0, ints[I_NCELL], k, False, b, cfg)
    if ti.static(fused):
        if k == 2:
            barrier(sync, wr)
            if wr[WR_ID] == 0:
                _end_step(st, par, node_i, node_f, ends, eb, scal, ints, cfg)
        barrier(sync, wr)
    elif ti.static(k == 2):
        _end_step(st, par, node_i, node_f, ends, eb, scal, ints, cfg)


@ti.func
def _level_passes(st: ti.template(), res: ti.template(), par: ti.template(), src: ti.template(),
                  bf: ti.template(), bs: ti.template(), scal: ti.template(), ints: ti.template(),
                  k, full: ti.template(), b, cfg: ti.template(), wr):
    """Worker wr's pass over its cells of every multirate level that steps now (level lv:
    rate 2^lv; single rate: level 0 only), and in the step's last pass over the levels that
    stepped at the base step before (they carry their new state on to the other slot).
    A level idles for 2^lv - 1 base steps after each of its steps; after the first of them
    both state slots hold its state, so the copies of the later ones would change nothing
    and are not made (nothing else writes an idle cell's state: the reflux of
    kernels/multirate.py comes at the end of a macro step, which every level starts)."""
    carry = 0
    if ti.static(not full):
        if k == 2:
            carry = 1
    for lv in range(NLEVELS):
        c0 = wr[WR_LEVEL0 + 2 * lv]
        c1 = wr[WR_LEVEL0 + 2 * lv + 1]
        phase = ints[I_MICRO] & ((1 << lv) - 1)
        if c1 > c0 and (phase == 0 or (carry == 1 and phase == 1)):
            cell_pass(st, res, par, src, bf, bs, scal, ints, c0, c1, k, full, b, cfg)


@ti.func
def _end_step(st: ti.template(), par: ti.template(), node_i: ti.template(), node_f: ti.template(),
              ends: ti.template(), eb: ti.template(), scal: ti.template(), ints: ti.template(),
              cfg: ti.template()):
    """After stage 5: the Windkessels, multirate's mass reflux at the end of a macro step,
    the lumped part, the time and the next step's stage-0 lumped values."""
    update_windkessels(node_i, node_f, ends, scal, ints, cfg)
    if ints[I_NMICRO] > 1 and ints[I_MICRO] == ints[I_NMICRO] - 1:
        reflux(st, par, node_i, node_f, ends, eb, scal, ints, cfg)
    lumped_update(node_i, node_f, scal, ints, cfg)
    end_step(scal, ints, cfg)
    lumped_stage(node_i, node_f, scal, ints, 0, cfg)


@ti.func
def nodes_rt(st: ti.template(), par: ti.template(), bf: ti.template(), bs: ti.template(),
             node_i: ti.template(),
             node_f: ti.template(), ends: ti.template(), eb: ti.template(), wave: ti.template(),
             scal: ti.template(), ints: ti.template(), kr, dtf, cfg: ti.template(),
             sync: ti.template(), wr):
    """The node star states of stage kr (fused kernels), followed by their barrier; then
    worker 0 does the lumped part of the stage (read only after later barriers)."""
    solve_nodes(st, par, bf, bs, node_i, node_f, ends, eb, wave, scal, ints, kr, ints[I_PAR], dtf,
                cfg, wr[WR_N0], wr[WR_N1])
    barrier(sync, wr)
    if wr[WR_ID] == 0:
        lumped_after_nodes(node_i, node_f, ends, bs, eb, scal, ints, kr, dtf, cfg)


@ti.func
def step_body(st: ti.template(), res: ti.template(), par: ti.template(), src: ti.template(),
              bf: ti.template(), bs: ti.template(), node_i: ti.template(), node_f: ti.template(),
              ends: ti.template(), eb: ti.template(), wave: ti.template(), scal: ti.template(),
              ints: ti.template(), cfg: ti.template(), sync: ti.template(), wr):
    """One BPR(3,4,3) step of worker wk (fused kernels): for stage k = 0, 1, 2 the node
    star states, the full residual and the next implicit p; the node code appears once."""
    if wr[WR_ID] == 0:
        begin_step(scal, ints, cfg)
    barrier(sync, wr)
    for kr in range(3):
        nodes_rt(st, par, bf, bs, node_i, node_f, ends, eb, wave, scal, ints, kr, 1.0, cfg, sync, wr)
        stage(st, res, par, src, bf, bs, node_f, node_i, ends, eb, scal, ints, kr, cfg, True, sync,
              wr)
