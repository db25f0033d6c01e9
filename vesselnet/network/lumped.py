"""The `lumped` section of a network file (format version 2): 0D compartments and
elements, checked and converted to SI (model/lumped.py has the equations).

    "lumped": {"units": "mmHg-mL", "period": 0.8, "closed": true,
               "compartments": [{"id": "LV", "type": "chamber", "EA": ..., "V": ...}, ...],
               "elements": [{"id": "AV", "type": "valve", "from": "LV", "to": "root"}, ...]}

An element's `from` / `to` is a compartment id or a network node where exactly one vessel
end lies (the 1D coupling).  docs/network-format.md documents every field.
"""
from __future__ import annotations

from ..model.lumped import VALVE_STEEPNESS, Compartment, Element
from ..units import MMHG
from .errors import NetworkError

ML = 1e-6
# factor to SI of each quantity, per unit system of the section
UNITS = {
    "SI": {"p": 1.0, "V": 1.0, "C": 1.0, "R": 1.0, "L": 1.0, "E": 1.0, "Q": 1.0, "k": 1.0,
           "B": 1.0},
    "mmHg-mL": {"p": MMHG, "V": ML, "C": ML / MMHG, "R": MMHG / ML, "L": MMHG / ML,
                "E": MMHG / ML, "Q": ML, "k": 1.0 / MMHG, "B": MMHG / ML ** 2},
}
FIELD_QUANTITY = {"C": "C", "V0": "V", "V": "V", "p": "p", "EA": "E", "EB": "E", "R": "R",
                  "L": "L", "Rmin": "R", "Rmax": "R", "Q": "Q", "steepness": "k", "B": "B"}


def _si(item, key, units, default=None):
    val = item.get(key, default)
    if val is None:
        return None
    return float(val) * UNITS[units][FIELD_QUANTITY[key]] if key in FIELD_QUANTITY else float(val)


