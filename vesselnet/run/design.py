"""Designs of virtual cohorts and their sensitivity analysis, with SALib.

A parameters file names the scalings to vary (run/variants.SCALINGS) and their ranges:

    {"parameters": {"stiffness": [0.8, 1.2], "R": [0.8, 1.2], "C": [0.8, 1.2]}}

`design` writes the variants CSV that `vesselnet sweep` runs, and beside it NAME.design.json
(the kind, the SALib problem, the sample size and seed), which `analyze` reads back to turn
the sweep's summary.csv into sensitivity indices: first-order and total Sobol indices
(Saltelli's sampling, Jansen/Saltelli estimators of SALib) or Morris' mu* and sigma, for
every summary output (systolic, diastolic, mean pressure and PWV at every probe).
SALib is an optional extra: pip install "vesselnet[cohort]".
"""
from __future__ import annotations

import csv
import io
import itertools
import json
from pathlib import Path

import numpy as np

from ..files import write_atomic
from .variants import SCALINGS

KINDS = ("sobol", "morris", "lhs", "grid")
OUTPUTS = ("P_sys_mmHg", "P_dia_mmHg", "P_mean_mmHg", "PWV_m_s")


def _salib():
    try:
        import SALib  # noqa: F401  (only whether it is there)
    except ImportError:
        raise ValueError('designs and sensitivity analysis need SALib: pip install '
                         '"vesselnet[cohort]" (or pip install SALib)') from None


def read_parameters(path) -> dict:
    """The SALib problem {num_vars, names, bounds} of a parameters file; errors name the
    file and the parameter."""
    path = Path(path)
    try:
        spec = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: cannot read a parameters file ({exc})") from None
    params = spec.get("parameters") if isinstance(spec, dict) else None
    if not isinstance(params, dict) or not params:
        raise ValueError(f'{path}: needs "parameters": {{NAME: [low, high], ...}}')
    names, bounds = [], []
    for name, rng in params.items():
        if name not in SCALINGS:
            raise ValueError(f"{path}: parameter {name!r} is not a scaling; use {', '.join(SCALINGS)}")
        if not (isinstance(rng, list) and len(rng) == 2 and all(isinstance(x, (int, float)) for x in rng)
                and 0 < rng[0] < rng[1] and np.all(np.isfinite(rng))):
            raise ValueError(f"{path}: parameter {name!r}: range must be [low, high] with "
                             f"0 < low < high, got {rng!r}")
        names.append(name)
        bounds.append([float(rng[0]), float(rng[1])])
    return {"num_vars": len(names), "names": names, "bounds": bounds}


def design(kind: str, problem: dict, n: int, seed: int = 1) -> np.ndarray:
    """The sample matrix (members x parameters) of a design: Saltelli's for Sobol indices
    (n (D + 2) members, first-order and total indices), Morris trajectories (n (D + 1)), a Latin hypercube (n), or a
    full grid of n levels per parameter (n^D)."""
    if kind not in KINDS:
        raise ValueError(f"design kind must be one of {', '.join(KINDS)}, got {kind!r}")
    if not (isinstance(n, (int, np.integer)) and n >= 2):
        raise ValueError(f"n must be an integer >= 2, got {n!r}")
    if kind == "grid":
        axes = [np.linspace(lo, hi, n) for lo, hi in problem["bounds"]]
        return np.array(list(itertools.product(*axes)))
    _salib()
    if kind == "sobol":
        from SALib.sample import sobol
        return sobol.sample(problem, n, calc_second_order=False, seed=seed)
    if kind == "morris":
        from SALib.sample import morris
        return morris.sample(problem, n, num_levels=4, seed=seed)
    from SALib.sample import latin
    return latin.sample(problem, n, seed=seed)


def write_design(kind: str, params_path, n: int, out_csv, seed: int = 1) -> tuple:
    """Write the variants CSV and its .design.json; returns (csv path, members)."""
    problem = read_parameters(params_path)
    X = design(kind, problem, n, seed)
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["name", *problem["names"]])
    for k, row in enumerate(X):
        w.writerow([f"d{k}", *(f"{x:.12g}" for x in row)])
    out_csv = Path(out_csv)
    write_atomic(out_csv, buf.getvalue())
    write_atomic(design_path(out_csv), json.dumps({"kind": kind, "problem": problem, "n": int(n),
                                                   "seed": int(seed), "members": len(X)}, indent=1))
    return out_csv, len(X)


def design_path(variants_csv) -> Path:
    """NAME.design.json beside NAME.csv."""
    p = Path(variants_csv)
    return p.with_name(p.stem + ".design.json")


def analyze(sweep_dir, design_file) -> dict:
    """{output column: {parameter: {index: value}}} from a sweep of a design; Sobol: S1, ST
    (and their 95% confidence half-widths); Morris: mu_star, sigma."""
    _salib()
    d = json.loads(Path(design_file).read_text())
    problem, kind = d["problem"], d["kind"]
    if kind not in ("sobol", "morris"):
        raise ValueError(f"{design_file}: a {kind} design has no sensitivity indices (use sobol or morris)")
    path = Path(sweep_dir) / "summary.csv"
    if not path.exists():
        raise ValueError(f"{sweep_dir}: no summary.csv (run vesselnet sweep with the design first)")
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    rows.sort(key=lambda r: int(r["member"]))
    if len(rows) != d["members"]:
        raise ValueError(f"{path}: {len(rows)} rows for a design of {d['members']} members")
    failed = [r["name"] for r in rows if r.get("status") != "ok"]
    if failed:
        raise ValueError(f"{path}: members {', '.join(failed[:5])} failed; the indices need every member")
    X = np.array([[float(r[p]) for p in problem["names"]] for r in rows])
    cols = [c for c in rows[0] if ":" in c and c.split(":", 1)[1] in OUTPUTS]
    out = {}
    for c in cols:
        Y = np.array([float(r[c]) for r in rows])
        if not np.all(np.isfinite(Y)):
            continue
        if kind == "sobol":
            from SALib.analyze import sobol
            s = sobol.analyze(problem, Y, calc_second_order=False, seed=d["seed"])
            out[c] = {p: {"S1": float(s["S1"][i]), "ST": float(s["ST"][i]),
                          "S1_conf": float(s["S1_conf"][i]), "ST_conf": float(s["ST_conf"][i])}
                      for i, p in enumerate(problem["names"])}
        else:
            from SALib.analyze import morris
            s = morris.analyze(problem, X, Y, num_levels=4, seed=d["seed"])
            out[c] = {p: {"mu_star": float(s["mu_star"][i]), "sigma": float(s["sigma"][i])}
                      for i, p in enumerate(problem["names"])}
    return out


def write_analysis(result: dict, sweep_dir) -> Path:
    """sensitivity.csv: one row per output and parameter."""
    out = Path(sweep_dir)
    keys = sorted({k for per in result.values() for v in per.values() for k in v})
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["output", "parameter", *keys])
    for c, per in result.items():
        for p, v in per.items():
            w.writerow([c, p, *(f"{v[k]:.6g}" for k in keys)])
    write_atomic(out / "sensitivity.csv", buf.getvalue())
    return out / "sensitivity.csv"
