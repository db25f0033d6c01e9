"""The haemodynamics of a run beside an adult's normal ranges (`vesselnet report`).

Every figure is computed from the last cycle of a Results (the recorded points of the 1D
vessels and the lumped series) and given as {"value", "unit", "normal": [lo, hi],
"source", "flag"}: flag is "low", "high" or "ok" against the normal range, and None
where the figure has no range or no value (value None: the run has nothing to compute it
from, e.g. an ejection fraction without a heart; "note" says why).

Where the figures come from:
* heart (a closed loop with chambers LV, RV, LA, RA): stroke volume, EDV, ESV, EF and
  output of the left ventricle from its volume; ejection time: the time the aortic valve
  (the element from LV) carries forward flow above 1% of its peak.  Without a heart, the
  prescribed inflow gives the output (its mean), the stroke volume (output / heart rate)
  and the ejection time (inflow above 1% of its peak).
* pressure sites: the aorta is the root vessel's inlet (the vessel at the first inlet, or
  where the aortic valve enters); brachial, radial, femoral and common carotid are the
  first artery whose id holds that word (case-insensitive, spaces and hyphens as
  underscores; veins such as femoral_vein_R42 are skipped), the right side first (an id with _R, R_, or right), at its midpoint.
* mean right-atrial and left-atrial pressure: chambers RA and LA; pulmonary arterial
  pressure: the compartment the valve from RV fills.
* SVR = (MAP_aorta - mean RA) / CO and PVR = (mean PA - mean LA) / CO [mmHg s/mL]
  (without a heart, SVR = MAP_aorta / CO).
* carotid-femoral PWV: path length from the aortic root to the femoral site minus that
  to the carotid site (along the vessels), over the difference of the feet of their
  pressure waves (the steepest rise, run/stats.foot_time).
* blood volume: each 1D vessel's volume by Simpson's rule over its inlet, midpoint and
  outlet areas, averaged over the cycle (arteries and veins apart), the chambers and the
  other compartments (cycle means).

The normal ranges and their sources are in NORMAL and in docs/haemodynamics.md.
"""
from __future__ import annotations

import re

import numpy as np

from ..units import MMHG
from .stats import foot_time

# key: (unit, lo, hi, source)
LANG2015 = ("Lang et al. 2015, ASE/EACVI chamber quantification, J Am Soc Echocardiogr 28:1-39 "
            "(2D echocardiography, men)")
CLINICAL = ("normal resting haemodynamics of clinical monitoring (right-heart catheter "
            "reference tables, e.g. rnceus.com/hemo/term.htm)")
ACC_AHA = ("Whelton et al. 2017 ACC/AHA guideline (normal < 120/80 mmHg); 90/60 mmHg the usual "
           "lower limit")
CENTRAL = (ACC_AHA + "; central systolic pressure runs up to 10-15 mmHg below brachial in "
           "young adults (McEniery et al. 2005, J Am Coll Cardiol 46:1753)")
PWV_SRC = ("Reference Values for Arterial Stiffness' Collaboration 2010, Eur Heart J 31:2338 "
           "(normal values about 6 to 11 m/s from under 30 to over 70 years); 10 m/s the "
           "2018 ESC/ESH threshold of aortic stiffening")
