"""Sample points as kernel arguments: a node end's star state, or a linear interpolation
between two cell centres."""
from __future__ import annotations

import numpy as np
import taichi as ti

from . import hostio
from . import lanes as LN


def point_weights(v: dict, s: float, end_of: dict, vi: int):
    """(pc0, pc1, w) of the point at s in [0, 1] of vessel v (index vi): pc0 = -e-1 for the
    star state of node end e (s = 0 or 1 at a node), else cells pc0, pc1 and the weight of
    pc1 (constant beyond the end centres)."""
    side = -1 if s <= 0.0 else (1 if s >= 1.0 else 0)
    e = end_of.get((vi, side)) if side else None
    if e is not None:
        return -e - 1, 0, 0.0
    if v["ncells"] == 1:
        return v["offset"], v["offset"], 0.0
    xc = s * v["ncells"] - 0.5
    i0 = int(np.clip(np.floor(xc), 0, v["ncells"] - 2))
    w = float(np.clip(xc - i0, 0.0, 1.0))
    return v["offset"] + i0, v["offset"] + i0 + 1, w


def sample_arrays(vessels: list, end_of: dict, points, sh=None, extra_ends=()) -> list:
    """[pc0, pc1, pw] as ti.ndarrays for points [(vessel index, s)], then the star-state
    slots `extra_ends` (the lumped items' virtual ends); in lane mode (sh: a lanes.Shape)
    the packs' points and, last, each point's (pack point, lane)."""
    pc0, pc1, pw = [], [], []
    for vi, s in points:
        a, b, w = point_weights(vessels[vi], s, end_of, vi)
        pc0.append(a)
        pc1.append(b)
        pw.append(w)
    for e in extra_ends:
        pc0.append(-int(e) - 1)
        pc1.append(0)
        pw.append(0.0)
    where = None
    if sh is not None:
        pc0, pc1, pw, where = LN.pack_points(pc0, pc1, pw, sh)
    arrs = []
    for data, dt in ((pc0, ti.i32), (pc1, ti.i32), (pw, ti.f64)):
        a = ti.ndarray(dt, shape=(len(data),))
        hostio.write(a, np.asarray(data, np.int32 if dt == ti.i32 else np.float64))
        arrs.append(a)
    if where is not None:
        arrs.append(where)
    return arrs
