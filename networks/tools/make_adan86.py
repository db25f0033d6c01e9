"""Write networks/adan86_closed_loop.json: the closed-loop ADAN86 of Blanco and co-workers
with every arterial segment and the venous segments of its reduced venous network in 1D.

Sources (numbers are facts, cited in the file's `source`; no text of them is copied):
* arteries, heart, valves, pulmonary circulation, venous wall and geometry: the CellML
  transcription of the closed-loop ADAN86 (filip-jezek/CellML2Modelica, commit afec88c;
  `../shared/data_raw/filip-jezek_CellML2Modelica_ADAN86/`): Parameters_cellml.txt (the last
  assignment of a name inside a component is the one in force) and
  main_ADAN_86_Heart_cellml.txt (which modules connect, and the arterial terminals).  The
  model is Blanco et al. 2015 (IEEE TBME 62:736, ADAN86) with the heart, pulmonary and
  venous 0D parts of Blanco & Feijoo 2013 (Med Eng Phys 35:652).
* which vein drains into which, and which arterial terminal drains into which vein: the
  reduced venous ADAN of the same repository (main_ADAN_86_VenousRed_cellml.txt, commit
  fe039b8, "Arteries = 74, Veins = 66"), transcribed below as VEIN_TRIBUTARIES and DRAINS.

Run from the repository root with ../shared present:

    python networks/tools/make_adan86.py

Decisions (each also written into the file's `source.decisions`):
* Vessel walls.  Arteries: the arterial tube law with K = E h0 / R0 (the source's segment
  compliance 2 pi r^3 l / (E h) is its linearisation: no Poisson factor), E per segment,
  h0 = r (0.2802 exp(-505.3 r) + 0.1324 exp(-11.14 r)) (the source's module law).  Veins:
  the paper's venous law (m = 10, n = -3/2, K = E h0^3 / (12 R0^3)) with the source's h.
  The source's venous E column equals its C column times 1e16 exactly (a slip of the
  parameter file); the wall modulus is taken from C instead, E = 2 pi r^3 l / (C h), the
  source's own relation (1.07 MPa for most veins, 1.47 MPa for the jugulars).
* Reference state and blood volume: every radius is the source's (its u = 0 geometry), so
  p0 = 0.  The source's loop fixes no blood volume (its venules sit at a fixed 100 Pa), so
  ours starts at rest at one pressure everywhere, vessels, compartments, capacitors and
  chambers (V = V0 + p / EB), the mean systemic filling pressure P_MS = 7 mmHg (Guyton,
  Polizo & Armstrong 1954, Am J Physiol 179:261; in humans 7-10 mmHg are cited), which
  fixes the blood volume (the source's initial chamber volumes, 500 mL per ventricle,
  would start the first beat at over 1,000 mmHg).
* Terminals: the source's terminal module (1.3 R_T, C_T, then 5.2 R_T: an RCR).  Each
  drains into the venules of its vein: a compliance per venous terminal holding its share
  of the source's venules (C_svl for head and arms, C_ivl for the rest, shared in
  proportion to the C_T that drain there), then a resistor (the same share of R_svl or
  R_ivl: every share keeps the source's time constant R C) into the vein's distal end.
  The venules' inertance is dropped (the 1D veins carry the inertia); the source's 0D veins
  and venae cavae (svn, svc, ivn, ivc) are replaced by the 1D veins.  The posterior
  intercostals, which the reduced venous network has no vein for, drain into the azygos
  vein (azygos_vein_T1_C4 of the source's venous parameters), added at the junction of
  the two superior vena cava segments.  ADAN86 terminals absent from the reduced network
  drain where their region does: the splanchnic ones (gastric, pancreatic, splenic,
  hepatic, mesenteric, jejunal, ileal, colic) into the hepatic vein (through the liver, as
  the reduced network's celiac trunk), the renal segmental ones into their renal vein,
  the posterior interosseous into the ulnar vein.
* Friction: Poiseuille's profile (gamma = 2, 8 pi mu per unit length), the source's
  segment resistance 8 mu l / (pi r^4).
* Heart valves: the source's law, L dQ/dt = dp - (R + B|Q|) Q, as one-way rl elements
  (the flow never reverses and stops once decelerated to 0 under an adverse gradient).
* Pulmonary elements whose inertance is negligible (1e-12 to 1e-6 Pa s^2/m^3, time
  constants under a microsecond) are resistors; the others keep R and L.
"""
from __future__ import annotations

