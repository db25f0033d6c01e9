"""Array layout of the kernels: the name of every row, and the compile-time configuration.

The solver (vesselnet/solver) fills these arrays; the kernels read them by these names
only.  Every array is a ti.ndarray, so the kernels compile once per process whatever the
mesh.  Float arrays hold f64, or (lane mode) vectors of L f64, one lane per ensemble
member (see lanes.py).

  st[slot, var, cell]   state; var = V_A, V_Q, V_P (area A [m^2], flow rate q = Au
                        [m^3/s], pressure p [Pa]).  Slots 0/1 hold Q^n and Q^{n+1}
                        (which is which flips every step: ints[I_PAR] is the slot of Q^n);
                        slots 2, 3, 4 hold stages 2, 3, 4 (stages.cell_pass).  Stage 5 is
                        Q^{n+1}: its A and q equal stage 4's (globally stiffly accurate).
  res[row, cell]        stored stage residuals (rows R_*), each a group of one row per stage
  par[row, cell]        static per-cell data (rows P_*), including the WENO values of the
                        wall parameters at faces and Gauss points (groups of 4 rows, AT_*)
  src[cell]             the vessel cell whose work a (ghost) cell repeats
  bf[side, cell]        vessel end (index into the end arrays) of a cell's left (0) or
                        right (1) face when that face lies at a boundary node, else -1
  bs[var, end]          star state (A, q, p) of every vessel end at a node
  eb[row, end]          per-end scratch of the node Newton (rows EB_*)
  ends[row, end]        END_CELL: the end cell, END_SIDE: +1 the vessel ends at the node
                        (its outlet), -1 it starts there (its inlet)
  node_i / node_f       per-node integers (NI_*) and floats (NF_*)
  wave[row, sample]     inflow waveform samples: WAVE_T times [s], WAVE_V values (one
                        dummy column 0; each node's samples at NI_WAVE0 .. + NI_WAVEN)
  scal[row, pack]       per-pack floats (S_*): one column in scalar mode, one per pack of
                        lane vectors in lane mode, so every member has its own t and dt
  ints[row]             integers (I_*); in lane mode it grows by one count of written
                        samples per pack and lane from I_LANE_NSAMP on
"""
# ----------------------------------------------------------------------- state variables
V_A, V_Q, V_P = 0, 1, 2             # rows of st[slot, var, cell], bs[var, end], sample out
NVAR = 3
NSLOT = 5                           # Q^n, Q^{n+1} (by parity) and stages 2, 3, 4
SLOT_STAGE4 = 4

# ----------------------------------------------------------------------- static per-cell rows
# The wall parameters A0, K0, Kinf, p0 are reconstructed once (WENO3, solver/params.py):
# 4 rows each, at the left face, right face and the two interior Gauss points of a cell.
AT_LEFT, AT_RIGHT, AT_GAUSS_M, AT_GAUSS_P = 0, 1, 2, 3
P_A0, P_K0, P_KI, P_P0 = 0, 4, 8, 12
P_TAU = 16                          # relaxation time tau_r [s]
P_M, P_N = 17, 18                   # tube-law exponents (the same in every lane)
P_RHO = 19                          # blood density [kg/m^3]
P_INV_DX = 20                       # 1/dx [1/m]
P_SA, P_SQ, P_SP = 21, 22, 23       # inverse reconstruction scales of A, q, p
P_A0C, P_K0C = 24, 25               # cell averages of A0, K0 (wave speed of the CFL rule)
P_DTPAR = 26                        # parabolic time-step bound nu (dx/L)^2 Tbar [s]
P_CFLDX = 27                        # CFL dx [m]
P_FRIC = 28                         # wall friction 2 (gamma + 2) pi mu / rho [m^2/s]
P_RATE = 29                         # multirate: the cell's step in base steps (1, 2, 4, ...)
NLEVELS = 5                         # multirate: rates 1, 2, 4, 8, 16 (level lv: rate 2^lv)
NPAR = 30

# ----------------------------------------------------------------------- stage residuals
# Each a group of rows indexed by the (0-based) stage j: L_A, L_q and L_pd of the three
# explicit stages; L_pnc and the relaxation p - F(A) of the implicit stages.
R_LA, R_LQ, R_LPD = 0, 3, 6         # stages 1..3
R_LPNC, R_REL = 9, 12               # stages 1..3 (stage 4's stay in registers)
NRES = 15

