"""Figures of a results folder: waveforms at the probes, space-time of a vessel."""
from __future__ import annotations

from pathlib import Path


from ..run.results import Results
from ..units import MMHG


def _plt():
    """pyplot on the Agg backend, with every text drawn as it is: a name is never read as
    mathematics (a $ in it would be, with matplotlib's defaults)."""
    import matplotlib
    matplotlib.use("Agg")
    if "text.parse_math" in matplotlib.rcParams:
        matplotlib.rcParams["text.parse_math"] = False
    import matplotlib.pyplot as plt
    return plt


def waveforms(res: Results, path, points=None):
    """P [mmHg] and Q [mL/s] over the last cycle at the given points (default: the
    probes, or every vessel's midpoint when there are none)."""
    plt = _plt()
    if points is None:
        points = [(v, s, n) for v, s, n in res.labels if n not in ("inlet", "mid", "outlet")]
        if not points:
            points = [(v, s, n) for v, s, n in res.labels if n == "mid"][:12]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for v, s, n in points:
        t, P = res.probe(v, "P", s)
        _, Q = res.probe(v, "Q", s)
        where = f"{v} at s = {s:g}"
        lab = where if n in ("inlet", "mid", "outlet") else f"{n}: {where}"
        ax[0].plot(t, P / MMHG, label=lab)
        ax[1].plot(t, Q * 1e6, label=lab)
    ax[0].set(xlabel="t in the last cycle [s]", ylabel="pressure P [mmHg]", title="pressure")
    ax[1].set(xlabel="t in the last cycle [s]", ylabel="flow rate Q [mL/s]", title="flow rate")
    ax[0].legend(fontsize=7, title="probe: vessel at s (0 inlet, 1 outlet)", title_fontsize=7)
    name = res.network.get("name", "") if isinstance(res.network, dict) else ""
    fig.suptitle(f"{name}: waveforms of the last cardiac cycle" if name else
                 "waveforms of the last cardiac cycle")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)


def spacetime(res: Results, vessel, path, quantity="P"):
    """x-t picture of one vessel over the last cycle (needs snapshots)."""
    if not res.snapshots or vessel not in res.snapshots:
        have = sorted(res.snapshots) if res.snapshots else []
        raise ValueError(f"no snapshots of vessel {vessel!r} in these results "
                         f"(run with --snapshots){'; have ' + ', '.join(have) if have else ''}")
    plt = _plt()
    sn = res.snapshots[vessel]
    key = {"P": "p", "Q": "q", "A": "A"}[quantity]
    scale, unit = {"P": (1 / MMHG, "mmHg"), "Q": (1e6, "mL/s"), "A": (1e6, "mm^2")}[quantity]
    fig, ax = plt.subplots(figsize=(6, 4))
    im = ax.pcolormesh(sn["x"] * 100, res.t, sn[key] * scale, shading="nearest")
    fig.colorbar(im, ax=ax, label=f"{quantity} [{unit}]")
    ax.set(xlabel="x [cm]", ylabel="t in last cycle [s]", title=vessel)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)


def heart(res: Results, path):
    """The heart of a run with a lumped part: the left (and right) ventricular pressure-volume
    loop, and the chamber and compartment pressures over the last beat [mmHg]; None when
    the run has no chamber."""
    names = res.lumped_names()
    chambers = [n[:-2] for n in names if n.endswith(":V") and n[:-2] in ("LV", "RV", "LA", "RA")]
    if not chambers:
        return None
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for ch in ("LV", "RV"):
        if ch in chambers:
            _, V = res.lumped(ch, "V")
            _, P = res.lumped(ch, "p")
            ax[0].plot(V * 1e6, P / MMHG, label=ch)
    ax[0].set(xlabel="volume V [mL]", ylabel="pressure p [mmHg]",
              title="ventricular pressure-volume loop")
    ax[0].legend(fontsize=8)
    for n in names:
        if n.endswith(":p"):
            t, P = res.lumped(n[:-2], "p")
            ax[1].plot(t, P / MMHG, label=n[:-2], lw=1.8 if n[:-2] in chambers else 1.0)
    root = [(v, s, nm) for v, s, nm in res.labels if nm == "inlet"][:1]
    for v, s, _ in root:
        t, P = res.probe(v, "P", s)
        ax[1].plot(t, P / MMHG, "k--", label=f"{v} inlet (1D)")
    ax[1].set(xlabel="t in the last beat [s]", ylabel="pressure p [mmHg]",
              title="heart and lumped pressures")
    ax[1].legend(fontsize=7, ncol=2)
    name = res.network.get("name", "") if isinstance(res.network, dict) else ""
    fig.suptitle(f"{name}: the heart over the last beat")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)