import math
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SOURCE = ROOT.parent / "shared" / "data_raw" / "filip-jezek_CellML2Modelica_ADAN86"

# the source's wall-thickness law h = r (a exp(b r) + c exp(d r)) [m]
H_LAW = (0.2802, -505.3, 0.1324, -11.14)
RHO, MU = 1050.0, 0.004           # the source's blood (kg/m^3, Pa s)
GAMMA = 2.0                        # Poiseuille's profile: friction 8 pi mu, the source's R
DX = 0.01                          # default cell length [m] (the 1 cm)
NEGLIGIBLE_L = 1e-3                # an inertance [Pa s^2/m^3] below this is a resistor
P_MS = 7.0 * 133.322387415         # the start: mean systemic filling pressure [Pa]

# (proximal vein, its tributary): the reduced venous ADAN's connections, flow runs from the
# tributary into the proximal vein (main_ADAN_86_VenousRed_cellml.txt, commit fe039b8),
# and the azygos vein (see the decisions)
VEIN_TRIBUTARIES = """
superior_vena_cava_C2 superior_vena_cava_C88; superior_vena_cava_C2 azygos_vein_T1_C4
superior_vena_cava_C88 brachiocephalic_vein_R90; superior_vena_cava_C88 brachiocephalic_vein_L124
brachiocephalic_vein_R90 vertebral_vein_R92; brachiocephalic_vein_R90 brachiocephalic_vein_R94
brachiocephalic_vein_R94 subclavian_vein_R96; brachiocephalic_vein_R94 internal_jugular_vein_R122
subclavian_vein_R96 external_jugular_vein_R98; subclavian_vein_R96 subclavian_vein_R100
subclavian_vein_R100 axillary_vein_R102
axillary_vein_R102 brachial_vein_R104; axillary_vein_R102 brachial_vein_R114
brachial_vein_R104 brachial_vein_R108; brachial_vein_R108 ulnar_vein_T7_R110
brachial_vein_R114 brachial_vein_R118; brachial_vein_R118 radial_vein_T3_R120
brachiocephalic_vein_L124 vertebral_vein_L126; brachiocephalic_vein_L124 brachiocephalic_vein_L128
brachiocephalic_vein_L128 subclavian_vein_L130; brachiocephalic_vein_L128 internal_jugular_vein_L156
subclavian_vein_L130 external_jugular_vein_L132; subclavian_vein_L130 subclavian_vein_L134
subclavian_vein_L134 axillary_vein_L136
axillary_vein_L136 brachial_vein_L138; axillary_vein_L136 brachial_vein_L148
brachial_vein_L138 brachial_vein_L142; brachial_vein_L142 ulnar_vein_T7_L144
brachial_vein_L148 brachial_vein_L152; brachial_vein_L152 radial_vein_T3_L154
inferior_vena_cava_C8 hepatic_vein_T1_C10; inferior_vena_cava_C8 inferior_vena_cava_C12
inferior_vena_cava_C12 inferior_vena_cava_C16
inferior_vena_cava_C16 renal_vein_T1_R18; inferior_vena_cava_C16 inferior_vena_cava_C20
inferior_vena_cava_C20 renal_vein_T1_L22; inferior_vena_cava_C20 inferior_vena_cava_C24
inferior_vena_cava_C24 common_iliac_vein_R26; inferior_vena_cava_C24 common_iliac_vein_L56
common_iliac_vein_R26 external_iliac_vein_R28
external_iliac_vein_R28 internal_iliac_vein_T1_R30; external_iliac_vein_R28 external_iliac_vein_R32
external_iliac_vein_R32 femoral_vein_R34; femoral_vein_R34 femoral_vein_R38
femoral_vein_R38 profunda_femoris_vein_T2_R40; femoral_vein_R38 femoral_vein_R42
femoral_vein_R42 femoral_vein_R46; femoral_vein_R46 popliteal_vein_R48
popliteal_vein_R48 anterior_tibial_vein_T4_R50; popliteal_vein_R48 popliteal_vein_R52
popliteal_vein_R52 posterior_tibial_vein_T6_R54
common_iliac_vein_L56 external_iliac_vein_L58
external_iliac_vein_L58 internal_iliac_vein_T1_L60; external_iliac_vein_L58 external_iliac_vein_L62
external_iliac_vein_L62 femoral_vein_L64; femoral_vein_L64 femoral_vein_L68
femoral_vein_L68 profunda_femoris_vein_T2_L70; femoral_vein_L68 femoral_vein_L72
femoral_vein_L72 femoral_vein_L76; femoral_vein_L76 popliteal_vein_L78
popliteal_vein_L78 anterior_tibial_vein_T4_L80; popliteal_vein_L78 popliteal_vein_L82
popliteal_vein_L82 posterior_tibial_vein_T6_L84
"""
# the venae cavae open into the right atrium
CAVAE = ("superior_vena_cava_C2", "inferior_vena_cava_C8")

