"""vesselnet: 1D blood flow in vessels and vessel networks.

Multiscale viscoelastic (Standard Linear Solid) wall model and its asymptotic-preserving
IMEX Runge-Kutta finite-volume scheme (Bertaglia & Pareschi), in Taichi kernels.

The layers, each importing only those below it (docs/architecture.md):
  units, files, backend    constants, atomic files, the one ti.init
  model                    tube laws, wall laws, vessels, nodes, tableau, WENO (NumPy)
  reference                NumPy twins of the scheme, exact Riemann solver, paper cases
  kernels                  the Taichi kernels
  solver                   flat layout, nodes, lanes, device arrays, the time loop
  network                  the JSON format, validation, builder
  run                      simulate, ensembles, results
  app                      command line, figures, benchmarks
"""
import os as _os

# keep stdout for results (--json prints one JSON object): no Taichi banner on import
_os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "False")
# no background thread at ti.init that asks Taichi's server for a newer version (a network
# request once a week, and a file read at every start)
_os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")

from . import backend  # noqa: E402,F401 (before any kernel module: its Taichi start-up mends)
from . import units  # noqa: E402
from .model import tubelaw, wall  # noqa: E402
from .model.nodes import Node  # noqa: E402
from .model.vessel import Vessel, cell_average  # noqa: E402
from .network import Network, NetworkError, load_network  # noqa: E402
from .run.cohort import simulate_ensemble  # noqa: E402
from .run.results import Results  # noqa: E402
from .run.simulate import simulate  # noqa: E402
from .solver import RunInfo, SimulationError, Solver  # noqa: E402

__version__ = "0.1.0"
__all__ = ["Network", "NetworkError", "load_network", "simulate", "simulate_ensemble", "Results", "Node",
           "Solver", "Vessel", "SimulationError", "RunInfo", "cell_average", "tubelaw", "units", "wall"]
