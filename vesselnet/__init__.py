"""vesselnet: 1D blood flow in vessels and vessel networks.

Multiscale viscoelastic (Standard Linear Solid) wall model and its asymptotic-preserving
IMEX Runge-Kutta finite-volume scheme (Bertaglia & Pareschi), in Taichi kernels.
"""
import os as _os

# keep stdout for results (--json prints one JSON object): no Taichi banner on import
_os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "False")

from . import tubelaw, wall  # noqa: E402
from .ensemble import simulate_ensemble  # noqa: E402
from .network import Network, NetworkError, load_network
from .nodes import Node
from .results import Results
from .simulate import simulate
from .solver import RunInfo, SimulationError, Solver
from .vessel import Vessel, cell_average

__version__ = "0.1.0"
__all__ = ["Network", "NetworkError", "load_network", "simulate", "simulate_ensemble", "Results", "Node",
           "Solver", "Vessel", "SimulationError", "RunInfo", "cell_average", "tubelaw", "wall"]