# arterial terminal -> the vein whose venules it drains into (the reduced venous ADAN's
# pairs; the rest by region, see the decisions)
_SPLANCHNIC = ("left_gastric_T3_C120 dorsal_pancreatic_T1_C124 splenic_T2_C126 "
               "hepatic_artery_proper_left_branch_C132 hepatic_artery_proper_right_branch_C134 "
               "middle_colic_T8_C140 jejunal_3_T10_C144 jejunal_6_T11_C148 ileocolic_T9_C152 "
               "ileal_4_T12_C156 ileal_6_T13_C160 superior_mesenteric_T4_C162 "
               "inferior_mesenteric_T5_C190")
DRAINS = {
    **{a: "hepatic_vein_T1_C10" for a in _SPLANCHNIC.split()},
    **{f"posterior_intercostal_{s}": "azygos_vein_T1_C4"
       for s in ("T1_R98", "T1_L102", "T2_R106", "T2_L110")},
    "inferior_segmental_T5_L170": "renal_vein_T1_L22", "superior_segmental_T4_L172": "renal_vein_T1_L22",
    "renal_posterior_branch_T3_L174": "renal_vein_T1_L22",
    "superior_segmental_T4_R182": "renal_vein_T1_R18", "inferior_segmental_T5_R184": "renal_vein_T1_R18",
    "renal_posterior_branch_T3_R186": "renal_vein_T1_R18",
    "internal_iliac_T1_R218": "internal_iliac_vein_T1_R30", "internal_iliac_T1_L196": "internal_iliac_vein_T1_L60",
    "profundus_T2_R224": "profunda_femoris_vein_T2_R40", "profundus_T2_L202": "profunda_femoris_vein_T2_L70",
    "anterior_tibial_T3_R230": "anterior_tibial_vein_T4_R50", "anterior_tibial_T3_L208": "anterior_tibial_vein_T4_L80",
    "posterior_tibial_T4_R236": "posterior_tibial_vein_T6_R54", "posterior_tibial_T4_L214": "posterior_tibial_vein_T6_L84",
    "posterior_interosseous_T3_R40": "ulnar_vein_T7_R110", "ulnar_T2_R42": "ulnar_vein_T7_R110",
    "radial_T1_R44": "radial_vein_T3_R120",
    "posterior_interosseous_T3_L88": "ulnar_vein_T7_L144", "ulnar_T2_L90": "ulnar_vein_T7_L144",
    "radial_T1_L92": "radial_vein_T3_L154",
    "external_carotid_T2_R26": "external_jugular_vein_R98", "external_carotid_T2_L62": "external_jugular_vein_L132",
    "internal_carotid_R8_C": "internal_jugular_vein_R122", "internal_carotid_L50_C": "internal_jugular_vein_L156",
    "vertebral_R272": "vertebral_vein_R92", "vertebral_L2": "vertebral_vein_L126",
}

