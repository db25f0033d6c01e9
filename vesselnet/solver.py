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
from . import kernels as K
from .reference import scheme as ref
from .vessel import Vessel

P_BAR = 1050.0     # reference density of the paper's dimensionless form [kg/m^3]
T_BAR = 1.0        # reference time [s]
NG = 2             # ghost cells per side


class SimulationError(RuntimeError):
    """The state became non-physical (A <= 0 or NaN); the message names vessel, cell,
    position and time."""


@dataclass
class RunInfo:
    steps: int
    t: float
    wall_s: float


class Solver:
    """Advance a batch of independent vessels with the AP IMEX finite-volume scheme.

    Parameters
    ----------
    vessels : list of :class:`vesselnet.vessel.Vessel`
    cfl, nu : stability constants of the time-step rule (paper: 0.9 and 0.5).  nu = 0
        (default) turns the parabolic branch off; see the module docstring.
    weno_eps : WENO epsilon (paper: 1e-6; 1e-14 in the Riemann problems).
    weno : 'z' (WENO-Z weights, default) or 'js' (Jiang-Shu).
    mode : 'serial' (many steps per launch, serial loops), 'parallel' (one step per
        launch, parallel loops over cells) or 'auto' (serial below 4,000 cells).
    """

    def __init__(self, vessels, *, cfl=0.9, nu=0.0, weno_eps=1e-6, weno="z", mode="auto",
                 arch=None):
        if isinstance(vessels, Vessel):
            vessels = [vessels]
        if not vessels:
            raise ValueError("Solver needs at least one vessel")
        if not (0 < cfl <= 1):
            raise ValueError(f"cfl must be in (0, 1], got {cfl!r}")
        if not (nu >= 0):
            raise ValueError(f"nu must be >= 0, got {nu!r}")
        if not (weno_eps > 0):
            raise ValueError(f"weno_eps must be > 0, got {weno_eps!r}")
        if weno not in ("z", "js"):
            raise ValueError(f"weno must be 'z' or 'js', got {weno!r}")
        backend.init(arch)
        self.cfl, self.nu, self.weno_eps, self.weno = cfl, nu, weno_eps, weno
        self._variant = K.WENO_Z if weno == "z" else K.WENO_JS
        self.vessels = [v.build() for v in vessels]
        names = [v["name"] for v in self.vessels]
        self._build_layout()
        total = self.ncells_total
        self.mode = ("serial" if total < 4000 else "parallel") if mode == "auto" else mode
        if self.mode not in ("serial", "parallel"):
            raise ValueError(f"mode must be 'auto', 'serial' or 'parallel', got {mode!r}")
        self._names = names
        self._upload()

    # ------------------------------------------------------------------ layout
    def _build_layout(self):
        offsets, src, par_cols, st0 = [], [], [], []
        off = 0
        for v in self.vessels:
            N = v["ncells"]
            offsets.append(off)
            idx = np.arange(N) + off + NG
            if v["bc"] == "periodic":
                ghost_l, ghost_r = idx[-NG:], idx[:NG]
            else:
                ghost_l, ghost_r = np.full(NG, idx[0]), np.full(NG, idx[-1])
            src.append(np.concatenate([ghost_l, idx, ghost_r]))
            scales = self._scales(v)
            v["scales"] = scales
            padded = {k: ref.pad(v[k], v["bc"]) for k in ("A0", "K0", "Kinf", "p0", "tau")}
            rpar = ref.reconstruct_params(padded, scales, self.weno_eps, self.weno)
            P = np.zeros((K.NPAR, N + 2 * NG))
            for name, row in (("A0", K.P_A0), ("K0", K.P_K0), ("Kinf", K.P_KI), ("p0", K.P_P0)):
                for j in range(4):   # cells 1..N+2 of the padded array are reconstructed
                    P[row + j, 1:-1] = rpar[name][j]
            P[K.P_TAU] = padded["tau"]
            P[K.P_M], P[K.P_N], P[K.P_RHO], P[K.P_DX] = v["m"], v["n"], v["rho"], v["dx"]
            P[K.P_SA], P[K.P_SQ], P[K.P_SP] = scales
            P[K.P_A0C], P[K.P_K0C] = padded["A0"], padded["K0"]
            P[K.P_DTPAR] = self.nu * (v["dx"] / v["length"]) ** 2 * T_BAR
            P[K.P_CFLDX] = self.cfl * v["dx"]
            par_cols.append(P)
            st0.append(np.stack([ref.pad(v[k], v["bc"]) for k in ("A", "q", "p")]))
            v["offset"] = off + NG
            off += N + 2 * NG
        self.ncells_total = off
        self._src = np.concatenate(src).astype(np.int32)
        self._par = np.concatenate(par_cols, axis=1)
        self._st0 = np.concatenate(st0, axis=1)

    @staticmethod
    def _scales(v):
        """Dimensionless reconstruction scales (paper appendix): A/Abar, q/(Abar U), p/(rho U^2)
        with Abar = mean initial A, U = L/T, rho = 1050 kg/m^3."""
        Abar = float(np.mean(v["A"]))
        U = v["length"] / T_BAR
        return (Abar, Abar * U, P_BAR * U * U)

    def _upload(self):
        n = self.ncells_total
        self.st = ti.ndarray(ti.f64, shape=(5, 3, n))
        self.res = ti.ndarray(ti.f64, shape=(K.NRES, n))
        self.par = ti.ndarray(ti.f64, shape=(K.NPAR, n))
        self.src = ti.ndarray(ti.i32, shape=(n,))
        self.scal = ti.ndarray(ti.f64, shape=(8,))
        self.ints = ti.ndarray(ti.i32, shape=(8,))
        st = np.zeros((5, 3, n))
        st[0] = self._st0
        st[1] = self._st0
        self.st.from_numpy(st)
        self.res.from_numpy(np.zeros((K.NRES, n)))
        self.par.from_numpy(self._par)
        self.src.from_numpy(self._src)
        scal = np.zeros(8)
        scal[K.S_EPS] = self.weno_eps
        self.scal.from_numpy(scal)
        ints = np.zeros(8, np.int32)
        ints[K.I_NCELL] = n
        ints[K.I_BADCELL] = n
        self.ints.from_numpy(ints)
        K.compute_dt(self.st, self.par, self.src, self.scal, self.ints)

    # ------------------------------------------------------------------ running
    @property
    def t(self) -> float:
        return float(self.scal.to_numpy()[K.S_T])

    @property
    def steps(self) -> int:
        return int(self.ints.to_numpy()[K.I_STEPS])

    @property
    def dt(self) -> float:
        """The time step the next step will take (before clipping to the end time)."""
        return float(self.scal.to_numpy()[K.S_DTNEXT])

    def run(self, t_end: float, *, chunk: int = 5000, progress=None) -> RunInfo:
        """Advance to time t_end [s].  `progress(t)` is called between chunks of steps."""
        if not np.isfinite(t_end):
            raise ValueError(f"t_end must be finite, got {t_end!r}")
        scal = self.scal.to_numpy()
        scal[K.S_TEND] = float(t_end)
        self.scal.from_numpy(scal)
        start = time.perf_counter()
        steps0 = self.steps
        while True:
            if self.mode == "serial":
                K.advance_serial(self.st, self.res, self.par, self.src, self.scal, self.ints,
                                 chunk, self._variant)
                ints = self.ints.to_numpy()
                t = self.t
            else:
                for _ in range(chunk):
                    K.step_parallel(self.st, self.res, self.par, self.src, self.scal, self.ints,
                                    self._variant)
                    sc = self.scal.to_numpy()
                    t = sc[K.S_T]
                    if t >= t_end:
                        break
                    if self.ints[K.I_STATUS] != K.STATUS_OK:
                        break
                ints = self.ints.to_numpy()
            if ints[K.I_STATUS] != K.STATUS_OK:
                self._raise_blowup(ints)
            if progress is not None:
                progress(t)
            if t >= t_end:
                break
        ti.sync()
        return RunInfo(steps=self.steps - steps0, t=self.t, wall_s=time.perf_counter() - start)

    def _locate(self, cell):
        for v in self.vessels:
            i = cell - v["offset"]
            if -NG <= i < v["ncells"] + NG:
                i = min(max(i, 0), v["ncells"] - 1)
                return v, i
        raise IndexError(cell)

    def _raise_blowup(self, ints):
        cell = int(ints[K.I_BADCELL])
        v, i = self._locate(cell)
        t = float(self.scal.to_numpy()[K.S_BADT])
        st = self.st.to_numpy()[1 - int(ints[K.I_PAR])]   # the new (rejected) state
        A, q, p = st[:, cell]
        raise SimulationError(
            f"non-physical state in vessel {v['name']!r} at cell {i} (x = {v['x'][i]:.6g} m) "
            f"at t = {t:.6g} s: A = {A:.6g} m^2, q = {q:.6g} m^3/s, p = {p:.6g} Pa "
            f"(A <= 0 or NaN)")

    # ------------------------------------------------------------------ output
    def state(self, which=0) -> dict:
        """Current cell averages of one vessel (by index or name): x, A, q, u, p [SI]."""
        if isinstance(which, str):
            which = self._names.index(which)
        v = self.vessels[which]
        b = int(self.ints.to_numpy()[K.I_PAR])
        st = self.st.to_numpy()[b]
        sl = slice(v["offset"], v["offset"] + v["ncells"])
        A, q, p = st[0, sl].copy(), st[1, sl].copy(), st[2, sl].copy()
        return dict(x=v["x"].copy(), A=A, q=q, u=q / A, p=p)
