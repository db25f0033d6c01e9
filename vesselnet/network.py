"""Vessel networks: the JSON file format (version 1), its validation, and a Python builder.

Parsing and validation are kept apart from the model (``Network``) and the solver
(``Network.build_solver``): a file is checked against a JSON schema (jsonschema, so the
rules read as data), then semantically (ids, nodes, connectivity, waveforms), and every
error is a ``NetworkError`` (a ValueError) whose message names the file, the vessel, node
or field, and the value.  The format is documented field by field in docs/network-format.md.

A network is a directed multigraph (networkx): each vessel is an edge from its proximal
node to its distal node.  Nodes are where boundary conditions live: an inlet, an outlet, a
junction of two or more vessel ends, or a 1-to-1 join.
"""
from __future__ import annotations

import copy
import csv
import json
import os
from pathlib import Path

import networkx as nx
import numpy as np

from . import tubelaw, wall as walls
from .nodes import Node
from .vessel import Vessel, cell_average

FORMAT = "vesselnet-network"
VERSION = 1
MIN_CELLS = 1      # cells of a vessel meshed by dx (short vessels would otherwise set the time step)
MMHG = 133.322387415

_num = {"type": "number"}
_pos = {"type": "number", "exclusiveMinimum": 0}
_nonneg = {"type": "number", "minimum": 0}
_wall_schema = {
    "type": "object",
    "required": ["law"],
    "properties": {
        "law": {"enum": ["elastic", "sls", "kelvin_voigt", "maxwell", "second_order"]},
        "E": _pos, "E0": _pos, "Einf": _nonneg, "tau_r": _nonneg, "eta": _nonneg,
        "ratio": {"type": "number", "exclusiveMinimum": 1},
    },
    "additionalProperties": False,
}
_stiffness_schema = {
    "type": "object",
    "properties": {"beta": _pos, "K": _pos, "c0": _pos},
    "minProperties": 1, "maxProperties": 1, "additionalProperties": False,
}
_waveform_schema = {
    "type": "object",
    "properties": {
        "t": {"type": "array", "items": _num, "minItems": 1},
        "q": {"type": "array", "items": _num, "minItems": 1},
        "p": {"type": "array", "items": _num, "minItems": 1},
        "file": {"type": "string"},
        "fourier": {
            "type": "object", "required": ["a0"],
            "properties": {"a0": _num, "a": {"type": "array", "items": _num},
                           "b": {"type": "array", "items": _num}},
            "additionalProperties": False},
        "t_unit": {"enum": ["s", "ms"]},
        "q_unit": {"enum": ["m3/s", "mL/s", "L/min"]},
        "p_unit": {"enum": ["Pa", "mmHg"]},
        "scale": _num,
    },
    "additionalProperties": False,
}
SCHEMA = {
    "type": "object",
    "required": ["vessels", "inlets", "outlets"],
    "properties": {
        "format": {"const": FORMAT},
        "version": {"const": VERSION},
        "name": {"type": "string"},
        "source": {"type": ["string", "object"]},
        "blood": {"type": "object",
                  "properties": {"rho": _pos, "mu": _nonneg},
                  "additionalProperties": False},
        "defaults": {"type": "object"},
        "initial": {"type": "object", "properties": {"p": _num, "q": _num},
                    "additionalProperties": False},
        "vessels": {
            "type": "array", "minItems": 1,
            "items": {
                "type": "object",
                "required": ["id", "from", "to", "length"],
                "properties": {
                    "id": {"type": "string", "minLength": 1},
                    "from": {"type": ["string", "integer"]},
                    "to": {"type": ["string", "integer"]},
                    "length": _pos,
                    "radius": _pos, "radius_distal": _pos,
                    "area": _pos, "area_distal": _pos,
                    "thickness": _pos, "thickness_distal": _pos,
                    "kind": {"enum": ["artery", "vein"]},
                    "m": _pos, "n": {"type": "number", "minimum": -2, "maximum": 0},
                    "wall": _wall_schema,
                    "stiffness": _stiffness_schema,
                    "p0": _num,
                    "gamma": {"type": "number", "exclusiveMinimum": -2},
                    "poisson": {"type": "number", "minimum": 0, "exclusiveMaximum": 1},
                    "ncells": {"type": "integer", "minimum": 1},
                    "dx": _pos,
                    "comment": {"type": "string"},
                },
                "additionalProperties": False,
            },
        },
        "inlets": {
            "type": "array", "minItems": 1,
            "items": {
                "type": "object",
                "required": ["node", "period"],
                "properties": {
                    "node": {"type": ["string", "integer"]},
                    "type": {"enum": ["flow", "pressure"]},
                    "period": _pos,
                    "waveform": _waveform_schema,
                    "comment": {"type": "string"},
                },
                "additionalProperties": False,
            },
        },
        "outlets": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["node", "type"],
                "properties": {
                    "node": {"type": ["string", "integer"]},
                    "type": {"enum": ["rcr", "resistance", "reflection"]},
                    "R1": _pos, "R2": _pos, "C": _pos, "R": _pos,
                    "Rt": {"type": "number", "minimum": -1, "maximum": 1},
                    "p_out": _num,
                    "comment": {"type": "string"},
                },
                "additionalProperties": False,
            },
        },
        "junctions": {
            "type": "array",
            "items": {
                "type": "object", "required": ["node"],
                "properties": {"node": {"type": ["string", "integer"]},
                               "pressure": {"enum": ["total", "static"]},
                               "coupling": {"enum": ["riemann", "face"]}},
                "additionalProperties": False,
            },
        },
        "probes": {
            "type": "array",
            "items": {
                "type": "object", "required": ["vessel", "s"],
                "properties": {"name": {"type": "string"}, "vessel": {"type": "string"},
                               "s": {"type": "number", "minimum": 0, "maximum": 1}},
                "additionalProperties": False,
            },
        },
        "simulation": {
            "type": "object",
            "properties": {"cycles": {"type": "integer", "minimum": 1},
                           "sample_rate": _pos, "cfl": {"type": "number", "exclusiveMinimum": 0,
                                                        "maximum": 1},
                           "periodic_tol_mmHg": _pos, "dx": _pos},
            "additionalProperties": False,
        },
    },
    "additionalProperties": False,
}
RCR_FIELDS = ("R1", "R2", "C")
VESSEL_DEFAULTS = {"kind": "artery", "p0": 0.0, "gamma": 9.0, "wall": None}