# measurement sites (probes): (label, vessel, s)
PROBES = (("ascending aorta", "ascending_aorta_A", 0.0), ("aortic arch", "aortic_arch_C46", 0.5),
          ("thoracic aorta", "thoracic_aorta_C104", 0.5), ("abdominal aorta", "abdominal_aorta_C164", 0.5),
          ("right common carotid", "common_carotid_R6_B", 0.5), ("right brachial", "brachial_R34", 0.5),
          ("right radial", "radial_T1_R44", 0.5), ("right femoral", "femoral_R222", 0.5),
          ("right anterior tibial", "anterior_tibial_T3_R230", 0.5),
          ("superior vena cava", "superior_vena_cava_C2", 0.5),
          ("inferior vena cava", "inferior_vena_cava_C12", 0.5),
          ("right internal jugular vein", "internal_jugular_vein_R122", 0.5),
          ("right femoral vein", "femoral_vein_R42", 0.5))


def parse_parameters(text: str) -> dict:
    """{component: {name: value}} of a CellML text's `var NAME: UNIT {init: VALUE ...}`
    lines outside // comments; the last assignment of a name in a component wins."""
    out = {}
    for comp, body in zip(*[iter(re.split(r"def comp (\w+) as", text)[1:])] * 2):
        vals = out.setdefault(comp, {})
        for line in body.splitlines():
            m = re.match(r"\s*var (\w+): \w+ \{init: ([-+0-9.eE]+)", line)
            if m:
                vals[m.group(1)] = float(m.group(2))
    return out


def arterial_tree(text: str):
    """(children {module: [child modules]}, terminals {module: 'svl' | 'ivl'}) of the main
    file: 'def map between X_module and Y_module' is X feeding Y; a terminal maps its u_out
    to the superior (svl) or inferior (ivl) venules."""
    children = {}
    for a, b in re.findall(r"def map between (\w+)_module and (\w+)_module for", text):
        children.setdefault(a, []).append(b)
    terminals = dict(re.findall(r"def map between Systemic and (\w+)_module for\s+"
                                r"vars u_(svl|ivl) and u_out", text))
    return children, terminals


def thickness(r: float) -> float:
    a, b, c, d = H_LAW
    return r * (a * math.exp(b * r) + c * math.exp(d * r))


