"""The network layer: the JSON format (version 1), its validation, and a Python builder.

  errors     NetworkError
  schema     the JSON schema and its check
  waveforms  inlet waveforms (samples, CSV files, Fourier series) in SI units
  vessels    solver vessels from validated entries
  validate   the semantic checks
  network    the Network description and builder; load_network
"""
from .errors import NetworkError
from .network import Network, load_network

__all__ = ["Network", "NetworkError", "load_network"]