# ----------------------------------------------------------------------- per-pack floats
S_T = 0                             # time [s]
S_DT = 1                            # this step's time step
S_DTNEXT = 2                        # the next step's (CFL minimum over the pack's cells)
S_TEND = 3                          # end time of this launch
S_IEPS = 4                          # 1 / WENO epsilon
S_BADT = 5                          # time of a failed step
S_TPREV = 6                         # time of the previous step (in-kernel sampling)
S_STATUS = 7                        # status as a float (one host read gives t and status)
NSCAL = 8

# ----------------------------------------------------------------------- integers
I_PAR = 0                           # slot of Q^n (0 or 1)
I_STEPS = 1                         # steps taken
I_STATUS = 2                        # STATUS_*
I_BADCELL = 3                       # first non-physical cell (NCELL: none)
I_NCELL = 4                         # cells of the kernel arrays
I_NNODE = 5                         # nodes of the kernel arrays
I_BADNODE = 6                       # first node that failed (NNODE: none)
I_SPLIT = 7                         # 1: land the last steps on t_end in equal steps
I_NSAMP = 8                         # samples written (in-kernel sampling)
I_NPACK = 9                         # packs (1 in scalar mode)
I_NCP, I_NNP, I_NEP = 10, 11, 12    # cells, nodes, ends per pack
I_ALLDONE = 13                      # 1: every pack and lane is at t_end
I_NLUMP = 14                        # lumped (0D) items among the nodes (0: no lumped pass)
I_MICRO = 15                        # multirate: base step within the macro step (0 .. NMICRO-1)
I_NMICRO = 16                       # multirate: base steps per macro step (1: single rate)
NINTS = 18
I_LANE_NSAMP = NINTS                # lane mode: samples written, per pack and lane
STATUS_OK, STATUS_NONPHYSICAL, STATUS_NODE = 0, 1, 2

# ----------------------------------------------------------------------- vessel ends
END_CELL, END_SIDE = 0, 1
END_RATE = 2                        # multirate: the end's vessel's step in base steps
# multirate, at a node whose ends step at different rates: 1 where the end's cell takes
# its share of the node's mass imbalance (kernels/multirate.py)
END_SHARE = 3
NEND = 4
# node Newton scratch per end: boundary-extrapolated A, u; Gamma_3 = p_b - psi_E0(A_b);
# the face's A0, K0; the iterate A and its u
EB_A, EB_U, EB_G3, EB_A0, EB_K0, EB_AIT, EB_UIT, EB_CB, EB_H, EB_DH = range(10)
# multirate, at a node whose ends step at different rates (kernels/multirate.py): the end's
# boundary-extrapolated (A, q, p) at its last two step times T1 < T2 (rows EB_V1 + var,
# EB_V2 + var), the end time TN of the step it is taking, and the mass M it has passed to
# the node since the last macro step
EB_T1, EB_T2, EB_TN, EB_V1, EB_V2, EB_M = 10, 11, 12, 13, 16, 19
# and, at an NI_MR_LUMP node, the mass the 0D part has received from the end
EB_R = 20
# the junction Newton's du/dA at the iterate (its last step is taken along it)
EB_DU = 21
NEB = 22

