"""Write networks/adan56_closed_loop.json from two bundled networks: the ADAN56 arterial
tree (adan56.json) and Regazzoni et al.'s closed loop (regazzoni2020.json).

The left ventricle ejects through the aortic valve (a diode at the vessel end: Regazzoni's
Rmin, Rmax) into the aortic root of ADAN56, whose prescribed inflow is dropped; each of
ADAN56's 31 terminal Windkessels keeps its published R1, C, R2 and drains into the systemic
venous compartment VEN_SYS instead of a fixed 0 Pa; Regazzoni's systemic arterial
compartment and its R-L outflow (AR_SYS) are replaced by the tree.  The heart (four
chambers, four valves), the pulmonary circulation and the venous return (VEN_SYS -> RA)
keep Regazzoni's published parameters and initial state, with one change that keeps
Regazzoni's total blood volume (1617.9 mL): the tree starts at rest at its reference
pressure (10 kPa) holding more blood than the AR_SYS compartment it replaces, and that
difference is taken from the initial volume of VEN_SYS.  Run from the repository root:

    python networks/tools/make_closed_loop.py

It also writes networks/adan56_closed_loop_veins.json: the same loop with the venous
return VEN_SYS -> RA carried by two 1D veins in parallel, the superior and inferior venae
cavae (VENAE below), with the paper's venous tube law (m = 10, n = -3/2, K = E h0^3 /
(12 R0^3)); Regazzoni's R_VEN_SYS stays as a resistor in front of each (2 R_VEN_SYS each,
R_VEN_SYS together) and each vena cava opens into RA by a link.
"""
import json
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]


MMHG = 133.322387415
# (id, length [m], radius [m] at the reference pressure): anatomical sizes, SVC about 7 cm
# long and 15-20 mm across; IVC from L5 to its entry into the right atrium about 22 cm,
# about 20 mm across (CT: 16 x 26 mm, Cureus 14:e31845, 2022, doi:10.7759/cureus.31845)
VENAE = (("superior_vena_cava", 0.07, 0.0085), ("inferior_vena_cava", 0.22, 0.0100))
# the wall of the paper's generic vein (Riemann problem RP5, table of the Riemann problems):
# E = 0.4 MPa and h0 / R0 = 0.3 mm / 3 mm = 0.1 (so K = E (h0/R0)^3 / 12 = 33 Pa, c0 = 0.6
# m/s); reference pressure p0 = 5 mmHg, a central venous pressure, at which the lumen has
# the anatomical radius above
VEIN_WALL = {"law": "elastic", "E": 0.4e6}
VEIN_H_OVER_R = 0.1
VEIN_P0 = 5.0 * MMHG


def _blood_beyond_ar_sys(vessels, outlets, p_rest, ar) -> float:
    """mL that the vessels at rest (and the capacitors at p_rest) hold beyond AR_SYS."""
    import vesselnet as vn
    probe = {"vessels": vessels, "inlets": [{"node": vessels[0]["from"], "period": 1.0,
                                             "waveform": {"t": [0, 1], "q": [0, 0]}}],
             "outlets": outlets, "initial": {"p": p_rest},
             "simulation": {"plausibility_warnings": False}}
    solver = vn.Network.from_dict(probe).build_solver(mode="serial")
    return ((solver.volume() + sum(o.get("C", 0.0) for o in outlets) * p_rest) * 1e6
            - ar["C"] * ar["p"])


