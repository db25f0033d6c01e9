"""Ensemble variants: scalings of a network's parameters, and their CSV file."""
from __future__ import annotations

import copy
import csv
from pathlib import Path

import numpy as np

from ..names import check_name
from ..network import Network

SCALINGS = ("stiffness", "radius", "length", "R", "C", "period", "stroke_volume", "tau_r",
            "contractility", "aortic_valve_R", "venous_C")
# scalings of a lumped part (a heart): the left ventricle's active elastance EA, the aortic
# valve's open resistance Rmin (a stenosis), the systemic venous compliance C (its initial
# pressure kept); "period" also scales the heart's beat and its chambers' timing
LUMPED_SCALINGS = {"contractility": ("compartments", "LV", "EA"),
                   "aortic_valve_R": ("elements", "AV", "Rmin"),
                   "venous_C": ("compartments", "VEN_SYS", "C")}


def scaled(network: Network, variant: dict) -> Network:
    """A copy of the network with the variant's scale factors applied (1 = unchanged)."""
    if "name" in variant:
        check_name(variant["name"], "variant name")
    bad = set(variant) - set(SCALINGS) - {"name"}
    if bad:
        raise ValueError(f"unknown variant field(s) {sorted(bad)}; use {', '.join(SCALINGS)}")
    f = {k: float(variant.get(k, 1.0)) for k in SCALINGS}
    for k, val in f.items():
        if not (np.isfinite(val) and val > 0):
            raise ValueError(f"variant {variant.get('name', '')!r}: {k} must be > 0, got {val!r}")
    d = copy.deepcopy(network.data)
    # the nominal network's pulse mesh stays: the members of a cohort share one mesh (SIMD
    # lanes pack only members of one mesh, and a stiffness or radius scaling would move
    # every member's cells with its wave speed); vessels meshed by a dx keep it
    val = network.validate()._validated
    nominal = {v["id"]: v["ncells"] for v in val["vessels"]}
    frozen = set(val["pulse_meshed"])
    for v in d["vessels"]:
        if v["id"] in frozen:
            v["ncells"] = nominal[v["id"]]
    for v in d["vessels"]:
        w = v.get("wall")
        if w:
            for key in ("E", "E0", "Einf"):
                if key in w:
                    w[key] *= f["stiffness"]
            if "tau_r" in w:
                w["tau_r"] *= f["tau_r"]
        st = v.get("stiffness")
        if st:
            key = next(iter(st))
            if key == "olufsen":               # K = 4/3 (k1 e^(k2 R0) + k3): scale k1, k3
                st[key] = {**st[key], "k1": st[key]["k1"] * f["stiffness"],
                           "k3": st[key]["k3"] * f["stiffness"]}
            else:
                st[key] *= np.sqrt(f["stiffness"]) if key == "c0" else f["stiffness"]
        for key in ("radius", "radius_distal"):
            if key in v:
                v[key] *= f["radius"]
        for key in ("area", "area_distal"):
            if key in v:
                v[key] *= f["radius"] ** 2
        v["length"] *= f["length"]
    for o in d["outlets"]:
        for key in ("R1", "R2", "R"):
            if key in o:
                o[key] *= f["R"]
        if "C" in o:
            o["C"] *= f["C"]
    for inl in d["inlets"]:
        inl["period"] *= f["period"]
        wf = inl.get("waveform", {})
        if "t" in wf:
            wf["t"] = [t * f["period"] for t in wf["t"]]
        if "file" in wf or "fourier" in wf:
            wf["scale"] = wf.get("scale", 1.0) * f["stroke_volume"] / f["period"]
            if "file" in wf and f["period"] != 1.0:
                raise ValueError("period scaling of a waveform file is not supported; inline the samples")
        elif "q" in wf:
            # same stroke volume spread over a longer period: flow / period factor
            wf["q"] = [q * f["stroke_volume"] / f["period"] for q in wf["q"]]
    lp = d.get("lumped")
    for key, (section, item, field) in LUMPED_SCALINGS.items():
        if f[key] == 1.0:
            continue
        hit = [x for x in (lp or {}).get(section, []) if x["id"] == item]
        if not hit:
            raise ValueError(f"variant {variant.get('name', '')!r}: {key} scales {item}.{field} "
                             f"of a lumped part, which network {network.name!r} does not have")
        hit[0][field] *= f[key]
    if lp is not None and f["period"] != 1.0:
        lp["period"] = lp.get("period", 1.0) * f["period"]
        for c in lp["compartments"]:
            for key in ("tC", "TC", "TR"):
                if key in c:
                    c[key] *= f["period"]
    net = network.derived(d)
    return net


def read_variants(path) -> list:
    """Variants from a CSV file: a header of scalings (and optionally 'name'), one row per
    member.  Errors name the file, the row and the column."""
    path = Path(path)
    if not path.exists():
        raise ValueError(f"{path}: no such file")
    rows = []
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        if not reader.fieldnames:
            raise ValueError(f"{path}: empty file (need a header of {', '.join(SCALINGS)})")
        bad = [c for c in reader.fieldnames if c not in SCALINGS and c != "name"]
        if bad:
            raise ValueError(f"{path}: unknown column(s) {bad}; use {', '.join(SCALINGS)} and name")
        for i, r in enumerate(reader, 2):
            v = {}
            for key, val in r.items():
                if key == "name":
                    check_name(val, f"{path}: line {i}, column name")
                    v["name"] = val
                    continue
                try:
                    v[key] = float(val)
                except (TypeError, ValueError):
                    raise ValueError(f"{path}: line {i}, column {key}: not a number: {val!r}") from None
                if not v[key] > 0:
                    raise ValueError(f"{path}: line {i}, column {key}: must be > 0, got {val}")
            rows.append(v)
    if not rows:
        raise ValueError(f"{path}: no variants")
    return rows
