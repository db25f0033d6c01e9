"""Semantic checks of a network description (after the schema): ids, nodes, boundary
conditions, connectivity, waveforms and the mesh.  Returns the validated pieces."""
from __future__ import annotations

import warnings
from pathlib import Path

from ..limits import check_cells
from ..units import GAMMA_PROFILE

from .errors import NetworkError, NetworkWarning, where
from .lumped import validate_lumped
from .plausibility import warn_implausible
from .schema import SCHEMA, schema_check
from . import mesh
from .vessels import cells_for, law_exponents, make_vessel, wall_law
from .waveforms import waveform

RCR_FIELDS = ("R1", "R2", "C")
VESSEL_DEFAULTS = {"kind": "artery", "p0": 0.0, "gamma": GAMMA_PROFILE, "wall": None}


def _pieces(vessels):
    """The connected pieces of the network: [(its nodes, its vessel ids)] (union-find)."""
    parent = {}

    def root(n):
        while parent.setdefault(n, n) != n:
            parent[n] = parent[parent[n]]
            n = parent[n]
        return n
    for v in vessels:
        parent[root(v["from"])] = root(v["to"])
    pieces = {}
    for v in vessels:
        nodes, ids = pieces.setdefault(root(v["from"]), (set(), []))
        nodes.update((v["from"], v["to"]))
        ids.append(v["id"])
    return list(pieces.values())


def files_base(path, files_dir=None) -> tuple:
    """(the folder a network's file references are relative to, the folder they must stay
    inside): the network file's folder (the working folder for a network built in Python),
    and `files_dir` when the user names one."""
    base = Path(path).parent if path else Path(".")
    return base, Path(files_dir) if files_dir is not None else base


def validate(data, path, files_dir=None) -> dict:
    """The validated pieces of a description: vessels (defaults filled in, meshed), nodes
    with their roles and ends, and the period; NetworkError naming the first problem.
    Waveform files resolve against the network file's folder and must stay inside it (or
    inside `files_dir`)."""
    schema_check(data, path)
    W = where(path)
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
        geo = v.get("geometry")
        if geo and "radius" in geo and len(geo["radius"]) != len(geo["points"]):
            raise NetworkError(f"{pre}: geometry.radius has {len(geo['radius'])} values for "
                               f"{len(geo['points'])} points (one radius per point)")
        try:
            wall_law(v.get("wall"), vid)
        except ValueError as exc:
            raise NetworkError(f"{pre}: wall: {exc}") from None
        vessels.append(v)

    nodes = {}                  # in the order a graph of the vessels as edges has them
    for v in vessels:
        for n in (v["from"], v["to"]):
            nodes.setdefault(n, {"ends": [], "role": None})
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
    base, root = files_base(path, files_dir)
    for k, inl in enumerate(data["inlets"]):
        n = node_ref("inlets", k, inl)
        typ = inl.get("type", "flow")
        t, val = waveform(inl.get("waveform"), typ, inl["period"], f"{W}inlets[{k}] (node {n!r})",
                          base, root)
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
        if "to" in o and (o["type"] != "rcr" or "p_out" in o):
            raise NetworkError(f"{W}outlets[{k}] (node {n!r}).to: only an rcr outlet drains into "
                               f"a compartment, and then without p_out")
        nodes[n]["role"] = "outlet"
        nodes[n]["outlet"] = dict(o)
    for k, j in enumerate(data.get("junctions", [])):
        n = node_ref("junctions", k, j)
        if len(nodes[n]["ends"]) < 2:
            raise NetworkError(f"{W}junctions[{k}]: node {n!r} has a single vessel end; it needs "
                               f"an inlet or an outlet, not a junction")
        nodes[n]["static"] = j.get("pressure", "total") == "static"
        nodes[n]["coupling"] = j.get("coupling")
    lumped = validate_lumped(data, nodes, W)
    if not vessels and lumped is None:
        raise NetworkError(f"{W}vessels: the network has no vessel (and no lumped section)")
    if not data["inlets"] and lumped is None:
        raise NetworkError(f"{W}inlets: the network has no inlet")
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
            same_law = law_exponents(a) == law_exponents(b)
            if same_law or nd.get("coupling") == "face":
                if not same_law:
                    raise NetworkError(f"{W}junctions: node {n!r}: coupling 'face' needs vessels with "
                                       f"the same tube law")
                nd["role"] = "join"
                continue
        nd["role"] = "junction"
        nd.setdefault("static", False)
    # connectivity: every connected piece needs an inlet (or a lumped element to drive it)
    for comp, ids in _pieces(vessels):
        if not any(nodes[n]["role"] in ("inlet", "lumped") for n in comp):
            ids = sorted(ids)
            raise NetworkError(f"{W}vessel {ids[0]!r} is disconnected from every inlet and lumped element "
                               f"(its part of the network: {', '.join(map(repr, ids[:5]))}"
                               f"{' ...' if len(ids) > 5 else ''})")
    coords = data.get("coordinates")
    if coords is not None:
        for n in coords:
            if n not in nodes:
                raise NetworkError(f"{W}coordinates: unknown node {n!r} (no vessel starts or ends there)")
        missing = [n for n in nodes if n not in coords]
        if missing:
            raise NetworkError(f"{W}coordinates: node {missing[0]!r} has none (give every node "
                               f"[x, y] or [x, y, z] in m, or leave coordinates out)")
    vid_set = {v["id"] for v in vessels}
    for k, pr in enumerate(data.get("probes", [])):
        if pr["vessel"] not in vid_set:
            raise NetworkError(f"{W}probes[{k}]: unknown vessel {pr['vessel']!r}")
    inflows = {n: (nd["inlet"]["t"], nd["inlet"]["v"]) for n, nd in nodes.items()
               if nd["role"] == "inlet" and nd["inlet"]["type"] == "flow"}
    if data.get("simulation", {}).get("plausibility_warnings", True):
        warn_implausible(vessels, data, inflows, W)
    period = periods[0] if periods else None
    if lumped is not None and lumped["period"] is not None:
        if period is not None and abs(period - lumped["period"]) > 1e-12 * period:
            raise NetworkError(f"{W}lumped.period: {lumped['period']} s differs from the inlets' "
                               f"period {period} s")
        period = float(lumped["period"])
    if period is None:
        raise NetworkError(f"{W}lumped.period: the network has no inlet, so it needs the beat "
                           f"length [s] here")
    mesh_rule, pulse_meshed = _mesh(vessels, data, nodes, period, W)
    return {"vessels": vessels, "nodes": nodes, "period": period, "lumped": lumped,
            "mesh": mesh_rule, "pulse_meshed": pulse_meshed}


