"""The bundled closed-loop ADAN86 (networks/tools/make_adan86.py): its numbers against the
source's parameter file (read here by a separate, plain reading of it), its structure,
and the loop's conservation and physiology when run."""
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

import vesselnet as vn
from vesselnet.bundled import resolve_network
from vesselnet.units import MMHG

SOURCE = (Path(__file__).resolve().parents[2] / "shared" / "data_raw"
          / "filip-jezek_CellML2Modelica_ADAN86")
needs_source = pytest.mark.skipif(not SOURCE.is_dir(), reason="../shared (the source) absent")


@pytest.fixture(scope="module")
def net():
    return json.loads(resolve_network("adan86_closed_loop").read_text())


def _source_values(component):
    """{name: value} of one component of Parameters_cellml.txt, the last assignment of a
    name winning, lines commented out with // skipped."""
    text = (SOURCE / "Parameters_cellml.txt").read_text()
    body = text.split(f"def comp {component} as", 1)[1].split("enddef;", 1)[0]
    out = {}
    for line in body.splitlines():
        line = line.split("//", 1)[0]
        if "var " in line and "init:" in line:
            name = line.split("var ", 1)[1].split(":", 1)[0].strip()
            out[name] = float(line.split("init:", 1)[1].split(",", 1)[0].split("}", 1)[0])
    return out


@needs_source
def test_every_segment_and_bed_is_the_sources(net):
    """Each artery's radius, length and E, each vein's radius, length, thickness and
    compliance (E h = 2 pi r^3 l / C), each bed's R_T and C_T, the chambers, the valves and
    the pulmonary compartments equal the source's values; the arteries are exactly the
    source's modules, connected as its maps connect them."""
    S, Vn = _source_values("Parameters_Systemic"), _source_values("Parameters_Venous")
    H, Pu = _source_values("Parameters_Heart"), _source_values("Parameters_Pulmonary")
    main = (SOURCE / "main_ADAN_86_Heart_cellml.txt").read_text()
    modules = set(re.findall(r"comp (\w+)_module using comp \w+;", main))
    arteries = {v["id"]: v for v in net["vessels"] if v["kind"] == "artery"}
    veins = {v["id"]: v for v in net["vessels"] if v["kind"] == "vein"}
    assert set(arteries) == modules and len(modules) == 115
    for vid, v in arteries.items():
        assert v["radius"] == S[f"r_{vid}"] and v["length"] == S[f"l_{vid}"]
        assert v["wall"]["E"] == S[f"E_{vid}"]
    for a, b in re.findall(r"def map between (\w+)_module and (\w+)_module for", main):
        assert arteries[a]["to"] == arteries[b]["from"]
    assert len(veins) == 65
    for vid, v in veins.items():
        assert (v["radius"], v["length"], v["thickness"]) == (Vn[f"r_{vid}"], Vn[f"l_{vid}"],
                                                              Vn[f"h_{vid}"])
        C = 2 * math.pi * v["radius"] ** 3 * v["length"] / (v["wall"]["E"] * v["thickness"])
        assert C == pytest.approx(Vn[f"C_{vid}"], rel=1e-6)
    beds = {o["node"][:-2]: o for o in net["outlets"]}
    assert len(beds) == 43
    for art, o in beds.items():
        assert o["R1"] == pytest.approx(1.3 * S[f"R_T_{art}"], rel=1e-12)
        assert o["R2"] == pytest.approx(5.2 * S[f"R_T_{art}"], rel=1e-12)
        assert o["C"] == S[f"C_T_{art}"]
    comps = {c["id"]: c for c in net["lumped"]["compartments"]}
    for ch in ("LA", "LV", "RA", "RV"):
        k = ch.lower()
        assert (comps[ch]["EA"], comps[ch]["EB"], comps[ch]["V0"]) == (
            H[f"E_{k}_A"], H[f"E_{k}_B"], H[f"q_{k}_0"])
    assert comps["LV"]["TC"] == H["T_vc"] * H["T"] and comps["RA"]["tC"] == H["t_ac"] * H["T"]
    el = {e["id"]: e for e in net["lumped"]["elements"]}
    for vid, key in (("AV", "aov"), ("MV", "miv"), ("TV", "trv"), ("PV", "puv")):
        assert el[vid]["one_way"] and (el[vid]["R"], el[vid]["L"], el[vid]["B"]) == (
            H[f"R_{key}"], H[f"L_{key}"], H[f"B_{key}"])
    assert comps["PUL_VEINS"]["C"] == Pu["C_pvn"] and el["pul_pvn"]["R"] == Pu["R_pvn"]
    # the venules of each side together are the source's venules compartment
    ven = [c for c in comps.values() if c["id"].startswith("venules_")]
    assert sum(c["C"] for c in ven) == pytest.approx(S["C_svl"] + S["C_ivl"], rel=1e-12)


