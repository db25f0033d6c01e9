"""Third-order WENO reconstruction from cell averages, in NumPy: the definition.

The host reconstructs the static wall parameters with it once per run (solver/layout.py);
the reference scheme uses it, and the Taichi WENO (kernels/weno.py) is tested against it.

All functions take the averages of cells i-1, i, i+1 (vm, v0, vp), a scale s that makes
the smoothness indicators dimensionless (the paper reconstructs the dimensionless
variables of its appendix, v/s) and eps (1e-6 by default, 1e-14 in the Riemann problems).

Two weight formulas over the same sub-stencils and linear weights d_k:
  'js' (Jiang-Shu):  alpha_k = d_k / (eps + beta_k)^2
  'z'  (Borges/Don WENO-Z, p = 2):  alpha_k = d_k (1 + (|beta_0 - beta_1| / (beta_k + eps))^2)
WENO3-JS falls to second order at smooth extrema; WENO-Z3 keeps (nearly) third order
there and is the default (see docs/numerics.md).
"""
import numpy as np

GAUSS2 = 1.0 / (2.0 * np.sqrt(3.0))   # interior Gauss points xi = -/+ GAUSS2 (cell = [-1/2, 1/2])
VARIANTS = ("z", "js")


def _weights(d0, d1, vm, v0, vp, s, eps, variant="z"):
    b0 = ((v0 - vm) / s) ** 2
    b1 = ((vp - v0) / s) ** 2
    if variant == "js":
        a0 = d0 / (eps + b0) ** 2
        a1 = d1 / (eps + b1) ** 2
    elif variant == "z":
        tau = np.abs(b0 - b1)
        a0 = d0 * (1.0 + (tau / (b0 + eps)) ** 2)
        a1 = d1 * (1.0 + (tau / (b1 + eps)) ** 2)
    else:
        raise ValueError(f"WENO variant must be one of {VARIANTS}, got {variant!r}")
    return a0 / (a0 + a1), a1 / (a0 + a1)


def faces(vm, v0, vp, s, eps, variant="z"):
    """(left edge value v^+_{i-1/2}, right edge value v^-_{i+1/2}) of cell i."""
    w0, w1 = _weights(2 / 3, 1 / 3, vm, v0, vp, s, eps, variant)
    left = w0 * (0.5 * vm + 0.5 * v0) + w1 * (1.5 * v0 - 0.5 * vp)
    w0, w1 = _weights(1 / 3, 2 / 3, vm, v0, vp, s, eps, variant)
    right = w0 * (-0.5 * vm + 1.5 * v0) + w1 * (0.5 * v0 + 0.5 * vp)
    return left, right


def gauss_point(vm, v0, vp, s, eps, xi, variant="z"):
    """Value and slope d/dxi at the interior point xi in (-1/2, 1/2).

    The two linear sub-stencil polynomials v0 + (v0 - vm) xi and v0 + (vp - v0) xi, with the
    linear weights that reproduce the parabola through the three averages:
    d_1 = (1 + xi - 1/(12 xi))/2 for values ((1/2, 1/2) at xi = -+1/(2 sqrt 3)) and
    d_1 = 1/2 + xi for slopes.
    """
    dval1 = 0.5 * (1.0 + xi - 1.0 / (12.0 * xi))
    w0, w1 = _weights(1.0 - dval1, dval1, vm, v0, vp, s, eps, variant)
    value = w0 * (v0 + (v0 - vm) * xi) + w1 * (v0 + (vp - v0) * xi)
    w0, w1 = _weights(0.5 - xi, 0.5 + xi, vm, v0, vp, s, eps, variant)
    slope = w0 * (v0 - vm) + w1 * (vp - v0)
    return value, slope


# which of the reconstruction scales (sA, sq, sp) makes each wall parameter dimensionless
PARAM_SCALE = {"A0": 0, "K0": 2, "Kinf": 2, "p0": 2}


def reconstruct(v, s, eps, variant="z"):
    """Left/right face values and Gauss-point (value, slope) of a padded array, cells 1..N+2."""
    vm, v0, vp = v[:-2], v[1:-1], v[2:]
    left, right = faces(vm, v0, vp, s, eps, variant)
    g = GAUSS2
    gm = gauss_point(vm, v0, vp, s, eps, -g, variant)
    gp = gauss_point(vm, v0, vp, s, eps, +g, variant)
    return left, right, gm, gp


def reconstruct_params(par, scales, eps, variant="z"):
    """WENO3 values of the static wall parameters (padded arrays) at faces and Gauss points.

    The parameters are extra variables of the augmented system (d/dt = 0), so they are
    reconstructed like the state; at a jump WENO picks the one-sided stencil, which keeps
    rest states exact.  Returns {name: (left, right, g-, g+)} for cells 1..N+2.
    """
    out = {}
    for name, si in PARAM_SCALE.items():
        left, right, gm, gp = reconstruct(par[name], scales[si], eps, variant)
        out[name] = (left, right, gm[0], gp[0])
    return out
