"""openBF models as vesselnet networks: the YAML configuration of openBF (INSIGNEO/openBF,
src/vessel.jl and docs/src/man/config.md; the older spellings with spaces, "gamma profile",
"project name", and per-vessel inlets of its 2019 version) and the CSV tables of openBF
v0.x (openBF-hub: name, sn, tn, wkn, L, M, Rp, Rd, E, Pext, R1, R2, C).

What maps onto what (docs/interop.md has the table):

* a vessel `label` from node `sn` to node `tn` -> vessel id from node "n<sn>" to "n<tn>";
  `L` -> length; `R0`, or `Rp` and `Rd` (a linear taper) -> radius (radius_distal);
* openBF's tube law P = Pext + beta (sqrt(A/A0) - 1), beta = sqrt(pi/A0) h0 E / (1 - 1/4),
  is ours with p0 = `Pext`, an elastic wall of modulus `E`, Poisson ratio 1/2 and
  thickness `h0`; without `h0`, openBF's empirical law h0 = R0 (a e^{b R0} + c e^{d R0})
  (a = 0.2802, b = -505.3 1/m, c = 0.1324, d = -11.14 1/m) at both ends;
* the mesh as openBF makes it: M cells, at least 5 and at least one per mm;
* `gamma_profile` (default 2) -> gamma of the wall friction;
* outlets: `R1`, `R2`, `Cc` (and `Pout`) -> an RCR Windkessel; `R1` and `Cc` without `R2`
  (a two-element RC terminal, as Alastruey's) -> an RCR whose R1 is the characteristic
  impedance rho c / A of the vessel's distal end and R2 = R1 - that (the same total
  resistance), or a plain resistance when Cc <= 1e-12 (Matthys' resistive terminals);
  `Rt` -> a reflection coefficient; a terminal vessel with none of them: Rt = 0;
* the inlet: the vessel whose `sn` is 1 takes the flow of `inlet_file` (default
  "<project_name>_inlet.dat", beside the YAML file: t [s], Q [m^3/s], one period ending at
  its last time), or vessels with `inlet: Q|P` and their own `inlet file` (several inlets);
* `blood` rho, mu; `solver` Ccfl, cycles, convergence_tolerance -> simulation cfl,
  cycles, periodic_tol_mmHg; `project_name` -> name.

What openBF can say and vesselnet cannot is refused with one line naming the key:
`visco-elastic: true` (openBF's own viscous term), `phi` other than 0, and
`inlet_impedance_matching: true` (an R1 that follows the flow), and any key neither code
knows.  The samples of the inflow file are put inside the network, so the written file
needs nothing beside it.
"""
from __future__ import annotations

import csv
import math
import re
from pathlib import Path

import numpy as np

from ..model import tubelaw
from ..names import is_name, shown, slug
from .errors import NetworkError
from .waveforms import read_csv, waveform_file

POISSON = 0.5                      # openBF's sigma
H0_LAW = (0.2802, -505.3, 0.1324, -11.14)
MIN_CELLS = 5                      # openBF's mesh: M >= 5 and >= L / 1 mm
CELLS_PER_M = 1e3
GAMMA_DEFAULT = 2.0                # openBF's default velocity profile (parabolic)
RESISTIVE_C = 1e-12                # Cc at or below: a purely resistive terminal
VESSEL_KEYS = {"label", "sn", "tn", "L", "E", "R0", "Rp", "Rd", "M", "h0", "Pext",
               "gamma_profile", "to_save", "initial_pressure", "initial_flow", "visco_elastic",
               "Rt", "R1", "R2", "Cc", "Pout", "inlet_impedance_matching", "outlet", "phi",
               "inlet", "inlet_file", "inlet_number", "wkn"}
TOP_KEYS = {"project_name", "write_results", "output_directory", "inlet_file", "solver",
            "blood", "network", "Heart_function"}
