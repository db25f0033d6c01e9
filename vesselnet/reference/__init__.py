"""NumPy twins of the scheme's building blocks, the exact Riemann solver and the paper's cases.

Written for clarity and vectorised over cells; the Taichi kernels are tested against them
to round-off (tests/test_kernels_vs_reference.py).  Nothing in the solver imports them.

  dot            DOT fluctuations
  scheme         residual and one BPR(3,4,3) step of one vessel
  junction       boundary-node star states
  exact_riemann  exact solution of the Riemann problem (elastic, discontinuous properties)
  paper          the paper's test cases as data (section 5)
"""
