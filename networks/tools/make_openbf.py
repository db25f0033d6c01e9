"""Convert openBF network files (YAML) into vesselnet networks (developer tool).

Reads ../shared/data_raw/INSIGNEO_openBF/models/... and writes networks/*.json:
ADAN56 (Boileau B6), circle of Willis (Alastruey 2007), the 37-artery in-vitro network
(Matthys 2007, Boileau B5) and the 116-artery Pulse Wave Database baseline subject
(Charlton 2019).  Conventions converted (openBF src/vessel.jl):

* openBF: P = Pext + beta (sqrt(A/A0) - 1), beta = sqrt(pi/A0) h0 E / (1 - nu^2), nu = 1/2:
  our radius = R0 (Rp, Rd taper), p0 = Pext, wall elastic E, poisson 0.5, thickness h0.
* h0 absent: openBF's empirical law h0 = R0 (a e^{b R0} + c e^{d R0}), a = 0.2802,
  b = -505.3 1/m, c = 0.1324, d = -11.14 1/m, evaluated at the proximal and distal radii.
* M (cells) -> ncells (openBF's mesh); gamma_profile -> gamma; outlet wk3 (R1, R2, Cc,
  Pout) -> rcr.  A wk3 with R1 and Cc but no R2 (Alastruey's two-element RC terminals) ->
  rcr with R1 = characteristic impedance rho c / A of the terminal vessel's distal end and
  R2 = R1_given - R1 (same total resistance); Cc = 1e-13 (Matthys' purely resistive
  terminals) -> resistance R1.
* inflow file: one period, t [s] and Q [m^3/s]; the period is its last time.

    python networks/tools/make_openbf.py [--shared ../shared]
"""
import argparse
import re
from pathlib import Path

import numpy as np
import yaml

from common import ROOT, SLS_RATIO, SLS_TAU, read_network, write_network
MODELS = "data_raw/INSIGNEO_openBF/models"

