"""Vessel networks: the Network description and builder, and loading it from a file.

Parsing and validation are kept apart from the model (``Network``) and the solver
(``Network.build_solver``): a file is checked against a JSON schema (schema.py), then
semantically (validate.py: ids, nodes, connectivity, waveforms), and every error is a
``NetworkError`` (a ValueError) whose message names the file, the vessel, node or field,
and the value.  The format is documented field by field in docs/network-format.md.

A network is a directed multigraph (networkx): each vessel is an edge from its proximal
node to its distal node.  Nodes are where boundary conditions live: an inlet, an outlet, a
junction of two or more vessel ends, or a 1-to-1 join.
"""
from __future__ import annotations

import copy
import json

from ..bundled import resolve_network
from ..files import write_atomic
from ..model.nodes import Node
from ..solver import Solver
from ..solver.timestep import default_cfl
from ..units import MU_BLOOD, RHO_BLOOD
from .errors import NetworkError, where
from .lumped import lumped_nodes
from .openbf import load_openbf
from .svonedsolver import load_svonedsolver
from .schema import FORMAT, VERSION
from .validate import files_base, validate
from .waveforms import inlined
from .vessels import make_vessel


class Network:
    """A vessel network: a networkx MultiDiGraph plus inlets, outlets, probes and blood.

    Build it from a file (:func:`load_network`), from a dict (:meth:`from_dict`), or
    piece by piece::

        net = Network(name="bifurcation", rho=1060.0, mu=0.0)
        net.add_vessel("parent", "in", "j", length=0.2, radius=0.01, thickness=1e-3,
                       wall={"law": "elastic", "E": 4e5})
        ...
        net.add_inlet("in", period=1.0, t=[...], q=[...])
        net.add_outlet("out1", "rcr", R1=..., R2=..., C=...)
    """

    def __init__(self, name: str = "network", *, rho: float = RHO_BLOOD, mu: float = MU_BLOOD,
                 source: str | None = None, path=None, files_dir=None):
        self.data = {"format": FORMAT, "version": VERSION, "name": name,
                     "blood": {"rho": rho, "mu": mu}, "vessels": [], "inlets": [], "outlets": [],
                     "junctions": [], "probes": []}
        if source is not None:
            self.data["source"] = source
        self.path = path
        self.files_dir = files_dir
        self._validated = None

    # ---------------------------------------------------------------- building
    def _add(self, section, item):
        """Append an item to a section of the description; the next use validates again."""
        self.data[section].append(item)
        self._validated = None
        return self

    def add_vessel(self, id: str, from_node, to_node, *, length: float, **fields) -> "Network":
        """A vessel from node `from_node` to `to_node`, `length` [m]; `fields` as in the
        file format (radius or area, wall, thickness or stiffness, kind, ...; SI units,
        docs/network-format.md).  Returns the network, so calls chain."""
        v = {"id": id, "from": from_node, "to": to_node, "length": length}
        v.update({k: val for k, val in fields.items() if val is not None})
        return self._add("vessels", v)

    def add_inlet(self, node, *, period: float, t=None, q=None, p=None, file=None, fourier=None,
                  type: str = "flow", **units) -> "Network":
        """An inlet at `node`: a periodic flow (q [m^3/s] INTO the vessel) or pressure (p [Pa])
        waveform of `period` [s], as samples t, q|p, a CSV `file` or a `fourier` series;
        `units` such as t_unit="ms", q_unit="mL/s", p_unit="mmHg", scale=..."""
        wf = {}
        for key, val in (("t", t), ("q", q), ("p", p), ("file", file), ("fourier", fourier)):
            if val is not None:
                wf[key] = list(map(float, val)) if key in "tqp" else val
        wf.update(units)
        return self._add("inlets", {"node": node, "type": type, "period": period, "waveform": wf})

    def add_outlet(self, node, type: str = "rcr", **params) -> "Network":
        """An outlet at `node`: "rcr" (R1, R2 [Pa s/m^3], C [m^3/Pa], p_out [Pa], or to=
        a compartment it drains into), "resistance" (R, p_out) or "reflection" (Rt in
        [-1, 1])."""
        return self._add("outlets", {"node": node, "type": type, **params})

    def add_junction(self, node, *, pressure: str = "total", coupling: str | None = None
                     ) -> "Network":
        """Options of the junction at `node` (nodes where vessels meet are junctions anyway):
        continuity of "total" or "static" pressure; coupling "riemann" (a node) or "face"
        (a 1-to-1 join as an interior face of the scheme)."""
        j = {"node": node, "pressure": pressure}
        if coupling:
            j["coupling"] = coupling
        return self._add("junctions", j)

    def set_lumped(self, *, units: str = "SI", period: float | None = None,
                   closed: bool = False) -> "Network":
        """Start (or reset the options of) the lumped (0D) part: `units` "SI" or "mmHg-mL",
        the heart's beat `period` [s], `closed` to check a closed loop (format version 2,
        docs/network-format.md)."""
        lp = self.data.setdefault("lumped", {"compartments": [], "elements": []})
        lp["units"] = units
        lp["closed"] = bool(closed)
        if period is not None:
            lp["period"] = float(period)
        self._validated = None
        return self

    def add_compartment(self, id: str, type: str = "compliance", **fields) -> "Network":
        """A 0D compartment: type "compliance" (C, V0, initial V or p) or "chamber" (EA, EB,
        V0, tC, TC, TR, initial V), in the lumped part's units."""
        if "lumped" not in self.data:
            self.set_lumped()
        self.data["lumped"]["compartments"].append({"id": id, "type": type, **fields})
        self._validated = None
        return self

    def add_element(self, id: str, type: str, from_: str, to: str, **fields) -> "Network":
        """A 0D element carrying flow from `from_` to `to` (compartment ids, or a node with
        one vessel end): type "resistor" (R), "rl" (R, L, initial Q; B, one_way=True for a
        valve with inertia), "valve" (Rmin, Rmax, law "smooth", "diode" or "ideal") or
        "link"."""
        if "lumped" not in self.data:
            self.set_lumped()
        self.data["lumped"]["elements"].append({"id": id, "type": type, "from": from_, "to": to,
                                                **fields})
        self._validated = None
        return self

    def add_probe(self, vessel: str, s: float, name: str | None = None) -> "Network":
        """A recorded point at s in [0, 1] along `vessel` (0: its inlet, 1: its outlet)."""
        pr = {"vessel": vessel, "s": s}
        if name:
            pr["name"] = name
        return self._add("probes", pr)

    @classmethod
    def from_dict(cls, data: dict, path=None, files_dir=None) -> "Network":
        """A validated network from a dict of the file format (`path`: the file it came from,
        named in error messages; its waveform files are found beside it and must stay in
        its folder, or in `files_dir` when given)."""
        if not isinstance(data, dict):
            raise NetworkError(f"{where(path)}a network file must hold a JSON object, got "
                               f"{type(data).__name__}")
        net = cls.__new__(cls)
        net.data = copy.deepcopy(data)
        for key in ("vessels", "inlets", "outlets", "junctions", "probes"):
            net.data.setdefault(key, [])
        net.path = path
        net.files_dir = files_dir
        net._validated = None
        net.validate()
        return net

    def derived(self, data: dict) -> "Network":
        """A network from a changed copy of this one's description (a variant, a
        calibration): same file, same folder for its waveform files."""
        return Network.from_dict(data, path=self.path, files_dir=self.files_dir)

    def pulse_meshed(self, cells_per_wavelength: float | None = None) -> "Network":
        """This network with every vessel meshed by the pulse rule (network/mesh.py):
        `cells_per_wavelength` N cells per wavelength of the pulse's highest harmonic (None:
        the file's simulation.cells_per_wavelength, else the default); the vessels' own
        ncells and dx and simulation.dx are set aside."""
        data = copy.deepcopy(self.data)
        for v in data["vessels"]:
            v.pop("ncells", None)
            v.pop("dx", None)
        for key in ("dx", "ncells"):
            data.get("defaults", {}).pop(key, None)
        sim = data.setdefault("simulation", {})
        sim.pop("dx", None)
        if cells_per_wavelength is not None:
            sim["cells_per_wavelength"] = float(cells_per_wavelength)
        return self.derived(data)

    @classmethod
    def from_graph(cls, G, *, inlets, outlets, name: str = "network", rho: float = RHO_BLOOD,
                   mu: float = MU_BLOOD, probes=()) -> "Network":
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

    def to_dict(self, self_contained: bool = False) -> dict:
        """A copy of the description, in the file format; `self_contained`: with every
        waveform file replaced by its samples (what results folders, checkpoints and sweep
        workers get, so that they need no file of the user's)."""
        data = copy.deepcopy(self.data)
        if self_contained:
            base, root = files_base(self.path, self.files_dir)
            W = where(self.path)
            for k, inl in enumerate(data["inlets"]):
                inl["waveform"] = inlined(inl.get("waveform"), inl.get("type", "flow"),
                                          f"{W}inlets[{k}] (node {inl['node']!r})", base, root)
        return data

    def save(self, path, self_contained: bool = False) -> None:
        """Write the description as a network JSON file (atomically); `self_contained`:
        with its waveform files' samples inside (to_dict)."""
        write_atomic(path, json.dumps(self.to_dict(self_contained), indent=1))

    # ---------------------------------------------------------------- validation
    def validate(self) -> "Network":
        """Check the description (raises NetworkError naming the item and field); cached
        until the network changes."""
        if self._validated is None:
            self._validated = validate(self.data, self.path, self.files_dir)
        return self

    @property
    def graph(self):
        """The vessels as edges (key: vessel id) between their nodes (a networkx
        MultiDiGraph)."""
        import networkx as nx          # only here: its import costs a tenth of a second
        G = nx.MultiDiGraph()
        for v in self.validate()._validated["vessels"]:
            G.add_edge(v["from"], v["to"], key=v["id"], id=v["id"])
        return G

    @property
    def vessel_ids(self) -> list:
        """Vessel ids in file order."""
        return [v["id"] for v in self.data["vessels"]]

    @property
    def period(self) -> float:
        """The cardiac period [s] (the inlets')."""
        return self.validate()._validated["period"]

    @property
    def name(self) -> str:
        """The network's name."""
        return self.data.get("name", "network")

    def vessel(self, vid: str) -> dict:
        """The validated entry of vessel `vid` (defaults filled in, ncells set)."""
        return self.validate()._validated["vessels"][self.vessel_ids.index(vid)]

    def node_roles(self) -> dict:
        """{node name: its role}: "inlet", "outlet", "junction" or "join"."""
        return {name: nd["role"] for name, nd in self.validate()._validated["nodes"].items()}

    def inlet_waveform(self, node=None) -> tuple:
        """(t [s] within one period, value [SI], period [s]) of an inlet's waveform as the
        solver takes it (units converted, a closing sample at t = period dropped); the
        value is a flow rate INTO the vessel [m^3/s] or a pressure [Pa].  node: the
        inlet's node (default: the first inlet)."""
        nodes = self.validate()._validated["nodes"]
        if node is None:
            node = self.data["inlets"][0]["node"]
        if node not in nodes or nodes[node]["role"] != "inlet":
            raise ValueError(f"network {self.name!r}: no inlet at node {node!r}")
        inl = nodes[node]["inlet"]
        return inl["t"].copy(), inl["v"].copy(), inl["period"]

    def summary(self) -> dict:
        """Counts of vessels, nodes by role, cells (after meshing)."""
        val = self.validate()._validated
        roles = {}
        for nd in val["nodes"].values():
            roles[nd["role"]] = roles.get(nd["role"], 0) + 1
        return {"vessels": len(val["vessels"]), "nodes": roles,
                "cells": int(sum(v["ncells"] for v in val["vessels"])),
                "period": val["period"]}

    def ideal_valve_at_vessel_end(self) -> bool:
        """Whether an ideal valve joins a vessel end: its star state is a switch between two
        laws per member, which runs without SIMD lanes (the only lumped item that does)."""
        lp = self.validate()._validated.get("lumped")
        return bool(lp) and any(e.kind == "valve" and e.law == "ideal"
                                and (e.a in lp["attached"] or e.b in lp["attached"])
                                for e in lp["elements"])

    # ---------------------------------------------------------------- solver
    def build_solver(self, *, cfl: float | None = None, dx: float | None = None,
                     arch: str | None = None, mode: str = "auto", **kw) -> Solver:
        """The Solver for this network (vessels, joins and boundary nodes) at rest; dx [m]
        overrides every vessel's mesh, `kw` go to Solver.  cfl None: the network's own
        (run_cfl)."""
        vessels, joins, nodes = self.build_parts(dx=dx)
        cfl = self.run_cfl(nodes) if cfl is None else cfl
        return Solver(vessels, joins=joins, nodes=nodes, cfl=cfl, arch=arch, mode=mode, **kw)

    def run_cfl(self, nodes=None) -> float:
        """The CFL number of a run of this network that names none: the file's
        simulation.cfl, else 1 without a 0D part and 0.9 with one
        (solver/timestep.default_cfl; nodes: those of build_parts, made here if None)."""
        sim = self.data.get("simulation", {})
        if "cfl" in sim:
            return sim["cfl"]
        return default_cfl(self.build_parts()[2] if nodes is None else nodes)

    def build_parts(self, *, dx: float | None = None, prefix: str = "") -> tuple:
        """(vessels, joins, nodes) for the solver; vessel and node names get `prefix`
        (run/ensemble.stack puts several networks side by side)."""
        val = self.validate()._validated
        vessels = [make_vessel(v, self.data, dx=dx) for v in val["vessels"]]
        if prefix:
            for v in vessels:
                v.name = prefix + v.name
        index = {v["id"]: k for k, v in enumerate(val["vessels"])}
        joins, nodes, coupled = [], [], {}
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
                if "to" in o:
                    nodes[-1].drain = o["to"]         # a compartment name, an index below
            elif role == "lumped":
                coupled[len(nodes)] = (name, ends)
                nodes.append(None)
        if val.get("lumped") is not None:
            lumped_nodes(val["lumped"], nodes, coupled, prefix)
        return vessels, joins, nodes