class NetworkError(ValueError):
    """Invalid network input; the message names the file, the item and the field."""


def _where(path) -> str:
    return f"{path}: " if path else ""


# ============================================================================ model
class Network:
    """A vessel network: a networkx MultiDiGraph plus inlets, outlets, probes and blood.

    Build it from a file (:func:`load_network`), from a dict (:meth:`from_dict`), or
    piece by piece::

        net = Network(name="bifurcation", rho=1060, mu=0.0)
        net.add_vessel("parent", "in", "j", length=0.2, radius=0.01, thickness=1e-3,
                       wall={"law": "elastic", "E": 4e5})
        ...
        net.add_inlet("in", period=1.0, t=[...], q=[...])
        net.add_outlet("out1", "rcr", R1=..., R2=..., C=...)
    """

    def __init__(self, name="network", *, rho=1060.0, mu=0.0, source=None, path=None):
        self.data = {"format": FORMAT, "version": VERSION, "name": name,
                     "blood": {"rho": rho, "mu": mu}, "vessels": [], "inlets": [], "outlets": [],
                     "junctions": [], "probes": []}
        if source is not None:
            self.data["source"] = source
        self.path = path
        self._validated = None

    # ---------------------------------------------------------------- building
    def _add(self, section, item):
        """Append an item to a section of the description; the next use validates again."""
        self.data[section].append(item)
        self._validated = None
        return self

    def add_vessel(self, id, from_node, to_node, *, length, **fields):
        v = {"id": id, "from": from_node, "to": to_node, "length": length}
        v.update({k: val for k, val in fields.items() if val is not None})
        return self._add("vessels", v)

    def add_inlet(self, node, *, period, t=None, q=None, p=None, file=None, fourier=None,
                  type="flow", **units):
        wf = {}
        for key, val in (("t", t), ("q", q), ("p", p), ("file", file), ("fourier", fourier)):
            if val is not None:
                wf[key] = list(map(float, val)) if key in "tqp" else val
        wf.update(units)
        return self._add("inlets", {"node": node, "type": type, "period": period, "waveform": wf})

    def add_outlet(self, node, type="rcr", **params):
        return self._add("outlets", {"node": node, "type": type, **params})

    def add_junction(self, node, *, pressure="total", coupling=None):
        j = {"node": node, "pressure": pressure}
        if coupling:
            j["coupling"] = coupling
        return self._add("junctions", j)

    def add_probe(self, vessel, s, name=None):
        pr = {"vessel": vessel, "s": s}
        if name:
            pr["name"] = name
        return self._add("probes", pr)

    @classmethod
    def from_dict(cls, data, path=None) -> "Network":
        net = cls.__new__(cls)
        net.data = copy.deepcopy(data)
        for key in ("vessels", "inlets", "outlets", "junctions", "probes"):
            net.data.setdefault(key, [])
        net.path = path
        net._validated = None
        net.validate()
        return net

    @classmethod
    def from_graph(cls, G, *, inlets, outlets, name="network", rho=1060.0, mu=0.0, probes=()):
        """From a networkx (Multi)DiGraph whose edges carry the vessel fields (id, length,
        radius, ...) as attributes; inlets/outlets/probes as lists of dicts of this format."""
        net = cls(name, rho=rho, mu=mu)
        for u, w, attrs in G.edges(data=True):
            a = dict(attrs)
            vid = a.pop("id", f"{u}-{w}")
            net.add_vessel(vid, u, w, **a)
        net.data["inlets"] = [dict(i) for i in inlets]
        net.data["outlets"] = [dict(o) for o in outlets]
        net.data["probes"] = [dict(p) for p in probes]
        return net

    def to_dict(self) -> dict:
        return copy.deepcopy(self.data)

    def save(self, path):
        write_atomic(path, json.dumps(self.data, indent=1))

    # ---------------------------------------------------------------- validation
    def validate(self) -> "Network":
        if self._validated is None:
            self._validated = _validate(self.data, self.path)
        return self

    @property
    def graph(self) -> nx.MultiDiGraph:
        return self.validate()._validated["graph"]

    @property
    def vessel_ids(self):
        return [v["id"] for v in self.data["vessels"]]

    @property
    def period(self) -> float:
        return self.validate()._validated["period"]

    @property
    def name(self) -> str:
        return self.data.get("name", "network")

    def vessel(self, vid) -> dict:
        return self.validate()._validated["vessels"][self.vessel_ids.index(vid)]

    def summary(self) -> dict:
        """Counts of vessels, nodes by role, cells (after meshing)."""
        val = self.validate()._validated
        roles = {}
        for nd in val["nodes"].values():
            roles[nd["role"]] = roles.get(nd["role"], 0) + 1
        return {"vessels": len(val["vessels"]), "nodes": roles,
                "cells": int(sum(v["ncells"] for v in val["vessels"])),
                "period": val["period"]}

    # ---------------------------------------------------------------- solver
    def build_solver(self, *, cfl=None, dx=None, arch=None, mode="auto", **kw):
        """The Solver for this network (vessels, joins and boundary nodes) at rest."""
        from .solver import Solver
        sim = self.data.get("simulation", {})
        cfl = cfl if cfl is not None else sim.get("cfl", 0.9)
        vessels, joins, nodes = self.build_parts(dx=dx)
        return Solver(vessels, joins=joins, nodes=nodes, cfl=cfl, arch=arch, mode=mode, **kw)

    def build_parts(self, *, dx=None, prefix=""):
        """(vessels, joins, nodes) for the solver; vessel and node names get `prefix`
        (ensemble.stack puts several networks side by side)."""
        val = self.validate()._validated
        vessels = [_make_vessel(v, self.data, dx=dx) for v in val["vessels"]]
        if prefix:
            for v in vessels:
                v.name = prefix + v.name
        index = {v["id"]: k for k, v in enumerate(val["vessels"])}
        joins, nodes = [], []
        for name, nd in val["nodes"].items():
            ends = [(index[vid], side) for vid, side in nd["ends"]]
            role = nd["role"]
            if role == "join":
                (a, sa), (b, sb) = ends
                joins.append((a, b) if sa > 0 else (b, a))
            elif role == "junction":
                nodes.append(Node(prefix + str(name), "junction", ends, static=nd.get("static", False)))
            elif role == "inlet":
                inl = nd["inlet"]
                nodes.append(Node(prefix + str(name), inl["type"], ends, period=inl["period"],
                                  wave_t=inl["t"], wave_v=inl["v"]))
            elif role == "outlet":
                o = nd["outlet"]
                kind = {"rcr": "rcr", "resistance": "resistance", "reflection": "reflection"}[o["type"]]
                nodes.append(Node(prefix + str(name), kind, ends, R1=o.get("R1", o.get("R", 0.0)),
                                  R2=o.get("R2", 0.0), C=o.get("C", 0.0), p_out=o.get("p_out", 0.0),
                                  Rt=o.get("Rt", 0.0)))
        return vessels, joins, nodes


