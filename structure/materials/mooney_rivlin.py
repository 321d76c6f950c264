"""Nearly incompressible Mooney-Rivlin hyperelasticity for the rubber gaskets of [Zhou2019].

Strain energy per reference volume (Mooney 1940, J. Appl. Phys. 11, 582; Rivlin 1948, Phil. Trans.
R. Soc. A 241, 379; decoupled form of Simo & Hughes 1998 ch. 9 / Holzapfel 2000 sec. 6.5)::

    W = C10 (I1b - 3) + C01 (I2b - 3) + K/2 (J - 1)^2,
    Bb = J^(-2/3) F F^T,  I1b = tr Bb,  I2b = (I1b^2 - tr(Bb^2)) / 2,

Cauchy stress::

    sigma = (2/J) dev[(C10 + I1b C01) Bb - C01 Bb^2] + K (J - 1) I.

The stress is a function of F_new alone, so it is objective by construction (sigma(R F) =
R sigma(F) R^T); F_old, dt and the incoming sigma are not used. The initial shear modulus is
mu0 = 2 (C10 + C01); K defaults to 2000 (C10 + C01) (K / mu0 = 1000, nu ~ 0.4995, about 1.7 GPa,
an **assumed** rubber value: the study gives no bulk modulus). An inverted point (J <= 0) returns
NaN stress so the element loop sees it.

hist layout (n_history = 1):
    0  stored strain energy density W (J/m^3 of reference volume); no dissipation
params layout: C10, C01, K.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from meshes.validation import fail, number

from .material_point import WaveSpeed, det9, point_kernels, rows9

N_HISTORY = 1
_OWNER = "MooneyRivlin"


@dataclass(frozen=True)
class MooneyRivlin(WaveSpeed):
    """Mooney-Rivlin constants, SI units (Pa, kg/m^3)."""

    C10: float | None = None     # Pa
    C01: float | None = None     # Pa
    K: float | None = None       # bulk modulus, Pa
    rho: float | None = None     # density, kg/m^3

    def __post_init__(self):
        c = lambda name, *a: number(f"{_OWNER}.{name}", *a)  # noqa: E731
        c("C10", self.C10, "Pa", "C10 >= 0", lambda v: v >= 0)
        c("C01", self.C01, "Pa", "C01 >= 0", lambda v: v >= 0)
        if self.C10 + self.C01 <= 0:
            fail(f"{_OWNER}.C10 + C01", self.C10 + self.C01, "Pa",
                 "a positive initial shear modulus 2 (C10 + C01)")
        c("K", self.K, "Pa", "a positive bulk modulus", lambda v: v > 0)
        c("rho", self.rho, "kg/m^3", "a positive density", lambda v: v > 0)

    @classmethod
    def gasket_zhou2019(cls, K: float | None = None, nu: float | None = None,
                        **overrides) -> "MooneyRivlin":
        """Gasket rubber of [Zhou2019]: C10 = 0.69 MPa, C01 = 0.17 MPa, rho = 1060. Bulk modulus
        K (Pa) or, if given, from Poisson's ratio nu; default K = 2000 (C10 + C01) (assumed)."""
        C10, C01 = 0.69e6, 0.17e6
        if K is None and nu is not None:
            nu = number(f"{_OWNER}.nu", nu, "-", "a Poisson's ratio in (-1, 0.5)", lambda v: -1.0 < v < 0.5)
            mu = 2.0 * (C10 + C01)
            K = 2.0 * mu * (1.0 + nu) / (3.0 * (1.0 - 2.0 * nu))
        kw = dict(C10=C10, C01=C01, K=2000.0 * (C10 + C01) if K is None else K, rho=1060.0)
        kw.update(overrides)
        return cls(**kw)

    @property
    def n_history(self) -> int:
        return N_HISTORY

    def shear_modulus(self) -> float:
        """Initial shear modulus mu0 = 2 (C10 + C01) (Pa)."""
        return 2.0 * (self.C10 + self.C01)

    def dilatational_modulus(self) -> float:
        """K + 4/3 mu0 (Pa) at the reference state; K dominates (K / mu0 >> 1), so the estimate
        holds under large shear too."""
        return self.K + 4.0 * self.shear_modulus() / 3.0

    def params(self) -> np.ndarray:
        return np.array([self.C10, self.C01, self.K], dtype=np.float64)