CASES = {
    "adan56": dict(
        yaml="boileau2015/adan56/adan56.yaml", inlet="boileau2015/adan56/adan56_inlet.dat",
        name="adan56", source={
            "reference": "Boileau et al. 2015, IJNMBE 31:e02732 (Benchmark 6, ADAN56); Blanco et al. 2014/2015 (ADAN)",
            "doi": "doi:10.1002/cnm.2732",
            "transcription": "openBF models/boileau2015/adan56 (77 segments, 31 RCR outlets, E = 225 kPa, Pext = 10 kPa)",
            "decisions": "rho = 1060 kg/m^3 as in Boileau's common blood properties and openBF (the deal.II transcription uses Blanco's 1040); mu = 4 mPa s; gamma 2; h0 from openBF's empirical law (not given in the transcription)"},
        probes={"aortic_arch_I": "aortic arch I", "thoracic_aorta_III": "thoracic aorta III",
                "abdominal_aorta_V": "abdominal aorta V", "common_carotid_R": "R common carotid",
                "renal_R": "R renal", "common_iliac_R": "R common iliac",
                "internal_carotid_R": "R internal carotid", "radial_R": "R radial",
                "internal_iliac_R": "R internal iliac",
                "posterior_interosseous_R": "R posterior interosseous",
                "femoral_R_I": "R femoral I", "anterior_tibial_R": "R anterior tibial"}),
    "circle_of_willis": dict(
        yaml="alastruey2007/circle_of_willis.yaml", inlet="alastruey2007/circle_of_willis_inlet.dat",
        name="circle_of_willis", source={
            "reference": "Alastruey J, Parker KH, Peiro J, Byrd SM, Sherwin SJ. Modelling the circle of Willis to assess the effects of anatomical variations and occlusions on cerebral flows. J Biomech 2007;40:1794-1805",
            "doi": "doi:10.1016/j.jbiomech.2006.07.008",
            "transcription": "openBF models/alastruey2007 (33 vessels with the ACoA and PCoA anastomoses, 11 terminals)",
            "decisions": "terminals R (resistance) + C: rcr with R1 = characteristic impedance of the terminal vessel and R2 = R - R1; h0 from openBF's empirical law"},
        probes={"1-Ascendingaorta": "ascending aorta", "5-L-commoncarotid": "L common carotid",
                "22-Basilar": "basilar", "23-L-MCA": "L MCA", "24-R-MCA": "R MCA",
                "31-ACoA": "ACoA", "19-L-PCoA": "L PCoA", "29-L-ACA-A2": "L ACA A2",
                "32-L-PCA-P2": "L PCA P2"}),
    "matthys37": dict(
        yaml="matthys2007/invitro_model.yaml", inlet="matthys2007/invitro_model_inlet.dat",
        name="matthys37", source={
            "reference": "Matthys KS et al. Pulse wave propagation in a model human arterial network: assessment of 1-D numerical simulations against in vitro measurements. J Biomech 2007;40:3476-3486; Alastruey et al. 2011; Boileau et al. 2015 (Benchmark 5)",
            "doi": "doi:10.1016/j.jbiomech.2007.05.027",
            "transcription": "openBF models/matthys2007 (37 silicone tubes, 16 resistive terminals)",
            "decisions": "stiffness: openBF's per-vessel effective E with openBF's h0 law (fitted by openBF's authors to the measured wave speeds), not the deal.II transcription's uniform E = 1.2 MPa; period 0.821 s of the measured inflow file (the 0.827 s of a 20-harmonic Fourier fit is a fit artefact); p_out = 0 Pa; rho 1050, mu 2.5 mPa s"},
        probes={"v1": "v1 (ascending aorta)", "v3": "v3", "v18": "v18", "v7": "v7", "v30": "v30"}),
    "pwdb116": dict(
        yaml="Charlton2019/config.yml", inlet="Charlton2019/inlet.dat", name="pwdb116",
        source={
            "reference": "Charlton PH et al. Modeling arterial pulse waves in healthy aging: a database for in silico evaluation of hemodynamics and pulse wave indexes. Am J Physiol Heart Circ Physiol 2019;317:H1062-H1085",
            "doi": "doi:10.1152/ajpheart.00218.2019",
            "transcription": "openBF models/Charlton2019 (baseline subject, 116 segments, 46 RCR outlets, E, h0, R0, Pext, Pout per segment)",
            "decisions": "elastic walls (phi = 0 in the transcription); 1 mm cells; rho 1060, mu 2.5 mPa s"},
        probes=None),
}


def h0_law(R):
    return R * (0.2802 * np.exp(-505.3 * R) + 0.1324 * np.exp(-11.14 * R))


def g(v, *keys, default=None):
    for k in keys:
        if k in v:
            return v[k]
    return default