# ============================================================================ loading
def load_network(path) -> Network:
    """Read and validate a network file; raises NetworkError naming the file and field."""
    path = Path(path)
    if not path.exists():
        raise NetworkError(f"{path}: no such file")
    try:
        text = path.read_text()
    except OSError as exc:
        raise NetworkError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise NetworkError(f"{path}: invalid JSON at line {exc.lineno} column {exc.colno}: "
                           f"{exc.msg}") from None
    return Network.from_dict(data, path=path)


def _schema_path(data, err) -> str:
    """'vessels[3] (aorta).length' for a jsonschema error."""
    parts = []
    node = data
    for p in err.absolute_path:
        if isinstance(p, int):
            label = f"[{p}]"
            try:
                item = node[p]
                if isinstance(item, dict) and ("id" in item or "node" in item):
                    label += f" ({item.get('id', item.get('node'))})"
            except (IndexError, KeyError, TypeError):
                pass
            parts.append(label)
        else:
            parts.append(("." if parts else "") + str(p))
        try:
            node = node[p]
        except (IndexError, KeyError, TypeError):
            node = None
    return "".join(parts) or "top level"


def _schema_check(data, path):
    import jsonschema
    if not isinstance(data, dict):
        raise NetworkError(f"{_where(path)}a network file must hold a JSON object, got "
                           f"{type(data).__name__}")
    validator = jsonschema.Draft202012Validator(SCHEMA)
    errors = sorted(validator.iter_errors(data), key=lambda e: list(map(str, e.absolute_path)))
    if errors:
        # the most specific error first: deepest path
        err = max(errors, key=lambda e: len(e.absolute_path))
        where = _schema_path(data, err)
        msg = err.message
        if err.validator == "required":
            msg = msg.replace("is a required property", "is missing (required)")
        elif err.validator == "additionalProperties":
            msg = "unknown field: " + msg.split("(")[-1].rstrip(")")
        raise NetworkError(f"{_where(path)}{where}: {msg}")


