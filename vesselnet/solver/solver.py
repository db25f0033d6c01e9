"""The Solver: vessels, joins and boundary nodes advanced together by the AP IMEX scheme.

A small facade over the layers below: the vessels are laid out flat (layout.py), the
nodes packed (nodepack.py), optionally the members of an ensemble packed in SIMD lanes
(lanes.py), uploaded (device.py), then advanced by the Taichi kernels (kernels/entry.py)
in the mode chosen by modes.py; a failed step is explained by failure.py.

The time step is global (the smallest over all vessels, or per ensemble member in lanes)
and follows the paper's rule (section 4.1), see layout.py.  Nothing in it depends on
tau_r, which is the asymptotic-preserving property: the relaxation is implicit and solved
in closed form.  The paper uses nu = 0.5; our default is nu = 0 (pure hyperbolic CFL).
The parabolic branch only matters where it exceeds the E0 CFL limit, and there the DOT
dissipation, which scales with c ~ sqrt(E0), is explicit: the paper's KV accuracy test
(E0 = 5e8 Pa) blows up at Nx = 15 with nu = 0.5 (dt = 2.2 ms against a CFL limit of
0.36 ms).
"""
from __future__ import annotations

import time
from typing import Callable, Optional, Sequence

import numpy as np
import taichi as ti

from .. import backend
from ..limits import check_cells
from ..kernels import entry as K
from ..kernels import layout as L
from ..kernels.timestep import HUGE
from ..model.nodes import Node
from ..model.vessel import Vessel
from . import hostio
from . import lanes as LN
from .device import DeviceArrays
from .errors import RunInfo
from .failure import diagnose
from .layout import build_layout
from .modes import WorkerControl, cell_shares, choose_mode, partition
from . import multirate as MR
from .nodepack import pack_nodes
from .sampling import sample_arrays
from .timestep import cell_speed_factors, check_cfl, vessel_time_steps
from .topology import check_topology, split_wall_jumps

WENO_VARIANTS = {"z": L.WENO_Z, "js": L.WENO_JS}
WENO_EPS_RANGE = (1e-30, 1e30)   # the kernels scale the smoothness indicators by 1/eps
INTERP_CAP = 1 << 30             # steps per sampling launch when the workers are fixed


