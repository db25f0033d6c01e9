"""The solver layer: from vessels and nodes to the kernels' arrays, and the time loop.

  errors     SimulationError, RunInfo
  topology   checks of joins and nodes; chains of joined vessels
  layout     the flat cell layout, ghosts, static per-cell rows
  timestep   the time-step rule on the host
  nodepack   boundary nodes as arrays
  lanes      ensemble members packed in SIMD lanes
  hostio     host copies of the kernels' arrays (in place on the CPU)
  device     the kernels' arrays: allocation, upload, host views
  modes      fused / serial / parallel, workers and their shares
  failure    the message of a failed step
  sampling   sample points as kernel arguments
  solver     the Solver facade
"""
from .errors import RunInfo, SimulationError
from .solver import Solver

__all__ = ["Solver", "SimulationError", "RunInfo"]