def _validate(data, path) -> dict:
    _schema_check(data, path)
    W = _where(path)
    defaults = data.get("defaults", {})
    vessels = []
    seen = {}
    for k, raw in enumerate(data["vessels"]):
        v = dict(VESSEL_DEFAULTS)
        v.update({kk: vv for kk, vv in defaults.items() if kk in SCHEMA["properties"]["vessels"]["items"]["properties"]})
        v.update(raw)
        vid = v["id"]
        if vid in seen:
            raise NetworkError(f"{W}vessels[{k}]: duplicated id {vid!r} (also vessels[{seen[vid]}])")
        seen[vid] = k
        pre = f"{W}vessel {vid!r}"
        if v["from"] == v["to"]:
            raise NetworkError(f"{pre}: from and to are the same node {v['from']!r}")
        if ("radius" in v) == ("area" in v):
            raise NetworkError(f"{pre}: give exactly one of radius or area (lumen at the "
                               f"reference pressure p0)")
        if "radius_distal" in v and "radius" not in v or "area_distal" in v and "area" not in v:
            raise NetworkError(f"{pre}: a distal radius/area needs the proximal one of the same kind")
        if "stiffness" not in v:
            if v["wall"] is None:
                raise NetworkError(f"{pre}: wall is missing (give wall with its moduli and a "
                                   f"thickness, or a stiffness)")
            if "thickness" not in v:
                raise NetworkError(f"{pre}: thickness is missing (needed to turn the wall "
                                   f"moduli into a stiffness; or give stiffness)")
        if "stiffness" in v and "beta" in v["stiffness"] and (v.get("m", 0.5), v.get("n", 0.0)) != (0.5, 0.0) \
                and v["kind"] == "vein":
            raise NetworkError(f"{pre}: stiffness.beta is defined for the arterial law only")
        try:
            _wall_law(v.get("wall"), vid)
        except ValueError as exc:
            raise NetworkError(f"{pre}: wall: {exc}") from None
        vessels.append(v)

    G = nx.MultiDiGraph()
    for v in vessels:
        G.add_edge(v["from"], v["to"], key=v["id"], id=v["id"])
    nodes = {n: {"ends": [], "role": None} for n in G.nodes}
    for v in vessels:
        nodes[v["to"]]["ends"].append((v["id"], +1))
        nodes[v["from"]]["ends"].append((v["id"], -1))

    def node_ref(kind, k, item):
        n = item["node"]
        if n not in nodes:
            raise NetworkError(f"{W}{kind}[{k}]: unknown node {n!r} (no vessel starts or ends there)")
        if nodes[n]["role"] is not None:
            raise NetworkError(f"{W}{kind}[{k}]: node {n!r} already has a {nodes[n]['role']}")
        if len(nodes[n]["ends"]) != 1 and kind != "junctions":
            raise NetworkError(f"{W}{kind}[{k}]: node {n!r} joins {len(nodes[n]['ends'])} vessel "
                               f"ends; a boundary condition needs a node with exactly one")
        return n

    periods = []
    base = Path(path).parent if path else Path(".")
    for k, inl in enumerate(data["inlets"]):
        n = node_ref("inlets", k, inl)
        typ = inl.get("type", "flow")
        t, val = _waveform(inl.get("waveform"), typ, inl["period"], f"{W}inlets[{k}] (node {n!r})", base)
        nodes[n]["role"] = "inlet"
        nodes[n]["inlet"] = {"type": typ, "period": float(inl["period"]), "t": t, "v": val}
        periods.append(float(inl["period"]))
    if len(set(periods)) > 1:
        raise NetworkError(f"{W}inlets: all inlets must share one period, got {sorted(set(periods))}")
    for k, o in enumerate(data["outlets"]):
        n = node_ref("outlets", k, o)
        need = {"rcr": RCR_FIELDS, "resistance": ("R",), "reflection": ("Rt",)}[o["type"]]
        for f in need:
            if f not in o:
                raise NetworkError(f"{W}outlets[{k}] (node {n!r}): {o['type']} outlet needs {f}")
        nodes[n]["role"] = "outlet"
        nodes[n]["outlet"] = dict(o)
    for k, j in enumerate(data.get("junctions", [])):
        n = node_ref("junctions", k, j)
        if len(nodes[n]["ends"]) < 2:
            raise NetworkError(f"{W}junctions[{k}]: node {n!r} has a single vessel end; it needs "
                               f"an inlet or an outlet, not a junction")
        nodes[n]["static"] = j.get("pressure", "total") == "static"
        nodes[n]["coupling"] = j.get("coupling")
    # remaining nodes: junctions (or joins) by default; free ends are errors
    vmap = {v["id"]: v for v in vessels}
    for n, nd in nodes.items():
        if nd["role"] is not None:
            continue
        ends = nd["ends"]
        if len(ends) == 1:
            vid, side = ends[0]
            raise NetworkError(f"{W}node {n!r}: the {'outlet' if side > 0 else 'inlet'} of vessel "
                               f"{vid!r} ends there with no boundary condition (add an inlet or "
                               f"an outlet for node {n!r})")
        if len(ends) == 2 and sorted(s for _, s in ends) == [-1, 1] and nd.get("coupling") != "riemann":
            a, b = (vmap[e[0]] for e in ends)
            same_law = _law_exponents(a) == _law_exponents(b)
            if same_law or nd.get("coupling") == "face":
                if not same_law:
                    raise NetworkError(f"{W}junctions: node {n!r}: coupling 'face' needs vessels with "
                                       f"the same tube law")
                nd["role"] = "join"
                continue
        nd["role"] = "junction"
        nd.setdefault("static", False)
    # connectivity: every connected piece needs an inlet
    if not data["inlets"]:
        raise NetworkError(f"{W}inlets: the network has no inlet")
    for comp in nx.weakly_connected_components(G):
        if not any(nodes[n]["role"] == "inlet" for n in comp):
            ids = sorted({e[2] for e in G.subgraph(comp).edges(keys=True)})
            raise NetworkError(f"{W}vessel {ids[0]!r} is disconnected from every inlet "
                               f"(its part of the network: {', '.join(map(repr, ids[:5]))}"
                               f"{' ...' if len(ids) > 5 else ''})")
    vid_set = {v["id"] for v in vessels}
    for k, pr in enumerate(data.get("probes", [])):
        if pr["vessel"] not in vid_set:
            raise NetworkError(f"{W}probes[{k}]: unknown vessel {pr['vessel']!r}")
    # mesh: cells per vessel
    sim_dx = data.get("simulation", {}).get("dx")
    for v in vessels:
        if "ncells" not in v:
            dx = v.get("dx", sim_dx)
            v["ncells"] = max(MIN_CELLS, int(np.ceil(v["length"] / dx - 1e-9))) if dx else \
                max(MIN_CELLS, int(np.ceil(v["length"] / 0.01 - 1e-9)))
    return {"vessels": vessels, "graph": G, "nodes": nodes,
            "period": periods[0] if periods else None}