class Solver:
    """Advance vessels, optionally coupled by joins and boundary nodes, with the AP IMEX
    finite-volume scheme.

    Parameters
    ----------
    vessels : a :class:`vesselnet.Vessel` or a list of them
    joins : list of (a, b) vessel indices: the outlet of a is glued to the inlet of b as
        an interior face of the scheme (DOT path across any change of properties; the two
        must share m, n and rho).  Such a chain is one vessel for the scheme.
    nodes : list of :class:`vesselnet.Node` (junctions, inflow, outlets).  A vessel end
        that is neither joined nor at a node is transmissive.
    cfl, nu : stability constants of the time-step rule (paper: 0.9 and 0.5; a network's
        run takes timestep.default_cfl).  nu = 0 (default) turns the parabolic branch off.
    weno_eps : WENO epsilon (paper: 1e-6; 1e-14 in the Riemann problems), 1e-30 to 1e30.
    weno : 'z' (WENO-Z weights, default) or 'js' (Jiang-Shu).
    mode : 'fused' (many steps per launch on `workers` CPU threads that meet at in-kernel
        barriers), 'serial' (fused on one thread), 'parallel' (seven launches per step of
        parallel loops over cells: for a GPU) or 'auto' (fused on the CPU, parallel on a GPU).
    arch : Taichi backend, 'cpu' or 'cuda' (see vesselnet.backend.init).
    workers : threads of the fused mode; default: one per modes.CELLS_PER_WORKER cells, at
        most Taichi's CPU threads.  The result does not depend on it (bit for bit).
    members, lanes : the vessels, joins and nodes are `members` copies of one network, in
        the order of run/ensemble.stack; with lanes = L >= 2 they are advanced L at a time
        as the lanes of one vector per cell (SIMD; see kernels/lanes.py), which needs
        members of one topology (the same cells per vessel and the same node types) and a
        number of members divisible by L.  Each member's numbers equal those it gets
        alone, bit for bit.  Host views (state, end_states, ...) show the members as
        without lanes.
    node_ghosts : 'linear' (default: the ghost cells beyond a vessel end at a node are
        linear extrapolations, so the reconstructions there are second order:
        kernels/ghosts.py) or 'copy' (copies of the end cell, first order there: the
        scheme of versions before it).
    multirate : False (default: one time step for every cell, the smallest) or True: each
        vessel steps with its own step, a power of two (at most 16) of a base step
        (kernels/multirate.py, solver/multirate.py), coupled at the nodes so that the
        volume is conserved to round-off; a lumped (0D) part steps with the base step, and
        so do the vessels at its heart chambers, valves and rl elements; a join between
        vessels of different rates is solved as a junction (nodes gets it).  Or the rates
        themselves, one per vessel (multirate.check_rates).  SIMD lanes: members = lanes,
        at member 0's rates.  Not with copied node ghosts.  A step is then a base step.
    """

    def __init__(self, vessels, *, joins: Sequence = (), nodes: Sequence[Node] = (),
                 cfl: float = 0.9, nu: float = 0.0, weno_eps: float = 1e-6, weno: str = "z",
                 mode: str = "auto", arch: Optional[str] = None, workers: Optional[int] = None,
                 members: int = 1, lanes: int = 0, node_ghosts: str = "linear",
                 multirate=False):
        if isinstance(vessels, Vessel):
            vessels = [vessels]
        if not vessels:
            raise ValueError("Solver needs at least one vessel")
        check_cfl(cfl)
        if not (nu >= 0):
            raise ValueError(f"nu must be >= 0, got {nu!r}")
        if not (WENO_EPS_RANGE[0] <= weno_eps <= WENO_EPS_RANGE[1]):
            raise ValueError(f"weno_eps must be between {WENO_EPS_RANGE[0]:g} and "
                             f"{WENO_EPS_RANGE[1]:g}, got {weno_eps!r}")
        if weno not in WENO_VARIANTS:
            raise ValueError(f"weno must be 'z' or 'js', got {weno!r}")
        if node_ghosts not in ("linear", "copy"):
            raise ValueError(f"node_ghosts must be 'linear' or 'copy', got {node_ghosts!r}")
        try:
            ncells = sum(int(v.ncells) for v in vessels)
        except (TypeError, ValueError, OverflowError):
            ncells = None              # Vessel.build names the vessel with a bad ncells
        if ncells is not None:
            check_cells(ncells, f"the solver's {len(vessels)} vessel(s)")
        backend.init(arch)
        self.cfl, self.nu, self.weno_eps, self.weno = cfl, nu, weno_eps, weno
        self.lanes = int(lanes) if lanes else 0
        self.vessels = [v.build() for v in vessels]
        self._names = [v["name"] for v in self.vessels]
        self.joins = [tuple(j) for j in joins]
        self.nodes = [nd.check() for nd in nodes]
        check_topology(self.vessels, self.joins, self.nodes)
        # a one-cell vessel joined across a jump in the wall is coupled by a junction
        self.joins, self.nodes = split_wall_jumps(self.vessels, self.joins, self.nodes)
        self.linear_ghosts = node_ghosts == "linear"
        given = None if multirate is None or isinstance(multirate, (bool, np.bool_)) else multirate
        self.multirate = given is not None or bool(multirate)
        rates, lane_members = None, members if self.lanes else 1
        if self.multirate:
            MR.check_options(self.lanes, members, self.linear_ghosts)
            self.joins, self.nodes, rates = MR.setup(self.vessels, self.joins, self.nodes, cfl,
                                                     nu, given, lane_members)
        self.rates = dict(zip(self._names, rates or [1] * len(self.vessels)))
        flat = build_layout(self.vessels, self.joins, cfl=cfl, nu=nu, weno_eps=weno_eps,
                            weno=weno, node_ends=[e for nd in self.nodes for e in nd.ends],
                            linear_ghosts=self.linear_ghosts, rates=rates,
                            members=lane_members,
                            node_groups=[[vi for vi, _side in nd.ends] for nd in self.nodes],
                            speed_factors=cell_speed_factors(self.vessels, self.joins))
        packed = pack_nodes(self.vessels, self.nodes, flat.ncells, flat.st0,
                            skip_ghosts=self.linear_ghosts)
        self.nmicro = 1
        levels = None
        if self.multirate:
            MR.mark_nodes(self.vessels, self.nodes, packed.end_of, rates, packed.ends,
                          packed.node_i, flat.src, packed.bf)
            self.nmicro = max(rates)
            levels = MR.level_starts(self.vessels, rates, flat.ncells, lane_members)
        self.ncells_total, self.nnodes, self.nends = flat.ncells, packed.nnodes, packed.nends
        self._end_of = packed.end_of
        self._src = flat.src
        self.nlump = packed.nlump
        if self.lanes and any(nd.kind == "coupled" and nd.lump["law"] == "ideal" for nd in self.nodes):
            raise ValueError("an ideal valve at a vessel end runs without SIMD lanes (lanes=0), "
                             "or use the 'diode' law")
        sh = None
        if self.lanes:
            sh = LN.Shape(members, lanes, flat.ncells, packed.nnodes, packed.nends,
                          packed.wave.shape[1] - 1, len(self.vessels))
            LN.check_topology(sh, flat.src, packed.bf, packed.ends, packed.node_i, flat.par)
        self._variant = L.make_cfg(WENO_VARIANTS[weno], self.lanes, self.linear_ghosts)
        ncells_k = sh.P * sh.nc if sh else flat.ncells
        self.mode, self._workers = choose_mode(mode, workers, ncells=ncells_k, lanes=self.lanes)
        self._dev = DeviceArrays(flat, packed, sh, lanes=self.lanes, weno_eps=weno_eps)
        # the default workers adapt to the machine while running (modes.WorkerControl);
        # workers given explicitly stay as they are
        counts = [self._workers, 1] if workers is None and self._workers > 1 else [self._workers]
        self._control = WorkerControl(counts) if len(counts) > 1 else None
        ends_k = [len(nd.ends) for nd in self.nodes[:self._dev.nnodes]]
        if self.multirate:           # a node's work per macro step: its ends times its solves
            ends_k = MR.node_work(self.nodes[:self._dev.nnodes], rates, self.nmicro)
        cost, cuts = (None, None) if sh else cell_shares(packed.bf, self.vessels, flat.src)
        self._parts = {nw: partition(nw, ncells_k, ends_k, levels, cost, cuts) for nw in counts}
        self._part_nw = None
        self._use_workers(self._workers)
        self._warm = set()           # fused kernels launched once (compiled) already
        self._buf = None
        if self.nmicro > 1:
            ints = hostio.read(self._dev.ints)
            ints[L.I_NMICRO] = self.nmicro
            hostio.write(self._dev.ints, ints)
        self._launch(K.compute_dt, self._dev.st, self._dev.par, self._dev.src, self._dev.scal,
                     self._dev.ints)
        self._node_i_host = packed.node_i
        if self.nlump:
            ints = hostio.read(self._dev.ints)
            ints[L.I_NLUMP] = self.nlump
            hostio.write(self._dev.ints, ints)
            self._launch(K.lumped_init, self._dev.node_i, self._dev.node_f, self._dev.scal,
                         self._dev.ints)

    def _launch(self, kernel, *args):
        """kernel(*args, variant); lane kernels compile with LLVM vectors (see
        backend.vector_codegen).  Scalar launches go straight to the kernel: entering the
        switch costs a few microseconds, a sizeable part of a GPU launch in parallel mode."""
        if self.lanes:
            with backend.vector_codegen():
                kernel(*args, self._variant)
        else:
            kernel(*args, self._variant)

    # ------------------------------------------------------------------ running
    @property
    def t(self) -> float:
        """The current time [s] (in lanes: of the member that is behind)."""
        return float(np.min(hostio.read(self._dev.scal)[L.S_T]))

    @property
    def steps(self) -> int:
        """Time steps taken so far."""
        return int(hostio.read(self._dev.ints)[L.I_STEPS])

    @property
    def dt(self) -> float:
        """The time step the next step will take (before clipping to the end time) [s];
        multirate: the next macro step (nmicro base steps)."""
        return float(np.min(hostio.read(self._dev.scal)[L.S_DTNEXT]))

    @property
    def base_dt(self) -> float:
        """The step the next base step will take [s]: dt, or under multirate dt / nmicro (the
        step of a rate 1 vessel and of the 0D part; `steps` counts these)."""
        return self.dt / self.nmicro

    def vessel_time_steps(self) -> dict:
        """{vessel name: the time step it would allow on its own} [s] in the initial state:
        the global step is the smallest, so that vessel sets the pace of all the others."""
        return dict(zip(self._names, vessel_time_steps(self.vessels, self.cfl, self.nu,
                                                     self.joins)))

    def _set_end(self, t_end: float, split: bool, new_samples: bool = False):
        """The end time of every pack and lane, whether all are there already, whether the
        last steps land on it in equal steps (split) and, for a new sampling window, the
        counts of samples written reset; one host round trip of scal and of ints.
        Returns the kernels' integers as set."""
        scal = hostio.read(self._dev.scal)
        scal[L.S_TEND] = float(t_end)
        hostio.write(self._dev.scal, scal)
        ints = hostio.read(self._dev.ints)
        ints[L.I_ALLDONE] = int(np.all(scal[L.S_T] >= t_end))
        ints[L.I_SPLIT] = int(split)
        if new_samples:
            ints[L.I_NSAMP] = 0
            ints[L.I_LANE_NSAMP:] = 0
        hostio.write(self._dev.ints, ints)
        return ints

    @property
    def workers(self) -> int:
        """The fused workers the solver runs on: with the default workers the count the
        controller has chosen (its short trial launches of the other count aside), else
        the count asked for."""
        return self._control.current if self._control else self._workers

    def _use_workers(self, nw: int) -> None:
        """Launch the fused kernels on nw workers from now on (their share of the work)."""
        if nw != self._part_nw:
            hostio.write(self._dev.part, self._parts[nw])
            self._part_nw = nw

    def _fused_launch(self, kernel, args_before, args_after, cap: int):
        """One launch of a fused kernel(..., max_steps, nw): up to `cap` steps, on the
        workers the controller picks (it learns from the launch's wall time).  Returns the
        kernels' integers after it."""
        ctl = self._control
        nw, steps, trial = ctl.plan(cap) if ctl else (self.workers, cap, False)
        self._use_workers(nw)
        dev = self._dev
        steps0 = int(hostio.read(dev.ints)[L.I_STEPS]) if ctl else 0
        dev.sync.fill(0)             # the barrier counters start at zero in every launch
        t0, c0 = time.perf_counter(), time.process_time()
        self._launch(kernel, *args_before, dev.sync, dev.part, *args_after, steps, nw)
        ints = hostio.read(dev.ints)
        if ctl and kernel in self._warm:    # a first launch includes its compilation
            ctl.record(nw, int(ints[L.I_STEPS]) - steps0, time.perf_counter() - t0, trial,
                       time.process_time() - c0)
        self._warm.add(kernel)
        return ints

    def _advance_fused(self, max_steps: int):
        """Up to max_steps steps towards the end time in one launch (fused modes)."""
        return self._fused_launch(K.advance_fused, self._dev.arrays(), (), max_steps)

    def _chunk(self, t_end: float, chunk: int):
        """Up to `chunk` steps towards t_end; returns (ints, t)."""
        if self.mode != "parallel":
            ints = self._advance_fused(chunk)
            return ints, self.t
        t = self.t
        for _ in range(chunk):
            self._launch(K.step_parallel, *self._dev.arrays())
            sc = hostio.read(self._dev.scal)          # one host read per step: time and status
            t = float(np.min(sc[L.S_T]))
            if t >= t_end or np.any(sc[L.S_STATUS] != L.STATUS_OK):
                break
        return hostio.read(self._dev.ints), t

    def run(self, t_end: float, *, chunk: int = 5000, progress: Optional[Callable] = None,
            land: bool = False) -> RunInfo:
        """Advance to time t_end [s].  `progress(t)` is called between chunks of steps.

        land=True spreads the remaining time over equal steps so that the last one is
        not a sliver (used when sampling at fixed times)."""
        if not np.isfinite(t_end):
            raise ValueError(f"t_end must be finite, got {t_end!r}")
        ints = self._set_end(t_end, split=land)
        start = time.perf_counter()
        steps0 = int(ints[L.I_STEPS])
        while True:
            ints, t = self._chunk(t_end, chunk)
            if ints[L.I_STATUS] != L.STATUS_OK:
                raise diagnose(self._dev, self.vessels, self.nodes, ints)
            if progress is not None:
                progress(t)
            if t >= t_end:
                break
        return RunInfo(steps=int(ints[L.I_STEPS]) - steps0, t=t,
                       wall_s=time.perf_counter() - start)

    def step(self, n: int = 1) -> RunInfo:
        """Take exactly n time steps of the scheme's own size (no end time to land on);
        multirate: n macro steps (every vessel its own steps, n x nmicro base steps)."""
        if not (isinstance(n, (int, np.integer)) and n >= 1):
            raise ValueError(f"n must be an integer >= 1, got {n!r}")
        n = int(n) * self.nmicro
        start = time.perf_counter()
        ints = self._set_end(np.finfo(float).max, split=False)
        steps0 = int(ints[L.I_STEPS])
        if self.mode != "parallel":
            while int(ints[L.I_STEPS]) - steps0 < n and ints[L.I_STATUS] == L.STATUS_OK:
                ints = self._advance_fused(n - (int(ints[L.I_STEPS]) - steps0))
        else:
            for _ in range(int(n)):
                self._launch(K.step_parallel, *self._dev.arrays())
        ints = hostio.read(self._dev.ints)
        if ints[L.I_STATUS] != L.STATUS_OK:
            raise diagnose(self._dev, self.vessels, self.nodes, ints)
        return RunInfo(steps=int(ints[L.I_STEPS]) - steps0, t=self.t,
                       wall_s=time.perf_counter() - start)

    # ------------------------------------------------------------------ checkpoints
    STATE_ARRAYS = ("st", "res", "bs", "eb", "node_f", "scal", "ints")

    def save_state(self) -> dict:
        """Everything that evolves (cells, residuals, node and Windkessel states, times,
        counters) as numpy arrays in the kernels' layout: load_state on a solver built
        the same way continues bit for bit as if never stopped."""
        return {name: getattr(self._dev, name).to_numpy() for name in self.STATE_ARRAYS}

    def load_state(self, state: dict) -> None:
        """Restore a save_state() of a solver built from the same vessels, nodes and options."""
        for name in self.STATE_ARRAYS:
            arr = getattr(self._dev, name)
            if name not in state:
                raise ValueError(f"state {name!r} is missing: the checkpoint is of another "
                                 f"version or was damaged")
            a = np.asarray(state[name])
            want = tuple(arr.shape) + ((self.lanes,) if self.lanes and name != "ints" else ())
            if a.shape != want:
                raise ValueError(f"state {name!r} has shape {a.shape}, this solver needs {want}: "
                                 f"the checkpoint is of another network, mesh or option")
            hostio.write(arr, a)

    # ------------------------------------------------------------------ output
    def state(self, which=0) -> dict:
        """Current cell averages of one vessel (by index or name): x, A, q, u, p [SI]."""
        if isinstance(which, str):
            which = self._names.index(which)
        v = self.vessels[which]
        b = int(hostio.read(self._dev.ints)[L.I_PAR])
        st = self._dev.cells_np(self._dev.st)[b]
        sl = slice(v["offset"], v["offset"] + v["ncells"])
        A, q, p = st[L.V_A, sl].copy(), st[L.V_Q, sl].copy(), st[L.V_P, sl].copy()
        return dict(x=v["x"].copy(), A=A, q=q, u=q / A, p=p)

    def set_state(self, which=0, *, A=None, q=None, p=None) -> None:
        """Overwrite the current cell averages of one vessel (by index or name): A [m^2],
        q [m^3/s], p [Pa], each a scalar or one value per cell (None: keep).  The next
        time step follows the new state."""
        if isinstance(which, str):
            which = self._names.index(which)
        v = self.vessels[which]
        dev = self._dev
        b = int(hostio.read(dev.ints)[L.I_PAR])
        full = dev.cells_np(dev.st)
        cells = np.arange(v["offset"], v["offset"] + v["ncells"])
        for var, val in ((L.V_A, A), (L.V_Q, q), (L.V_P, p)):
            if val is None:
                continue
            vals = np.broadcast_to(np.asarray(val, float), (v["ncells"],))
            if not np.all(np.isfinite(vals)) or (var == L.V_A and np.any(vals <= 0)):
                raise ValueError(f"set_state: {('A', 'q', 'p')[var]} must be finite"
                                 f"{' and > 0' if var == L.V_A else ''}")
            row = full[b, var]
            row[cells] = vals
            # ghosts repeat their source cell (layout.py); both state slots, as an idle
            # multirate level keeps them (kernels/step.py _level_passes)
            full[0, var] = full[1, var] = row[self._src]
        hostio.write(dev.st, full if dev.sh is None else LN.pack(full, dev.sh.nc, dev.sh))
        if self.multirate:              # the ends' histories restart from the new state
            eb = hostio.read(dev.eb)
            eb[L.EB_T1] = eb[L.EB_T2] = -HUGE
            eb[L.EB_TN] = self.t
            hostio.write(dev.eb, eb)
        self._launch(K.compute_dt, dev.st, dev.par, dev.src, dev.scal, dev.ints)

    def volume(self) -> float:
        """Total blood volume in the vessels [m^3] (sum of A dx over all cells)."""
        b = int(hostio.read(self._dev.ints)[L.I_PAR])
        A = self._dev.cells_np(self._dev.st)[b, L.V_A]
        return float(sum(np.sum(A[v["offset"]:v["offset"] + v["ncells"]]) * v["dx"]
                         for v in self.vessels))

    def lumped_volume(self) -> float:
        """Blood volume in the lumped part [m^3]: every compartment's V and the capacitor
        volume C P_C of every RCR that drains into a compartment (the 0D side of the loop)."""
        if not self.nlump:
            return 0.0
        f = self._dev.nodes_np(self._dev.node_f)
        vol = 0.0
        for k, nd in enumerate(self.nodes):
            if nd.kind == "compartment":
                vol += float(f[L.NF_PC, k])
            elif nd.kind == "rcr" and nd.drain >= 0:
                vol += nd.C * float(f[L.NF_PC, k])
        return vol

    def end_states(self) -> np.ndarray:
        """Star states (A, q, p) at every node end for the current state, shape (3, nends);
        columns follow the order of the nodes' ends."""
        self._launch(K.node_states, *self._dev.arrays())
        return self._dev.ends_np(self._dev.bs)[:, :self.nends]

    def end_index(self, vessel: int, side: int) -> Optional[int]:
        """Column of end_states() for a vessel end, or None when that end has no node."""
        return self._end_of.get((vessel, side))

    def windkessel_pressures(self) -> np.ndarray:
        """Capacitor pressure P_C [Pa] of every node (0 for non-RCR nodes)."""
        return self._dev.nodes_np(self._dev.node_f)[L.NF_PC, :self.nnodes].copy()

    # ------------------------------------------------------------------ sampling
    def sample_points(self, points, lumped_ends=()) -> list:
        """Kernel arguments for points [(vessel index, s in [0, 1])]: a node end's star
        state at s = 0 or 1 when that end has a node, else linear interpolation of the
        cell averages between cell centres (constant beyond the end centres); then the
        virtual ends `lumped_ends` (from lumped_points)."""
        return sample_arrays(self.vessels, self._end_of, points, self._dev.sh, lumped_ends)

    def lumped_points(self, names: Optional[Sequence[str]] = None) -> tuple:
        """Kernel arguments that sample the lumped items (every one, or the nodes named):
        their virtual ends hold (V [m^3], Q [m^3/s], p [Pa]) of a compartment (Q: its
        dV/dt) and (0, Q, 0) of an element.  Returns (virtual ends, names, kinds)."""
        idx = [k for k, nd in enumerate(self.nodes) if nd.lump is not None
               and (names is None or nd.name in names)]
        node_i = self._node_i_host               # every member's (the device holds P packs')
        return ([int(node_i[L.NI_VEND, k]) for k in idx], [self.nodes[k].name for k in idx],
                [self.nodes[k].kind for k in idx])

    def new_output(self, nsamples: int, npoints: int):
        """A float array out[nsamples, 3, npoints] for run_sampled."""
        return ti.ndarray(ti.f64, shape=(nsamples, L.NVAR, npoints))

    def run_sampled(self, times, pts, out, exact: bool = False) -> None:
        """Advance through the increasing sample times [s], recording the points `pts`
        (from sample_points) into the ti.ndarray out[len(times), 3, npoints].

        exact=False (fused and serial modes): the scheme keeps its own time step and each
        sample is interpolated linearly in time between the two steps around it.
        exact=True: the steps land on every sample time (the time step is capped by the
        sampling interval; one launch per sample).  Parallel mode always lands exactly."""
        dev = self._dev
        tarr = ti.ndarray(ti.f64, shape=(len(times),))
        hostio.write(tarr, np.asarray(times, float))
        self._set_end(times[-1], split=True, new_samples=True)
        npts = pts[0].shape[0]
        kout = out if dev.sh is None else dev.floats((len(times), L.NVAR, npts))
        if self.mode != "parallel" and not exact:
            if self._buf is None or self._buf.shape[2] != npts:
                self._buf = dev.floats((2, L.NVAR, npts))   # point values at the last two steps
            first = 1
            while True:
                ints = self._fused_launch(K.advance_interp, dev.arrays(),
                                          (tarr, *pts[:3], kout, self._buf, first), INTERP_CAP)
                first = 0
                if ints[L.I_NSAMP] >= len(times) or ints[L.I_STATUS] != L.STATUS_OK:
                    break
        else:
            for ks, t in enumerate(times):
                self.run(t, land=True)
                self._launch(K.sample_now, *dev.arrays(), *pts[:3], kout, ks)
        ints = hostio.read(dev.ints)
        if dev.sh is not None:           # lane l of pack point which[j] is point j
            which, lane = pts[3]
            hostio.write(out, np.ascontiguousarray(hostio.read(kout)[:, :, which, lane]))
        if ints[L.I_STATUS] != L.STATUS_OK:
            raise diagnose(dev, self.vessels, self.nodes, ints)
