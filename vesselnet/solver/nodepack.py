"""Boundary nodes as the kernels' arrays: node_i / node_f rows per node, the vessel ends
(cell, side), the boundary faces of the end cells, and the waveform samples."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..kernels import layout as L

KIND_CODES = {"junction": L.NODE_JUNCTION, "flow": L.NODE_FLOW, "pressure": L.NODE_PRESSURE,
              "rcr": L.NODE_RCR, "resistance": L.NODE_RESIST, "reflection": L.NODE_REFLECT,
              "compartment": L.NODE_COMPARTMENT, "element": L.NODE_ELEMENT,
              "coupled": L.NODE_COUPLED}
LAW_CODES = {"compliance": L.LAW_COMPLIANCE, "chamber": L.LAW_CHAMBER,
             "resistor": L.LAW_RESISTOR, "rl": L.LAW_RL, "smooth": L.LAW_SMOOTH,
             "diode": L.LAW_DIODE, "link": L.LAW_LINK, "ideal": L.LAW_IDEAL}
# lumped parameters -> their node_f rows (the state y0 goes to NF_PC)
LUMP_ROWS = {"C": L.LF_C, "V0": L.LF_V0, "EA": L.LF_EA, "EB": L.LF_EB, "tC": L.LF_TC0,
             "TC": L.LF_TCD, "TR": L.LF_TRD, "period": L.NF_PERIOD, "R": L.LF_R, "L": L.LF_L,
             "Rmin": L.LF_RMIN, "Rmax": L.LF_RMAX, "k": L.LF_K, "y0": L.NF_PC,
             "B": L.LF_B, "one_way": L.LF_ONEWAY}


@dataclass
class NodeArrays:
    node_i: np.ndarray       # (NNI, max(nnodes, 1)) i32
    node_f: np.ndarray       # (NNF, max(nnodes, 1))
    ends: np.ndarray         # (NEND, max(nends, 1)) i32: END_CELL, END_SIDE
    bf: np.ndarray           # (2, ncells) i32: the end at a cell's left / right face, or -1
                             # (GHOST_SKIP: kernels/layout.py)
    wave: np.ndarray         # (2, 1 + samples): WAVE_T, WAVE_V; column 0 a dummy
    end_of: dict             # (vessel index, side) -> end index
    nnodes: int
    nends: int               # vessel ends, and one virtual end after each lumped item's own
    nlump: int = 0


def end_cell(v: dict, side: int) -> int:
    """The flat cell at a vessel's outlet (side +1) or inlet (-1)."""
    return v["offset"] + (v["ncells"] - 1 if side > 0 else 0)


def pack_nodes(vessels: list, nodes: list, ncells: int, st0: np.ndarray,
               skip_ghosts: bool = False) -> NodeArrays:
    """The node arrays of checked nodes on laid-out vessels (st0: the initial flat state,
    whose end-cell pressure starts an RCR's capacitor unless the node gives P_C0).
    skip_ghosts: the ghost cells beyond node ends get bf = GHOST_SKIP, so that the cell
    loops skip them (with linear ghosts no kernel reads them: kernels/ghosts.py)."""
    nn = len(nodes)
    nreal = sum(len(nd.ends) for nd in nodes)
    nlump = sum(nd.kind in ("compartment", "element", "coupled") for nd in nodes)
    ne = nreal + nlump
    node_i = np.zeros((L.NNI, max(nn, 1)), np.int32)
    node_f = np.zeros((L.NNF, max(nn, 1)))
    ends = np.zeros((L.NEND, max(ne, 1)), np.int32)
    ends[L.END_RATE] = 1                      # single rate (solver/multirate.py sets others)
    bf = np.full((2, ncells), -1, np.int32)
    t_list, v_list = [np.zeros(1)], [np.zeros(1)]
    nw = 1
    e = 0
    end_of = {}
    for k, nd in enumerate(nodes):
        node_i[L.NI_TYPE, k] = KIND_CODES[nd.kind]
        node_i[L.NI_NENDS, k] = len(nd.ends)
        node_i[L.NI_END0, k] = e
        node_i[L.NI_STATIC, k] = int(nd.static)
        node_i[L.NI_LA, k] = nd.drain
        node_i[L.NI_VEND, k] = -1
        node_i[L.NI_SINK:L.NI_SINK_G + L.NSINK_G, k] = -1
        node_i[L.NI_MR_LUMP, k] = 0
        node_f[L.NF_R1, k], node_f[L.NF_R2, k], node_f[L.NF_C, k] = nd.R1, nd.R2, nd.C
        node_f[L.NF_POUT, k], node_f[L.NF_RT, k] = nd.p_out, nd.Rt
        node_f[L.NF_PERIOD, k] = nd.period
        if nd.kind in ("flow", "pressure"):
            t = np.asarray(nd.wave_t, float)
            node_i[L.NI_WAVE0, k], node_i[L.NI_WAVEN, k] = nw, len(t)
            t_list.append(t)
            v_list.append(np.asarray(nd.wave_v, float))
            nw += len(t)
        for vi, side in nd.ends:
            cell = end_cell(vessels[vi], side)
            ends[L.END_CELL, e], ends[L.END_SIDE, e] = cell, side
            bf[1 if side > 0 else 0, cell] = e
            end_of[(vi, side)] = e
            e += 1
        if nd.lump is not None:
            # its virtual end (samples of V, Q, p) right after its own ends, so that every
            # member's ends stay one block (lane packing)
            node_i[L.NI_VEND, k] = e
            e += 1
        if nd.kind == "rcr":
            vi, side = nd.ends[0]
            cell = end_cell(vessels[vi], side)
            node_f[L.NF_PC, k] = st0[L.V_P, cell] if nd.P_C0 is None else nd.P_C0
        if nd.lump is not None:
            lp = nd.lump
            node_i[L.NI_LAW, k] = LAW_CODES[lp["law"]]
            node_i[L.NI_LA, k] = lp.get("a", -1)
            node_i[L.NI_LB, k] = lp.get("b", lp.get("dir", 0))
            for key, row in LUMP_ROWS.items():
                if key in lp:
                    node_f[row, k] = float(lp[key])
    if skip_ghosts:
        for k in range(e):
            if ends[L.END_SIDE, k] != 0:
                for g in (1, 2):
                    bf[:, ends[L.END_CELL, k] + g * ends[L.END_SIDE, k]] = L.GHOST_SKIP
    wave = np.stack([np.concatenate(t_list), np.concatenate(v_list)])
    return NodeArrays(node_i=node_i, node_f=node_f, ends=ends, bf=bf, wave=wave, end_of=end_of,
                      nnodes=nn, nends=ne, nlump=nlump)