SOLVER_KEYS = {"Ccfl", "cycles", "convergence_tolerance", "jump"}
POSITIVE = {"L", "E", "R0", "Rp", "Rd", "M", "h0", "R1", "R2", "Cc", "sn", "tn"}
TABLE_COLUMNS = {"name": "label", "sn": "sn", "tn": "tn", "wkn": "wkn", "l": "L", "m": "M",
                 "rp": "Rp", "rd": "Rd", "e": "E", "pext": "Pext", "r1": "R1", "r2": "R2",
                 "c": "Cc"}


def h0_law(R: float) -> float:
    """openBF's wall thickness for a radius R [m] (src/vessel.jl)."""
    a, b, c, d = H0_LAW
    return R * (a * math.exp(b * R) + c * math.exp(d * R))


def _key(k) -> str:
    """openBF's keys in one spelling: 'gamma profile', 'visco-elastic' -> underscores."""
    return str(k).strip().replace(" ", "_").replace("-", "_")


def _number(path, where, key, value, positive=False) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise NetworkError(f"{path}: {where}.{key}: {shown(value)} is not a number") from None
    if not math.isfinite(x) or positive and not x > 0:
        raise NetworkError(f"{path}: {where}.{key}: {shown(value)} must be a "
                           f"{'positive ' if positive else ''}finite number")
    return x


def read_yaml(path) -> dict:
    """The openBF YAML file as a dict with its keys in one spelling (NetworkError for what
    is not a YAML mapping)."""
    import yaml
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise NetworkError(f"{path}: cannot read ({exc})") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark is not None else ""
        raise NetworkError(f"{path}: invalid YAML{at}: "
                           f"{getattr(exc, 'problem', None) or exc}") from None
    if not isinstance(data, dict) or not isinstance(data.get("network"), list):
        raise NetworkError(f"{path}: an openBF configuration needs a 'network' list of vessels")
    out = {_key(k): v for k, v in data.items()}
    out["network"] = [{_key(k): v for k, v in (ves or {}).items()} if isinstance(ves, dict)
                      else ves for ves in data["network"]]
    return out


def read_table(path) -> dict:
    """An openBF v0.x CSV table (one row per vessel) as the YAML form; its inflow file is
    '<stem>_inlet.dat' beside it."""
    path = Path(path)
    try:
        rows = list(csv.reader(path.read_text(encoding="utf-8").splitlines()))
    except (OSError, UnicodeDecodeError) as exc:
        raise NetworkError(f"{path}: cannot read ({exc})") from None
    # headers as 'name, sn, tn, wkn, L, ...' or 'Name, sn, tn, wkn, l(m), M, Rp(m), ...'
    head = [re.sub(r"\(.*\)", "", c).strip().lower() for c in rows[0] if c.strip()] if rows else []
    if head[:5] != ["name", "sn", "tn", "wkn", "l"]:
        raise NetworkError(f"{path}: not an openBF table (its header must start with name, sn, "
                           f"tn, wkn, L)")
    unknown = [c for c in head if c not in TABLE_COLUMNS]
    if unknown:
        raise NetworkError(f"{path}: column {unknown[0]!r}: not an openBF column vesselnet knows "
                           f"({', '.join(TABLE_COLUMNS)})")
    head = [TABLE_COLUMNS[c] for c in head]
    network = []
    for i, row in enumerate(rows[1:], 2):
        cells = [c.strip() for c in row]
        if not any(cells):
            continue
        ves = {}
        for k, c in zip(head, cells):
            if c != "":
                ves[k] = c
        for k in ("R1", "R2", "Cc", "Pext"):      # zeros: no outlet element, no pressure
            if k in ves and float(ves[k]) == 0.0:
                del ves[k]
        if ves.get("Rp") == ves.get("Rd"):
            ves.pop("Rd", None)
        ves["_line"] = i
        network.append(ves)
    return {"project_name": path.stem, "inlet_file": f"{path.stem}_inlet.dat",
            "network": network}