def _law_exponents(v):
    m, n = tubelaw.exponents(v["kind"])
    return (v.get("m", m), v.get("n", n))


def _wall_law(w, vid):
    """WallLaw from a wall dict (elastic with unit modulus when only a stiffness is given)."""
    if w is None:
        return walls.elastic(1.0)
    law = w["law"]
    f = {k: val for k, val in w.items() if k != "law"}

    def need(*names):
        for nm in names:
            if nm not in f:
                raise ValueError(f"{law} law needs {nm}")
    if law == "elastic":
        need("E")
        return walls.elastic(f["E"])
    if law == "sls":
        need("E0", "Einf")
        if ("tau_r" in f) == ("eta" in f):
            raise ValueError("sls law needs exactly one of tau_r or eta")
        return walls.sls(f["E0"], f["Einf"], f.get("tau_r"), eta=f.get("eta"))
    if law == "maxwell":
        need("E0", "eta")
        return walls.maxwell(f["E0"], f["eta"])
    if law == "kelvin_voigt":
        need("E", "eta")
        return walls.kelvin_voigt(f["E"], f["eta"], f.get("ratio", 625.0))
    if law == "second_order":
        need("E0", "Einf", "eta")
        return walls.second_order(f["E0"], f["Einf"], f["eta"], f.get("ratio", 625.0))
    raise ValueError(f"unknown law {law!r}")


