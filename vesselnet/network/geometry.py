"""Where a network's vessels are: node positions, centerlines, and a flat picture of them.

A network may give its nodes positions (the format's "coordinates", [x, y] or [x, y, z] in
m) and each vessel a centerline (its "geometry": "points" along it from its start to its
end, [x, y, z] in m, optionally a "radius" at each point).  Pictures (network.png, the
results page) need two coordinates: a network with 3D positions is projected onto the
plane of its two widest principal directions (the first drawn upright, the inlet at
the top; a body seen from the front or the side); 2D positions are drawn as they are; a
network without positions gets a schematic tree (layout).  The VTK export uses the true
3D points.
"""
from __future__ import annotations

import re

import numpy as np


def _radius(v: dict) -> float:
    if "radius" in v:
        return float(v["radius"])
    return float(np.sqrt(float(v.get("area", 1e-6)) / np.pi))


UPPER = re.compile(r"carotid|vertebral|subclavian|brachi|axillary|radial|ulnar|interosseous|"
                   r"jugular|superior_vena_cava|"
                   r"temporal|cerebr|basilar|ophthalm|facial|thyroid|lingual|occipital|"
                   r"maxillary|MCA|ACA|PCA|PCoA|ACoA|communicating", re.I)
RIGHT = re.compile(r"(^|[_\s-])R([_\s-]|$)|right", re.I)
LEFT = re.compile(r"(^|[_\s-])L([_\s-]|$)|left", re.I)


def _side(name: str) -> int:
    """-1 for the body's right side (drawn left), 1 for its left, 0 for the midline."""
    return -1 if RIGHT.search(name) else 1 if LEFT.search(name) else 0


def layout(network: dict) -> dict:
    """{node: (x, y)}: the network's own coordinates [m] projected to a picture when it has
    them (flat_positions), else each vessel its length [m] above (head, neck, arms) or
    below (the rest) its start, x spreading the leaves of a spanning tree evenly (a tidy
    tree, the body's right side first).  Vessels out of the inlet's reach (the 1D veins of
    a closed loop) are drawn as trees of their own to the right, each from a node where
    vessels only end (a vena cava at the heart, at height 0) against the flow."""
    if network.get("coordinates"):
        return {n: tuple(xy) for n, xy in zip(network["coordinates"],
                                              flat(network, positions3d(network).values()))}
    vessels = network["vessels"]
    out_edges, in_edges = {}, {}
    for v in vessels:
        out_edges.setdefault(v["from"], []).append(v)
        in_edges.setdefault(v["to"], []).append(v)
    root = network["inlets"][0]["node"] if network.get("inlets") else vessels[0]["from"]
    depth, children, up, side = {}, {}, {}, {}
    roots = []

    def grow(start, against):
        """Breadth first from `start`, along the vessels (against their direction too for
        a tree drawn from its sink)."""
        depth[start], up[start], side[start] = 0.0, False, 0
        roots.append(start)
        order = [start]
        for n in order:
            steps = [(v, v["to"]) for v in out_edges.get(n, [])]
            if against:
                steps += [(v, v["from"]) for v in in_edges.get(n, [])]
            for v, m in steps:
                if m not in depth:
                    side[m] = _side(str(v["id"]))
                    up[m] = up[n] or bool(UPPER.search(str(v["id"])))
                    depth[m] = depth[n] + (1.0 if up[m] else -1.0) * float(v["length"])
                    children.setdefault(n, []).append(m)
                    order.append(m)
    grow(root, False)
    nodes = list(dict.fromkeys([v["from"] for v in vessels] + [v["to"] for v in vessels]))
    while any(n not in depth for n in nodes):
        rest = [n for n in nodes if n not in depth]
        sinks = [n for n in rest if n in in_edges and n not in out_edges]
        grow((sinks or rest)[0], True)
    score = {}

    def lean(n):                              # which side of the body a subtree is on
        score[n] = side.get(n, 0) + sum(lean(k) for k in children.get(n, []))
        return score[n]
    x, leaf = {}, [0]

    def place(n):
        kids = sorted(children.get(n, []), key=lambda k: np.sign(score[k]))
        if not kids:
            x[n] = float(leaf[0])
            leaf[0] += 1
            return
        for k in kids:
            place(k)
        x[n] = float(np.mean([x[k] for k in kids]))
    for r in roots:
        lean(r)
        place(r)
        leaf[0] += 1                          # a gap between the trees
    width = max(leaf[0] - 2, 1)
    height = max(depth.values()) - min(depth.values())
    scale = max(height, 1e-3) / width                  # keep the picture about square
    return {n: (x.get(n, 0.0) * scale, depth[n]) for n in depth}


