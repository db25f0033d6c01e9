"""The time-step rule (paper section 4.1) and the start and end of every step.

    dt = max( CFL dx / max|u +- c| ,  nu (dx / L)^2 Tbar )

with the wave speed c of the instantaneous modulus E0 (nothing depends on tau_r: the
relaxation is implicit, which is the asymptotic-preserving property).  par rows P_CFLDX
and P_DTPAR hold CFL dx and nu (dx/L)^2 Tbar per cell (solver/layout.py).  The NumPy twin
used on the host is solver/timestep.py.
"""
import taichi as ti

from .lanemath import vabs
from .lanes import all_lanes, fill, uniform
from .layout import (I_ALLDONE, I_MICRO, I_NMICRO, I_NPACK, I_PAR, I_SPLIT, I_STATUS, I_STEPS, P_A0C,
                     P_CFLDX, P_DTPAR,
                     P_K0C, P_M, P_N, P_RHO, S_BADT, S_DT, S_DTNEXT, S_STATUS, S_T, S_TEND, STATUS_OK)
from .tubelaw import law_terms

# larger than any time step or physical value: the start of the CFL minimum, and the bound
# beyond which a state counts as overflowed
HUGE = 1e300
# steps that land on t_end: the remaining time over the next step is rounded up to whole
# steps, less this slack, so that a remainder of 3.0000000001 steps takes 3, not 4
LAND_SLACK = 1e-12
# a time within this relative distance of t_end is t_end (no sliver step left by round-off)
T_SNAP = 1e-13


@ti.func
def sound_speed2(par: ti.template(), j, A, cfg: ti.template()):
    """c^2 [m^2/s^2] at cell j for area A, with the instantaneous stiffness (cell averages of
    A0 and K0)."""
    m = uniform(par[P_M, j], cfg)
    n = uniform(par[P_N, j], cfg)
    _e, g = law_terms(A / par[P_A0C, j], m, n)
    return par[P_K0C, j] * g / par[P_RHO, j]


@ti.func
def cfl_dt(par: ti.template(), j, u, c):
    """The time-step rule at cell j for velocity u and wave speed c."""
    return ti.max(par[P_CFLDX, j] / (vabs(u) + c), par[P_DTPAR, j])


@ti.func
def macro_factor(ints: ti.template(), r):
    """NMICRO / r: a cell of rate r that allows a step dt allows a macro step of dt times
    this (1 in single-rate stepping)."""
    return ti.cast(ints[I_NMICRO] // r, ti.f64)


@ti.func
def init_dt_min(scal: ti.template(), ints: ti.template(), cfg: ti.template()):
    """Start the CFL minimum of the next step of every pack (and lane)."""
    for p in range(ints[I_NPACK]):
        scal[S_DTNEXT, p] = fill(HUGE, cfg)


@ti.func
def begin_step(scal: ti.template(), ints: ti.template(), cfg: ti.template()):
    """dt of this step for every pack (and lane): clipped to t_end, or split into equal steps
    that land on it; 0 where t_end is reached.  Multirate (kernels/multirate.py): this is
    the macro step, chosen at its first base step; S_DT is its base step (dt / NMICRO)."""
    if ints[I_MICRO] == 0:
        for p in range(ints[I_NPACK]):
            dt = ti.min(scal[S_DTNEXT, p], scal[S_TEND, p] - scal[S_T, p])
            if ints[I_SPLIT] != 0:
                rem = scal[S_TEND, p] - scal[S_T, p]
                nst = ti.ceil(rem / scal[S_DTNEXT, p] * (1.0 - LAND_SLACK))
                dt = rem / ti.max(nst, 1.0)
            scal[S_DT, p] = dt / ti.cast(ints[I_NMICRO], ti.f64)
            scal[S_DTNEXT, p] = fill(HUGE, cfg)


@ti.func
def end_step(scal: ti.template(), ints: ti.template(), cfg: ti.template()):
    """Time of every pack (and lane) after the step; ints[I_ALLDONE]: all at t_end."""
    done = 1
    for p in range(ints[I_NPACK]):
        dt = scal[S_DT, p]
        if ints[I_STATUS] == STATUS_OK:
            t = scal[S_T, p] + dt
            scal[S_T, p] = ti.select(
                scal[S_TEND, p] - t < T_SNAP * ti.max(1.0, vabs(scal[S_TEND, p])), scal[S_TEND, p], t)
        else:
            scal[S_BADT, p] = scal[S_T, p] + dt
        scal[S_STATUS, p] = fill(ti.cast(ints[I_STATUS], ti.f64), cfg)  # one read: t and status
        if not all_lanes(scal[S_T, p] >= scal[S_TEND, p], cfg):
            done = 0
    ints[I_ALLDONE] = done
    ints[I_PAR] = 1 - ints[I_PAR]
    ints[I_STEPS] = ints[I_STEPS] + 1
    ints[I_MICRO] = (ints[I_MICRO] + 1) % ints[I_NMICRO]