def _make_vessel(v, data, dx=None) -> Vessel:
    """A solver Vessel from a validated vessel dict (SI units), at rest."""
    blood = data.get("blood", {})
    rho = float(blood.get("rho", 1060.0))
    mu = float(blood.get("mu", 0.0))
    L = float(v["length"])
    N = int(v["ncells"]) if dx is None else max(MIN_CELLS, int(np.ceil(L / dx - 1e-9)))
    if "radius" in v:
        r0, r1 = v["radius"], v.get("radius_distal", v["radius"])
        A0 = cell_average(lambda x: np.pi * (r0 + (r1 - r0) * x / L) ** 2, L, N)
    else:
        a0, a1 = v["area"], v.get("area_distal", v["area"])
        A0 = cell_average(lambda x: a0 + (a1 - a0) * x / L, L, N)
    m0, n0 = _law_exponents(v)
    law = _wall_law(v.get("wall"), v["id"])
    if "poisson" in v:        # thin-wall law with Poisson ratio nu: K = E h0 / (R0 (1 - nu^2))
        f = 1.0 / (1.0 - float(v["poisson"]) ** 2)
        law = walls.WallLaw(np.asarray(law.E0) * f, np.asarray(law.Einf) * f, law.tau_r, law.law)
    kw = dict(length=L, ncells=N, A0=A0, wall=law, kind=v["kind"], p0=float(v["p0"]), rho=rho,
              mu=mu, gamma=float(v["gamma"]), name=v["id"], m=m0, n=n0)
    if "stiffness" in v:
        st = v["stiffness"]
        if "beta" in st:        # p = p0 + beta (sqrt(A) - sqrt(A0)):  K = beta sqrt(A0)
            Kinf = st["beta"] * np.sqrt(A0)
        elif "K" in st:
            Kinf = np.full(N, float(st["K"]))
        else:                   # c0^2 = K (m - n) / rho at A = A0
            Kinf = np.full(N, rho * st["c0"] ** 2 / (m0 - n0))
        ratio = float(np.max(np.asarray(law.E0) / np.maximum(np.asarray(law.Einf), 1e-300))) \
            if np.all(np.asarray(law.Einf) > 0) else None
        if ratio is None:
            raise NetworkError(f"vessel {v['id']!r}: a direct stiffness needs a wall law with "
                               f"Einf > 0 (the ratio E0/Einf scales it)")
        kw.update(K0=Kinf * ratio, Kinf=Kinf)
    else:
        h0, h1 = v["thickness"], v.get("thickness_distal", v["thickness"])
        kw["h0"] = cell_average(lambda x: h0 + (h1 - h0) * x / L, L, N)
    init = data.get("initial", {})
    if "p" in init:
        vv = Vessel(**kw)
        b = vv.build()
        A = tubelaw.area_from_pressure(np.full(N, float(init["p"])), b["A0"], b["Kinf"], b["p0"],
                                       b["m"], b["n"])
        kw["A"] = A
        kw["p"] = np.full(N, float(init["p"]))
    if "q" in init:
        kw["q"] = float(init["q"])
    return Vessel(**kw)