NORMAL = {
    "HR_bpm": ("1/min", 60.0, 100.0, "normal resting adult heart rate (American Heart Association)"),
    "CO_L_min": ("L/min", 4.0, 8.0, CLINICAL),
    "SV_mL": ("mL", 50.0, 100.0, CLINICAL),
    "EF": ("", 0.52, 0.72, LANG2015),
    "LV_EDV_mL": ("mL", 62.0, 150.0, LANG2015),
    "LV_ESV_mL": ("mL", 21.0, 61.0, LANG2015),
    "ejection_s": ("s", None, None, "Weissler et al. 1968, Circulation 37:149: LVET = 0.413 - "
                   "0.0017 HR s (men), +- 2 SD of 0.010 s"),
    "P_aorta_sys_mmHg": ("mmHg", 90.0, 120.0, CENTRAL),
    "P_aorta_dia_mmHg": ("mmHg", 60.0, 80.0, CENTRAL),
    "P_brachial_sys_mmHg": ("mmHg", 90.0, 120.0, ACC_AHA),
    "P_brachial_dia_mmHg": ("mmHg", 60.0, 80.0, ACC_AHA),
    "MAP_brachial_mmHg": ("mmHg", 70.0, 100.0, CLINICAL),
    "P_RA_mean_mmHg": ("mmHg", 2.0, 6.0, CLINICAL),
    "P_PA_sys_mmHg": ("mmHg", 20.0, 30.0, CLINICAL),
    "P_PA_dia_mmHg": ("mmHg", 8.0, 12.0, CLINICAL),
    "P_LA_mean_mmHg": ("mmHg", 4.0, 12.0, CLINICAL + " (wedge pressure)"),
    "SVR_mmHg_s_mL": ("mmHg s/mL", 800 / 1333.22, 1200 / 1333.22,
                      CLINICAL + ": 800-1200 dyn s cm^-5"),
    "PVR_mmHg_s_mL": ("mmHg s/mL", 37 / 1333.22, 250 / 1333.22, CLINICAL + ": 37-250 dyn s cm^-5"),
    "PWV_cf_m_s": ("m/s", 4.0, 10.0, PWV_SRC),
}
for _site in ("aorta", "brachial", "radial", "femoral"):        # reported without a range
    NORMAL.setdefault(f"MAP_{_site}_mmHg", ("mmHg", None, None, None))
    NORMAL.setdefault(f"PP_{_site}_mmHg", ("mmHg", None, None, None))
SITES = ("brachial", "radial", "femoral", "common_carotid")
RIGHT = re.compile(r"(_r($|_)|^r_|right)", re.IGNORECASE)
EJECTING = 0.01          # a valve or inflow carries forward flow above this fraction of its peak


def _entry(key, value, note=None, normal=None):
    unit, lo, hi, src = NORMAL.get(key, ("", None, None, None))
    if normal is not None:
        lo, hi = normal
    out = {"value": None if value is None else float(value), "unit": unit,
           "normal": None if lo is None else [float(lo), float(hi)], "source": src, "flag": None}
    if value is not None and lo is not None and np.isfinite(value):
        out["flag"] = "low" if value < lo else "high" if value > hi else "ok"
    if note:
        out["note"] = note
    return out


def _site_vessel(ids, word):
    """The first vessel whose id holds `word` (spaces and hyphens read as underscores:
    "Right Common Carotid" holds common_carotid), the right side first."""
    hits = [v for v in ids if word in re.sub(r"[\s\-]+", "_", v.lower())]
    right = [v for v in hits if RIGHT.search(v)]
    return (right or hits or [None])[0]


def _path_lengths(network: dict, root: str) -> dict:
    """{vessel id: distance [m] from the root vessel's inlet to the vessel's midpoint}
    along the vessels (breadth-first over the tree from the root's inlet node)."""
    import networkx as nx
    G = nx.Graph()
    for v in network["vessels"]:
        G.add_edge(v["from"], v["to"], key=v["id"], length=float(v["length"]))
    start = next(v["from"] for v in network["vessels"] if v["id"] == root)
    dist = nx.single_source_dijkstra_path_length(G, start, weight="length")
    out = {}
    for v in network["vessels"]:
        a, b = dist.get(v["from"], np.inf), dist.get(v["to"], np.inf)
        out[v["id"]] = min(a, b) + 0.5 * float(v["length"])
    return out