def validate_lumped(data, nodes, W) -> dict | None:
    """The checked lumped section: {"compartments": [Compartment], "elements": [Element],
    "period", "closed", "attached": {node: element index}, "drains": {node: compartment}};
    marks attached nodes with role "lumped".  None without a lumped section."""
    sec = data.get("lumped")
    drains = {o["node"]: o["to"] for o in data.get("outlets", []) if "to" in o}
    if sec is None:
        if drains:
            node, comp = next(iter(drains.items()))
            raise NetworkError(f"{W}outlets (node {node!r}): to {comp!r} needs a lumped section "
                               f"with that compartment")
        return None
    units = sec.get("units", "SI")
    period = sec.get("period")
    comps, index = [], {}
    for k, c in enumerate(sec["compartments"]):
        pre = f"{W}lumped.compartments[{k}] ({c['id']})"
        if c["id"] in index:
            raise NetworkError(f"{pre}: duplicated id {c['id']!r}")
        if c["id"] in nodes:
            raise NetworkError(f"{pre}: id {c['id']!r} is also a network node; give the "
                               f"compartment another name")
        V0 = _si(c, "V0", units, 0.0)
        if V0 < 0:
            raise NetworkError(f"{pre}.V0: must be >= 0, got {c['V0']!r}")
        if c["type"] == "compliance":
            if "C" not in c or not c["C"] > 0:
                raise NetworkError(f"{pre}.C: a compliance needs C > 0, got {c.get('C')!r}")
            C = _si(c, "C", units)
            if ("V" in c) == ("p" in c):
                raise NetworkError(f"{pre}: give exactly one initial value, V or p")
            V = _si(c, "V", units) if "V" in c else V0 + C * _si(c, "p", units)
            comp = Compartment(c["id"], "compliance", V=V, V0=V0, C=C)
        else:
            for key in ("EA", "EB", "tC", "TC", "TR", "V"):
                if key not in c:
                    raise NetworkError(f"{pre}: a chamber needs {key}")
            if not c["EB"] > 0:
                raise NetworkError(f"{pre}.EB: the passive elastance must be > 0, got {c['EB']!r}")
            if c["EA"] < 0:
                raise NetworkError(f"{pre}.EA: must be >= 0, got {c['EA']!r}")
            for key in ("TC", "TR"):
                if not c[key] > 0:
                    raise NetworkError(f"{pre}.{key}: must be > 0 [s], got {c[key]!r}")
            if period is None:
                raise NetworkError(f"{W}lumped.period: a chamber needs the beat length [s]")
            if c["TC"] + c["TR"] > period:
                raise NetworkError(f"{pre}: TC + TR = {c['TC'] + c['TR']} s exceeds the beat "
                                   f"(lumped.period = {period} s)")
            comp = Compartment(c["id"], "chamber", V=_si(c, "V", units), V0=V0,
                               EA=_si(c, "EA", units), EB=_si(c, "EB", units), tC=float(c["tC"]),
                               TC=float(c["TC"]), TR=float(c["TR"]), period=float(period))
        if comp.V < 0:
            raise NetworkError(f"{pre}: the initial volume is negative ({comp.V!r} m^3)")
        index[c["id"]] = k
        comps.append(comp)

    elems, names, attached = [], set(), {}
    flows_in = {c.name: 0 for c in comps}
    flows_out = {c.name: 0 for c in comps}
    for k, e in enumerate(sec.get("elements", [])):
        pre = f"{W}lumped.elements[{k}] ({e['id']})"
        if e["id"] in names:
            raise NetworkError(f"{pre}: duplicated id {e['id']!r}")
        names.add(e["id"])
        a, b = e["from"], e["to"]
        if a == b:
            raise NetworkError(f"{pre}: from and to are the same, {a!r}")
        at_node = []
        for side, ref in (("from", a), ("to", b)):
            if ref in index:
                continue
            if ref not in nodes:
                raise NetworkError(f"{pre}.{side}: {ref!r} is neither a compartment nor a network node")
            nd = nodes[ref]
            if len(nd["ends"]) != 1:
                raise NetworkError(f"{pre}.{side}: node {ref!r} joins {len(nd['ends'])} vessel ends; "
                                   f"a lumped element attaches to a node with exactly one")
            if ref in attached:
                raise NetworkError(f"{pre}.{side}: the vessel end at node {ref!r} is already "
                                   f"attached to element {elems[attached[ref]].name!r}")
            if nd["role"] is not None:
                raise NetworkError(f"{pre}.{side}: node {ref!r} already has a {nd['role']}")
            at_node.append(ref)
        if len(at_node) == 2:
            raise NetworkError(f"{pre}: joins two vessel ends ({a!r}, {b!r}); join vessels at a "
                               f"node instead")
        typ = e["type"]
        if typ == "link" and not at_node:
            raise NetworkError(f"{pre}: a link joins a vessel end to a compartment; use a "
                               f"resistor between two compartments")
        if typ != "rl":
            for key in ("B", "one_way"):
                if key in e:
                    raise NetworkError(f"{pre}.{key}: only an rl element has {key}")
        if e.get("B", 0.0) < 0:
            raise NetworkError(f"{pre}.B: the Bernoulli loss must be >= 0, got {e['B']!r}")
        law = e.get("law", "diode" if at_node else "smooth")
        need = {"resistor": ("R",), "rl": ("R", "L"), "valve": ("Rmin",) if law == "ideal"
                else ("Rmin", "Rmax"), "link": ()}[typ]
        for key in need:
            if key not in e or not e[key] > 0:
                raise NetworkError(f"{pre}.{key}: must be > 0, got {e.get(key)!r}")
        if typ == "valve" and law != "ideal" and not e["Rmax"] > e["Rmin"]:
            raise NetworkError(f"{pre}.Rmax: must exceed Rmin ({e['Rmin']!r}), got {e['Rmax']!r}")
        if typ == "valve" and at_node and law == "smooth":
            raise NetworkError(f"{pre}.law: a valve at a vessel end uses the 'diode' law "
                               f"(Rmin forward, Rmax backward) or the 'ideal' one (no "
                               f"backflow), got {law!r}")
        el = Element(e["id"], typ, a, b, R=_si(e, "R", units, 0.0), L=_si(e, "L", units, 0.0),
                     Rmin=_si(e, "Rmin", units, 0.0), Rmax=_si(e, "Rmax", units, 0.0), law=law,
                     steepness=_si(e, "steepness", units, None) or VALVE_STEEPNESS,
                     Q=_si(e, "Q", units, 0.0), B=_si(e, "B", units, 0.0),
                     one_way=bool(e.get("one_way", False)))
        for ref in at_node:
            attached[ref] = len(elems)
            nodes[ref]["role"] = "lumped"
            nodes[ref]["lumped"] = len(elems)
        if a in flows_out:
            flows_out[a] += 1
        if b in flows_in:
            flows_in[b] += 1
        elems.append(el)
    for node, comp in drains.items():
        if comp not in index:
            raise NetworkError(f"{W}outlets (node {node!r}).to: unknown compartment {comp!r}")
        flows_in[comp] += 1
    for c in comps:
        if flows_in[c.name] + flows_out[c.name] == 0:
            raise NetworkError(f"{W}lumped.compartments[{index[c.name]}] ({c.name}): no element "
                               f"or outlet connects it")
    closed = bool(sec.get("closed", False))
    if closed:
        if data.get("inlets"):
            raise NetworkError(f"{W}lumped.closed: a closed loop has no inlets (the heart drives "
                               f"it), got {len(data['inlets'])}")
        for o in data.get("outlets", []):
            if "to" not in o:
                raise NetworkError(f"{W}outlets (node {o['node']!r}): drains to a fixed pressure in "
                                   f"a closed loop; give 'to': a compartment")
        for c in comps:
            for what, count in (("into", flows_in), ("out of", flows_out)):
                if count[c.name] == 0:
                    raise NetworkError(f"{W}lumped.compartments[{index[c.name]}] ({c.name}): "
                                       f"nothing flows {what} it, but lumped.closed is true "
                                       f"(the loop is open there)")
    return {"compartments": comps, "elements": elems, "period": period, "closed": closed,
            "attached": attached, "drains": drains, "units": units}


