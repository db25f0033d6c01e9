"""Figures of a sweep folder (summary.csv of 'vesselnet sweep'): the spread of every summary
output per probe, and each output against each parameter that was varied."""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ..run.variants import SCALINGS

# summary columns "PROBE:OUTPUT" and how to show them
OUTPUTS = {"P_sys_mmHg": "systolic P [mmHg]", "P_dia_mmHg": "diastolic P [mmHg]",
           "P_mean_mmHg": "mean P [mmHg]", "PWV_m_s": "local PWV [m/s]",
           "PWV_ff_m_s": "foot-to-foot PWV [m/s]"}


def read_sweep(folder) -> dict:
    """{"rows": the members that ran (status ok), "params": the scalings that vary,
    "probes": [names], "outputs": [output keys present]} of a sweep folder."""
    path = Path(folder) / "summary.csv"
    if not path.exists():
        raise ValueError(f"{folder}: no summary.csv here (not a folder written by 'vesselnet sweep')")
    with open(path, newline="") as fh:
        rows = [r for r in csv.DictReader(fh) if r.get("status", "ok") == "ok"]
    if not rows:
        raise ValueError(f"{path}: no member ran successfully")
    cols = list(rows[0])
    params = [p for p in SCALINGS if p in cols and len({r[p] for r in rows}) > 1]
    probes = list(dict.fromkeys(c.split(":")[0] for c in cols if ":" in c))
    outputs = [o for o in OUTPUTS if any(c.endswith(":" + o) for c in cols)]
    return {"rows": rows, "params": params, "probes": probes, "outputs": outputs}


def _column(rows, key):
    return np.array([float(r[key]) if r.get(key, "") not in ("", "nan") else np.nan for r in rows])


def sweep_figures(folder) -> list:
    """Write FOLDER/sweep_outputs.png (box plots per probe and output) and, when parameters
    vary, FOLDER/sweep_scatter.png (outputs at the first probe against each parameter)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sw = read_sweep(folder)
    rows, probes, outputs, params = sw["rows"], sw["probes"], sw["outputs"], sw["params"]
    files = []
    fig, axes = plt.subplots(1, len(outputs), figsize=(3.2 * len(outputs), 4), squeeze=False)
    for ax, o in zip(axes[0], outputs):
        data = [_column(rows, f"{p}:{o}") for p in probes]
        data = [d[np.isfinite(d)] for d in data]
        ax.boxplot(data, showmeans=True)
        ax.set_xticks(range(1, len(probes) + 1), probes, rotation=45, ha="right", fontsize=7)
        ax.set_title(OUTPUTS[o], fontsize=9)
    fig.suptitle(f"{len(rows)} members: summary outputs per probe (box: quartiles, whiskers 1.5 IQR, "
                 f"triangle: mean)", fontsize=9)
    fig.tight_layout()
    files.append(Path(folder) / "sweep_outputs.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    if params:
        probe = probes[0]
        fig, axes = plt.subplots(len(outputs), len(params), figsize=(3 * len(params), 2.4 * len(outputs)),
                                 squeeze=False)
        for i, o in enumerate(outputs):
            y = _column(rows, f"{probe}:{o}")
            for j, p in enumerate(params):
                ax = axes[i][j]
                ax.scatter(_column(rows, p), y, s=8)
                if i == len(outputs) - 1:
                    ax.set_xlabel(f"{p} (scale factor)")
                if j == 0:
                    ax.set_ylabel(OUTPUTS[o], fontsize=8)
        fig.suptitle(f"outputs at {probe} against the varied parameters", fontsize=9)
        fig.tight_layout()
        files.append(Path(folder) / "sweep_scatter.png")
        fig.savefig(files[-1], dpi=110)
        plt.close(fig)
    return files


def sensitivity_figure(result: dict, folder) -> Path:
    """FOLDER/sensitivity.png: the indices of every output (bars per parameter)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out = Path(folder)
    keys = sorted({k for per in result.values() for v in per.values() for k in v})
    main = "ST" if "ST" in keys else "mu_star"
    first = "S1" if "S1" in keys else None
    cols = list(result)
    params = list(next(iter(result.values()))) if result else []
    fig, ax = plt.subplots(figsize=(max(6, 0.5 * len(cols) * len(params)), 4))
    width = 0.8 / max(len(params), 1)
    for j, p in enumerate(params):
        xs = np.arange(len(cols)) + j * width
        ax.bar(xs, [result[c][p][main] for c in cols], width, label=f"{p} ({main})", alpha=0.5)
        if first:
            ax.bar(xs, [result[c][p][first] for c in cols], width * 0.5, label=f"{p} ({first})")
    ax.set_xticks(np.arange(len(cols)) + 0.4 - width / 2, cols, rotation=60, ha="right", fontsize=7)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("sensitivity of the summary outputs to the varied parameters")
    fig.tight_layout()
    fig.savefig(out / "sensitivity.png", dpi=110)
    plt.close(fig)
    return out / "sensitivity.png"