def haemodynamics(res) -> dict:
    """The report of the module docstring for a Results."""
    net = res.network or {}
    vessels = net.get("vessels", [])
    ids = [v["id"] for v in vessels]
    T = float(res.summary.get("period_s") or (res.t[-1] - res.t[0]) * len(res.t) / max(len(res.t) - 1, 1))
    hr = 60.0 / T
    rep = {"HR_bpm": _entry("HR_bpm", hr)}
    lumped = set(res.lumped_names()) if hasattr(res, "lumped_names") else set()
    elements = {e["id"]: e for e in net.get("lumped", {}).get("elements", [])} if net.get("lumped") else {}

    def lump(name, q):
        return res.lumped(name, q)[1] if f"{name}:{q}" in lumped else None

    def mmhg(name):
        p = lump(name, "p")
        return None if p is None else p / MMHG

    # the heart, or the prescribed inflow
    lv = (res.summary.get("heart") or {}).get("LV")
    av = next((e for e in elements.values() if e.get("from") == "LV"), None)
    root = None
    if av is not None and av.get("to") is not None:
        root = next((v["id"] for v in vessels if v["from"] == av["to"]), None)
    if root is None and net.get("inlets"):
        node = net["inlets"][0]["node"]
        root = next((v["id"] for v in vessels if v["from"] == node), None)
    if lv:
        co = lv["CO_L_min"]
        rep.update(CO_L_min=_entry("CO_L_min", co), SV_mL=_entry("SV_mL", lv["SV_mL"]),
                   EF=_entry("EF", lv["EF"]), LV_EDV_mL=_entry("LV_EDV_mL", lv["EDV_mL"]),
                   LV_ESV_mL=_entry("LV_ESV_mL", lv["ESV_mL"]))
        flow = lump(av["id"], "Q") if av is not None else None
    else:
        flow = res.probe(root, "Q", 0.0)[1] if root is not None else None
        co = float(np.mean(flow)) * 60e3 if flow is not None else None
        rep.update(CO_L_min=_entry("CO_L_min", co, "mean of the prescribed inflow"),
                   SV_mL=_entry("SV_mL", None if co is None else co / hr * 1e3,
                                "prescribed inflow: output / heart rate"))
        for k in ("EF", "LV_EDV_mL", "LV_ESV_mL"):
            rep[k] = _entry(k, None, "no heart in this network (a prescribed inflow)")
    lo_hi = (0.413 - 0.0017 * hr - 0.02, 0.413 - 0.0017 * hr + 0.02)
    ej = None
    if flow is not None and np.max(flow) > 0:
        ej = float(np.count_nonzero(flow > EJECTING * np.max(flow))) * T / len(flow)
    rep["ejection_s"] = _entry("ejection_s", ej, None if ej is not None else "no inflow recorded",
                               normal=lo_hi)
    co_mls = None if co is None else co * 1e3 / 60.0
    # pressures at the sites
    P = {}
    if root is not None:
        P["aorta"] = res.probe(root, "P", 0.0)[1] / MMHG
    sites = {"aorta": root}
    arteries = [v["id"] for v in vessels if v.get("kind", "artery") != "vein"]
    for word in SITES:
        vid = _site_vessel(arteries, word)
        sites[word] = vid
        if vid is not None:
            P[word] = res.probe(vid, "P", 0.5)[1] / MMHG
    for name, key in (("aorta", "aorta"), ("brachial", "brachial")):
        p = P.get(name)
        for part, f in (("sys", np.max), ("dia", np.min)):
            k = f"P_{key}_{part}_mmHg"
            rep[k] = _entry(k, None if p is None else f(p), None if p is not None else
                            f"no vessel id holds {name!r}")
    for name in ("aorta", "brachial", "radial", "femoral"):
        p = P.get(name)
        key = f"MAP_{name}_mmHg"
        rep[key] = _entry(key, None if p is None else np.mean(p))
        rep[f"PP_{name}_mmHg"] = _entry(f"PP_{name}_mmHg", None if p is None else np.ptp(p))
    # the heart's other side
    ra, la = mmhg("RA"), mmhg("LA")
    pv = next((e for e in elements.values() if e.get("from") == "RV"), None)
    pa = mmhg(pv["to"]) if pv is not None else None
    no_heart = "no such chamber or compartment in this network"
    rep["P_RA_mean_mmHg"] = _entry("P_RA_mean_mmHg", None if ra is None else np.mean(ra),
                                   None if ra is not None else no_heart)
    rep["P_PA_sys_mmHg"] = _entry("P_PA_sys_mmHg", None if pa is None else np.max(pa),
                                  None if pa is not None else no_heart)
    rep["P_PA_dia_mmHg"] = _entry("P_PA_dia_mmHg", None if pa is None else np.min(pa),
                                  None if pa is not None else no_heart)
    rep["P_LA_mean_mmHg"] = _entry("P_LA_mean_mmHg", None if la is None else np.mean(la),
                                   None if la is not None else no_heart)
    # resistances
    svr = None
    if co_mls and "aorta" in P:
        svr = (np.mean(P["aorta"]) - (np.mean(ra) if ra is not None else 0.0)) / co_mls
    rep["SVR_mmHg_s_mL"] = _entry("SVR_mmHg_s_mL", svr, None if ra is not None else
                                  "no right atrium: MAP / CO")
    pvr = None
    if co_mls and pa is not None and la is not None:
        pvr = (np.mean(pa) - np.mean(la)) / co_mls
    rep["PVR_mmHg_s_mL"] = _entry("PVR_mmHg_s_mL", pvr, None if pvr is not None else no_heart)
    # carotid-femoral pulse wave velocity
    pwv, note = None, None
    car, fem = sites.get("common_carotid"), sites.get("femoral")
    if root is None or car is None or fem is None:
        note = "needs an aortic root, a common carotid and a femoral vessel"
    else:
        L = _path_lengths(net, root)
        dt = foot_time(res.t, P["femoral"]) - foot_time(res.t, P["common_carotid"])
        dist = L[fem] - L[car]
        if dt > 0 and dist > 0:
            pwv = dist / dt
        else:
            note = f"the femoral foot is not after the carotid one (dt = {dt:.3g} s)"
    rep["PWV_cf_m_s"] = _entry("PWV_cf_m_s", pwv, note)
    if pwv is not None:
        rep["PWV_cf_m_s"]["sites"] = [car, fem]
    rep["sites"] = sites
    rep["blood_volume_mL"] = _volumes(res, vessels, net, lump)
    return rep


