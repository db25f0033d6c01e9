"""The kernels' arrays on the device: allocated once per solver, filled from the host
layout (or its lane packing), and read back in the flat member-major layout."""
from __future__ import annotations

import numpy as np
import taichi as ti

from ..kernels import layout as L
from ..kernels.timestep import HUGE
from ..kernels.workers import NPART, SYNC_STRIDE
from . import hostio
from . import lanes as LN

MAX_WORKERS = 64            # fused workers a launch may have (sizes sync and part)


def float_array(shape, lanes: int):
    """A float array of the kernels: f64, or vectors of `lanes` f64."""
    if lanes:
        return ti.ndarray(ti.types.vector(lanes, ti.f64), shape=shape)
    return ti.ndarray(ti.f64, shape=shape)


def kernel_data(flat, nodes, sh) -> dict:
    """The numpy arrays the kernels get: the flat layout, or (sh: a lanes.Shape) its lane
    packing, whose index arrays are those of the first P members."""
    d = dict(par=flat.par, st0=flat.st0, src=flat.src, bf=nodes.bf, ends=nodes.ends,
             node_i=nodes.node_i, node_f=nodes.node_f, wave=nodes.wave)
    if sh is None:
        return d
    nk, nnk, nek = sh.P * sh.nc, max(sh.P * sh.nn, 1), max(sh.P * sh.ne, 1)
    d.update(par=LN.pack(flat.par, sh.nc, sh), st0=LN.pack(flat.st0, sh.nc, sh),
             src=flat.src[:nk], bf=nodes.bf[:, :nk], ends=nodes.ends[:, :nek],
             node_i=nodes.node_i[:, :nnk], wave=LN.pack_wave(nodes.wave, sh))
    d["node_f"] = (LN.pack(nodes.node_f, sh.nn, sh) if sh.nn else np.zeros((L.NNF, 1, sh.L)))
    return d


def initial_eb(ne: int, lane: tuple = ()) -> np.ndarray:
    """The node scratch of ne ends before any step: no multirate history yet (its times at
    -HUGE, so the first record starts it: kernels/multirate.py)."""
    eb = np.zeros((L.NEB, ne) + lane)
    eb[L.EB_T1] = eb[L.EB_T2] = -HUGE
    return eb


class DeviceArrays:
    """The ti.ndarrays of one solver (names as in kernels/layout.py).

    flat, nodes : the host layout (layout.FlatLayout, nodepack.NodeArrays)
    sh : lanes.Shape in lane mode, else None
    """

    def __init__(self, flat, nodes, sh, *, lanes: int, weno_eps: float):
        self.lanes = lanes
        self.sh = sh
        d = kernel_data(flat, nodes, sh)
        n = sh.P * sh.nc if sh else flat.ncells            # cells the kernels see
        nn = sh.P * sh.nn if sh else nodes.nnodes
        ne = max(sh.P * sh.ne if sh else nodes.nends, 1)
        lane = (lanes,) if lanes else ()
        self.ncells, self.nnodes = n, nn
        self.st = self.floats((L.NSLOT, L.NVAR, n))
        self.res = self.floats((L.NRES, n))
        self.par = self.floats((L.NPAR, n))
        self.src = ti.ndarray(ti.i32, shape=(n,))
        self.bf = ti.ndarray(ti.i32, shape=(2, n))
        self.bs = self.floats((L.NVAR, ne))
        self.eb = self.floats((L.NEB, ne))
        self.ends = ti.ndarray(ti.i32, shape=(L.NEND, ne))
        self.node_i = ti.ndarray(ti.i32, shape=d["node_i"].shape)
        self.node_f = self.floats(d["node_f"].shape[:2])
        self.wave = self.floats(d["wave"].shape[:2])
        npack = sh.P if sh else 1
        self.scal = self.floats((L.NSCAL, npack))   # per pack (and lane): each its own t and dt
        nints = L.I_LANE_NSAMP + npack * lanes if lanes else L.NINTS
        self.ints = ti.ndarray(ti.i32, shape=(nints,))
        self.sync = ti.ndarray(ti.i32, shape=(SYNC_STRIDE * (MAX_WORKERS + 1),))
        self.part = ti.ndarray(ti.i32, shape=(NPART, MAX_WORKERS + 1))
        st = np.zeros((L.NSLOT, L.NVAR, n) + lane)
        st[0] = d["st0"]
        st[1] = d["st0"]
        hostio.write(self.st, st)
        hostio.write(self.res, np.zeros((L.NRES, n) + lane))
        hostio.write(self.par, d["par"])
        hostio.write(self.src, d["src"])
        hostio.write(self.bf, d["bf"])
        hostio.write(self.bs, np.zeros((L.NVAR, ne) + lane))
        hostio.write(self.eb, initial_eb(ne, lane))
        hostio.write(self.ends, d["ends"])
        hostio.write(self.node_i, d["node_i"])
        hostio.write(self.node_f, d["node_f"])
        hostio.write(self.wave, d["wave"])
        scal = np.zeros((L.NSCAL, npack) + lane)
        scal[L.S_IEPS] = 1.0 / weno_eps
        hostio.write(self.scal, scal)
        ints = np.zeros(nints, np.int32)
        ints[L.I_NCELL] = n
        ints[L.I_BADCELL] = n
        ints[L.I_NNODE] = nn
        ints[L.I_BADNODE] = max(nn, 1)
        ints[L.I_NPACK] = npack
        ints[L.I_NCP], ints[L.I_NNP], ints[L.I_NEP] = ((sh.nc, max(sh.nn, 1), max(sh.ne, 1)) if sh
                                                       else (n, max(nodes.nnodes, 1), ne))
        ints[L.I_ALLDONE] = 1                          # t = t_end = 0
        ints[L.I_NMICRO] = 1                           # single rate (Solver sets multirate)
        hostio.write(self.ints, ints)

    def floats(self, shape):
        """A new float array of this solver's mode."""
        return float_array(shape, self.lanes)

    def arrays(self) -> tuple:
        """The arrays every kernel takes, in its argument order."""
        return (self.st, self.res, self.par, self.src, self.bf, self.bs, self.node_i,
                self.node_f, self.ends, self.eb, self.wave, self.scal, self.ints)

    # host views in the flat member-major layout (lanes unpacked)
    def cells_np(self, arr) -> np.ndarray:
        a = hostio.read(arr)
        return a if self.sh is None else LN.unpack(a, self.sh.nc, self.sh)

    def nodes_np(self, arr) -> np.ndarray:
        a = hostio.read(arr)
        if self.sh is None:
            return a
        return LN.unpack(a, self.sh.nn, self.sh) if self.sh.nn else a[..., 0]

    def ends_np(self, arr) -> np.ndarray:
        a = hostio.read(arr)
        if self.sh is None:
            return a
        return LN.unpack(a, self.sh.ne, self.sh) if self.sh.ne else a[..., 0]