def build() -> dict:
    par = parse_parameters((SOURCE / "Parameters_cellml.txt").read_text())
    S, V, H, Pp = (par["Parameters_Systemic"], par["Parameters_Venous"], par["Parameters_Heart"],
                   par["Parameters_Pulmonary"])
    children, terminals = arterial_tree((SOURCE / "main_ADAN_86_Heart_cellml.txt").read_text())
    root = "ascending_aorta_A"
    # ---- arteries, breadth-first from the root
    vessels, outlets, order = [], [], [root]
    node_of = {root: "aortic_root"}
    for name in order:
        r, l = S[f"r_{name}"], S[f"l_{name}"]
        vessels.append({"id": name, "from": node_of[name], "to": f"{name}_d", "length": l,
                        "radius": r, "thickness": thickness(r), "wall": {"law": "elastic",
                        "E": S[f"E_{name}"]}, "kind": "artery", "p0": 0.0, "gamma": GAMMA})
        for child in children.get(name, []):
            node_of[child] = f"{name}_d"
            order.append(child)
    missing = sorted(set(terminals) - set(order)) + sorted(
        n for n in order if n not in children and n not in terminals)
    if missing:
        sys.exit(f"make_adan86: terminals and leaves disagree: {missing}")
    # ---- veins: flow from each tributary into its proximal vein
    pairs = [p.split() for p in re.split(r"[;\n]", VEIN_TRIBUTARIES) if p.strip()]
    tribs = {}
    for prox, dist in pairs:
        tribs.setdefault(prox, []).append(dist)
    veins, stack, to_node = [], list(CAVAE), {c: f"{c}_rh" for c in CAVAE}
    while stack:
        name = stack.pop(0)
        r, h, l, C = V[f"r_{name}"], V[f"h_{name}"], V[f"l_{name}"], V[f"C_{name}"]
        E = 2.0 * math.pi * r ** 3 * l / (C * h)        # from the compliance (decisions)
        veins.append({"id": name, "from": f"{name}_u", "to": to_node[name], "length": l,
                      "radius": r, "thickness": h, "wall": {"law": "elastic", "E": round(E, 1)},
                      "kind": "vein", "p0": 0.0, "gamma": GAMMA})
        for t in tribs.get(name, []):
            to_node[t] = f"{name}_u"
            stack.append(t)
    vein_ids = {v["id"] for v in veins}
    leaves = sorted(n for n in vein_ids if n not in tribs)
    if set(DRAINS) != set(terminals) or not set(DRAINS.values()) <= set(leaves):
        sys.exit("make_adan86: DRAINS must map every arterial terminal to a venous terminal: "
                 f"{sorted(set(terminals) ^ set(DRAINS))} "
                 f"{sorted(set(DRAINS.values()) - set(leaves))}")
    if set(DRAINS.values()) != set(leaves):
        sys.exit(f"make_adan86: venous terminals without a bed: {sorted(set(leaves) - set(DRAINS.values()))}")
    # ---- terminal RCRs into the venules of their vein
    side_of_vein, CT_of_vein = {}, {}
    for art, vein in DRAINS.items():
        side_of_vein[vein] = terminals[art]
        CT_of_vein[vein] = CT_of_vein.get(vein, 0.0) + S[f"C_T_{art}"]
        RT, CT = S[f"R_T_{art}"], S[f"C_T_{art}"]
        outlets.append({"node": f"{art}_d", "type": "rcr", "R1": 1.3 * RT, "C": CT,
                        "R2": 5.2 * RT, "to": f"venules_{vein}"})
    total_CT = {side: sum(c for v, c in CT_of_vein.items() if side_of_vein[v] == side)
                for side in ("svl", "ivl")}
    comps, elems = [], []
    for vein in leaves:
        side = side_of_vein[vein]
        share = CT_of_vein[vein] / total_CT[side]
        comps.append({"id": f"venules_{vein}", "type": "compliance",
                      "C": S[f"C_{side}"] * share, "p": P_MS})
        elems.append({"id": f"R_venules_{vein}", "type": "resistor", "from": f"venules_{vein}",
                      "to": f"{vein}_u", "R": S[f"R_{side}"] / share})
    # ---- heart: four chambers (Blanco & Feijoo's activation) and four inertial valves
    T = H["T"]
    for ch, (tC, TC, TR), V0 in (
            ("LA", (H["t_ac"] * T, H["T_ac"] * T, H["T_ar"] * T), H["q_la_0"]),
            ("LV", (0.0, H["T_vc"] * T, H["T_vr"] * T), H["q_lv_0"]),
            ("RA", (H["t_ac"] * T, H["T_ac"] * T, H["T_ar"] * T), H["q_ra_0"]),
            ("RV", (0.0, H["T_vc"] * T, H["T_vr"] * T), H["q_rv_0"])):
        k = ch.lower()
        comps.append({"id": ch, "type": "chamber", "EA": H[f"E_{k}_A"], "EB": H[f"E_{k}_B"],
                      "V0": V0, "tC": tC % T, "TC": TC, "TR": TR,
                      "V": V0 + P_MS / H[f"E_{k}_B"]})
    # ---- pulmonary circulation: sinus, arteries, arterioles, capillaries, veins
    pul = {"pas": "PUL_SINUS", "pat": "PUL_ARTERIES", "par": "PUL_ARTERIOLES",
           "pcp": "PUL_CAPILLARIES", "pvn": "PUL_VEINS"}
    for key, cid in pul.items():
        comps.append({"id": cid, "type": "compliance", "C": Pp[f"C_{key}"], "p": P_MS})
    for key, a, b in (("pas", "pas", "pat"), ("pat", "pat", "par"), ("par", "par", "pcp"),
                      ("pcp", "pcp", "pvn"), ("psh", "par", "pvn"), ("pvn", "pvn", "LA")):
        R, L = Pp[f"R_{key}"], Pp[f"I_{key}"]
        e = {"id": f"pul_{key}", "from": pul.get(a, a), "to": pul.get(b, b), "R": R}
        e.update({"type": "rl", "L": L, "Q": 0.0} if L > NEGLIGIBLE_L else {"type": "resistor"})
        elems.append(e)
    for vid, a, b in (("trv", "RA", "RV"), ("puv", "RV", "PUL_SINUS"), ("miv", "LA", "LV"),
                      ("aov", "LV", "aortic_root")):
        elems.append({"id": {"trv": "TV", "puv": "PV", "miv": "MV", "aov": "AV"}[vid],
                      "type": "rl", "from": a, "to": b, "R": H[f"R_{vid}"], "L": H[f"L_{vid}"],
                      "B": H[f"B_{vid}"], "one_way": True, "Q": 0.0})
    for c in CAVAE:
        elems.append({"id": f"{c}_RA", "type": "link", "from": f"{c}_rh", "to": "RA"})
    names = {v["id"] for v in vessels} | vein_ids
    probes = [{"name": lab, "vessel": vid, "s": s} for lab, vid, s in PROBES if vid in names]
    return {
        "format": "vesselnet-network", "version": 2, "name": "adan86_closed_loop",
        "source": {
            "reference": "Blanco PJ, Watanabe SM, Passos MA, Lemos PA, Feijoo RA, An anatomically "
                         "detailed arterial network model for one-dimensional computational "
                         "hemodynamics, IEEE Trans Biomed Eng 62 (2015) 736-753 (ADAN86); heart, "
                         "valves, pulmonary and venous parts: Blanco PJ, Feijoo RA, A "
                         "dimensionally-heterogeneous closed-loop model for the cardiovascular "
                         "system and its applications, Med Eng Phys 35 (2013) 652-667",
            "transcription": "CellML closed-loop ADAN86 (filip-jezek/CellML2Modelica commit afec88c: "
                             "Parameters.cellml, main_ADAN_86_Heart.cellml; the venous connections "
                             "and the arterial terminals' veins from main_ADAN_86_VenousRed.cellml, "
                             "commit fe039b8, the reduced venous ADAN with 66 veins)",
            "decisions": " ".join(line.strip() for line in __doc__.split("Decisions")[1]
                                  .split("\n")[1:] if line.strip()),
            "tool": "networks/tools/make_adan86.py",
            "units": "SI (Pa, m, m^3, s)",
        },
        "blood": {"rho": RHO, "mu": MU}, "initial": {"p": P_MS},
        "vessels": vessels + veins, "inlets": [], "outlets": outlets, "probes": probes,
        "lumped": {"units": "SI", "period": T, "closed": True, "compartments": comps,
                   "elements": elems},
        "simulation": {"cycles": 20, "sample_rate": 1000.0, "periodic_tol_mmHg": 0.5, "dx": DX},
    }


if __name__ == "__main__":
    if not SOURCE.is_dir():
        sys.exit(f"make_adan86: the source folder {SOURCE} is missing")
    sys.path.insert(0, str(ROOT / "networks" / "tools"))
    from common import write_network
    net = build()
    write_network(net, net["name"])
    print(f"wrote networks/{net['name']}.json: {len(net['vessels'])} vessels "
          f"({sum(v['kind'] == 'vein' for v in net['vessels'])} veins), "
          f"{len(net['outlets'])} beds, {len(net['lumped']['compartments'])} compartments")