def _mesh(vessels, data, nodes, period, W):
    """Cells per vessel: its own ncells, else its dx or simulation.dx, else the pulse mesh
    (network/mesh.py) at simulation.cells_per_wavelength.  Returns the pulse rule's numbers
    (None when no vessel uses it) and the ids of the vessels it meshed."""
    sim = data.get("simulation", {})
    sim_dx = sim.get("dx")
    pulse = [v for v in vessels if "ncells" not in v and v.get("dx", sim_dx) is None]
    rule = None
    if pulse:
        waves = [(nd["inlet"]["t"], nd["inlet"]["v"]) for nd in nodes.values()
                 if nd["role"] == "inlet"]
        H = mesh.pulse_harmonics(waves, period)
        N = float(sim.get("cells_per_wavelength", mesh.CELLS_PER_WAVELENGTH))
        rule = mesh.describe(H, N, period)
        if H > mesh.HARMONICS_WARN and sim.get("plausibility_warnings", True):
            warnings.warn(f"{W}inlets: 99.9% of the inflow's energy lies only within its first "
                          f"{H} harmonics (noisy samples?): the pulse mesh resolves them all "
                          f"(a cell crossed by the wave in {rule['cell_transit_time_s'] * 1e3:.3g} "
                          f"ms); give simulation.dx or cells_per_wavelength for a coarser mesh",
                          NetworkWarning, stacklevel=3)
    pulse_meshed = []                  # (vessel, wave speed, lumen) of the pulse mesh
    for v in vessels:
        if "ncells" in v:
            continue
        dx = v.get("dx", sim_dx)
        if dx is not None:
            v["ncells"] = cells_for(v["length"], dx)
            continue
        try:
            c, area = mesh.at_rest(make_vessel(dict(v, ncells=1), data))
        except ValueError as exc:                  # NetworkError included
            raise NetworkError(f"{W}{str(exc).removeprefix(W)}") from None
        try:
            v["ncells"] = mesh.pulse_cells(v["length"], c, period, rule["harmonics"],
                                           rule["cells_per_wavelength"])
        except NetworkError as exc:
            raise NetworkError(f"{W}vessel {v['id']!r}: {exc}") from None
        pulse_meshed.append((v, c, area))
    if pulse_meshed:
        cells = mesh.two_cells_where_free(*zip(*[(v["length"], c, area, v["ncells"])
                                                 for v, c, area in pulse_meshed]))
        for (v, _c, _a), n in zip(pulse_meshed, cells):
            v["ncells"] = n
    try:
        for v in vessels:
            check_cells(v["ncells"], f"vessel {v['id']!r}")
        check_cells(sum(v["ncells"] for v in vessels), "the network")
    except ValueError as exc:
        raise NetworkError(f"{W}{exc}") from None
    return rule, [v["id"] for v in pulse]
