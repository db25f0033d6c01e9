"""The kernels the solver launches: thin entries over the step, the node solve and sampling.

  advance_fused     up to max_steps steps in one launch on nw workers (CPU)
  advance_interp    the same up to the last sample time, recording samples on the way
  step_parallel     one step as seven launches of parallel loops (GPU)
  compute_dt        the first time step
  node_states       the node star states for the current state (output)
  sample_now        record the sample points now (parallel mode, exact sampling)
  probe_workers     (workers.py) do nw fused workers run at the same time?

Every kernel takes the arrays of layout.py and the compile-time configuration cfg last.
"""
import taichi as ti

from .lanes import atomic_min, pack_of
from .layout import (I_ALLDONE, I_MICRO, I_NCELL, I_NCP, I_NNODE, I_NPACK, I_NSAMP, I_PAR, I_STATUS, S_DTNEXT,
                     S_T, S_TPREV, STATUS_OK, V_A, V_Q)
from .lumped import lumped_after_nodes, lumped_rhs, lumped_stage
from .nodes import solve_nodes
from .sampling import record_samples, sample_points
from .multirate import cell_rate
from .step import nodes_rt, stage, step_body
from .timestep import begin_step, cfl_dt, init_dt_min, macro_factor, sound_speed2
from .types import arr1, arr2, arr3, iarr1, iarr2, sarr
from .workers import CPU_CHUNK, WR_ID, barrier, probe_workers, worker_range  # noqa: F401 (re-exported)


@ti.kernel
def par_begin(scal: sarr, ints: iarr1, cfg: ti.template()):
    """Parallel mode, step start: the time step."""
    begin_step(scal, ints, cfg)


@ti.kernel
def par_nodes(st: arr3, res: arr2, par: arr2, src: iarr1, bf: iarr2, bs: arr2, node_i: iarr2,
              node_f: arr2, ends: iarr2, eb: arr2, wave: arr2, scal: sarr, ints: iarr1,
              k: ti.i32, cfg: ti.template()):
    """Parallel mode: node star states of stage k (parallel over nodes), then the lumped
    part of the stage (one thread)."""
    solve_nodes(st, par, bf, bs, node_i, node_f, ends, eb, wave, scal, ints, k, ints[I_PAR], 1.0,
                cfg, 0, ints[I_NNODE])
    lumped_after_nodes(node_i, node_f, ends, bs, eb, scal, ints, k, 1.0, cfg)


@ti.kernel
def lumped_init(node_i: iarr2, node_f: arr2, scal: sarr, ints: iarr1, cfg: ti.template()):
    """The stage-0 values of the lumped part for the current state (after an upload)."""
    lumped_stage(node_i, node_f, scal, ints, 0, cfg)


@ti.kernel
def par_stage(st: arr3, res: arr2, par: arr2, src: iarr1, bf: iarr2, bs: arr2, node_i: iarr2,
              node_f: arr2, ends: iarr2, eb: arr2, wave: arr2, scal: sarr, ints: iarr1,
              k: ti.template(), cfg: ti.template()):
    """Parallel mode: stage k's loops (parallel over cells)."""
    stage(st, res, par, src, bf, bs, node_f, node_i, ends, eb, scal, ints, k, cfg, False, ints, 0)


def step_parallel(st, res, par, src, bf, bs, node_i, node_f, ends, eb, wave, scal, ints,
                  cfg):
    """One time step with parallel loops: 7 launches (step start, then nodes and cells for
    each of the three stages); launch costs are small next to the cells of a big mesh."""
    args = (st, res, par, src, bf, bs, node_i, node_f, ends, eb, wave, scal, ints)
    par_begin(scal, ints, cfg)
    for k in range(3):
        par_nodes(*args, k, cfg)
        par_stage(*args, k, cfg)


