"""The single-vessel core solver: several independent vessels advanced together.

Orchestration in plain Python; the numerics are in kernels.py (Taichi) and mirrored in
reference/ (NumPy).  Vessels are laid side by side in one flat cell array with two ghost
cells per side; one global time step (the smallest over all vessels) follows the paper's
rule (section 4.1)

    dt = max( CFL dx / max|u +- c| ,  nu (dx / L)^2 T )       CFL = 0.9, T = 1 s

with the wave speed c of the instantaneous modulus E0 and the dimensionless mesh size
dx/L.  Nothing in it depends on tau_r, which is the asymptotic-preserving property: the
relaxation is implicit and solved in closed form.

The paper uses nu = 0.5; our default is nu = 0 (pure hyperbolic CFL).  The parabolic
branch only matters where it exceeds the E0 CFL limit, and there the DOT dissipation,
which scales with c ~ sqrt(E0), is explicit: the paper's KV accuracy test (E0 = 5e8 Pa)
blows up at Nx = 15 with nu = 0.5 (dt = 2.2 ms against a CFL limit of 0.36 ms).
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import taichi as ti

from . import backend
from . import junctions as J
from . import kernels as K
from . import lanes as LN
from .nodes import KINDS, Node
from .reference import scheme as ref
from .vessel import Vessel

P_BAR = 1050.0     # reference density of the paper's dimensionless form [kg/m^3]
T_BAR = 1.0        # reference time [s]
NG = 2             # ghost cells per side
# cells per fused worker: below ~100 cells a second worker gains little (B4 at 27-64 cells:
# 1.15-1.35x) and can lose more waiting for its thread at the start of a launch; from ~300
# cells on, two workers run 1.7-1.9x faster (measured on 2 cores)
CELLS_PER_WORKER = 100
MAX_WORKERS = 64


_PROBED = {}


def _concurrent_workers(n):
    """n if n fused workers run at the same time on this Taichi (probed once per process,
    see kernels.probe_workers), else 1 with a warning."""
    if n <= 1:
        return 1
    if n not in _PROBED:
        sync = ti.ndarray(ti.i32, shape=(K.SYNC_STRIDE * (n + 1),))
        sync.fill(0)
        K.probe_workers(sync, n, 200_000_000)
        flags = sync.to_numpy()[K.SYNC_STRIDE::K.SYNC_STRIDE][:n]
        _PROBED[n] = bool(np.all(flags == 1))
        if not _PROBED[n]:
            import warnings
            warnings.warn(f"Taichi did not run {n} fused workers at the same time; the fused "
                          f"kernels run on one thread (mode 'serial')")
    return n if _PROBED[n] else 1


class SimulationError(RuntimeError):
    """The state became non-physical (A <= 0 or NaN), or a boundary node did not converge;
    the message names vessel, cell, position and time, or the node, its vessels and the
    residual.  Attributes: `vessels` (names of the vessels involved), `node` (the node's
    name, or None), `t` [s]."""

    def __init__(self, message, *, vessels=(), node=None, t=None):
        super().__init__(message)
        self.vessels = list(vessels)
        self.node = node
        self.t = t


@dataclass
class RunInfo:
    steps: int
    t: float
    wall_s: float


class Solver:
    """Advance vessels, optionally coupled by joins and boundary nodes, with the AP IMEX
    finite-volume scheme.

    Parameters
    ----------
    vessels : list of :class:`vesselnet.vessel.Vessel`
    joins : list of (a, b) vessel indices: the outlet of a is glued to the inlet of b as
        an interior face of the scheme (DOT path across any change of properties; the two
        must share m, n and rho).  Such a chain is one vessel for the scheme.
    nodes : list of :class:`vesselnet.nodes.Node` (junctions, inflow, outlets).  A vessel
        end that is neither joined nor at a node is transmissive.
    cfl, nu : stability constants of the time-step rule (paper: 0.9 and 0.5).  nu = 0
        (default) turns the parabolic branch off; see the module docstring.
    weno_eps : WENO epsilon (paper: 1e-6; 1e-14 in the Riemann problems), 1e-30 to 1e30.
    weno : 'z' (WENO-Z weights, default) or 'js' (Jiang-Shu).
    mode : 'fused' (many steps per launch on `workers` CPU threads that meet at in-kernel
        barriers), 'serial' (fused on one thread), 'parallel' (seven launches per step of
        parallel loops over cells: for a GPU) or 'auto' (fused on the CPU, parallel on a GPU).
    workers : threads of the fused mode; default: one per CELLS_PER_WORKER cells, at most
        Taichi's CPU threads.  The result does not depend on it (bit for bit).
    members, lanes : the vessels, joins and nodes are `members` copies of one network, in
        the order of ensemble.stack; with lanes = L >= 2 they are advanced L at a time as
        the lanes of one vector per cell (SIMD; see kernels.py, "lanes"), which needs
        members of one topology (the same cells per vessel and the same node types) and a
        number of members divisible by L.  Results equal those without lanes to round-off.
        Host views (state, end_states, ...) show the members as without lanes.
    """

    def __init__(self, vessels, *, joins=(), nodes=(), cfl=0.9, nu=0.0, weno_eps=1e-6,
                 weno="z", mode="auto", arch=None, workers=None, members=1, lanes=0):
        if isinstance(vessels, Vessel):
            vessels = [vessels]
        if not vessels:
            raise ValueError("Solver needs at least one vessel")
        if not (0 < cfl <= 1):
            raise ValueError(f"cfl must be in (0, 1], got {cfl!r}")
        if not (nu >= 0):
            raise ValueError(f"nu must be >= 0, got {nu!r}")
        if not (1e-30 <= weno_eps <= 1e30):
            # the kernels scale the smoothness indicators by 1/eps (kernels._factors)
            raise ValueError(f"weno_eps must be between 1e-30 and 1e30, got {weno_eps!r}")
        if weno not in ("z", "js"):
            raise ValueError(f"weno must be 'z' or 'js', got {weno!r}")
        backend.init(arch)
        self.cfl, self.nu, self.weno_eps, self.weno = cfl, nu, weno_eps, weno
        self.lanes = int(lanes) if lanes else 0
        self.vessels = [v.build() for v in vessels]
        self._names = [v["name"] for v in self.vessels]
        self.joins = [tuple(j) for j in joins]
        self.nodes = [nd.check() for nd in nodes]
        self._check_topology()
        self._build_layout()
        self._build_nodes()
        self._shape = None
        self._nk, self._nn_k, self._ne_k = self.ncells_total, self.nnodes, self.nends
        if self.lanes:
            sh = LN.Shape(members, lanes, self.ncells_total, self.nnodes, self.nends,
                          self._wave.shape[1] - 1, len(self.vessels))
            LN.check_topology(sh, self._src, self._bf, self._ends, self._node_i, self._par)
            self._shape = sh
            self._nk, self._nn_k, self._ne_k = sh.P * sh.nc, sh.P * sh.nn, sh.P * sh.ne
        self._variant = K.make_cfg(K.WENO_Z if weno == "z" else K.WENO_JS, self.lanes)
        self.mode, self.workers = self._choose_mode(mode, workers)
        self._upload()

    def _choose_mode(self, mode, workers):
        if mode not in ("auto", "fused", "serial", "parallel"):
            raise ValueError(f"mode must be 'auto', 'fused', 'serial' or 'parallel', got {mode!r}")
        on_cpu = backend.current_arch() == "cpu"
        if mode == "auto":
            mode = "fused" if on_cpu else "parallel"
        if mode in ("serial", "parallel") and workers not in (None, 1):
            raise ValueError(f"workers applies to mode 'fused' (or 'auto' on the CPU), "
                             f"not {mode!r}; got workers={workers!r}")
        if mode == "parallel":
            if self.lanes:
                raise ValueError("lanes run in the fused modes ('fused', 'serial', or 'auto' on "
                                 "the CPU), not in mode 'parallel'")
            return mode, 1
        # a fused worker must have a thread of its own (see kernels.py, "workers")
        limit = _concurrent_workers(min(backend.cpu_threads(), MAX_WORKERS)) if on_cpu else 1
        if mode == "serial":
            return mode, 1
        if workers is None:
            workers = max(1, min(limit, self.ncells_total // CELLS_PER_WORKER))
        elif not (isinstance(workers, (int, np.integer)) and 1 <= workers <= limit):
            raise ValueError(f"workers must be an integer from 1 to {limit} (the CPU threads "
                             f"Taichi runs on), got {workers!r}")
        return mode, int(workers)

    # ------------------------------------------------------------------ topology
    def _check_topology(self):
        nv = len(self.vessels)
        used = {}
        for a, b in self.joins:
            for i in (a, b):
                if not (0 <= i < nv):
                    raise ValueError(f"join ({a}, {b}): no vessel {i}")
            va, vb = self.vessels[a], self.vessels[b]
            for key in ("m", "n", "rho"):
                if va[key] != vb[key]:
                    raise ValueError(f"join of {va['name']!r} and {vb['name']!r}: {key} differs "
                                     f"({va[key]} vs {vb[key]}); couple them with a junction")
            for end in ((a, +1), (b, -1)):
                if end in used:
                    raise ValueError(f"vessel {self.vessels[end[0]]['name']!r}: its "
                                     f"{'outlet' if end[1] > 0 else 'inlet'} is coupled twice")
                used[end] = "join"
        for nd in self.nodes:
            for vi, side in nd.ends:
                if not (0 <= vi < nv) or side not in (-1, 1):
                    raise ValueError(f"node {nd.name!r}: bad vessel end ({vi}, {side})")
                if (vi, side) in used:
                    raise ValueError(f"vessel {self.vessels[vi]['name']!r}: its "
                                     f"{'outlet' if side > 0 else 'inlet'} is coupled twice")
                if self.vessels[vi]["bc"] == "periodic":
                    raise ValueError(f"vessel {self.vessels[vi]['name']!r} is periodic and "
                                     f"cannot have boundary nodes")
                used[(vi, side)] = nd.name

    def _chains(self):
        """Vessel index -> chain id (vessels glued by joins share reconstruction scales)."""
        parent = list(range(len(self.vessels)))

        def root(i):
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i
        for a, b in self.joins:
            parent[root(a)] = root(b)
        return [root(i) for i in range(len(self.vessels))]

    # ------------------------------------------------------------------ layout
    def _build_layout(self):
        offsets, off = [], 0
        for v in self.vessels:
            v["offset"] = off + NG
            offsets.append(off)
            off += v["ncells"] + 2 * NG
        self.ncells_total = n = off
        # ghost cells alias a vessel cell: periodic partner, joined neighbour or end cell
        src = np.arange(n)
        for v in self.vessels:
            o, N = v["offset"], v["ncells"]
            if v["bc"] == "periodic":
                src[o - NG:o] = np.arange(o + N - NG, o + N)
                src[o + N:o + N + NG] = np.arange(o, o + NG)
            else:
                src[o - NG:o] = o
                src[o + N:o + N + NG] = o + N - 1
        # joins: the ghosts beyond a joined end alias the next cells along the chain (through
        # a 1-cell vessel into the one after it); where the chain ends, its end cell
        after = {a: b for a, b in self.joins}
        before = {b: a for a, b in self.joins}

        def cells_after(vi):
            out, cur = [], after.get(vi)
            while cur is not None and len(out) < NG:
                v = self.vessels[cur]
                out += list(range(v["offset"], v["offset"] + v["ncells"]))
                cur = after.get(cur)
            return out

        def cells_before(vi):
            out, cur = [], before.get(vi)
            while cur is not None and len(out) < NG:
                v = self.vessels[cur]
                out = list(range(v["offset"], v["offset"] + v["ncells"])) + out
                cur = before.get(cur)
            return out
        for iv, v in enumerate(self.vessels):
            o, N = v["offset"], v["ncells"]
            nxt = cells_after(iv)
            for k in range(NG):
                if nxt:
                    src[o + N + k] = nxt[min(k, len(nxt) - 1)]
            prv = cells_before(iv)
            for k in range(NG):
                if prv:
                    src[o - 1 - k] = prv[max(len(prv) - 1 - k, 0)]
        self._src = src.astype(np.int32)
        # per-cell values on the flat layout; ghosts take their source cell's values
        flat = {}
        for key in ("A0", "K0", "Kinf", "p0", "tau", "A", "q", "p"):
            arr = np.zeros(n)
            for v in self.vessels:
                arr[v["offset"]:v["offset"] + v["ncells"]] = v[key]
            flat[key] = arr[src]
        chain = self._chains()
        chain_scales = {}
        for c in set(chain):
            members = [self.vessels[i] for i in range(len(self.vessels)) if chain[i] == c]
            Abar = float(np.mean(np.concatenate([v["A"] for v in members])))
            U = sum(v["length"] for v in members) / T_BAR
            chain_scales[c] = (Abar, Abar * U, P_BAR * U * U)
        par = np.zeros((K.NPAR, n))
        for iv, v in enumerate(self.vessels):
            o, N = v["offset"], v["ncells"]
            cols = slice(o - NG, o + N + NG)
            scales = chain_scales[chain[iv]]
            v["scales"] = scales
            padded = {k: flat[k][cols] for k in ("A0", "K0", "Kinf", "p0", "tau")}
            rpar = ref.reconstruct_params(padded, scales, self.weno_eps, self.weno)
            P = np.zeros((K.NPAR, N + 2 * NG))
            for name, row in (("A0", K.P_A0), ("K0", K.P_K0), ("Kinf", K.P_KI), ("p0", K.P_P0)):
                for j in range(4):   # cells 1..N+2 of the padded array are reconstructed
                    P[row + j, 1:-1] = rpar[name][j]
            P[K.P_TAU] = padded["tau"]
            P[K.P_M], P[K.P_N], P[K.P_RHO], P[K.P_IDX] = v["m"], v["n"], v["rho"], 1.0 / v["dx"]
            P[K.P_SA], P[K.P_SQ], P[K.P_SP] = (1.0 / x for x in scales)   # kernels multiply
            P[K.P_A0C], P[K.P_K0C] = padded["A0"], padded["K0"]
            P[K.P_DTPAR] = self.nu * (v["dx"] / v["length"]) ** 2 * T_BAR
            P[K.P_CFLDX] = self.cfl * v["dx"]
            P[K.P_FRIC] = v["fric"]
            par[:, cols] = P
        self._par = par
        self._st0 = np.stack([flat["A"], flat["q"], flat["p"]])

    def _build_nodes(self):
        """Flat node arrays: node_i/node_f rows per node, ends (cell, side), waveforms."""
        nn = len(self.nodes)
        ne = sum(len(nd.ends) for nd in self.nodes)
        self.nnodes, self.nends = nn, ne
        node_i = np.zeros((J.NNI, max(nn, 1)), np.int32)
        node_f = np.zeros((J.NNF, max(nn, 1)))
        ends = np.zeros((2, max(ne, 1)), np.int32)
        bf = np.full((2, self.ncells_total), -1, np.int32)
        t_list, v_list = [np.zeros(1)], [np.zeros(1)]
        nw = 1
        e = 0
        self._end_of = {}
        for k, nd in enumerate(self.nodes):
            node_i[J.NI_TYPE, k] = KINDS[nd.kind]
            node_i[J.NI_NENDS, k] = len(nd.ends)
            node_i[J.NI_END0, k] = e
            node_i[J.NI_STATIC, k] = int(nd.static)
            node_f[J.NF_R1, k], node_f[J.NF_R2, k], node_f[J.NF_C, k] = nd.R1, nd.R2, nd.C
            node_f[J.NF_POUT, k], node_f[J.NF_RT, k] = nd.p_out, nd.Rt
            node_f[J.NF_PERIOD, k] = nd.period
            if nd.kind in ("flow", "pressure"):
                t = np.asarray(nd.wave_t, float)
                node_i[J.NI_WAVE0, k], node_i[J.NI_WAVEN, k] = nw, len(t)
                t_list.append(t)
                v_list.append(np.asarray(nd.wave_v, float))
                nw += len(t)
            for vi, side in nd.ends:
                v = self.vessels[vi]
                cell = v["offset"] + (v["ncells"] - 1 if side > 0 else 0)
                ends[0, e], ends[1, e] = cell, side
                bf[1 if side > 0 else 0, cell] = e
                self._end_of[(vi, side)] = e
                e += 1
            if nd.kind == "rcr":
                vi, side = nd.ends[0]
                cell = self.vessels[vi]["offset"] + (self.vessels[vi]["ncells"] - 1 if side > 0 else 0)
                node_f[J.NF_PC, k] = self._st0[2, cell] if nd.P_C0 is None else nd.P_C0
        self._node_i, self._node_f, self._ends, self._bf = node_i, node_f, ends, bf
        self._wave = np.stack([np.concatenate(t_list), np.concatenate(v_list)])

    def _farray(self, shape):
        """A float array of the kernels: f64, or vectors of the lanes."""
        if self.lanes:
            return ti.ndarray(ti.types.vector(self.lanes, ti.f64), shape=shape)
        return ti.ndarray(ti.f64, shape=shape)

    def _kernel_data(self):
        """The numpy arrays the kernels get: the flat layout, or its lane packing."""
        d = dict(par=self._par, st0=self._st0, src=self._src, bf=self._bf, ends=self._ends,
                 node_i=self._node_i, node_f=self._node_f, wave=self._wave)
        sh = self._shape
        if sh is None:
            return d
        nk, nnk, nek = self._nk, max(self._nn_k, 1), max(self._ne_k, 1)
        d.update(par=LN.pack(self._par, sh.nc, sh), st0=LN.pack(self._st0, sh.nc, sh),
                 src=self._src[:nk], bf=self._bf[:, :nk], ends=self._ends[:, :nek],
                 node_i=self._node_i[:, :nnk], wave=LN.pack_wave(self._wave, sh))
        d["node_f"] = (LN.pack(self._node_f, sh.nn, sh) if sh.nn
                       else np.zeros((J.NNF, 1, sh.L)))
        return d

    def _upload(self):
        n = self._nk
        d = self._kernel_data()
        lane = (self.lanes,) if self.lanes else ()
        self.st = self._farray((5, 3, n))
        self.res = self._farray((K.NRES, n))
        self.par = self._farray((K.NPAR, n))
        self.src = ti.ndarray(ti.i32, shape=(n,))
        self.bf = ti.ndarray(ti.i32, shape=(2, n))
        ne = max(self._ne_k, 1)
        self.bs = self._farray((3, ne))
        self.eb = self._farray((7, ne))
        self.ends = ti.ndarray(ti.i32, shape=(2, ne))
        self.node_i = ti.ndarray(ti.i32, shape=d["node_i"].shape)
        self.node_f = self._farray(d["node_f"].shape[:2])
        self.wave = self._farray(d["wave"].shape[:2])
        npack = self._shape.P if self._shape else 1
        self.scal = self._farray((8, npack))  # per pack (and lane): each its own t and dt
        nints = K.I_LANE_NSAMP + npack * self.lanes if self.lanes else K.NINTS
        self.ints = ti.ndarray(ti.i32, shape=(nints,))
        self.sync = ti.ndarray(ti.i32, shape=(K.SYNC_STRIDE * (MAX_WORKERS + 1),))
        self.part = ti.ndarray(ti.i32, shape=(2, MAX_WORKERS + 1))
        self.part.from_numpy(self._partition())
        st = np.zeros((5, 3, n) + lane)
        st[0] = d["st0"]
        st[1] = d["st0"]
        self.st.from_numpy(st)
        self.res.from_numpy(np.zeros((K.NRES, n) + lane))
        self.par.from_numpy(d["par"])
        self.src.from_numpy(d["src"])
        self.bf.from_numpy(d["bf"])
        self.bs.from_numpy(np.zeros((3, ne) + lane))
        self.eb.from_numpy(np.zeros((7, ne) + lane))
        self.ends.from_numpy(d["ends"])
        self.node_i.from_numpy(d["node_i"])
        self.node_f.from_numpy(d["node_f"])
        self.wave.from_numpy(d["wave"])
        scal = np.zeros((8, npack) + lane)
        scal[K.S_IEPS] = 1.0 / self.weno_eps
        self.scal.from_numpy(scal)
        ints = np.zeros(nints, np.int32)
        ints[K.I_NCELL] = n
        ints[K.I_BADCELL] = n
        ints[K.I_NNODE] = self._nn_k
        ints[K.I_BADNODE] = max(self._nn_k, 1)
        sh = self._shape
        ints[K.I_NPACK] = npack
        ints[K.I_NCP], ints[K.I_NNP], ints[K.I_NEP] = ((sh.nc, max(sh.nn, 1), max(sh.ne, 1)) if sh
                                                       else (n, max(self.nnodes, 1), ne))
        ints[K.I_ALLDONE] = 1                          # t = t_end = 0
        self.ints.from_numpy(ints)
        self._launch(K.compute_dt, self.st, self.par, self.src, self.scal, self.ints)

    # host views of the kernel arrays in the flat member-major layout (unpacking lanes)
    def _cells_np(self, arr):
        a = arr.to_numpy()
        return a if self._shape is None else LN.unpack(a, self._shape.nc, self._shape)

    def _nodes_np(self, arr):
        a = arr.to_numpy()
        if self._shape is None:
            return a
        return LN.unpack(a, self._shape.nn, self._shape) if self._shape.nn else a[..., 0]

    def _ends_np(self, arr):
        a = arr.to_numpy()
        if self._shape is None:
            return a
        return LN.unpack(a, self._shape.ne, self._shape) if self._shape.ne else a[..., 0]

    def _partition(self):
        """Each fused worker's cells (row 0: first cell of worker w, and the end) and nodes
        (row 1).  Cells and nodes are solved in different phases between barriers, so each is
        shared out on its own: cells by count, nodes by their number of vessel ends (the cost
        of a node solve grows with its ends)."""
        nw = self.workers
        part = np.zeros((2, MAX_WORKERS + 1), np.int32)
        part[0, :nw + 1] = [w * self._nk // nw for w in range(nw + 1)]
        ends = np.concatenate([[0], np.cumsum([len(nd.ends) for nd in self.nodes[:self._nn_k]])])
        part[1, :nw + 1] = [np.argmin(np.abs(ends - w * ends[-1] / nw)) for w in range(nw + 1)]
        part[1, nw] = self._nn_k
        return part

    def _launch(self, kernel, *args):
        """kernel(*args, variant); lane kernels compile with LLVM vectors (see
        backend.vector_codegen).  Scalar launches go straight to the kernel: entering the
        switch costs ~3 us, a fifth of a GPU launch in parallel mode."""
        if self.lanes:
            with backend.vector_codegen():
                kernel(*args, self._variant)
        else:
            kernel(*args, self._variant)

    def _arrays(self):
        return (self.st, self.res, self.par, self.src, self.bf, self.bs, self.node_i,
                self.node_f, self.ends, self.eb, self.wave, self.scal, self.ints)

    # ------------------------------------------------------------------ running
    @property
    def t(self) -> float:
        return float(np.min(self.scal.to_numpy()[K.S_T]))     # lanes: the one behind

    @property
    def steps(self) -> int:
        return int(self.ints.to_numpy()[K.I_STEPS])

    @property
    def dt(self) -> float:
        """The time step the next step will take (before clipping to the end time)."""
        return float(np.min(self.scal.to_numpy()[K.S_DTNEXT]))

    def _advance_fused(self, max_steps):
        """Up to max_steps steps towards scal[S_TEND] in one launch (fused modes)."""
        self.sync.fill(0)          # the barrier counters start at zero in every launch
        self._launch(K.advance_fused, *self._arrays(), self.sync, self.part, max_steps,
                     self.workers)

    def _set_end(self, t_end):
        """The end time of every pack and lane, and whether all are there already."""
        scal = self.scal.to_numpy()
        scal[K.S_TEND] = float(t_end)
        self.scal.from_numpy(scal)
        ints = self.ints.to_numpy()
        ints[K.I_ALLDONE] = int(np.all(scal[K.S_T] >= t_end))
        self.ints.from_numpy(ints)

    def run(self, t_end: float, *, chunk: int = 5000, progress=None, land=False) -> RunInfo:
        """Advance to time t_end [s].  `progress(t)` is called between chunks of steps.

        land=True spreads the remaining time over equal steps so that the last one is
        not a sliver (used when sampling at fixed times)."""
        if not np.isfinite(t_end):
            raise ValueError(f"t_end must be finite, got {t_end!r}")
        self._set_end(t_end)
        ints = self.ints.to_numpy()
        ints[K.I_SPLIT] = int(land)
        self.ints.from_numpy(ints)
        start = time.perf_counter()
        steps0 = int(ints[K.I_STEPS])
        arrays = self._arrays()
        while True:
            if self.mode != "parallel":
                self._advance_fused(chunk)
                ints = self.ints.to_numpy()
                t = self.t
            else:
                for _ in range(chunk):
                    self._launch(K.step_parallel, *arrays)
                    sc = self.scal.to_numpy()          # one host read per step: time and status
                    t = float(np.min(sc[K.S_T]))
                    if t >= t_end or np.any(sc[K.S_STATUS] != K.STATUS_OK):
                        break
                ints = self.ints.to_numpy()
            if ints[K.I_STATUS] != K.STATUS_OK:
                self._raise_failure(ints)
            if progress is not None:
                progress(t)
            if t >= t_end:
                break
        return RunInfo(steps=int(ints[K.I_STEPS]) - steps0, t=t,
                       wall_s=time.perf_counter() - start)

    def _locate(self, cell):
        for v in self.vessels:
            i = cell - v["offset"]
            if -NG <= i < v["ncells"] + NG:
                i = min(max(i, 0), v["ncells"] - 1)
                return v, i
        raise IndexError(cell)

    def _raise_failure(self, ints):
        badt = self.scal.to_numpy()[K.S_BADT]          # per pack (and lane)
        t = float(np.max(badt))
        if ints[K.I_STATUS] == K.STATUS_NODE or 0 <= ints[K.I_BADNODE] < self._nn_k:
            # a failed node is the cause of whatever else went wrong in that step
            k = int(ints[K.I_BADNODE])
            node_f = self._nodes_np(self.node_f)
            if self._shape is not None:       # the first member (lane) of the pack that failed
                sh = self._shape
                p, j = divmod(k, sh.nn)
                lanes = [l for l in range(sh.L) if node_f[J.NF_FAIL, (p * sh.L + l) * sh.nn + j]]
                lane = lanes[0] if lanes else 0
                k, t = (p * sh.L + lane) * sh.nn + j, float(badt[p, lane])
            nd = self.nodes[k]
            res = float(node_f[J.NF_RES, k])
            names = [self.vessels[vi]["name"] for vi, _ in nd.ends]
            why = (f"relative mass residual {res:.3g} after {J.MAX_OUTER} Newton iterations"
                   if nd.kind == "junction" else
                   f"no star state found in {J.MAX_INNER} Newton iterations (the boundary "
                   f"condition has no solution with A > 0 near this state)")
            raise SimulationError(
                f"{nd.kind} node {nd.name!r} (vessels {', '.join(names)}) did not converge at "
                f"t = {t:.6g} s: {why}", vessels=names, node=nd.name, t=t)
        cell = int(ints[K.I_BADCELL])
        st = self._cells_np(self.st)[int(ints[K.I_PAR])]   # the new (rejected) state: the step
        # that failed still ended with the parity flip, so it is the current slot
        if self._shape is not None:           # the first member (lane) of the pack that failed
            sh = self._shape
            p, c = divmod(cell, sh.nc)
            cand = [(p * sh.L + l) * sh.nc + c for l in range(sh.L)]
            bad = [x for x in cand if not (st[0, x] > 0 and np.all(np.abs(st[:, x]) < 1e300))]
            cell = (bad or cand)[0]
            t = float(badt[p, cand.index(cell)])
        v, i = self._locate(cell)
        A, q, p = st[:, cell]
        raise SimulationError(
            f"non-physical state in vessel {v['name']!r} at cell {i} (x = {v['x'][i]:.6g} m) "
            f"at t = {t:.6g} s: A = {A:.6g} m^2, q = {q:.6g} m^3/s, p = {p:.6g} Pa "
            f"(A <= 0 or NaN)", vessels=[v["name"]], t=t)

    # ------------------------------------------------------------------ output
    def state(self, which=0) -> dict:
        """Current cell averages of one vessel (by index or name): x, A, q, u, p [SI]."""
        if isinstance(which, str):
            which = self._names.index(which)
        v = self.vessels[which]
        b = int(self.ints.to_numpy()[K.I_PAR])
        st = self._cells_np(self.st)[b]
        sl = slice(v["offset"], v["offset"] + v["ncells"])
        A, q, p = st[0, sl].copy(), st[1, sl].copy(), st[2, sl].copy()
        return dict(x=v["x"].copy(), A=A, q=q, u=q / A, p=p)

    def volume(self) -> float:
        """Total blood volume in the vessels [m^3] (sum of A dx over all cells)."""
        b = int(self.ints.to_numpy()[K.I_PAR])
        A = self._cells_np(self.st)[b, 0]
        return float(sum(np.sum(A[v["offset"]:v["offset"] + v["ncells"]]) * v["dx"]
                         for v in self.vessels))

    def end_states(self) -> np.ndarray:
        """Star states (A, q, p) at every node end for the current state, shape (3, nends);
        columns follow the order of the nodes' ends."""
        self._launch(K.node_states, *self._arrays())
        return self._ends_np(self.bs)[:, :self.nends]

    def end_index(self, vessel: int, side: int):
        """Column of end_states() for a vessel end, or None when that end has no node."""
        return self._end_of.get((vessel, side))

    def windkessel_pressures(self) -> np.ndarray:
        """Capacitor pressure P_C [Pa] of every node (0 for non-RCR nodes)."""
        return self._nodes_np(self.node_f)[J.NF_PC, :self.nnodes].copy()

    # ------------------------------------------------------------------ sampling
    def sample_points(self, points):
        """Kernel arguments for points [(vessel index, s in [0, 1])]: a node end's star
        state at s = 0 or 1 when that end has a node, else linear interpolation of the
        cell averages between cell centres (constant beyond the end centres)."""
        pc0, pc1, pw = [], [], []
        for vi, s in points:
            v = self.vessels[vi]
            side = -1 if s <= 0.0 else (1 if s >= 1.0 else 0)
            e = self._end_of.get((vi, side)) if side else None
            if e is not None:
                pc0.append(-e - 1)
                pc1.append(0)
                pw.append(0.0)
                continue
            if v["ncells"] == 1:
                pc0.append(v["offset"])
                pc1.append(v["offset"])
                pw.append(0.0)
                continue
            xc = s * v["ncells"] - 0.5
            i0 = int(np.clip(np.floor(xc), 0, v["ncells"] - 2))
            w = float(np.clip(xc - i0, 0.0, 1.0))
            pc0.append(v["offset"] + i0)
            pc1.append(v["offset"] + i0 + 1)
            pw.append(w)
        where = None
        if self._shape is not None:           # the packs' points, and each point's lane
            pc0, pc1, pw, where = LN.pack_points(pc0, pc1, pw, self._shape)
        arrs = []
        for data, dt in ((pc0, ti.i32), (pc1, ti.i32), (pw, ti.f64)):
            a = ti.ndarray(dt, shape=(len(data),))
            a.from_numpy(np.asarray(data, np.int32 if dt == ti.i32 else np.float64))
            arrs.append(a)
        if where is not None:
            arrs.append(where)
        return arrs

    def run_sampled(self, times, pts, out, exact=False):
        """Advance through the increasing sample times [s], recording the points `pts`
        (from sample_points) into the ti.ndarray out[len(times), 3, npoints].

        exact=False (fused and serial modes): the scheme keeps its own time step and each sample is
        interpolated linearly in time between the two steps around it.  exact=True: the
        steps land on every sample time (the time step is capped by the sampling
        interval; one launch per sample).  Parallel mode always lands exactly."""
        tarr = ti.ndarray(ti.f64, shape=(len(times),))
        tarr.from_numpy(np.asarray(times, float))
        self._set_end(times[-1])
        ints = self.ints.to_numpy()
        ints[K.I_SPLIT] = 1
        ints[K.I_NSAMP] = 0
        ints[K.I_LANE_NSAMP:] = 0
        self.ints.from_numpy(ints)
        npts = pts[0].shape[0]
        kout = out if self._shape is None else self._farray((len(times), 3, npts))
        if self.mode != "parallel" and not exact:
            if getattr(self, "_buf", None) is None or self._buf.shape[2] != npts:
                self._buf = self._farray((2, 3, npts))
            self.sync.fill(0)
            self._launch(K.advance_interp, *self._arrays(), self.sync, self.part, tarr, *pts[:3],
                         kout, self._buf, self.workers)
            ints = self.ints.to_numpy()
        else:
            for ks, t in enumerate(times):
                self.run(t, land=True)
                self._launch(K.sample_now, *self._arrays(), *pts[:3], kout, ks)
            ints = self.ints.to_numpy()
        if self._shape is not None:           # lane l of pack point which[j] is point j
            which, lane = pts[3]
            out.from_numpy(np.ascontiguousarray(kout.to_numpy()[:, :, which, lane]))
        if ints[K.I_STATUS] != K.STATUS_OK:
            self._raise_failure(ints)
