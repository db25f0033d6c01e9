"""A vesselnet network as an svZeroDSolver model (SimVascular's 0D solver, `svzerod` on PyPI).

Each 1D vessel becomes a BloodVessel block (R, C, L in series-shunt form: P_in - P_out =
R Q_in + L dQ_out/dt, Q_in - Q_out = C dP_in/dt) from its geometry and wall at the
reference state A = A0 (p = p0), summed over its cells so that a tapered vessel keeps its
distribution:

    R = sum rho f dx / A0^2     (f = 2 (gamma + 2) pi mu / rho, the wall friction of the
                                 1D model: its steady pressure drop)
    C = sum A0 dx / (Kinf (m - n))   (dA/dp at A0 with the asymptotic stiffness: the
                                      wall's response to slow changes, those of the means)
    L = sum rho dx / A0

Nodes where several vessels meet become NORMAL_JUNCTIONs (mass conservation and one
pressure); a flow or pressure inlet a FLOW or PRESSURE condition with the waveform over one
period; RCR and resistance outlets RCR (Rp = R1, C, Rd = R2, Pd = p_out) and RESISTANCE (R,
Pd) conditions.  Units: CGS, svZeroDSolver's own (dyn/cm^2, mL/s, dyn s/cm^5, cm^5/dyn).
Refused with one line: a lumped part (heart, valves, 0D compartments: issue 20), a
reflection outlet, an outlet at the start of a vessel.

The beat-averaged pressures and flows of the two models of one tree agree (docs/interop.md:
they differ by what the 1D model has and a 0D one has not: convective and nonlinear wall
terms, the total-pressure coupling at junctions).
"""
from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np

from ..model import tubelaw
from ..names import suffixed
from .errors import NetworkError
from .vessels import make_vessel

PA = 10.0                 # dyn/cm^2 per Pa
M3 = 1e6                  # mL per m^3
R_CGS = PA / M3           # dyn s/cm^5 per Pa s/m^3
C_CGS = M3 / PA           # cm^5/dyn per m^3/Pa
L_CGS = PA / M3           # dyn s^2/cm^5 per Pa s^2/m^3


def vessel_rcl(built: dict, p_mean=None) -> tuple:
    """(R [Pa s/m^3], C [m^3/Pa], L [Pa s^2/m^3]) of a built vessel at A = A0, or at the
    area of the pressure p_mean [Pa] (the asymptotic tube law: the state of the means)."""
    A0, dx, rho = np.asarray(built["A0"]), float(built["dx"]), float(built["rho"])
    m, n = float(built["m"]), float(built["n"])
    Kinf = np.asarray(built["Kinf"])
    A = A0
    if p_mean is not None:
        A = tubelaw.area_from_pressure(np.full(len(A0), float(p_mean)), A0, Kinf, built["p0"],
                                       m, n)
    dpdA = tubelaw.d_coeff(A, A0, Kinf, m, n)        # the asymptotic law's dp/dA
    R = float(np.sum(rho * built["fric"] * dx / A ** 2))
    C = float(np.sum(dx / dpdA))
    L = float(np.sum(rho * dx / A))
    return R, C, L