def openbf_to_network(data: dict, path, files_dir=None) -> dict:
    """A vesselnet network description (the JSON format) of an openBF configuration (the
    dict of read_yaml or read_table); NetworkError naming the key of anything that has no
    counterpart here."""
    path = Path(path)
    base = path.parent
    root = Path(files_dir) if files_dir is not None else base
    for k in data:
        if k not in TOP_KEYS:
            raise NetworkError(f"{path}: {k}: not an openBF key vesselnet knows")
    for key in ("blood", "solver"):
        if data.get(key) is not None and not isinstance(data[key], dict):
            raise NetworkError(f"{path}: {key}: {shown(data[key])} must be a mapping of keys")
    blood = data.get("blood") or {}
    rho = _number(path, "blood", "rho", blood.get("rho", 1060.0), positive=True)
    mu = _number(path, "blood", "mu", blood.get("mu", 0.004))
    vessels, outlets, inlets, nodes_in, nodes_out, seen = [], [], [], {}, {}, set()
    for k, ves in enumerate(data["network"]):
        if not isinstance(ves, dict):
            raise NetworkError(f"{path}: network[{k}]: a vessel must be a mapping of keys")
        where = f"network[{k}]" + (f" (line {ves.pop('_line')})" if "_line" in ves else "")
        label = str(ves.get("label", "")).strip()
        if not is_name(label):
            raise NetworkError(f"{path}: {where}.label: {shown(ves.get('label'))} is not a "
                               f"vessel id vesselnet takes (letters, digits, spaces and "
                               f"_ - . ( ) [ ] = +, at most 100)")
        where = f"network[{k}] ({label})"
        if label in seen:
            raise NetworkError(f"{path}: {where}.label: used twice")
        seen.add(label)
        for key in ves:
            if key not in VESSEL_KEYS:
                raise NetworkError(f"{path}: {where}.{key}: not an openBF key vesselnet knows")
        num = {key: _number(path, where, key, ves[key], positive=key in POSITIVE)
               for key in ("L", "E", "R0", "Rp", "Rd", "M", "h0", "Pext", "gamma_profile",
                           "Rt", "R1", "R2", "Cc", "Pout", "initial_pressure", "initial_flow",
                           "phi", "sn", "tn") if key in ves}
        for key in ("sn", "tn", "L", "E"):
            if key not in num:
                raise NetworkError(f"{path}: {where}: {key} is missing (required by openBF)")
        if str(ves.get("visco_elastic", False)).lower() in ("true", "1", "yes"):
            raise NetworkError(f"{path}: {where}.visco-elastic: openBF's visco-elastic wall "
                               f"(its Cv term) has no counterpart among vesselnet's wall laws; "
                               f"give the wall as a vesselnet network instead")
        if num.get("phi", 0.0) != 0.0:
            raise NetworkError(f"{path}: {where}.phi: {num['phi']:g}: a viscoelastic phase angle "
                               f"has no counterpart among vesselnet's wall laws (only phi = 0)")
        if str(ves.get("inlet_impedance_matching", False)).lower() in ("true", "1", "yes"):
            raise NetworkError(f"{path}: {where}.inlet_impedance_matching: an R1 that follows "
                               f"the flow is not an RCR; give R1 instead")
        Rp = num.get("Rp", num.get("R0"))
        if Rp is None:
            raise NetworkError(f"{path}: {where}: R0 (or Rp and Rd) is missing")
        Rd = num.get("Rd", Rp)
        sn, tn = int(num["sn"]), int(num["tn"])
        L = num["L"]
        # (capped: an absurd length or M is then refused by the cell count limit, by name)
        cells = max(int(min(num.get("M", MIN_CELLS), 1e12)), MIN_CELLS,
                    math.ceil(min(L * CELLS_PER_M, 1e12)))
        out = {"id": label, "from": f"n{sn}", "to": f"n{tn}", "length": L, "radius": Rp}
        if Rd != Rp:
            out["radius_distal"] = Rd
        if "h0" in num:
            out["thickness"] = num["h0"]
        else:
            out["thickness"] = h0_law(Rp)
            if Rd != Rp:
                out["thickness_distal"] = h0_law(Rd)
        out.update(wall={"law": "elastic", "E": num["E"]}, poisson=POISSON,
                   p0=num.get("Pext", 0.0), gamma=num.get("gamma_profile", GAMMA_DEFAULT),
                   ncells=cells)
        vessels.append(out)
        nodes_out.setdefault(out["from"], []).append(label)
        nodes_in.setdefault(out["to"], []).append(label)
        kind = str(ves.get("inlet", "")).strip().upper()
        if kind:
            if kind not in ("Q", "P"):
                raise NetworkError(f"{path}: {where}.inlet: {shown(ves['inlet'])}: openBF inlets "
                                   f"are Q (flow) or P (pressure)")
            inlets.append((out["from"], "flow" if kind == "Q" else "pressure",
                           str(ves.get("inlet_file", data.get("inlet_file", "")))))
        out["_outlet"] = {key: num[key] for key in ("Rt", "R1", "R2", "Cc", "Pout") if key in num}
    if not inlets:
        first = [v for v in vessels if v["from"] == "n1"]
        if not first:
            raise NetworkError(f"{path}: network: no vessel starts at node 1 (openBF's inlet) "
                               f"and none has an inlet key")
        name = data.get("inlet_file") or f"{data.get('project_name', path.stem)}_inlet.dat"
        inlets.append(("n1", "flow", str(name)))
    out_inlets, period = [], None
    for node, typ, fname in inlets:
        where = f"inlet at node {node}"
        if not fname:
            raise NetworkError(f"{path}: {where}: no inflow file (inlet_file)")
        t, v = read_csv(waveform_file(fname, f"{path}: {where}", base, root), f"{path}: {where}")
        keep = np.concatenate([[True], t[1:] > np.maximum.accumulate(t[:-1])])
        t, v = t[keep], v[keep]              # digitised files can step back in time
        period = float(t[-1])
        key = "q" if typ == "flow" else "p"
        out_inlets.append({"node": node, "type": typ, "period": period,
                           "waveform": {"t": t.tolist(), key: v.tolist()},
                           "comment": f"openBF inflow file {fname}"
                           + (f" ({int((~keep).sum())} samples that went back in time dropped)"
                              if not keep.all() else "")})
    # outlets: terminal vessels (their distal node starts no vessel)
    for ves in vessels:
        o = ves.pop("_outlet")
        node = ves["to"]
        if node in nodes_out or len(nodes_in[node]) > 1:
            if o:
                raise NetworkError(f"{path}: vessel {ves['id']!r}: outlet keys "
                                   f"{sorted(o)} on a vessel that is not terminal")
            continue
        outlets.append(_outlet(path, ves, o, rho))
    net = {"format": "vesselnet-network", "version": 1,
           "name": _name(data, path), "source": {
               "converted_from": f"openBF configuration {path.name}",
               "by": "vesselnet import openbf (vesselnet/network/openbf.py)"},
           "blood": {"rho": rho, "mu": mu}, "vessels": vessels, "inlets": out_inlets,
           "outlets": outlets}
    sim = {}
    solver = data.get("solver") or {}
    for key in solver:
        if _key(key) not in SOLVER_KEYS:
            raise NetworkError(f"{path}: solver.{key}: not an openBF key vesselnet knows")
    solver = {_key(k): v for k, v in solver.items()}
    if "Ccfl" in solver:
        sim["cfl"] = min(1.0, _number(path, "solver", "Ccfl", solver["Ccfl"], positive=True))
    if "cycles" in solver:
        sim["cycles"] = int(_number(path, "solver", "cycles", solver["cycles"], positive=True))
    if "convergence_tolerance" in solver:
        sim["periodic_tol_mmHg"] = _number(path, "solver", "convergence_tolerance",
                                           solver["convergence_tolerance"], positive=True)
    if sim:
        net["simulation"] = sim
    return net


