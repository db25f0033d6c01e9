"""Sampling inside the kernels: point values at node ends or between cell centres, and
samples at fixed times interpolated between the scheme's own steps."""
import taichi as ti

from .layout import (I_LANE_NSAMP, I_NCP, I_NEP, I_NPACK, I_NSAMP, I_PAR, NVAR, S_T, S_TPREV,
                     nlanes)

# a sample is due when its time is at most the step's time within this relative slack
# (a sample time that the steps land on must not wait for the next step by round-off)
SAMPLE_SLACK = 1e-14


@ti.func
def sample_points(st: ti.template(), bs: ti.template(), ints: ti.template(), pc0: ti.template(),
                  pc1: ti.template(), pw: ti.template(), out: ti.template(), ks):
    """out[ks, :, k] = (A, q, p) at sample point k: a star state of a node end (pc0 < 0:
    end -pc0-1) or a linear interpolation between the centres of cells pc0 and pc1."""
    b = ints[I_PAR]
    for k in range(pc0.shape[0]):
        c0 = pc0[k]
        if c0 < 0:
            for v in ti.static(range(NVAR)):
                out[ks, v, k] = bs[v, -c0 - 1]
        else:
            w = pw[k]
            for v in ti.static(range(NVAR)):
                out[ks, v, k] = (1.0 - w) * st[b, v, c0] + w * st[b, v, pc1[k]]


@ti.func
def _record_lane(t, tp, ints: ti.template(), times: ti.template(), pc0: ti.template(),
                 out: ti.template(), buf: ti.template(), p, lane: ti.template(),
                 cfg: ti.template()):
    """Write the samples of pack p's lane `lane` (lane < 0: scalar mode, one pack) due by
    time t, interpolated between the previous step (tp, buf[0]) and this one (t, buf[1]).
    Its count of samples written: ints[I_NSAMP] (scalar mode) or ints[I_LANE_NSAMP + p L +
    lane]; returns it."""
    slot = I_NSAMP
    if ti.static(lane >= 0):
        slot = I_LANE_NSAMP + p * ti.static(nlanes(cfg)) + lane
    ks = ints[slot]
    nsamp = times.shape[0]
    while ks < nsamp and times[ks] <= t * (1.0 + SAMPLE_SLACK):
        wt = 1.0
        if t > tp:
            wt = ti.min(ti.max((times[ks] - tp) / (t - tp), 0.0), 1.0)
        for k in range(out.shape[2]):
            if ti.static(lane < 0):
                for v in ti.static(range(NVAR)):
                    out[ks, v, k] = (1.0 - wt) * buf[0, v, k] + wt * buf[1, v, k]
            else:
                c0 = pc0[k]                    # the point's pack: of its cell or node end
                pk = c0 // ints[I_NCP] if c0 >= 0 else (-c0 - 1) // ints[I_NEP]
                if pk == p:
                    for v in ti.static(range(NVAR)):
                        out[ks, v, k][lane] = ((1.0 - wt) * buf[0, v, k][lane]
                                               + wt * buf[1, v, k][lane])
        ks += 1
        ints[slot] = ks
    return ks


@ti.func
def record_samples(scal: ti.template(), ints: ti.template(), times: ti.template(), pc0: ti.template(),
                   out: ti.template(), buf: ti.template(), cfg: ti.template()):
    """The samples due at this step (each pack and lane at its own time), then buf[0] =
    buf[1].  ints[I_NSAMP]: the samples all have written (advance_interp's loop condition)."""
    if ti.static(nlanes(cfg) > 0):
        kmin = times.shape[0]
        for p in range(ints[I_NPACK]):
            t = scal[S_T, p]
            tp = scal[S_TPREV, p]
            for ll in ti.static(range(nlanes(cfg))):
                kmin = ti.min(kmin, _record_lane(t[ll], tp[ll], ints, times, pc0, out, buf, p,
                                                 ll, cfg))
            scal[S_TPREV, p] = t
        ints[I_NSAMP] = kmin
    else:
        _record_lane(scal[S_T, 0], scal[S_TPREV, 0], ints, times, pc0, out, buf, 0, -1, cfg)
        scal[S_TPREV, 0] = scal[S_T, 0]
    for v in ti.static(range(NVAR)):
        for k in range(out.shape[2]):
            buf[0, v, k] = buf[1, v, k]
