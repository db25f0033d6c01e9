"""The network as a picture: every vessel a line, coloured by a quantity of the last cycle.

Layout: the network's node coordinates when it has them (the format's optional
"coordinates"); else a tidy tree grown from the first inlet, each
vessel its length away from its start, the leaves spread evenly across; a vessel that
closes a loop (circle of Willis) is drawn between the places its two nodes already have.
So that a whole-body network reads as a body, seen from the front: vessels of the head,
neck and arms (by their names: carotid, vertebral, subclavian, brachial, cerebral, ...)
and all that branches from them go up, the rest down, and at every branching the body's
right side is drawn left of the left side.  Line width follows the vessel's radius.
"""
from __future__ import annotations

import re

import numpy as np

from ..run.results import Results
from ..units import MMHG

# name: (label, unit, value of one vessel's midpoint waveforms P [Pa], Q [m^3/s])
QUANTITIES = {
    "pulse_pressure": ("pulse pressure", "mmHg", lambda P, Q: float(np.ptp(P) / MMHG)),
    "mean_pressure": ("mean pressure", "mmHg", lambda P, Q: float(np.mean(P) / MMHG)),
    "mean_flow": ("mean flow", "mL/s", lambda P, Q: float(np.mean(Q) * 1e6)),
    "pwv": ("local pulse wave velocity", "m/s", None),
}
LABELS = 12                      # vessels labelled on the picture: the widest


def _radius(v: dict) -> float:
    if "radius" in v:
        return float(v["radius"])
    return float(np.sqrt(float(v.get("area", 1e-6)) / np.pi))


UPPER = re.compile(r"carotid|vertebral|subclavian|brachi|axillary|radial|ulnar|interosseous|"
                   r"temporal|cerebr|basilar|ophthalm|facial|thyroid|lingual|occipital|"
                   r"maxillary|MCA|ACA|PCA|PCoA|ACoA|communicating", re.I)
RIGHT = re.compile(r"(^|[_\s-])R([_\s-]|$)|right", re.I)
LEFT = re.compile(r"(^|[_\s-])L([_\s-]|$)|left", re.I)


def _side(name: str) -> int:
    """-1 for the body's right side (drawn left), 1 for its left, 0 for the midline."""
    return -1 if RIGHT.search(name) else 1 if LEFT.search(name) else 0


def layout(network: dict) -> dict:
    """{node: (x, y)}: the network's own coordinates [m] when it has them (x, y of each
    node), else each vessel its length [m] above (head, neck, arms) or below (the rest) its
    start, x spreading the leaves of a spanning tree evenly (a tidy tree, the body's right
    side first); nodes out of the inlet's reach go last."""
    if network.get("coordinates"):
        return {n: (float(c[0]), float(c[1])) for n, c in network["coordinates"].items()}
    vessels = network["vessels"]
    out_edges = {}
    for v in vessels:
        out_edges.setdefault(v["from"], []).append(v)
        out_edges.setdefault(v["to"], [])
    root = network["inlets"][0]["node"] if network.get("inlets") else vessels[0]["from"]
    depth, children, order, up, side = {root: 0.0}, {}, [root], {root: False}, {root: 0}
    for n in order:                           # breadth first along the vessels' direction
        for v in out_edges.get(n, []):
            if v["to"] not in depth:
                side[v["to"]] = _side(str(v["id"]))
                up[v["to"]] = up[n] or bool(UPPER.search(str(v["id"])))
                depth[v["to"]] = depth[n] + (1.0 if up[v["to"]] else -1.0) * float(v["length"])
                children.setdefault(n, []).append(v["to"])
                order.append(v["to"])
    for n in out_edges:                       # not reached downstream: place them anyway
        if n not in depth:
            depth[n] = min(depth.values()) - 0.05
            children.setdefault(root, []).append(n)
            order.append(n)
    score = {}

    def lean(n):                              # which side of the body a subtree is on
        score[n] = side.get(n, 0) + sum(lean(k) for k in children.get(n, []))
        return score[n]
    lean(root)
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
    place(root)
    width = max(leaf[0] - 1, 1)
    height = max(depth.values()) - min(depth.values())
    scale = max(height, 1e-3) / width                  # keep the picture about square
    return {n: (x.get(n, 0.0) * scale, depth[n]) for n in depth}