def _outlet(path, ves, o, rho) -> dict:
    """The vesselnet outlet of a terminal openBF vessel (see the module docstring)."""
    node = ves["to"]
    if "R1" in o and "Cc" in o and "R2" in o:
        return {"node": node, "type": "rcr", "R1": o["R1"], "R2": o["R2"], "C": o["Cc"],
                "p_out": o.get("Pout", 0.0)}
    if "R1" in o and "Cc" in o:
        if o["Cc"] <= RESISTIVE_C:
            return {"node": node, "type": "resistance", "R": o["R1"], "p_out": o.get("Pout", 0.0)}
        Rd = ves.get("radius_distal", ves["radius"])
        h = ves.get("thickness_distal", ves["thickness"])
        A = math.pi * Rd ** 2                  # the tube law's own K and wave speed at A0
        K = ves["wall"]["E"] / float(tubelaw.wall_factor(A, h)) / (1 - POISSON ** 2)
        Z0 = rho * float(tubelaw.wave_speed(A, A, K, 0.5, 0.0, rho)) / A
        if not o["R1"] > Z0:
            raise NetworkError(f"{path}: vessel {ves['id']!r}.R1: {o['R1']:g} is below the "
                               f"characteristic impedance {Z0:.4g} of its end: no RC terminal")
        return {"node": node, "type": "rcr", "R1": Z0, "R2": o["R1"] - Z0, "C": o["Cc"],
                "p_out": o.get("Pout", 0.0),
                "comment": f"openBF RC terminal R = {o['R1']:g}, C = {o['Cc']:g}: R1 = rho c / A "
                           f"of the vessel's end, R2 = R - R1"}
    if set(o) - {"Rt", "Pout"}:
        raise NetworkError(f"{path}: vessel {ves['id']!r}: outlet keys {sorted(o)}: an openBF "
                           f"Windkessel needs R1 and Cc (and R2 for three elements)")
    return {"node": node, "type": "reflection", "Rt": o.get("Rt", 0.0)}