def convert(shared, key):
    c = CASES[key]
    d = yaml.safe_load(open(shared / MODELS / c["yaml"]))
    blood = d["blood"]
    rho = float(blood["rho"])
    wf = np.loadtxt(shared / MODELS / c["inlet"])
    period = float(wf[-1, 0])
    # digitised files can step back in time: keep the samples whose time increases
    keep = np.concatenate([[True], wf[1:, 0] > np.maximum.accumulate(wf[:-1, 0])])
    if not keep.all():
        c["source"]["inflow"] = f"{int((~keep).sum())} samples that went back in time dropped"
    wf = wf[keep]
    vessels, outlets, probes = [], [], []
    ids = set()
    for v in d["network"]:
        vid = str(v["label"]).strip()
        assert vid not in ids, vid
        ids.add(vid)
        Rp = float(g(v, "Rp", "R0"))
        Rd = float(g(v, "Rd", "R0", default=Rp))
        E = float(v["E"])
        out = {"id": vid, "from": f"n{v['sn']}", "to": f"n{v['tn']}", "length": float(v["L"]),
               "radius": Rp}
        if abs(Rd - Rp) > 1e-12:
            out["radius_distal"] = Rd
        if "h0" in v:
            out["thickness"] = float(v["h0"])
        else:
            out["thickness"] = float("%.8g" % h0_law(Rp))
            if "radius_distal" in out:
                out["thickness_distal"] = float("%.8g" % h0_law(Rd))
        out["wall"] = {"law": "elastic", "E": E}
        out["poisson"] = 0.5
        out["p0"] = float(g(v, "Pext", default=0.0))
        out["gamma"] = float(g(v, "gamma_profile", "gamma profile", default=9.0))
        if "M" in v:
            out["ncells"] = max(4, int(v["M"]))
        else:
            out["dx"] = 1e-3
        vessels.append(out)
        if v.get("outlet") == "wk3":
            R1 = float(v["R1"])
            Cc = float(v["Cc"])
            pout = float(g(v, "Pout", default=0.0))
            if Cc <= 1e-12 and "R2" not in v:
                outlets.append({"node": out["to"], "type": "resistance", "R": R1, "p_out": pout})
            elif "R2" not in v:
                A = np.pi * Rd ** 2
                K = E * out.get("thickness_distal", out["thickness"]) / Rd / (1 - 0.25)
                cw = np.sqrt(0.5 * K / rho)
                Z0 = rho * cw / A
                outlets.append({"node": out["to"], "type": "rcr", "R1": float("%.6g" % Z0),
                                "R2": float("%.6g" % (R1 - Z0)), "C": Cc, "p_out": pout,
                                "comment": f"RC terminal R = {R1:g}, C = {Cc:g}"})
            else:
                outlets.append({"node": out["to"], "type": "rcr", "R1": R1, "R2": float(v["R2"]),
                                "C": Cc, "p_out": pout})
    if c["probes"]:
        for vid, name in c["probes"].items():
            assert vid in ids, vid
            probes.append({"name": name, "vessel": vid, "s": 0.5})
    else:
        for v in vessels[:1] + [v for v in vessels if re.search(r"(Carotid|Radial|Femoral|Brachial|Abdominal Aorta|Thoracic Aorta)", v["id"])][:11]:
            probes.append({"name": v["id"], "vessel": v["id"], "s": 0.5})
    inlet_node = vessels[0]["from"]
    t = [float("%.12g" % x) for x in wf[:, 0]]
    q = [float("%.10g" % x) for x in wf[:, 1]]
    p_init = max(v["p0"] for v in vessels)
    net = {"format": "vesselnet-network", "version": 1, "name": c["name"], "source": c["source"],
           "blood": {"rho": rho, "mu": float(blood["mu"])}, "initial": {"p": p_init},
           "vessels": vessels,
           "inlets": [{"node": inlet_node, "type": "flow", "period": period,
                       "waveform": {"t": t, "q": q}}],
           "outlets": outlets, "probes": probes,
           "simulation": {"cycles": 15, "sample_rate": 1000.0, "periodic_tol_mmHg": 1.0}}
    write_network(net, c["name"])
    return net


def sls_variant(name):
    """ADAN56 with SLS walls: E0 = SLS_RATIO E, Einf = E, tau_r = SLS_TAU (see common.py)."""
    net = read_network(name)
    net["name"] = name + "_sls"
    net["source"]["viscoelastic"] = (f"Standard Linear Solid walls: Einf = E of the elastic model, E0/Einf = {SLS_RATIO}, "
                                     f"tau_r = {SLS_TAU} s (Bertaglia & Pareschi Table 4; Bertaglia et al. 2020; Xiao et al. 2014)")
    for v in net["vessels"]:
        E = v["wall"]["E"]
        v["wall"] = {"law": "sls", "E0": float("%.8g" % (SLS_RATIO * E)), "Einf": E, "tau_r": SLS_TAU}
    write_network(net, name + "_sls")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--shared", default=str(ROOT.parent / "shared"))
    shared = Path(ap.parse_args().shared)
    for key in CASES:
        net = convert(shared, key)
        print(key, len(net["vessels"]), "vessels", len(net["outlets"]), "outlets")
    sls_variant("adan56")


if __name__ == "__main__":
    main()