# ============================================================================ waveforms
_T_UNIT = {"s": 1.0, "ms": 1e-3}
_Q_UNIT = {"m3/s": 1.0, "mL/s": 1e-6, "L/min": 1e-3 / 60.0}
_P_UNIT = {"Pa": 1.0, "mmHg": MMHG}


def _waveform(wf, typ, period, where, base):
    """(t [s], value [SI]) samples of one period, from inline samples, a CSV file or a
    Fourier series."""
    if wf is None:
        raise NetworkError(f"{where}: waveform is missing")
    key = "q" if typ == "flow" else "p"
    other = "p" if key == "q" else "q"
    if other in wf:
        raise NetworkError(f"{where}: a {typ} inlet takes waveform.{key}, not waveform.{other}")
    sources = [s for s in ("file", "fourier") if s in wf] + (["samples"] if "t" in wf or key in wf else [])
    if len(sources) != 1:
        raise NetworkError(f"{where}: waveform needs exactly one of t/{key} samples, file or "
                           f"fourier, got {sources or 'none'}")
    vscale = (_Q_UNIT[wf.get("q_unit", "m3/s")] if key == "q" else _P_UNIT[wf.get("p_unit", "Pa")])
    vscale *= float(wf.get("scale", 1.0))
    tscale = _T_UNIT[wf.get("t_unit", "s")]
    if sources[0] == "fourier":
        fo = wf["fourier"]
        a, b = np.asarray(fo.get("a", []), float), np.asarray(fo.get("b", []), float)
        if len(a) != len(b):
            raise NetworkError(f"{where}: fourier a and b must have the same length, got "
                               f"{len(a)} and {len(b)}")
        t = np.linspace(0.0, period, 1000, endpoint=False)
        k = np.arange(1, len(a) + 1)[:, None]
        w = 2 * np.pi * k * t / period
        v = fo["a0"] + np.sum(a[:, None] * np.cos(w) + b[:, None] * np.sin(w), axis=0)
        return t, v * vscale
    if sources[0] == "file":
        fpath = Path(wf["file"])
        if not fpath.is_absolute():
            fpath = base / fpath
        t, v = _read_csv(fpath, where)
    else:
        if "t" not in wf or key not in wf:
            raise NetworkError(f"{where}: waveform samples need both t and {key}")
        t, v = np.asarray(wf["t"], float), np.asarray(wf[key], float)
        if len(t) != len(v):
            raise NetworkError(f"{where}: waveform t has {len(t)} samples but {key} has {len(v)}")
    t = t * tscale
    v = v * vscale
    if len(t) > 1 and np.any(np.diff(t) <= 0):
        i = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
        raise NetworkError(f"{where}: waveform times must increase, got t[{i}] = {float(t[i])!r} s "
                           f"after {float(t[i - 1])!r} s")
    if t[0] < -1e-12 or t[-1] > period * (1 + 1e-9):
        raise NetworkError(f"{where}: waveform times must lie in [0, period = {period} s], got "
                           f"[{t[0]}, {t[-1]}] s")
    if len(t) > 1 and abs(t[-1] - period) <= 1e-9 * period:
        # a closing sample at t = period repeats t = 0 (periodic): drop it
        t, v = t[:-1], v[:-1]
    return np.maximum(t, 0.0), v


