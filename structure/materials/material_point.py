"""The material-point contract shared by every structural material model, and its helpers.

Units: SI (m, kg, s, Pa, J). Stress is Cauchy stress in Voigt order (xx, yy, zz, yz, xz, xy) with
tensor (not engineering) shear components; strain increments are stored the same way.

The contract (what the element loop calls, one quadrature point at a time)::

    update(params: float64[:], F_new: float64[3,3], F_old: float64[3,3], dt: float,
           sigma: float64[6], hist: float64[:]) -> None          # in place

``F_old``/``F_new`` are the deformation gradients at the start/end of the step relative to one
fixed reference configuration, ``sigma`` enters as the Cauchy stress at the start of the step and
leaves as the stress at the end, ``hist`` holds the model's internal variables (all zero for a
virgin point). Each model module also provides ``update_batch(params, F_new (n,3,3),
F_old (n,3,3), dt, sigma (n,6), hist (n,nh))`` (numba ``parallel=True``) and a frozen dataclass with
``params()``, ``n_history``, ``rho``, ``dilatational_modulus()`` and ``wave_speed()``.

Objective stress rate. The hypoelastic models (Johnson-Cook, Prony, plastic-kinematic) integrate
the Jaumann rate with the Hughes-Winget algorithm (Hughes & Winget 1980, IJNME 15, 1862;
Belytschko et al. 2014, sec. 9.5): with the midpoint gradient F_m = (F_new + F_old)/2,

    L dt = (F_new - F_old) F_m^-1,   D dt = sym(L dt),   W dt = skew(L dt),
    Q = (I - W dt/2)^-1 (I + W dt/2)        (Cayley transform: exactly orthogonal),
    sigma_rot = Q sigma Q^T,  then  sigma_new = sigma_rot + (constitutive increment from D dt).

For a rigid rotation F = R(t) F0, L dt is exactly skew and Q equals R_new R_old^T, so stress and
tensor-valued history rotate exactly with the body (rotation increments below pi per step).
``polar_decomposition`` (F = R U) is provided for Green-Naghdi-type outputs and springback.

Energy densities in hist (plastic work, dissipation, stored energy) are per unit *reference*
volume: the element loop sums them with the reference quadrature weights.

Numba caching: a kernel's on-disk cache is keyed on its own file only, so after editing a helper
here delete ``structure/materials/__pycache__/*.nb[ic]`` (a fresh clone is unaffected).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numba import njit

VOIGT = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))


@runtime_checkable
class MaterialModel(Protocol):
    """What the element loop needs from a material dataclass."""

    rho: float

    @property
    def n_history(self) -> int: ...

    def params(self) -> np.ndarray: ...

    def dilatational_modulus(self) -> float: ...

    def wave_speed(self) -> float: ...


class WaveSpeed:
    """Mixin: the dilatational wave speed sqrt(M / rho) [m/s] from ``dilatational_modulus()``."""

    def wave_speed(self) -> float:
        return math.sqrt(self.dilatational_modulus() / self.rho)


@dataclass(frozen=True)
class IsotropicElastic(WaveSpeed):
    """Base of the models whose elasticity is Young's modulus and Poisson's ratio: their first
    three fields (the models' own follow)."""

    E: float | None = None            # Young's modulus, Pa
    nu: float | None = None           # Poisson's ratio, -
    rho: float | None = None          # density, kg/m^3

    def shear_modulus(self) -> float:
        return self.E / (2.0 * (1.0 + self.nu))

    def bulk_modulus(self) -> float:
        return self.E / (3.0 * (1.0 - 2.0 * self.nu))

    def dilatational_modulus(self) -> float:
        """K + 4G/3 [Pa]: the P-wave modulus, for the stable time step."""
        return self.bulk_modulus() + 4.0 * self.shear_modulus() / 3.0


def point_kernels(cls, update, update_batch) -> None:
    """Give a model's dataclass its module's point kernels as ``cls.update`` and
    ``cls.update_batch`` (the contract above), called once at the end of each model module."""
    cls.update = staticmethod(update)
    cls.update_batch = staticmethod(update_batch)


# ----------------------------------------------------------------------------- Voigt helpers
def from_voigt(v: np.ndarray) -> np.ndarray:
    """Voigt (..., 6) -> symmetric 3x3 tensor(s) (..., 3, 3)."""
    v = np.asarray(v, dtype=np.float64)
    T = np.empty(v.shape[:-1] + (3, 3))
    for k, (i, j) in enumerate(VOIGT):
        T[..., i, j] = v[..., k]
        T[..., j, i] = v[..., k]
    return T


def pressure(sigma: np.ndarray) -> np.ndarray:
    """Pressure p = -tr(sigma)/3 (Pa), positive in compression."""
    s = np.asarray(sigma)
    return -(s[..., 0] + s[..., 1] + s[..., 2]) / 3.0


def deviator(sigma: np.ndarray) -> np.ndarray:
    """Deviatoric part s = sigma + p I in Voigt order."""
    s = np.array(sigma, dtype=np.float64, copy=True)
    m = (s[..., 0] + s[..., 1] + s[..., 2]) / 3.0
    for k in range(3):
        s[..., k] -= m
    return s


def von_mises(sigma: np.ndarray) -> np.ndarray:
    """Von Mises equivalent stress sqrt(3/2 s:s) (Pa)."""
    s = deviator(sigma)
    ss = (s[..., 0] ** 2 + s[..., 1] ** 2 + s[..., 2] ** 2
          + 2.0 * (s[..., 3] ** 2 + s[..., 4] ** 2 + s[..., 5] ** 2))
    return np.sqrt(1.5 * ss)


# ----------------------------------------------------------------------------- numba kinematics
@njit(cache=True, inline="always")
def rows9(F):
    """The nine entries of a 3 x 3 array, row by row, as a tuple."""
    return (F[0, 0], F[0, 1], F[0, 2], F[1, 0], F[1, 1], F[1, 2], F[2, 0], F[2, 1], F[2, 2])


@njit(cache=True, inline="always")
def det9(f):
    """det F of a row-major 9-tuple."""
    return (f[0] * (f[4] * f[8] - f[5] * f[7]) - f[1] * (f[3] * f[8] - f[5] * f[6])
            + f[2] * (f[3] * f[7] - f[4] * f[6]))


@njit(cache=True, inline="always")
def hughes_winget(fn, fo):
    """The Hughes-Winget increment of the module docstring from F_new and F_old as row-major
    9-tuples: (D dt in Voigt tensor order as a 6-tuple, Q as a row-major 9-tuple,
    J = (det F_old + det F_new) / 2). Straight-line code: the element loop runs it over the
    points of an element at once (vectorised). Energy densities per reference volume use
    J sigma : D dt (det F_mid is not used for this: the midpoint of two rotations is no rotation)."""
    m00 = 0.5 * (fn[0] + fo[0]); m01 = 0.5 * (fn[1] + fo[1]); m02 = 0.5 * (fn[2] + fo[2])
    m10 = 0.5 * (fn[3] + fo[3]); m11 = 0.5 * (fn[4] + fo[4]); m12 = 0.5 * (fn[5] + fo[5])
    m20 = 0.5 * (fn[6] + fo[6]); m21 = 0.5 * (fn[7] + fo[7]); m22 = 0.5 * (fn[8] + fo[8])
    c00 = m11 * m22 - m12 * m21; c01 = m02 * m21 - m01 * m22; c02 = m01 * m12 - m02 * m11
    c10 = m12 * m20 - m10 * m22; c11 = m00 * m22 - m02 * m20; c12 = m02 * m10 - m00 * m12
    c20 = m10 * m21 - m11 * m20; c21 = m01 * m20 - m00 * m21; c22 = m00 * m11 - m01 * m10
    r = 1.0 / (m00 * c00 + m01 * c10 + m02 * c20)
    d00 = fn[0] - fo[0]; d01 = fn[1] - fo[1]; d02 = fn[2] - fo[2]
    d10 = fn[3] - fo[3]; d11 = fn[4] - fo[4]; d12 = fn[5] - fo[5]
    d20 = fn[6] - fo[6]; d21 = fn[7] - fo[7]; d22 = fn[8] - fo[8]
    # L dt = dF * inv(F_mid), inv = c * r
    l00 = (d00 * c00 + d01 * c10 + d02 * c20) * r
    l01 = (d00 * c01 + d01 * c11 + d02 * c21) * r
    l02 = (d00 * c02 + d01 * c12 + d02 * c22) * r
    l10 = (d10 * c00 + d11 * c10 + d12 * c20) * r
    l11 = (d10 * c01 + d11 * c11 + d12 * c21) * r
    l12 = (d10 * c02 + d11 * c12 + d12 * c22) * r
    l20 = (d20 * c00 + d21 * c10 + d22 * c20) * r
    l21 = (d20 * c01 + d21 * c11 + d22 * c21) * r
    l22 = (d20 * c02 + d21 * c12 + d22 * c22) * r
    de = (l00, l11, l22, 0.5 * (l12 + l21), 0.5 * (l02 + l20), 0.5 * (l01 + l10))
    # S = W dt / 2 with axial vector w: S x = w x x
    w1 = 0.25 * (l21 - l12); w2 = 0.25 * (l02 - l20); w3 = 0.25 * (l10 - l01)
    ww = w1 * w1 + w2 * w2 + w3 * w3
    f = 2.0 / (1.0 + ww)
    # Q = I + f (S + S^2),  S^2 = w w^T - |w|^2 I
    q = (1.0 + f * (w1 * w1 - ww), f * (-w3 + w1 * w2), f * (w2 + w1 * w3),
         f * (w3 + w2 * w1), 1.0 + f * (w2 * w2 - ww), f * (-w1 + w2 * w3),
         f * (-w2 + w3 * w1), f * (w1 + w3 * w2), 1.0 + f * (w3 * w3 - ww))
    return de, q, 0.5 * (det9(fn) + det9(fo))


@njit(cache=True)
def kinematics(F_new, F_old):
    """``hughes_winget`` of two 3 x 3 arrays."""
    return hughes_winget(rows9(F_new), rows9(F_old))


@njit(cache=True, inline="always")
def hooke_increment(G, K, de, s):
    """Hooke's law on the strain increment: s + lambda tr(de) I + 2 G de (Voigt 6-tuples,
    tensor shear), lambda = K - 2G/3: the elastic trial stress of the hypoelastic models."""
    tr = de[0] + de[1] + de[2]
    lam = K - 2.0 * G / 3.0
    return (s[0] + (lam * tr + 2.0 * G * de[0]), s[1] + (lam * tr + 2.0 * G * de[1]),
            s[2] + (lam * tr + 2.0 * G * de[2]), s[3] + 2.0 * G * de[3], s[4] + 2.0 * G * de[4],
            s[5] + 2.0 * G * de[5])


@njit(cache=True, inline="always")
def elastic_increment(G, K, de, sigma):
    """``hooke_increment`` in place on the array ``sigma`` (6)."""
    t = hooke_increment(G, K, de, (sigma[0], sigma[1], sigma[2], sigma[3], sigma[4], sigma[5]))
    for i in range(6):
        sigma[i] = t[i]


@njit(cache=True, inline="always")
def rotated(q, s):
    """Q s Q^T of the symmetric tensor s (Voigt 6-tuple) by Q (row-major 9-tuple), a 6-tuple."""
    s00 = s[0]; s11 = s[1]; s22 = s[2]; s12 = s[3]; s02 = s[4]; s01 = s[5]
    # T = Q s
    t00 = q[0] * s00 + q[1] * s01 + q[2] * s02
    t01 = q[0] * s01 + q[1] * s11 + q[2] * s12
    t02 = q[0] * s02 + q[1] * s12 + q[2] * s22
    t10 = q[3] * s00 + q[4] * s01 + q[5] * s02
    t11 = q[3] * s01 + q[4] * s11 + q[5] * s12
    t12 = q[3] * s02 + q[4] * s12 + q[5] * s22
    t20 = q[6] * s00 + q[7] * s01 + q[8] * s02
    t21 = q[6] * s01 + q[7] * s11 + q[8] * s12
    t22 = q[6] * s02 + q[7] * s12 + q[8] * s22
    # (T Q^T)_ij = sum_k T_ik Q_jk
    return (t00 * q[0] + t01 * q[1] + t02 * q[2], t10 * q[3] + t11 * q[4] + t12 * q[5],
            t20 * q[6] + t21 * q[7] + t22 * q[8], t10 * q[6] + t11 * q[7] + t12 * q[8],
            t00 * q[6] + t01 * q[7] + t02 * q[8], t00 * q[3] + t01 * q[4] + t02 * q[5])


@njit(cache=True)
def rotate_voigt(q, a, k):
    """In place: a[k:k+6] <- Q a Q^T for the symmetric tensor stored at a[k:k+6] (Voigt)."""
    t = rotated(q, (a[k], a[k + 1], a[k + 2], a[k + 3], a[k + 4], a[k + 5]))
    for i in range(6):
        a[k + i] = t[i]


@njit(cache=True)
def polar_decomposition(F):
    """F = R U with R proper orthogonal and U symmetric positive definite (via eig of F^T F)."""
    C = F.T @ F
    lam, V = np.linalg.eigh(C)
    U = np.zeros((3, 3))
    Uinv = np.zeros((3, 3))
    for a in range(3):
        s = math.sqrt(lam[a])
        for i in range(3):
            for j in range(3):
                U[i, j] += s * V[i, a] * V[j, a]
                Uinv[i, j] += V[i, a] * V[j, a] / s
    return F @ Uinv, U


# ----------------------------------------------------------------------------- drivers (tests)
def drive(update, params, F, t, n_history, sigma0=None, hist0=None):
    """Run ``update`` at one point over a prescribed history F (m,3,3) at times t (m,).

    Returns sigma (m, 6) and hist (m, n_history); row 0 is the initial state."""
    F = np.ascontiguousarray(F, dtype=np.float64)
    m = len(t)
    sig = np.zeros((m, 6))
    hist = np.zeros((m, n_history))
    if sigma0 is not None:
        sig[0] = sigma0
    if hist0 is not None:
        hist[0] = hist0
    for k in range(1, m):
        s = sig[k - 1].copy()
        h = hist[k - 1].copy()
        update(params, F[k], F[k - 1], float(t[k] - t[k - 1]), s, h)
        sig[k] = s
        hist[k] = h
    return sig, hist


def drive_diagonal(update, params, stretch, t, n_history, free=(1, 2), rtol=1e-10, maxit=60):
    """Diagonal F = diag(stretch[k]) with the stretch of the ``free`` axes solved each step so that
    their normal stresses vanish (uniaxial stress: free=(1, 2); equibiaxial: free=(2,)). The free
    axes share one stretch (isotropic material). Secant iteration on the mean free-axis stress.

    Returns sigma (m, 6), hist (m, n_history) and the solved stretches (m, 3)."""
    lam = np.array(stretch, dtype=np.float64, copy=True)
    free = list(free)
    m = len(t)
    sig = np.zeros((m, 6))
    hist = np.zeros((m, n_history))
    F_old = np.diag(lam[0])

    def trial(k, x):
        F_new = np.diag(lam[k]).copy()
        for a in free:
            F_new[a, a] = x
        s = sig[k - 1].copy()
        h = hist[k - 1].copy()
        update(params, F_new, F_old, float(t[k] - t[k - 1]), s, h)
        return np.mean(s[free]), s, h, F_new

    for k in range(1, m):
        x0 = lam[k - 1, free[0]]
        if k >= 2:
            x0 = x0 * x0 / lam[k - 2, free[0]]
        r0, s, h, Fn = trial(k, x0)
        x1 = x0 * (1.0 + 1e-6)
        for _ in range(maxit):
            scale = max(np.max(np.abs(s)), 1.0)
            if abs(r0) <= rtol * scale:
                break
            r1, s, h, Fn = trial(k, x1)
            if abs(r1) <= rtol * scale or r1 == r0:
                break
            x0, x1, r0 = x1, x1 - r1 * (x1 - x0) / (r1 - r0), r1
        else:
            raise RuntimeError(f"drive_diagonal: free-axis stress did not vanish at step {k}")
        for a in free:
            lam[k, a] = Fn[a, a]
        sig[k], hist[k], F_old = s, h, Fn
    return sig, hist, lam
