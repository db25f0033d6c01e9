"""Small NumPy reference implementations of each numerical building block.

They are written for clarity, vectorised over cells, and the Taichi kernels are tested
against them to round-off (tests/test_kernels_vs_reference.py).
"""