def _volumes(res, vessels, net, lump) -> dict:
    """Where the blood sits [mL], cycle means: 1D arteries, 1D veins, chambers, compartments."""
    art = ven = 0.0
    for v in vessels:
        try:
            A = [res.probe(v["id"], "A", s)[1].mean() for s in (0.0, 0.5, 1.0)]
        except ValueError:
            continue
        vol = float(v["length"]) * (A[0] + 4 * A[1] + A[2]) / 6 * 1e6
        if v.get("kind", "artery") == "vein":
            ven += vol
        else:
            art += vol
    out = {"arteries_1D": art, "veins_1D": ven}
    comps = net.get("lumped", {}).get("compartments", []) if net.get("lumped") else []
    heart = {c["id"]: float(np.mean(lump(c["id"], "V"))) * 1e6 for c in comps
             if c.get("type") == "chamber" and lump(c["id"], "V") is not None}
    other = {c["id"]: float(np.mean(lump(c["id"], "V"))) * 1e6 for c in comps
             if c.get("type") != "chamber" and lump(c["id"], "V") is not None}
    if heart:
        out["heart"] = sum(heart.values())
        out["chambers"] = heart
    if other:
        out["compartments_total"] = sum(other.values())
        out["compartments"] = other
    out["note"] = ("1D vessels by Simpson's rule over inlet, midpoint and outlet; the "
                   "Windkessels' capacitors are not counted")
    return out


def report_lines(rep: dict) -> list:
    """The report as lines for people: value, unit, normal range, flag."""
    lines = []
    for key, e in rep.items():
        if not isinstance(e, dict) or "value" not in e:
            continue
        v = e["value"]
        val = "-" if v is None else f"{v:.4g}"
        rng = "" if e["normal"] is None else f"normal {e['normal'][0]:.3g}-{e['normal'][1]:.3g}"
        flag = {"low": "  LOW", "high": "  HIGH", "ok": "", None: ""}[e["flag"]]
        lines.append(f"  {key:<22} {val:>9} {e['unit']:<10} {rng}{flag}"
                     + (f"  ({e['note']})" if e.get("note") and v is None else ""))
    bv = rep.get("blood_volume_mL", {})
    parts = [f"{k} {v:.0f}" for k, v in bv.items() if isinstance(v, float)]
    if parts:
        lines.append("  blood volume [mL]: " + ", ".join(parts))
    return lines