@ti.kernel
def advance_fused(st: arr3, res: arr2, par: arr2, src: iarr1, bf: iarr2, bs: arr2, node_i: iarr2,
                  node_f: arr2, ends: iarr2, eb: arr2, wave: arr2, scal: sarr, ints: iarr1,
                  sync: iarr1, part: iarr2, max_steps: ti.i32, nw: ti.i32,
                  cfg: ti.template()):
    """Up to max_steps time steps in one launch on nw workers, stopping at t_end or on a
    non-physical state or a failed node.  Every worker reads the stop condition between
    the same two barriers, so all take the same decision."""
    for wi in range(nw * CPU_CHUNK):
        if wi % CPU_CHUNK == 0:
            wr = worker_range(part, wi // CPU_CHUNK, nw)
            for _ in range(max_steps):
                if ints[I_STATUS] == STATUS_OK and ints[I_ALLDONE] == 0:
                    step_body(st, res, par, src, bf, bs, node_i, node_f, ends, eb, wave, scal,
                               ints, cfg, sync, wr)


@ti.kernel
def compute_dt(st: arr3, par: arr2, src: iarr1, scal: sarr, ints: iarr1, cfg: ti.template()):
    """dt for the state in the current base slot (first step)."""
    b = ints[I_PAR]
    init_dt_min(scal, ints, cfg)
    for j in range(ints[I_NCELL]):
        if src[j] == j:
            A = st[b, V_A, j]
            c = ti.sqrt(sound_speed2(par, j, A, cfg))
            u = st[b, V_Q, j] / A
            atomic_min(scal, S_DTNEXT, pack_of(j, ints, I_NCP, cfg),
                       cfl_dt(par, j, u, c) * macro_factor(ints, cell_rate(par, j, cfg)), cfg)


@ti.kernel
def node_states(st: arr3, res: arr2, par: arr2, src: iarr1, bf: iarr2, bs: arr2, node_i: iarr2,
                node_f: arr2, ends: iarr2, eb: arr2, wave: arr2, scal: sarr, ints: iarr1,
                cfg: ti.template()):
    """Star states of all node ends for the current state and time (for output)."""
    solve_nodes(st, par, bf, bs, node_i, node_f, ends, eb, wave, scal, ints, 0, ints[I_PAR], 0.0,
                cfg, 0, ints[I_NNODE])
    lumped_rhs(node_i, node_f, ends, bs, ints, 0, cfg)


@ti.kernel
def sample_now(st: arr3, res: arr2, par: arr2, src: iarr1, bf: iarr2, bs: arr2,
               node_i: iarr2, node_f: arr2, ends: iarr2, eb: arr2, wave: arr2, scal: sarr,
               ints: iarr1, pc0: iarr1, pc1: iarr1, pw: arr1, out: arr3, ks: ti.i32,
               cfg: ti.template()):
    """Record the sample points for the current state into out[ks] (parallel mode, exact
    sampling)."""
    solve_nodes(st, par, bf, bs, node_i, node_f, ends, eb, wave, scal, ints, 0, ints[I_PAR], 0.0,
                cfg, 0, ints[I_NNODE])
    lumped_rhs(node_i, node_f, ends, bs, ints, 0, cfg)
    sample_points(st, bs, ints, pc0, pc1, pw, out, ks)


@ti.kernel
def advance_interp(st: arr3, res: arr2, par: arr2, src: iarr1, bf: iarr2, bs: arr2,
                   node_i: iarr2, node_f: arr2, ends: iarr2, eb: arr2, wave: arr2, scal: sarr,
                   ints: iarr1, sync: iarr1, part: iarr2, times: arr1, pc0: iarr1, pc1: iarr1,
                   pw: arr1, out: arr3, buf: arr3, first0: ti.i32, max_steps: ti.i32, nw: ti.i32,
                   cfg: ti.template()):
    """Advance towards the last sample time with the scheme's own time step and record the
    sample points at every sample time by linear interpolation in time between the two
    steps around it (nw workers as in advance_fused; worker 0 samples), for at most
    max_steps steps: the host launches again until every sample is written, with first0 =
    1 only for the first launch of a sampling window, so that the samples equal those of
    one long launch bit for bit.  The point values at each step come from the step's own
    stage-1 node solve, so sampling costs no extra node solve.  ints[I_NSAMP]: samples
    written so far (the loop condition every worker reads).  buf[0] / buf[1]: the point
    values at the previous / current step."""
    for wi in range(nw * CPU_CHUNK):
        if wi % CPU_CHUNK == 0:
            wr = worker_range(part, wi // CPU_CHUNK, nw)
            nsamp = times.shape[0]
            first = first0
            nstep = 0
            while ints[I_NSAMP] < nsamp and ints[I_STATUS] == STATUS_OK and nstep < max_steps:
                nstep += 1
                fin = 0
                if ints[I_ALLDONE] == 1:       # the host set t_end = times[-1] (every pack)
                    fin = 1
                elif wr[WR_ID] == 0:
                    begin_step(scal, ints, cfg)
                barrier(sync, wr)
                for kr in range(3):
                    if fin == 0 or kr == 0:
                        nodes_rt(st, par, bf, bs, node_i, node_f, ends, eb, wave, scal, ints, kr,
                                  1.0 - fin, cfg, sync, wr)
                        if (wr[WR_ID] == 0 and kr == 0 and ints[I_STATUS] == STATUS_OK
                                and ints[I_MICRO] == 0):   # multirate: every vessel at t
                            sample_points(st, bs, ints, pc0, pc1, pw, buf, 1)
                            if first == 1:
                                for p in range(ints[I_NPACK]):
                                    scal[S_TPREV, p] = scal[S_T, p]
                                first = 0
                            record_samples(scal, ints, times, pc0, out, buf, cfg)
                        if fin == 0:
                            stage(st, res, par, src, bf, bs, node_f, node_i, ends, eb, scal, ints, kr,
                                  cfg, True, sync, wr)
                if fin == 1:
                    barrier(sync, wr)      # worker 0 has sampled: ints[I_NSAMP] is final