OPENBF_SUFFIXES = (".yaml", ".yml", ".csv")
SVONEDSOLVER_SUFFIXES = (".in",)


def load_network(path, files_dir=None) -> Network:
    """Read and validate a network file, or a bundled network by name ("adan56"), or an
    openBF model (.yaml, .yml, or a v0.x .csv table: network/openbf.py), or an svOneDSolver
    deck (.in: network/svonedsolver.py); raises NetworkError naming the file
    and field.  The files it refers to (waveforms) must lie in
    its folder, or in `files_dir` when given."""
    path = resolve_network(path)
    if not path.exists():
        raise NetworkError(f"{path}: no such file")
    if path.suffix.lower() in OPENBF_SUFFIXES:         # an openBF model (network/openbf.py)
        return Network.from_dict(load_openbf(path, files_dir), path=path, files_dir=files_dir)
    if path.suffix.lower() in SVONEDSOLVER_SUFFIXES:   # an svOneDSolver deck
        data, _notes = load_svonedsolver(path, files_dir)
        return Network.from_dict(data, path=path, files_dir=files_dir)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise NetworkError(f"{path}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise NetworkError(f"{path}: not UTF-8 text (byte {exc.start}); a network file is "
                           f"JSON") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise NetworkError(f"{path}: invalid JSON at line {exc.lineno} column {exc.colno}: "
                           f"{exc.msg}") from None
    except RecursionError:
        raise NetworkError(f"{path}: JSON nested too deeply to be a network") from None
    try:
        return Network.from_dict(data, path=path, files_dir=files_dir)
    except RecursionError:
        raise NetworkError(f"{path}: JSON nested too deeply to be a network") from None