def lumped_nodes(lp: dict, nodes: list, coupled: dict, prefix: str = "") -> None:
    """Append the lumped items to the solver's `nodes` (model/nodes.py kinds compartment,
    element, coupled): compartments after the network's nodes, then the 0D-0D elements;
    the placeholders at the positions in `coupled` ({position: (node name, its ends)})
    become the elements that join a vessel end, and RCR nodes' drain names become
    indices."""
    from ..model.nodes import Node
    where = {}
    for c in lp["compartments"]:
        where[c.name] = len(nodes)
        law = {"law": c.kind, "V0": c.V0, "y0": c.V}
        if c.kind == "chamber":
            law.update(EA=c.EA, EB=c.EB, tC=c.tC, TC=c.TC, TR=c.TR, period=c.period, C=1.0)
        else:
            law["C"] = c.C
        nodes.append(Node(prefix + c.name, "compartment", [], lump=law))
    by_node = {name: pos for pos, (name, _e) in coupled.items()}
    for e in lp["elements"]:
        law = {"law": e.law if e.kind == "valve" else e.kind, "R": e.R, "L": e.L,
               "Rmin": e.Rmin, "Rmax": e.Rmax, "k": e.steepness, "y0": e.Q, "B": e.B,
               "one_way": e.one_way}
        if e.a in by_node or e.b in by_node:
            pos = by_node.get(e.a, by_node.get(e.b))
            comp = e.b if e.a in by_node else e.a
            law.update(a=where[comp], dir=1 if e.a in by_node else -1)
            nodes[pos] = Node(prefix + e.name, "coupled", coupled[pos][1], lump=law)
        else:
            law.update(a=where[e.a], b=where[e.b])
            nodes.append(Node(prefix + e.name, "element", [], lump=law))
    for nd in nodes:
        if nd.kind == "rcr" and isinstance(nd.drain, str):
            nd.drain = where[nd.drain]
