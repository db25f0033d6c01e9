"""The model in plain Python and NumPy: what the equations are, not how they run.

  tubelaw   tube laws of arteries and veins, wave speed, Riemann invariants
  wall      wall laws mapped onto the Standard Linear Solid
  vessel    one vessel on its mesh: geometry, wall, initial state, validation
  nodes     boundary nodes (junctions, inlets, outlets) as the solver takes them
  imex      the BPR(3,4,3) tableau
  weno      the WENO3 reconstruction (NumPy definition)
"""
