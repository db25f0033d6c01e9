"""Lane packing: B members of one topology as B / L cell arrays of L-lane vectors.

The solver lays the members of an ensemble side by side (run/ensemble.stack): member k
owns cells [k nc, (k+1) nc), nodes [k nn, (k+1) nn), vessel ends [k ne, (k+1) ne) and waveform
samples [1 + k nw, 1 + (k+1) nw) of the flat arrays.  In lane mode (see kernels/lanes.py)
member k = p L + l becomes lane l of pack p: the kernels see the cells, nodes and
ends of P = B / L members (the index arrays of members 0..P-1, which are those of any P
members shifted), and every float element holds the L members of a pack.  Plain NumPy,
used by the solver only.
"""
import numpy as np

from ..kernels import layout

MAX_LANES = 64     # the kernel code grows with the lanes (compile time ~ lanes x the scalar one)


class Shape:
    """Per-member counts of a stacked batch of B members, packed L per lane vector."""

    def __init__(self, members, lanes, ncells, nnodes, nends, nwave, nvessels):
        B, L = members, lanes
        if not (isinstance(L, (int, np.integer)) and 2 <= L <= MAX_LANES):
            raise ValueError(f"lanes must be an integer from 2 to {MAX_LANES}, got {lanes!r}")
        if not (isinstance(B, (int, np.integer)) and B >= 1 and B % L == 0):
            raise ValueError(f"lanes = {L} needs a number of members divisible by it, got {members!r}")
        for what, count in (("cells", ncells), ("nodes", nnodes), ("vessel ends", nends),
                            ("waveform samples", nwave), ("vessels", nvessels)):
            if count % B:
                raise ValueError(f"lanes: {count} {what} do not split into {B} equal members")
        self.B, self.L, self.P = B, L, B // L
        self.nc, self.nn, self.ne = ncells // B, nnodes // B, nends // B
        self.nw, self.nv = nwave // B, nvessels // B


def check_topology(sh, src, bf, ends, node_i, par):
    """ValueError unless every member has member 0's cells, ends, nodes and tube-law
    exponents (the values the kernels take from lane 0)."""
    B = sh.B
    k = np.arange(B)[:, None]

    def same(name, rows):
        bad = np.flatnonzero(np.any(rows != rows[0], axis=tuple(range(1, rows.ndim))))
        if bad.size:
            raise ValueError(f"lanes: member {bad[0]} differs from member 0 in its {name}; "
                             f"lanes need members of one topology (same cells per vessel)")
    same("cell layout", src.reshape(B, sh.nc) - k * sh.nc)
    b = bf.reshape(2, B, sh.nc).swapaxes(0, 1)
    same("boundary faces", np.where(b >= 0, b - k[:, :, None] * sh.ne, b))
    if sh.ne:
        e = ends[:, :B * sh.ne].reshape(layout.NEND, B, sh.ne).swapaxes(0, 1).copy()
        real = e[:, layout.END_SIDE] != 0          # side 0: a lumped item's virtual end
        e[:, layout.END_CELL] = np.where(real, e[:, layout.END_CELL] - k * sh.nc, 0)
        same("vessel ends", e)
    if sh.nn:
        ni = node_i[:, :B * sh.nn].reshape(layout.NNI, B, sh.nn).swapaxes(0, 1).copy()
        ni[:, layout.NI_END0] -= k * sh.ne
        # lumped references: nodes (a compartment, an element's ends) and virtual ends
        ni[:, layout.NI_VEND] = np.where(ni[:, layout.NI_VEND] >= 0, ni[:, layout.NI_VEND] - k * sh.ne, -1)
        ni[:, layout.NI_LA] = np.where(ni[:, layout.NI_LA] >= 0, ni[:, layout.NI_LA] - k * sh.nn, -1)
        elem = ni[:, layout.NI_TYPE] == layout.NODE_ELEMENT
        ni[:, layout.NI_LB] = np.where(elem, ni[:, layout.NI_LB] - k * sh.nn, ni[:, layout.NI_LB])
        # multirate: a mixed node's sink end and the ghosts that repeat its cell
        ni[:, layout.NI_SINK] = np.where(ni[:, layout.NI_SINK] >= 0,
                                         ni[:, layout.NI_SINK] - k * sh.ne, -1)
        g = slice(layout.NI_SINK_G, layout.NI_SINK_G + layout.NSINK_G)
        ni[:, g] = np.where(ni[:, g] >= 0, ni[:, g] - k[:, :, None] * sh.nc, -1)
        has = ni[:, layout.NI_WAVEN] > 0
        ni[:, layout.NI_WAVE0] = np.where(has, ni[:, layout.NI_WAVE0] - k * sh.nw, ni[:, layout.NI_WAVE0])
        same("nodes (type, ends or number of waveform samples)", ni)
    for row, name in ((layout.P_M, "tube-law exponent m"), (layout.P_N, "tube-law exponent n"),
                      (layout.P_RATE, "multirate rates")):
        same(name, par[row].reshape(B, sh.nc))


def pack(a, per, sh):
    """(..., B per) member-major -> (..., P per, L): member p L + l to lane l of pack p."""
    lead = a.shape[:-1]
    return np.ascontiguousarray(
        a.reshape(*lead, sh.P, sh.L, per).swapaxes(-1, -2).reshape(*lead, sh.P * per, sh.L))


def unpack(a, per, sh):
    """The inverse of pack: (..., P per, L) -> (..., B per)."""
    lead = a.shape[:-2]
    return a.reshape(*lead, sh.P, per, sh.L).swapaxes(-1, -2).reshape(*lead, sh.B * per)


def pack_wave(wave, sh):
    """Waveform samples (2, 1 + B nw): column 0 is a dummy; each member's samples follow."""
    body = pack(wave[:, 1:], sh.nw, sh) if sh.nw else np.zeros((2, 0, sh.L))
    return np.concatenate([np.repeat(wave[:, :1, None], sh.L, axis=2), body], axis=1)


def pack_points(pc0, pc1, pw, sh):
    """Sample points of the whole batch (cells of member k, or -e-1 for node end e) as points
    of the packs: returns (pc0, pc1, pw) of the distinct pack points and, per original point,
    its pack point and lane."""
    keys, index, which, lane = [], {}, [], []
    for c0, c1, w in zip(pc0, pc1, pw):
        if c0 < 0:
            k, e = divmod(-c0 - 1, sh.ne)
            p, l = divmod(k, sh.L)
            key = (-(p * sh.ne + e) - 1, 0, 0.0)
        else:
            k, c = divmod(c0, sh.nc)
            p, l = divmod(k, sh.L)
            key = (p * sh.nc + c, p * sh.nc + c1 - k * sh.nc, w)
        if key not in index:
            index[key] = len(keys)
            keys.append(key)
        which.append(index[key])
        lane.append(l)
    k0, k1, kw = zip(*keys)
    return list(k0), list(k1), list(kw), (np.array(which), np.array(lane))