@njit(cache=True, inline="always")
def inverse_cube_root_squared(J):
    """J^(-2/3) without a libm call, so that it vectorises: y = J^(-1/3) from the Taylor seed
    1 - d/3 + 2 d^2/9 (d = J - 1) and five division-free Newton steps on y^-3 = J,
    y <- y (4 - J y^3) / 3, whose relative error e goes to 2 e^2: the seed's error is under 3 %
    for J in [0.5, 2] (``CUBE_ROOT_RANGE``), so the result is exact to round-off there."""
    d = J - 1.0
    y = 1.0 - d / 3.0 + 2.0 * d * d / 9.0
    for _ in range(5):
        y = y * (4.0 - J * y * y * y) / 3.0
    return y * y


CUBE_ROOT_RANGE = (0.5, 2.0)


@njit(cache=True, inline="always")
def stress(params, f, J, s):
    """(Cauchy stress, a Voigt 6-tuple; stored energy W) at F (row-major 9-tuple) with J = det F
    and s = J^(-2/3); see the module docstring. Straight-line code (the column pass runs it over
    an element's points side by side)."""
    C10 = params[0]; C01 = params[1]; K = params[2]
    # Bb = J^-2/3 F F^T in Voigt order (b0..b5)
    b0 = s * (f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    b1 = s * (f[3] * f[3] + f[4] * f[4] + f[5] * f[5])
    b2 = s * (f[6] * f[6] + f[7] * f[7] + f[8] * f[8])
    b3 = s * (f[3] * f[6] + f[4] * f[7] + f[5] * f[8])
    b4 = s * (f[0] * f[6] + f[1] * f[7] + f[2] * f[8])
    b5 = s * (f[0] * f[3] + f[1] * f[4] + f[2] * f[5])
    # Bb^2 (symmetric)
    bb0 = b0 * b0 + b5 * b5 + b4 * b4
    bb1 = b5 * b5 + b1 * b1 + b3 * b3
    bb2 = b4 * b4 + b3 * b3 + b2 * b2
    bb3 = b5 * b4 + b1 * b3 + b3 * b2
    bb4 = b0 * b4 + b5 * b3 + b4 * b2
    bb5 = b0 * b5 + b5 * b1 + b4 * b3
    I1 = b0 + b1 + b2
    I2 = 0.5 * (I1 * I1 - (bb0 + bb1 + bb2))
    c1 = C10 + I1 * C01
    t0 = c1 * b0 - C01 * bb0; t1 = c1 * b1 - C01 * bb1; t2 = c1 * b2 - C01 * bb2
    m = (t0 + t1 + t2) / 3.0
    g = 2.0 / J
    p = K * (J - 1.0)
    return ((g * (t0 - m) + p, g * (t1 - m) + p, g * (t2 - m) + p, g * (c1 * b3 - C01 * bb3),
             g * (c1 * b4 - C01 * bb4), g * (c1 * b5 - C01 * bb5)),
            C10 * (I1 - 3.0) + C01 * (I2 - 3.0) + 0.5 * K * (J - 1.0) ** 2)


@njit(cache=True, inline="always")
def point_stress(params, f):
    """``stress`` at F (row-major 9-tuple) with J^(-2/3) from pow; NaN stress and energy at an
    inverted point (J <= 0)."""
    J = det9(f)
    if not J > 0.0:
        nan = np.nan
        return (nan, nan, nan, nan, nan, nan), nan
    return stress(params, f, J, J ** (-2.0 / 3.0))


@njit(cache=True)
def update(params, F_new, F_old, dt, sigma, hist):
    """Cauchy stress of F_new into sigma, stored energy into hist[0]; see the module docstring."""
    a, w = point_stress(params, rows9(F_new))
    for i in range(6):
        sigma[i] = a[i]
    hist[0] = w


@njit(parallel=True, cache=True)
def update_batch(params, F_new, F_old, dt, sigma, hist):
    """``update`` over n points: F_new (n,3,3) (F_old unused), sigma (n,6), hist (n,1), in place."""
    for i in prange(F_new.shape[0]):
        update(params, F_new[i], F_old[i], dt, sigma[i], hist[i])


point_kernels(MooneyRivlin, update, update_batch)
