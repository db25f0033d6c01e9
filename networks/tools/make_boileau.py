"""Regenerate the Boileau et al. 2015 benchmark networks B1-B4 (developer tool).

Parameters are the published values of Boileau et al. 2015 (IJNMBE 31:e02732,
doi:10.1002/cnm.2732), tables of benchmarks 1-4, typed in here; the inflow waveforms are
read from ../shared/data_raw (openBF's copies of the benchmark inflows) and inlined.

Stiffness is kept exactly as published: p = p_d + beta (sqrt(A) - sqrt(A_d)),
beta = (4/3) sqrt(pi) E h / A_d, with A_d the area at the diastolic pressure p_d; in our
format that is area = A_d, p0 = p_d, stiffness.beta = beta.

    python networks/tools/make_boileau.py [--shared ../shared]
"""
import argparse
from pathlib import Path

import numpy as np

from common import ROOT, SLS_RATIO, SLS_TAU, read_network, write_network
DOI = "doi:10.1002/cnm.2732"
REF = "Boileau E, Nithiarasu P, Blanco PJ, et al. A benchmark study of numerical schemes for one-dimensional arterial blood flow modelling. IJNMBE 2015;31:e02732"


def beta(E, h, r_d):
    return 4.0 / 3.0 * np.sqrt(np.pi) * E * h / (np.pi * r_d ** 2)


def vessel(id, a, b, L, r_d, h, E, p_d, gamma, dx, comment):
    return {"id": id, "from": a, "to": b, "length": L, "radius": r_d, "p0": p_d,
            "stiffness": {"beta": float("%.10g" % beta(E, h, r_d))}, "gamma": gamma,
            "dx": dx, "comment": comment + f" (r_d = {r_d} m, h = {h} m, E = {E} Pa at p_d = {p_d} Pa)"}