def closed_loop_veins() -> dict:
    net = closed_loop()
    lumped = net["lumped"]
    ven = next(e for e in lumped["elements"] if e["id"] == "VEN_SYS")
    lumped["elements"].remove(ven)
    veins = []
    for vid, length, radius in VENAE:
        a, b = f"{vid}_in", f"{vid}_out"
        veins.append({"id": vid, "from": a, "to": b, "length": length, "radius": radius,
                      "thickness": VEIN_H_OVER_R * radius, "wall": VEIN_WALL, "kind": "vein", "p0": VEIN_P0,
                      "p_init": VEIN_P0, "dx": 0.01})
        lumped["elements"].append({"id": f"R_{vid}", "type": "resistor", "from": "VEN_SYS",
                                   "to": a, "R": 2 * ven["R"],
                                   "comment": "Regazzoni's R_VEN_SYS, shared by the two venae"})
        lumped["elements"].append({"id": f"{vid}_RA", "type": "link", "from": b, "to": "RA"})
    # the veins' blood at rest also comes out of VEN_SYS's initial volume
    vc = next(c for c in lumped["compartments"] if c["id"] == "VEN_SYS")
    import vesselnet as vn
    vol = 0.0
    for v in veins:
        one = {"vessels": [v], "inlets": [{"node": v["from"], "period": 1.0,
                                           "waveform": {"t": [0, 1], "q": [0, 0]}}],
               "outlets": [{"node": v["to"], "type": "reflection", "Rt": 1.0}],
               "simulation": {"plausibility_warnings": False}}
        vol += vn.Network.from_dict(one).build_solver(mode="serial").volume() * 1e6
    vc["p"] = round((vc["C"] * vc["p"] - vol) / vc["C"], 6)
    net["vessels"] = net["vessels"] + veins
    net["name"] = "adan56_closed_loop_veins"
    net["source"]["veins"] = (
        "superior and inferior venae cavae, 1D with the paper's venous tube law (m = 10, n = "
        "-3/2, K = E h0^3/(12 R0^3)); lengths and radii: anatomical (SVC about 7 cm, 15-20 mm; "
        "IVC about 22 cm, 20 mm, CT of 200 adults: doi:10.7759/cureus.31845); wall E = 0.4 "
        "MPa and h0/R0 = 0.1 as the paper's generic vein (Riemann problem RP5: 0.3 mm over "
        "3 mm); reference pressure 5 mmHg; VEN_SYS -> 2 R_VEN_SYS -> each vena cava -> RA; "
        f"VEN_SYS's initial volume also gives up the {vol:.1f} mL the venae hold at rest")
    net["source"]["tool"] = "networks/tools/make_closed_loop.py"
    return net


def closed_loop() -> dict:
    tree = json.loads((HERE / "adan56.json").read_text())
    reg = json.loads((HERE / "regazzoni2020.json").read_text())
    lumped = reg["lumped"]
    lumped["compartments"] = [c for c in lumped["compartments"] if c["id"] != "AR_SYS"]
    lumped["elements"] = [e for e in lumped["elements"] if e["id"] != "AR_SYS"]
    root = tree["inlets"][0]["node"]
    for e in lumped["elements"]:
        if e["id"] == "AV":
            e.update(to=root, law="diode")
    ar = next(c for c in json.loads((HERE / "regazzoni2020.json").read_text())["lumped"]
              ["compartments"] if c["id"] == "AR_SYS")
    extra_mL = _blood_beyond_ar_sys(tree["vessels"], tree["outlets"], tree["initial"]["p"], ar)
    ven = next(c for c in lumped["compartments"] if c["id"] == "VEN_SYS")
    ven["p"] = round((ven["C"] * ven["p"] - extra_mL) / ven["C"], 6)
    for o in tree["outlets"]:
        o.pop("p_out", None)
        o["to"] = "VEN_SYS"
    out = {
        "format": "vesselnet-network", "version": 2, "name": "adan56_closed_loop",
        "source": {
            "reference": "arterial tree: " + tree["source"]["reference"] + "; heart, valves, "
                         "pulmonary circulation and systemic veins: " + reg["source"]["reference"],
            "arteries": tree["source"],
            "lumped": reg["source"]["parameters"],
            "coupling": "the left ventricle ejects through the aortic valve (diode, Regazzoni's "
                        "Rmin/Rmax) into the aortic root; ADAN56's 31 Windkessels keep their "
                        "published R1, C, R2 and drain into VEN_SYS; Regazzoni's AR_SYS "
                        "compartment and its R-L outflow are replaced by the tree; heart rate "
                        "75/min (Regazzoni's); the tree starts at rest at 10 kPa, the lumped "
                        "part at Regazzoni's initial state except VEN_SYS, whose initial "
                        f"volume gives up the {extra_mL:.1f} mL the tree and its capacitors "
                        "hold beyond AR_SYS's, so that the total blood volume is Regazzoni's",
            "tool": "networks/tools/make_closed_loop.py",
        },
        "blood": tree["blood"], "initial": tree["initial"], "vessels": tree["vessels"],
        "inlets": [], "outlets": tree["outlets"], "probes": tree["probes"],
        "lumped": lumped,
        "simulation": {"cycles": 30, "sample_rate": 1000.0, "periodic_tol_mmHg": 0.5},
    }
    return out


if __name__ == "__main__":
    for name, make in (("adan56_closed_loop", closed_loop),
                       ("adan56_closed_loop_veins", closed_loop_veins)):
        path = HERE / f"{name}.json"
        path.write_text(json.dumps(make(), indent=1) + "\n")
        print(f"wrote {path}")
