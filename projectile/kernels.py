"""SPH smoothing kernels in 3-D, both with support radius 2h.

Cubic spline (M4 B-spline), Monaghan & Lattanzio 1985, sigma = 1/(pi h^3), q = r/h:
    W = sigma (1 - 3/2 q^2 + 3/4 q^3)   0 <= q < 1
    W = sigma/4 (2 - q)^3              1 <= q < 2
Wendland C2, Wendland 1995 (Dehnen & Aly 2012 scaling to support 2h), alpha = 21/(16 pi h^3):
    W = alpha (1 - q/2)^4 (2 q + 1)     0 <= q < 2
Both integrate to one over R^3 (tested). ``kernel_id``: 0 cubic spline, 1 Wendland C2.
"""
import math

import numpy as np
from numba import njit

CUBIC_SPLINE = 0
WENDLAND_C2 = 1
KERNELS = {"cubic_spline": CUBIC_SPLINE, "wendland_c2": WENDLAND_C2}
SUPPORT = 2.0  # support radius in units of h, both kernels


def constants(dtype):
    """The numbers the kernels and the pair terms use, in one floating type (``F64``, ``F32``),
    so that the same code runs in either precision (a float64 literal would promote a float32
    expression to float64): indices ZERO, QUARTER, HALF, THREE_QUARTERS, ONE, TWO, THREE, and
    the cubic spline's and Wendland C2's normalisations."""
    return tuple(dtype(c) for c in (0.0, 0.25, 0.5, 0.75, 1.0, 2.0, 3.0, 1.0 / math.pi, 21.0 / (16.0 * math.pi),
                                    -105.0 / (16.0 * math.pi)))


ZERO, QUARTER, HALF, THREE_QUARTERS, ONE, TWO, THREE, SIGMA_CS, SIGMA_W, DSIGMA_W = range(10)
F64 = constants(np.float64)
F32 = constants(np.float32)


@njit(cache=True, inline="always")
def shape(kernel_id, q, k=F64):
    """Dimensionless kernel f(q) and its derivative f'(q), W = sigma f / h^3, dW/dr = sigma f' / h^4,
    written without branches (so that the pair loop vectorises): cubic spline with t = max(2 - q, 0),
    u = max(1 - q, 0): f = t^3/4 - u^3, f' = -3/4 t^2 + 3 u^2 (the two pieces above, sigma = 1/pi);
    Wendland C2 with t = max(1 - q/2, 0): f = t^4 (2 q + 1), f' = -5 q t^3 (sigma = 21/(16 pi)).
    ``k``: ``constants`` in the precision of q."""
    if kernel_id == CUBIC_SPLINE:
        t = max(k[TWO] - q, k[ZERO])
        u = max(k[ONE] - q, k[ZERO])
        return ((k[QUARTER] * t * t * t - u * u * u) * k[SIGMA_CS],
                (k[THREE] * u * u - k[THREE_QUARTERS] * t * t) * k[SIGMA_CS])
    t = max(k[ONE] - k[HALF] * q, k[ZERO])
    t3 = t * t * t
    return k[SIGMA_W] * t3 * t * (k[TWO] * q + k[ONE]), k[DSIGMA_W] * q * t3


@njit(cache=True, inline="always")
def w(kernel_id, r, h):
    """Kernel value W(r, h) [1/m^3]."""
    return shape(kernel_id, r / h)[0] / (h * h * h)


@njit(cache=True, inline="always")
def dw_dr(kernel_id, r, h):
    """Radial derivative dW/dr [1/m^4] (non-positive)."""
    return shape(kernel_id, r / h)[1] / (h * h * h * h)


def kernel_id(name: str) -> int:
    """Kernel id for a kernel name; a one-line error for an unknown one."""
    try:
        return KERNELS[name]
    except KeyError:
        raise ValueError(f"projectile.kernel = {name!r}: expected one of {sorted(KERNELS)}") from None


@njit(cache=True)
def w_array(kid, r, h):
    """Vectorised kernel value for tests and post-processing."""
    out = np.empty(r.size)
    for i in range(r.size):
        out[i] = w(kid, r[i], h)
    return out