def network_to_svzerod(net, cycles: int = 10, steps_per_cycle: int = 500,
                       p_mean=None) -> dict:
    """The svZeroDSolver configuration (a dict for svzerod.simulate or a JSON file).
    p_mean: {vessel id: mean pressure [Pa]} of a run (its midpoints): each block at the
    area of its vessel's mean pressure instead of A0 (export of a results folder)."""
    data = net.to_dict(self_contained=True)
    if data.get("lumped"):
        raise NetworkError(f"{net.name}: a network with a lumped part (heart, valves, 0D "
                           f"compartments) is not exported to svZeroDSolver yet; export its "
                           f"open tree (prescribed inflow, Windkessel outlets)")
    val = net.validate()._validated
    vessels = val["vessels"]
    index = {v["id"]: k for k, v in enumerate(vessels)}
    nodes = val["nodes"]
    bcs, junctions, out_vessels = [], [], []
    bc_of = {}                     # (vessel index, "inlet"/"outlet") -> bc name
    T = net.period
    for name, nd in nodes.items():
        role = nd["role"]
        ends = [(index[vid], side) for vid, side in nd["ends"]]
        if role in ("junction", "join"):
            junctions.append({"junction_name": f"J_{name}", "junction_type": "NORMAL_JUNCTION",
                              "inlet_vessels": [k for k, s in ends if s > 0],
                              "outlet_vessels": [k for k, s in ends if s < 0]})
        elif role == "inlet":
            inl = nd["inlet"]
            (k, side), = ends
            if side > 0:
                raise NetworkError(f"{net.name}: inlet at node {name!r} is at the end of vessel "
                                   f"{vessels[k]['id']!r}; svZeroDSolver takes inlets at a "
                                   f"vessel's start")
            t = np.append(inl["t"], T)
            v = np.append(inl["v"], inl["v"][0])
            bc = f"IN_{name}"
            if inl["type"] == "flow":
                bcs.append({"bc_name": bc, "bc_type": "FLOW",
                            "bc_values": {"Q": (v * M3).tolist(), "t": t.tolist()}})
            else:
                bcs.append({"bc_name": bc, "bc_type": "PRESSURE",
                            "bc_values": {"P": (v * PA).tolist(), "t": t.tolist()}})
            bc_of[(k, "inlet")] = bc
        elif role == "outlet":
            o = nd["outlet"]
            (k, side), = ends
            if side < 0:
                raise NetworkError(f"{net.name}: outlet at node {name!r} is at the start of "
                                   f"vessel {vessels[k]['id']!r}; svZeroDSolver takes outlets "
                                   f"at a vessel's end")
            bc = f"OUT_{name}"
            if o["type"] == "rcr":
                bcs.append({"bc_name": bc, "bc_type": "RCR", "bc_values": {
                    "Rp": o["R1"] * R_CGS, "C": o["C"] * C_CGS, "Rd": o["R2"] * R_CGS,
                    "Pd": o.get("p_out", 0.0) * PA}})
            elif o["type"] == "resistance":
                bcs.append({"bc_name": bc, "bc_type": "RESISTANCE", "bc_values": {
                    "R": o["R"] * R_CGS, "Pd": o.get("p_out", 0.0) * PA}})
            else:
                raise NetworkError(f"{net.name}: outlet at node {name!r}: a {o['type']!r} "
                                   f"outlet has no svZeroDSolver condition (RCR and "
                                   f"resistance outlets do)")
            bc_of[(k, "outlet")] = bc
    for k, v in enumerate(vessels):
        b = make_vessel(v, data).build()
        R, C, L = vessel_rcl(b, None if p_mean is None else p_mean.get(v["id"]))
        entry = {"vessel_id": k, "vessel_name": v["id"], "vessel_length": float(v["length"]) * 100,
                 "zero_d_element_type": "BloodVessel",
                 "zero_d_element_values": {"R_poiseuille": R * R_CGS, "C": C * C_CGS,
                                           "L": L * L_CGS}}
        cond = {side: bc_of[(k, side)] for side in ("inlet", "outlet") if (k, side) in bc_of}
        if cond:
            entry["boundary_conditions"] = cond
        out_vessels.append(entry)
    return {"simulation_parameters": {"number_of_cardiac_cycles": int(cycles),
                                      "number_of_time_pts_per_cardiac_cycle": int(steps_per_cycle),
                                      "output_all_cycles": False, "steady_initial": True},
            "boundary_conditions": bcs, "junctions": junctions, "vessels": out_vessels}


