"""The Taichi layer: the scheme's hot loops as Taichi functions and kernels.

One concern per module, importing downward in this order:
  layout     names of every array row and the compile-time configuration (plain Python)
  types      argument types of the entry kernels
  lanemath   math on scalars or lane vectors (what Taichi's LLVM vectors lack)
  lanes      values of the current mode: scalars or lane vectors
  tubelaw    the tube law: wave speed, celerity integral
  tableau    the BPR(3,4,3) coefficients as compile-time constants
  weno       WENO3 reconstruction
  dot        DOT fluctuations on the segment path
  residual   the semi-discrete residual of one cell
  timestep   the time-step rule, step start and end
  stages     stage updates (explicit A, q; implicit p) and the pass over the cells
  waveform   prescribed waveforms
  nodes      the star states of vessel ends at boundary nodes (one Newton for all kinds)
  workers    threads of the fused kernels and their barrier
  step       one time step from the above
  sampling   point values and samples at fixed times
  entry      the kernels the solver launches
Each numerical building block has a NumPy twin in vesselnet/reference (or model/weno.py),
and tests/test_kernels_vs_reference.py checks them against each other.
"""