def test_the_veins_drain_every_bed_into_the_right_atrium(net):
    """Every bed drains into a venule compartment that feeds a vein, and every vein reaches
    the right atrium through the venae cavae (a tree of 65 veins, flow towards the heart)."""
    import networkx as nx
    veins = [v for v in net["vessels"] if v["kind"] == "vein"]
    G = nx.DiGraph([(v["from"], v["to"]) for v in veins])
    links = {e["from"]: e["to"] for e in net["lumped"]["elements"] if e["type"] == "link"}
    ends = {n for n, ra in links.items() if ra == "RA"}
    assert len(ends) == 2 and nx.is_forest(G.to_undirected())
    for v in veins:
        assert any(nx.has_path(G, v["to"], e) or v["to"] == e for e in ends), v["id"]
    feeds = {e["from"]: e["to"] for e in net["lumped"]["elements"]
             if e["id"].startswith("R_venules_")}
    starts = {v["from"] for v in veins}
    for o in net["outlets"]:
        assert o["to"] in feeds and feeds[o["to"]] in starts
    vn.Network.from_dict(net).validate()       # the closed-loop checks (every part has in- and outflow)


def test_a_short_run_conserves_blood_and_moves_it_round(net):
    """The first beat at dx = 4 cm: no failure, blood volume constant to round-off, the left
    ventricle ejects into the aorta and the right atrium receives venous blood."""
    res = vn.simulate(vn.Network.from_dict(net), cycles=1, dx=0.04)
    assert abs(res.summary["blood_volume_drift"]) < 1e-12
    _, Qav = res.lumped("AV", "Q")
    assert Qav.max() > 2e-4
    _, Qsvc = res.lumped("superior_vena_cava_C2_RA", "Q")
    assert Qsvc.mean() > 0.0


@pytest.mark.slow
def test_adan86_closed_loop_periodic_with_the_source_parameters(net):
    """Until periodic (0.5 mmHg) at dx = 1 cm with the source's parameters: within 20 beats,
    blood volume constant to 1e-9, the venae cavae and the right atrium between 0 and 15
    mmHg, every vein above 0 mmHg (none collapses), the aortic pressure pulsatile and the
    two ventricles' outputs equal."""
    res = vn.simulate(vn.Network.from_dict(net), cycles=20, until_periodic=True, tol_mmHg=0.5,
                      dx=0.01)
    s = res.summary
    assert s["periodic"] and abs(s["blood_volume_drift"]) < 1e-9
    lv, rv = s["heart"]["LV"], s["heart"]["RV"]
    assert abs(lv["SV_mL"] - rv["SV_mL"]) < 0.01 * lv["SV_mL"]
    veins = {v["id"] for v in net["vessels"] if v["kind"] == "vein"}
    for vid in veins:
        for x in (0.0, 0.5, 1.0):
            _, P = res.probe(vid, "P", x)
            assert P.min() > 0.0, (vid, x)
            if "vena_cava" in vid:
                assert P.max() < 15 * MMHG
    _, Pra = res.lumped("RA", "p")
    assert 0 < Pra.min() and Pra.max() < 15 * MMHG
    _, Pao = res.probe("ascending_aorta_A", "P", 0.0)
    assert np.ptp(Pao) > 15 * MMHG and Pao.min() > 30 * MMHG


def test_the_picture_draws_the_veins_as_their_own_trees(net):
    """The schematic layout (network.png, the page): the arteries from the aortic root,
    the 1D veins out of its reach as trees of their own to its right, each from its vena
    cava's end at the heart (height 0), the head's veins above and the legs' below, each
    vein as long in the picture as it is."""
    from vesselnet.network.geometry import layout
    pos = layout(net)
    arteries = [v for v in net["vessels"] if v["kind"] == "artery"]
    veins = [v for v in net["vessels"] if v["kind"] == "vein"]
    right_of_arteries = max(pos[n][0] for v in arteries for n in (v["from"], v["to"]))
    assert min(pos[n][0] for v in veins for n in (v["from"], v["to"])) > right_of_arteries
    for cava in ("superior_vena_cava_C2", "inferior_vena_cava_C8"):
        assert pos[f"{cava}_rh"][1] == 0.0
    ij = next(v for v in veins if v["id"] == "internal_jugular_vein_R122")
    ft = next(v for v in veins if v["id"] == "posterior_tibial_vein_T6_R54")
    assert pos[ij["from"]][1] > 0.0 > pos[ft["from"]][1]
    for v in veins:
        assert abs(pos[v["from"]][1] - pos[v["to"]][1]) == pytest.approx(v["length"])