# a vessel outlet joined to a compartment: a resistance this small [Pa s/m^3] (0.00075
# mmHg s/mL: 0.02 mmHg at 30 mL/s) to the compartment's mean pressure
OUTLET_R = 1e5


def open_tree(res):
    """The 1D part of a closed-loop run as an open network for svZeroDSolver, driven the
    way the run drove it (a Results of a closed loop): every lumped element that feeds a
    vessel's inlet (the aortic valve; the venules into 1D veins) becomes a flow inlet with
    the element's recorded flow over the last beat; a vessel outlet joined to a compartment
    (1D veins into the right atrium) a resistance outlet of OUTLET_R at the compartment's
    mean pressure; every Windkessel that drains into a compartment drains at that
    compartment's mean pressure instead.  Without a lumped part, the run's own network."""
    from .network import Network
    d = copy.deepcopy(res.network)
    lp = d.get("lumped")
    if not lp:
        return Network.from_dict(d)
    starts = {v["from"] for v in d["vessels"]}
    ends = {v["to"] for v in d["vessels"]}
    comps = {c["id"] for c in lp.get("compartments", [])}
    if any(v["from"] in comps or v["to"] in comps for v in d["vessels"]):
        raise NetworkError(f"{d.get('name')}: vessels that start or end at a compartment are "
                           f"not exported to svZeroDSolver")
    av = next((e for e in lp.get("elements", []) if e.get("from") == "LV"), None)
    if av is None or av.get("to") not in starts:
        raise NetworkError(f"{d.get('name')}: a closed loop exports to svZeroDSolver through "
                           f"the valve from LV into a vessel; this one has none")
    T = float(res.summary.get("period_s") or lp.get("period"))
    mean_p = lambda comp: float(np.mean(res.lumped(comp, "p")[1]))
    d["inlets"] = []
    for e in lp.get("elements", []):
        if e["from"] in comps and e["to"] in starts:
            t, Q = res.lumped(e["id"], "Q")
            t = np.asarray(t) - (t[-1] - T)              # the last beat, in (0, T]
            d["inlets"].append({"node": e["to"], "type": "flow", "period": T,
                                "waveform": {"t": np.concatenate([[0.0], t]).tolist(),
                                             "q": np.concatenate([[Q[-1]], Q]).tolist()}})
        elif e["to"] in comps and e["from"] in ends:
            d["outlets"].append({"node": e["from"], "type": "resistance", "R": OUTLET_R,
                                 "p_out": mean_p(e["to"])})
        elif (e["from"] in starts | ends) or (e["to"] in starts | ends):
            raise NetworkError(f"{d.get('name')}: lumped element {e['id']!r} joins a vessel end "
                               f"the way svZeroDSolver's export does not take (only into a "
                               f"vessel's inlet or out of its outlet)")
    for o in d["outlets"]:
        if "to" in o:
            o["p_out"] = mean_p(o.pop("to"))
    d.pop("lumped")
    d["version"] = 1
    d["name"] = suffixed(d.get("name", "network"), "_tree")
    d.setdefault("simulation", {})["plausibility_warnings"] = False
    return Network.from_dict(d)


def write_svzerod(net, path, cycles: int = 10, p_mean=None) -> Path:
    """Write the configuration to `path` (JSON); returns the path."""
    from ..files import write_atomic
    cfg = network_to_svzerod(net, cycles=cycles, p_mean=p_mean)
    write_atomic(Path(path), json.dumps(cfg, indent=1))
    return Path(path)


def beat_means(result, names) -> dict:
    """{vessel name: (mean inlet pressure [Pa], mean inlet flow [m^3/s])} over the last
    cycle of an svzerod.simulate result (a pandas DataFrame with name, time, pressure_in,
    flow_in per vessel, CGS)."""
    out = {}
    for nm in names:
        rows = result[result["name"] == nm]
        out[nm] = (float(np.mean(rows["pressure_in"])) / PA, float(np.mean(rows["flow_in"])) / M3)
    return out