def positions3d(network: dict) -> dict:
    """{node: (x, y, z)} [m]: the network's coordinates (z = 0 for 2D ones), else the
    schematic layout at z = 0."""
    given = network.get("coordinates")
    if given:
        return {n: tuple(map(float, c)) + (0.0,) * (3 - len(c)) for n, c in given.items()}
    return {n: (x, y, 0.0) for n, (x, y) in layout(network).items()}


def centerline(v: dict, pos: dict, s) -> np.ndarray:
    """Points [len(s), 3] at the fractions s in [0, 1] of vessel v's length: along its
    geometry's polyline by arc length when it has one, else on the straight line between
    its nodes' positions `pos`."""
    s = np.clip(np.asarray(s, float), 0.0, 1.0)
    geo = v.get("geometry")
    if geo and len(geo.get("points", ())) >= 2:
        pts = np.array([list(map(float, p)) + [0.0] * (3 - len(p)) for p in geo["points"]])
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        if arc[-1] > 0:
            return np.column_stack([np.interp(s * arc[-1], arc, pts[:, k]) for k in range(3)])
    a, b = np.array(pos[v["from"]], float), np.array(pos[v["to"]], float)
    return a[None, :] + s[:, None] * (b - a)[None, :]


def picture_frame(network: dict):
    """(origin, 2 x 3 axes) of the picture plane of a network with 3D coordinates, or None
    when its positions are 2D (or it has none)."""
    given = network.get("coordinates") or {}
    pts = [list(map(float, c)) + [0.0] * (3 - len(c)) for c in given.values()]
    flat3 = all(len(c) == 2 for c in given.values())
    for v in network.get("vessels", []):
        for p in (v.get("geometry") or {}).get("points", ()):
            pts.append(list(map(float, p)) + [0.0] * (3 - len(p)))
            flat3 = flat3 and len(p) == 2
    if not pts or flat3:
        return None
    P = np.array(pts)
    origin = P.mean(axis=0)
    _, _, vt = np.linalg.svd(P - origin, full_matrices=False)
    axes = np.zeros((2, 3))
    axes[: len(vt[:2])] = vt[:2]
    if not np.any(axes[1]):                    # a straight line: any perpendicular
        axes[1] = np.cross(axes[0], [0.0, 0.0, 1.0] if abs(axes[0][2]) < 0.9 else [1.0, 0, 0])
        axes[1] /= np.linalg.norm(axes[1])
    up, side = axes[0], axes[1]
    inl = network.get("inlets") or []
    if inl and inl[0]["node"] in given:        # the inlet at the top of the picture
        c = np.array(list(map(float, given[inl[0]["node"]])) + [0.0] * (3 - len(given[inl[0]["node"]])))
        if np.dot(c - origin, up) < 0:
            up = -up
    return origin, np.array([side, up])


def flat(network: dict, points) -> np.ndarray:
    """3D points [n, 3] (or 2D ones) of the network as picture coordinates [n, 2]."""
    P = np.array([list(map(float, p)) + [0.0] * (3 - len(p)) for p in points]).reshape(-1, 3)
    fr = picture_frame(network)
    if fr is None:
        return P[:, :2]
    origin, axes = fr
    return (P - origin) @ axes.T


def vessel_polylines(network: dict, s_points: int = 2) -> list:
    """Per vessel, its picture polyline [k, 2]: the projected geometry's points when it has
    a centerline, else the straight segment between its nodes' picture positions."""
    pos2 = layout(network)
    out = []
    for v in network["vessels"]:
        geo = v.get("geometry")
        if geo and len(geo.get("points", ())) >= 2:
            out.append(flat(network, geo["points"]))
        else:
            out.append(np.array([pos2[v["from"]], pos2[v["to"]]], float))
    return out