def _name(data, path) -> str:
    name = str(data.get("project_name", path.stem)).strip()
    return name if is_name(name) else "openbf_model"


def load_openbf(path, files_dir=None) -> dict:
    """The vesselnet network description of an openBF file (.yaml/.yml or a v0.x .csv)."""
    path = Path(path)
    data = read_table(path) if path.suffix.lower() == ".csv" else read_yaml(path)
    return openbf_to_network(data, path, files_dir)


# ---------------------------------------------------------------------- the reverse
def network_to_openbf(net) -> tuple:
    """(openBF configuration dict, inflow samples [n, 2]: t [s], Q [m^3/s], ending at
    t = period) of a vesselnet Network that openBF can run: elastic arteries, one flow
    inlet, RCR and reflection outlets.  ValueError naming what openBF cannot take."""
    val = net.validate()._validated
    name = net.name
    if val.get("lumped") is not None:
        raise NetworkError(f"network {name!r}: a lumped (0D) part has no openBF form")
    inlets = [(n, nd) for n, nd in val["nodes"].items() if nd["role"] == "inlet"]
    if len(inlets) != 1 or inlets[0][1]["inlet"]["type"] != "flow":
        raise NetworkError(f"network {name!r}: openBF takes one flow inlet (at node 1), this "
                           f"network has {len(inlets)} inlet(s)"
                           + ("" if len(inlets) != 1 else " of pressure"))
    for n, nd in val["nodes"].items():
        if nd.get("static"):
            raise NetworkError(f"network {name!r}: junction {n!r}: static-pressure continuity "
                               f"has no openBF form")
    # integer nodes, the inlet first, then in the order vessels meet them
    order = [inlets[0][0]]
    for v in val["vessels"]:
        for n in (v["from"], v["to"]):
            if n not in order:
                order.append(n)
    number = {n: k + 1 for k, n in enumerate(order)}
    vessels, _, _ = net.build_parts()
    built = {b.name: b.build() for b in vessels}
    network = []
    for v in val["vessels"]:
        b = built[v["id"]]
        where = f"network {name!r}: vessel {v['id']!r}"
        if (b["m"], b["n"]) != (0.5, 0.0):
            raise NetworkError(f"{where}: openBF has the arterial tube law only (m = 1/2, n = 0)")
        if not np.allclose(b["K0"], b["Kinf"], rtol=1e-12, atol=0):
            raise NetworkError(f"{where}: a viscoelastic wall has no openBF form (elastic only)")
        Rp = float(np.sqrt(v["area"] / np.pi)) if "area" in v else float(v["radius"])
        Rd = (float(np.sqrt(v.get("area_distal", v["area"]) / np.pi)) if "area" in v
              else float(v.get("radius_distal", v["radius"])))
        ves = {"label": v["id"], "sn": number[v["from"]], "tn": number[v["to"]],
               "L": float(v["length"]), "M": int(v["ncells"])}
        ves.update({"R0": Rp} if Rd == Rp else {"Rp": Rp, "Rd": Rd})
        h = v.get("thickness")
        hd = v.get("thickness_distal", h)
        law = h is not None and "stiffness" not in v and math.isclose(h, h0_law(Rp), rel_tol=1e-7) \
            and math.isclose(hd, h0_law(Rd), rel_tol=1e-7)
        if "stiffness" in v or h != hd and not law:
            if Rd != Rp:
                raise NetworkError(f"{where}: a tapered vessel whose stiffness is not E h0 / R "
                                   f"with one h0 (or openBF's h0 law) has no openBF form")
        # openBF's beta = sqrt(pi/A0) h0 E / (1 - 1/4) equals our K: E from K, h0 and R0
        h0 = h0_law(Rp) if law or h is None else h
        if "stiffness" in v:                  # uniform K (untapered): E from K, h0 and R0
            E = float(b["Kinf"][0]) * (1 - POISSON ** 2) * Rp / h0
        else:                                 # the same beta with openBF's sigma = 1/2
            nu = float(v.get("poisson", 0.0))
            E = float(v["wall"]["E"]) * (1 - POISSON ** 2) / (1 - nu ** 2)
        ves["E"] = E
        if not law:
            ves["h0"] = h0
        ves.update(Pext=float(v["p0"]), gamma_profile=float(v["gamma"]))
        nd = val["nodes"][v["to"]]
        if nd["role"] == "outlet":
            o = nd["outlet"]
            if o["type"] == "rcr" and "to" not in o:
                ves.update(R1=float(o["R1"]), R2=float(o["R2"]), Cc=float(o["C"]),
                           Pout=float(o.get("p_out", 0.0)))
            elif o["type"] == "reflection":
                ves["Rt"] = float(o["Rt"])
            else:
                raise NetworkError(f"{where}: its {o['type']} outlet"
                                   f"{' into a compartment' if 'to' in o else ''} has no openBF "
                                   f"form (RCR Windkessels and reflections only)")
        network.append(ves)
    inl = inlets[0][1]["inlet"]
    t, q, T = inl["t"], inl["v"], inl["period"]
    samples = np.column_stack([np.append(t, T), np.append(q, q[0])])   # openBF's period: last t
    blood = net.data.get("blood", {})
    sim = net.data.get("simulation", {})
    cfg = {"project_name": name, "inlet_file": f"{slug(name)}_inlet.dat",
           "write_results": ["P", "Q", "A", "u"],
           "blood": {"rho": float(blood.get("rho", 1060.0)), "mu": float(blood.get("mu", 0.004))},
           # Ccfl: the file's CFL number, else openBF's own default, 0.9, for openBF's scheme
           # (vesselnet's 1 on open networks is its own scheme's: docs/numerics.md)
           "solver": {"Ccfl": float(sim.get("cfl", 0.9)), "cycles": int(sim.get("cycles", 10)),
                      "jump": 100, "convergence_tolerance": float(sim.get("periodic_tol_mmHg", 1.0))},
           "network": network}
    return cfg, samples


def write_openbf(net, folder) -> list:
    """Write folder/<name>.yaml and its inflow file; returns their paths."""
    import yaml

    from ..files import write_atomic
    cfg, samples = network_to_openbf(net)
    folder = Path(folder)
    yml = folder / f"{slug(net.name)}.yaml"
    dat = folder / cfg["inlet_file"]
    write_atomic(dat, "".join(f"{t:.12g} {q:.12g}\n" for t, q in samples))
    write_atomic(yml, yaml.safe_dump(cfg, sort_keys=False))
    return [yml, dat]