def vessel_values(res: Results, quantity: str) -> dict:
    """{vessel id: value} of a quantity (QUANTITIES) at each vessel's midpoint."""
    if quantity not in QUANTITIES:
        raise ValueError(f"unknown quantity {quantity!r}; choose from {', '.join(QUANTITIES)}")
    f = QUANTITIES[quantity][2]
    if f is None:
        return local_pwv(res)
    out = {}
    for v in res.network["vessels"]:
        _, P = res.probe(v["id"], "P", 0.5)
        _, Q = res.probe(v["id"], "Q", 0.5)
        out[v["id"]] = f(P, Q)
    return out


def local_pwv(res: Results) -> dict:
    """{vessel id: the wave speed of its tube law at its midpoint's mean area [m/s]}, with the
    instantaneous modulus (Bramwell-Hill; the vessel rebuilt on the run's own mesh)."""
    from ..model import tubelaw
    from ..network import Network
    from ..network.validate import validate
    from ..network.vessels import make_vessel
    data = res.network
    val = validate(Network.from_dict(data).to_dict(), None)
    out = {}
    for v in val["vessels"]:
        n = len(res.A0.get(v["id"], [])) or int(v["ncells"])
        b = make_vessel(v, data, dx=float(v["length"]) / n).build()
        i = min(b["ncells"] // 2, b["ncells"] - 1)
        _, A = res.probe(v["id"], "A", 0.5)
        out[v["id"]] = float(tubelaw.wave_speed(float(np.mean(A)), b["A0"][i], b["K0"][i],
                                                b["m"], b["n"], b["rho"]))
    return out


def network_picture(res: Results, path, quantity: str = "pulse_pressure") -> dict:
    """Draw the network coloured by `quantity` into `path` (PNG); returns the values."""
    import matplotlib
    matplotlib.use("Agg")
    if "text.parse_math" in matplotlib.rcParams:
        matplotlib.rcParams["text.parse_math"] = False     # names are drawn as they are
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    net = res.network
    pos = layout(net)
    values = vessel_values(res, quantity)
    label, unit, _ = QUANTITIES[quantity]
    segs = [[pos[v["from"]], pos[v["to"]]] for v in net["vessels"]]
    vals = np.array([values[v["id"]] for v in net["vessels"]])
    radii = np.array([_radius(v) for v in net["vessels"]])
    widths = 1.0 + 5.0 * radii / max(radii.max(), 1e-12)
    fig, ax = plt.subplots(figsize=(8, 9))
    lc = LineCollection(segs, array=vals, cmap="viridis", linewidths=widths, capstyle="round")
    ax.add_collection(lc)
    fig.colorbar(lc, ax=ax, label=f"{label} [{unit}]", shrink=0.7)
    mids = np.array([[(a[0] + b[0]) / 2, (a[1] + b[1]) / 2] for a, b in segs])
    span = np.ptp(mids, axis=0) + 1e-12
    placed = []
    for k in np.argsort(-radii * np.array([float(v["length"]) for v in net["vessels"]])):
        if len(placed) == LABELS:
            break
        if any(np.all(np.abs((mids[k] - mids[j]) / span) < (0.25, 0.04)) for j in placed):
            continue                           # too close to a label already there
        placed.append(k)
        ax.annotate(net["vessels"][k]["id"], tuple(mids[k]), fontsize=7, xytext=(4, 0),
                    textcoords="offset points", va="center")
    ax.autoscale()
    ax.margins(0.08)
    ax.set_xticks([])
    ax.set_ylabel("distance along the vessels from the inlet [m] (head and arms up)")
    ax.set_title(f"{net.get('name', 'network')}: {label} over the last cycle "
                 f"({len(net['vessels'])} vessels)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return values