def _read_csv(fpath, where):
    """Two numeric columns (t, value); an optional header line; comments start with #."""
    if not fpath.exists():
        raise NetworkError(f"{where}: waveform file {str(fpath)!r} does not exist")
    rows = []
    with open(fpath, newline="") as fh:
        sample = fh.read(2048)
        fh.seek(0)
        delim = "," if "," in sample else None
        reader = csv.reader(fh, delimiter=",") if delim else (line.split() for line in fh)
        for lineno, row in enumerate(reader, 1):
            row = [c.strip() for c in row if c.strip() != ""]
            if not row or row[0].startswith("#"):
                continue
            try:
                vals = [float(c) for c in row]
            except ValueError:
                if not rows and lineno == 1 or not rows:
                    continue     # header
                raise NetworkError(f"{where}: waveform file {str(fpath)!r} line {lineno}: "
                                   f"non-numeric value in {row!r}") from None
            if len(vals) != 2:
                raise NetworkError(f"{where}: waveform file {str(fpath)!r} line {lineno}: expected "
                                   f"2 columns (t, value), got {len(vals)}")
            rows.append(vals)
    if not rows:
        raise NetworkError(f"{where}: waveform file {str(fpath)!r} holds no samples")
    arr = np.asarray(rows)
    return arr[:, 0], arr[:, 1]


# ============================================================================ output helpers
def write_atomic(path, text_or_bytes):
    """Write a file so that readers never see it half-written (temp file + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    mode = "wb" if isinstance(text_or_bytes, bytes) else "w"
    with open(tmp, mode) as fh:
        fh.write(text_or_bytes)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
