"""vesselnet: 1D blood flow in vessels and vessel networks.

Multiscale viscoelastic (Standard Linear Solid) wall model and its asymptotic-preserving
IMEX Runge-Kutta finite-volume scheme (Bertaglia & Pareschi), in Taichi kernels.
"""
from . import tubelaw, wall
from .solver import RunInfo, SimulationError, Solver
from .vessel import Vessel, cell_average

__version__ = "0.1.0"
__all__ = ["Solver", "Vessel", "SimulationError", "RunInfo", "cell_average", "tubelaw", "wall"]