# ----------------------------------------------------------------------- nodes
NODE_JUNCTION, NODE_FLOW, NODE_PRESSURE, NODE_RCR, NODE_RESIST, NODE_REFLECT = range(1, 7)
# lumped (0D) items live among the nodes (kernels/lumped.py): a compartment and a 0D-0D
# element have no vessel end; a coupled element joins one vessel end to a compartment
NODE_COMPARTMENT, NODE_ELEMENT, NODE_COUPLED = 7, 8, 9
# node_i rows: kind, number of ends, first end, first waveform sample and their count,
# 1 for a junction of static pressure; lumped: the items an element joins (a -> b; a
# coupled element: its compartment in NI_LA and in NI_LB +1 when the flow's `from` end is
# the vessel, -1 when it is the compartment; an RCR: NI_LA the compartment it drains into,
# or -1), the law (LAW_*), and the virtual end whose star state slot holds (V, Q, p) for
# the samples
NI_TYPE, NI_NENDS, NI_END0, NI_WAVE0, NI_WAVEN, NI_STATIC = range(6)
NI_LA, NI_LB, NI_LAW, NI_VEND = 6, 7, 8, 9
# multirate: at a node whose ends step at different rates, the end that takes the node's
# mass imbalance after each macro step (-1: every end at one rate)
NI_SINK = 10
NI_SINK_G = 11                      # and the (up to four) ghost cells that repeat its cell, or -1
NSINK_G = 4
# multirate: 1 at a node between a vessel end of rate > 1 and the 0D part (a coupled end, an
# RCR draining into a compartment): the 0D part, stepping with the base step, gets that
# end's flow as last solved, and the difference is put right after each macro step
NI_MR_LUMP = 15
NNI = 16
LAW_COMPLIANCE, LAW_CHAMBER = 0, 1                              # compartments
LAW_RESISTOR, LAW_RL, LAW_SMOOTH, LAW_DIODE, LAW_LINK, LAW_IDEAL = 0, 1, 2, 3, 4, 5  # elements
# node_f rows: R1 (or R), R2 [Pa s/m^3], C [m^3/Pa], p_out [Pa], reflection coefficient,
# waveform period [s], capacitor pressure P_C [Pa], the RCR right-hand side F_k of the
# three explicit stages (3 rows), the junction's last mass residual, and 1 after a failure
NF_R1, NF_R2, NF_C, NF_POUT, NF_RT, NF_PERIOD, NF_PC = range(7)
NF_F = 7                            # rows NF_F + k, k = 0, 1, 2
NF_RES, NF_FAIL = 10, 11
# lumped items: the state (V [m^3] of a compartment, Q [m^3/s] of an rl element) is NF_PC
# and its stage right-hand sides NF_F + k; parameters C, V0, EA, EB, tC, TC, TR (the
# period is NF_PERIOD), R, L, Rmin, Rmax, valve steepness k; the stage value of the state,
# the stage pressure of a compartment (or flow of an element) and the accumulated
# dV/dt of a compartment; NF_Q2: an RCR's outflow (P_C - p_out)/R2 at the stage
LF_C, LF_V0, LF_EA, LF_EB, LF_TC0, LF_TCD, LF_TRD = range(12, 19)
LF_R, LF_L, LF_RMIN, LF_RMAX, LF_K = range(19, 24)
LF_YK, LF_P, LF_ACC, NF_Q2 = range(24, 28)
# an rl element's Bernoulli loss B [Pa s^2/m^6] and 1.0 when it is one-way (a valve)
LF_B, LF_ONEWAY = 28, 29
# a junction's head at its last solve and the acoustic estimate it started from (the next
# solve starts from the one shifted by the change of the other)
NF_HJ, NF_HA = 30, 31
NNF = 32
WAVE_T, WAVE_V = 0, 1

# ----------------------------------------------------------------------- configuration
# The compile-time switch of every kernel: the WENO weights and the lanes per vector
# (0: scalars), cfg = weno + 2 * lanes.  The helpers run at compile time (ti.static).
WENO_Z, WENO_JS = 0, 1


GHOSTS_LINEAR = 64   # flag of make_cfg: node-end ghost cells as linear extrapolations
GHOST_SKIP = -2      # bf of a node-end ghost cell that no kernel reads (linear ghosts)


def make_cfg(weno: int, lanes: int = 0, linear_ghosts: bool = True) -> int:
    """The compile-time configuration for WENO variant `weno`, `lanes` lanes (< 32) and the
    ghost cells of vessel ends at nodes (kernels/ghosts.py)."""
    return weno + 2 * lanes + (GHOSTS_LINEAR if linear_ghosts else 0)


def nlanes(cfg: int) -> int:
    """Lanes per vector of a configuration (0: scalar mode)."""
    return (cfg % GHOSTS_LINEAR) // 2


def linear_ghosts(cfg: int) -> bool:
    """Whether a configuration extrapolates the node-end ghosts linearly (else copies)."""
    return cfg >= GHOSTS_LINEAR


def weno_of(cfg: int) -> int:
    """WENO variant of a configuration (WENO_Z or WENO_JS)."""
    return cfg % 2