def inflow(shared, case):
    d = np.loadtxt(shared / f"data_raw/INSIGNEO_openBF/models/boileau2015/{case}/{case}_inlet.dat")
    return [float("%.12g" % x) for x in d[:, 0]], [float("%.10g" % x) for x in d[:, 1]]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--shared", default=str(ROOT.parent / "shared"))
    shared = Path(ap.parse_args().shared)
    common = {"format": "vesselnet-network", "version": 1}

    # B1: pulse propagation in a single long vessel (inviscid), non-reflecting outlet
    t = np.linspace(0.0, 0.1, 201)
    q = 1e-6 * np.exp(-1e4 * (t - 0.05) ** 2)
    write_network({**common, "name": "boileau_b1_pulse",
          "source": {"reference": REF, "doi": DOI, "case": "Benchmark 1, pulse propagation in a single vessel",
                     "assumptions": "Inflow Q(t) = 1e-6 exp(-1e4 (t - 0.05)^2) m^3/s given as 201 samples over [0, 0.1] s; "
                                    "period 10 s so the pulse is not repeated within the 1.5 s run; mu = 0 (inviscid variant)"},
          "blood": {"rho": 1050.0, "mu": 0.0}, "initial": {"p": 0.0},
          "vessels": [vessel("vessel", "in", "out", 10.0, 0.01, 1.5e-3, 4.0e5, 0.0, 9.0, 2.5e-3,
                             "single vessel")],
          "inlets": [{"node": "in", "type": "flow", "period": 10.0,
                      "waveform": {"t": [float("%.12g" % x) for x in t] + [10.0],
                                   "q": [float("%.10g" % x) for x in q] + [0.0]}}],
          "outlets": [{"node": "out", "type": "reflection", "Rt": 0.0}],
          "probes": [{"name": "x=2.5m", "vessel": "vessel", "s": 0.25},
                     {"name": "x=5m", "vessel": "vessel", "s": 0.5},
                     {"name": "x=7.5m", "vessel": "vessel", "s": 0.75}],
          # an idealised 10 m tube, not a vessel of the body: no unit-slip warnings
          "simulation": {"cycles": 1, "sample_rate": 1000.0, "plausibility_warnings": False}},
         "boileau_b1_pulse")

    tc, qc = inflow(shared, "cca")
    write_network({**common, "name": "boileau_b2_carotid",
          "source": {"reference": REF, "doi": DOI, "case": "Benchmark 2, common carotid artery",
                     "inflow": "cca_inlet.dat of openBF (the benchmark inflow), t [s], Q [m^3/s], T = 1.1 s",
                     "assumptions": "initial state p = p_d, u = 0; Windkessel capacitor starts at p_d"},
          "blood": {"rho": 1060.0, "mu": 4.0e-3}, "initial": {"p": 10933.0},
          "vessels": [vessel("common_carotid", "in", "out", 0.126, 3.0e-3, 3.0e-4, 7.0e5, 10933.0, 2.0,
                             2e-3, "Boileau B2")],
          "inlets": [{"node": "in", "type": "flow", "period": 1.1, "waveform": {"t": tc, "q": qc}}],
          "outlets": [{"node": "out", "type": "rcr", "R1": 2.4875e8, "R2": 1.8697e9, "C": 1.7529e-10,
                       "p_out": 0.0}],
          "probes": [{"name": "midpoint", "vessel": "common_carotid", "s": 0.5}],
          "simulation": {"cycles": 12, "sample_rate": 1000.0, "periodic_tol_mmHg": 0.01}},
         "boileau_b2_carotid")

    tu, qu = inflow(shared, "uta")
    write_network({**common, "name": "boileau_b3_thoracic_aorta",
          "source": {"reference": REF, "doi": DOI, "case": "Benchmark 3, upper thoracic aorta",
                     "inflow": "uta_inlet.dat of openBF (the benchmark inflow, Xiao et al. 2014), T = 0.955 s",
                     "assumptions": "initial state p = p_d, u = 0"},
          "blood": {"rho": 1060.0, "mu": 4.0e-3}, "initial": {"p": 9460.0},
          "vessels": [vessel("thoracic_aorta", "in", "out", 0.24137, 1.2e-2, 1.2e-3, 4.0e5, 9460.0, 9.0,
                             4e-3, "Boileau B3")],
          "inlets": [{"node": "in", "type": "flow", "period": 0.955, "waveform": {"t": tu, "q": qu}}],
          "outlets": [{"node": "out", "type": "rcr", "R1": 1.1752e7, "R2": 1.1167e8, "C": 1.0163e-8,
                       "p_out": 0.0}],
          "probes": [{"name": "midpoint", "vessel": "thoracic_aorta", "s": 0.5}],
          "simulation": {"cycles": 15, "sample_rate": 1000.0, "periodic_tol_mmHg": 0.01}},
         "boileau_b3_thoracic_aorta")

    ti_, qi = inflow(shared, "ibif")
    rcr = {"type": "rcr", "R1": 6.8123e7, "R2": 3.1013e9, "C": 3.6664e-10, "p_out": 0.0}
    write_network({**common, "name": "boileau_b4_aortic_bifurcation",
          "source": {"reference": REF, "doi": DOI, "case": "Benchmark 4, aortic bifurcation",
                     "inflow": "ibif_inlet.dat of openBF (the benchmark inflow), T = 1.1 s",
                     "assumptions": "initial state p = p_d, u = 0; symmetric daughters"},
          "blood": {"rho": 1060.0, "mu": 4.0e-3}, "initial": {"p": 9460.0},
          "vessels": [vessel("aorta", "in", "bif", 0.086, 8.6e-3, 1.032e-3, 5.0e5, 9460.0, 9.0, 2e-3, "parent"),
                      vessel("iliac_1", "bif", "out1", 0.085, 6.0e-3, 0.72e-3, 7.0e5, 9460.0, 9.0, 2e-3, "daughter"),
                      vessel("iliac_2", "bif", "out2", 0.085, 6.0e-3, 0.72e-3, 7.0e5, 9460.0, 9.0, 2e-3, "daughter")],
          "inlets": [{"node": "in", "type": "flow", "period": 1.1, "waveform": {"t": ti_, "q": qi}}],
          "outlets": [{"node": "out1", **rcr}, {"node": "out2", **rcr}],
          "probes": [{"name": "aorta_mid", "vessel": "aorta", "s": 0.5},
                     {"name": "junction", "vessel": "aorta", "s": 1.0},
                     {"name": "iliac_mid", "vessel": "iliac_1", "s": 0.5}],
          "simulation": {"cycles": 15, "sample_rate": 1000.0, "periodic_tol_mmHg": 0.01}},
         "boileau_b4_aortic_bifurcation")
    for name in ("boileau_b2_carotid", "boileau_b4_aortic_bifurcation"):
        sls_variant(name)


SLS_WALL = {"law": "sls", "E0": SLS_RATIO, "Einf": 1.0, "tau_r": SLS_TAU}
SLS_NOTE = ("Viscoelastic variant: Standard Linear Solid wall with E0/Einf = 0.7619/0.5333 = 1.4286 and "
            "tau_r = 0.02 s, the thoracic-aorta values of Bertaglia & Pareschi (Table 4), from Bertaglia et al. 2020 "
            "and Xiao et al. 2014; the published beta is kept as the asymptotic (elastic-equilibrium) stiffness.")


def sls_variant(name):
    net = read_network(name)
    net["name"] = name + "_sls"
    net["source"]["viscoelastic"] = SLS_NOTE
    for v in net["vessels"]:
        v["wall"] = dict(SLS_WALL)
    write_network(net, name + "_sls")


if __name__ == "__main__":
    main()
