"""The ghost cells beyond a vessel end at a boundary node, as the reconstructions see them.

The flat layout (solver/layout.py) keeps two ghost cells beyond every vessel end; at a
node they are copies of the end cell.  A copy makes the WENO3 stencil that reaches into
them flat, so WENO picks it and the reconstruction of the end cell (its faces, Gauss
points and boundary-extrapolated state) is first order: the error of a whole network
then falls only as dx (a tube between an inflow and a resistance: order 1.2-1.6, where
periodic vessels show the scheme's 3).  Read as linear extrapolations of the end cell
and its neighbour instead,

    ghost_1 = v_0 + (v_0 - v_1),   ghost_2 = v_0 + 2 (v_0 - v_1),

the two candidate stencils of WENO3 coincide with the line through v_0 and v_1, so every
value reconstructed in the end cell is second-order accurate.  The wall parameters are
extrapolated the same way (solver/layout.py), so a state at rest (A = A0, p = p0) stays
exactly at rest.  An area (and a stiffness) is kept above half the end cell's, so a
steep end cannot make a ghost negative.  A vessel of one cell between two nodes keeps
copies (it has no neighbour to extrapolate with).

With linear ghosts nothing reads the ghost cells beyond node ends, so the cell loops skip
them (bf = GHOST_SKIP, solver/nodepack.py): at coarse meshes they were a large part of
the work (ADAN56 at 4 cm: 308 ghost cells beside 263 cells).
make_cfg(..., linear_ghosts=False) gives the copies of earlier versions.
"""
import taichi as ti

from .layout import linear_ghosts

FLOOR = 0.5          # an extrapolated area is at least this fraction of the end cell's


@ti.func
def _line(v0, v1, k, positive: ti.template()):
    """v0 + k (v0 - v1); with positive, at least FLOOR v0."""
    g = v0 + k * (v0 - v1)
    if ti.static(positive):
        g = ti.select(g > FLOOR * v0, g, FLOOR * v0)
    return g


@ti.func
def modes(bf: ti.template(), src: ti.template(), i):
    """How the reads beyond cell i's neighbours change on each side (read once per cell,
    used for A, q and p): 0 as stored; 1 i starts (ends) its chain at a node: both ghosts
    extrapolated; 2 its neighbour does: the second one; 3 a one-cell chain between two
    nodes: copies of cell i."""
    eL = bf[0, i]
    eR = bf[1, i]
    jm = src[i - 1]
    jp = src[i + 1]
    mL = 0
    mR = 0
    if eL >= 0 and eR >= 0:
        mL = 3
        mR = 3
    else:
        if eL >= 0:
            mL = 1
        elif bf[0, jm] >= 0 and bf[1, jm] < 0:
            mL = 2
        if eR >= 0:
            mR = 1
        elif bf[1, jp] >= 0 and bf[0, jp] < 0:
            mR = 2
    return mL, mR


@ti.func
def stencil(mL, mR, vm2, vm1, v0, vp1, vp2, positive: ti.template(), cfg: ti.template()):
    """The five values around a cell with the ghosts beyond a node end of its chain read
    as linear extrapolations (modes gives mL, mR); as stored with linear_ghosts off."""
    a2, a1, b1, b2 = vm2, vm1, vp1, vp2
    if ti.static(linear_ghosts(cfg)):
        if mL == 3:
            a2, a1, b1, b2 = v0, v0, v0, v0
        else:
            if mL == 1:
                a1 = _line(v0, vp1, 1.0, positive)
                a2 = _line(v0, vp1, 2.0, positive)
            elif mL == 2:
                a2 = _line(vm1, v0, 1.0, positive)
            if mR == 1:
                b1 = _line(v0, vm1, 1.0, positive)
                b2 = _line(v0, vm1, 2.0, positive)
            elif mR == 2:
                b2 = _line(vp1, v0, 1.0, positive)
    return a2, a1, b1, b2


@ti.func
def end_stencil(bf: ti.template(), c, s, v_end, v_inner, v_ghost, positive: ti.template(),
                cfg: ti.template()):
    """(inner, ghost): the values on either side of end cell c (side s: +1 the vessel's
    end, -1 its start) for the reconstruction at its node face: its inner neighbour and the
    extrapolation of the two; a one-cell chain between two nodes has copies of v_end on both
    sides (the ghost cells themselves are not kept); with linear_ghosts off, the cells'."""
    a, g = v_inner, v_ghost
    if ti.static(linear_ghosts(cfg)):
        other = bf[0, c] if s > 0 else bf[1, c]
        a, g = v_end, v_end
        if other < 0:
            a, g = v_inner, _line(v_end, v_inner, 1.0, positive)
    return a, g
