"""Linear viscoelastic generalised Maxwell solid in shear (Prony series) with an elastic bulk modulus.

Relaxation modulus (TPU KRYSTALFLEX PE499 of [Zhou2019], 17 terms)::

    G(t) = G0 (g_inf + sum_i g_i exp(-t / tau_i)),     sigma = s + K tr(eps) I  (hypoelastic).

Deviatoric stress s = s_inf + sum_i h_i with s_inf' = 2 G0 g_inf e' and Maxwell branches
h_i' + h_i / tau_i = 2 G0 g_i e' (e' the deviatoric rate of deformation, ' the Jaumann rate).
Each branch is integrated recursively with the exact exponential update for a strain rate that
is constant over the step (Taylor, Pister & Goudreau 1970; Simo & Hughes 1998, ch. 10), x = dt/tau:

    h_i(n+1) = exp(-x) Q h_i(n) Q^T + 2 G0 g_i (1 - exp(-x)) / x  De,

exact for piecewise-linear strain histories at any step size, unconditionally stable. Q is the
Hughes-Winget rotation (``material_point``). The dissipated energy of each branch,
integral h:h / (2 G_i tau_i) dt over the step, is integrated exactly too (closed form below).

G0 is **assumed** 1.0 GPa ([Zhou2019] does not print it). K defaults to the isotropic value from
nu = 0.485 and the instantaneous modulus G0 (g_inf + sum g_i): K = 2 G (1 + nu) / (3 (1 - 2 nu)),
about 33 GPa for G0 = 1 GPa; pass ``K`` to override.

hist layout (n_history = 1 + 6 N):
    0               dissipated energy density (J/m^3 of reference volume), >= 0
    1 + 6 i ... +6  Voigt deviatoric stress h_i of branch i (Pa), i = 0 .. N-1
params layout: K, G0, g_inf, N, g_1..g_N, tau_1..tau_N.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from meshes.validation import fail, number

from .material_point import WaveSpeed, kinematics, point_kernels, rotate_voigt

_OWNER = "Prony"

# [Zhou2019] TPU KRYSTALFLEX PE499: (g_i, tau_i / s), long-term g_inf = 0.001404
TPU_PE499_G = (0.44231, 0.11511, 0.17258, 0.08917, 0.07606, 0.04828, 0.02867, 0.01444, 0.00611,
               0.00249, 0.00097, 0.00058, 0.00050, 0.00041, 0.00036, 0.00029, 0.00016)
TPU_PE499_TAU = tuple(10.0 ** k for k in range(-10, 7))
TPU_PE499_G_INF = 0.001404


@dataclass(frozen=True)
class Prony(WaveSpeed):
    """Prony-series shear relaxation plus elastic bulk, SI units (Pa, s, kg/m^3)."""

    G0: float | None = None          # instantaneous shear modulus normaliser, Pa
    g: tuple | None = None           # relative branch weights g_i, -
    tau: tuple | None = None         # relaxation times tau_i, s
    g_inf: float | None = None       # long-term weight, - (None: 1 - sum g_i)
    rho: float | None = None         # density, kg/m^3
    K: float | None = None           # bulk modulus, Pa (None: from nu and G0)
    nu: float | None = None          # Poisson's ratio used when K is None, -

    def __post_init__(self):
        c = lambda name, *a: number(f"{_OWNER}.{name}", *a)  # noqa: E731
        c("G0", self.G0, "Pa", "a positive shear modulus", lambda v: v > 0)
        c("rho", self.rho, "kg/m^3", "a positive density", lambda v: v > 0)
        for name in ("g", "tau"):
            v = getattr(self, name)
            if v is None or (hasattr(v, "__len__") and len(v) == 0):
                fail(f"{_OWNER}.{name}", None, "", "a non-empty sequence")
            if isinstance(v, str) or not hasattr(v, "__len__"):
                fail(f"{_OWNER}.{name}", v, "", "a sequence, one per term")
        if len(self.g) != len(self.tau):
            raise ValueError(f"{_OWNER}.tau has {len(self.tau)} entries: expected one per weight "
                             f"g ({len(self.g)})")
        object.__setattr__(self, "g", tuple(c(f"g[{i}]", v, "-", "a weight g_i >= 0",
                                              lambda v: v >= 0) for i, v in enumerate(self.g)))
        object.__setattr__(self, "tau", tuple(
            c(f"tau[{i}]", v, "s", "a positive relaxation time", lambda v: v > 0)
            for i, v in enumerate(self.tau)))
        total = sum(self.g)
        if total > 1.0 + 1e-12:
            raise ValueError(f"{_OWNER}.g sums to {total:.6g} (-): expected the Prony weights "
                             "g_i to sum to at most 1")
        if self.g_inf is None:
            object.__setattr__(self, "g_inf", 1.0 - total)
        c("g_inf", self.g_inf, "-", f"a long-term weight in [0, {1 - total:.6g}] so that "
          "g_inf + sum g_i <= 1", lambda v: 0 <= v <= 1.0 - total + 1e-12)
        if self.K is None:
            nu = c("nu", self.nu, "-", "a Poisson's ratio in (-1, 0.5) (or give K)",
                   lambda v: -1.0 < v < 0.5)
            G = self.instantaneous_shear_modulus()
            object.__setattr__(self, "K", 2.0 * G * (1.0 + nu) / (3.0 * (1.0 - 2.0 * nu)))
        c("K", self.K, "Pa", "a positive bulk modulus", lambda v: v > 0)

    @classmethod
    def tpu_krystalflex_pe499(cls, G0: float = 1.0e9, **overrides) -> "Prony":
        """TPU interlayer of [Zhou2019]: 17-term table, g_inf = 0.001404, rho = 1070, nu = 0.485;
        G0 = 1 GPa is an assumption."""
        kw = dict(G0=G0, g=TPU_PE499_G, tau=TPU_PE499_TAU, g_inf=TPU_PE499_G_INF, rho=1070.0,
                  nu=0.485)
        kw.update(overrides)
        return cls(**kw)

    @property
    def n_terms(self) -> int:
        return len(self.g)

    @property
    def n_history(self) -> int:
        return 1 + 6 * self.n_terms

    def instantaneous_shear_modulus(self) -> float:
        return self.G0 * (self.g_inf + sum(self.g))

    def relaxation_modulus(self, t) -> np.ndarray:
        """G(t) = G0 (g_inf + sum g_i exp(-t/tau_i)) (Pa)."""
        t = np.asarray(t, dtype=np.float64)[..., None]
        return self.G0 * (self.g_inf + np.sum(np.array(self.g) * np.exp(-t / np.array(self.tau)), -1))

    def dilatational_modulus(self) -> float:
        """K + 4/3 G(0) (Pa): the instantaneous (stiffest) P-wave modulus, for the time step."""
        return self.K + 4.0 * self.instantaneous_shear_modulus() / 3.0

    def params(self) -> np.ndarray:
        return np.array([self.K, self.G0, self.g_inf, float(self.n_terms), *self.g, *self.tau],
                        dtype=np.float64)


@njit(cache=True)
def _factors(x):
    """exp(-x), (1 - exp(-x))/x, and the dissipation factors phi/x^2, E1^2/x, E2 (see update)."""
    if x <= 0.0:
        return 1.0, 1.0, 0.0, 0.0, 0.0
    e1 = -math.expm1(-x)                    # 1 - exp(-x)
    e2 = e1 - 0.5 * e1 * e1                 # (1 - exp(-2x)) / 2
    if x < 1e-3:                            # phi = x - e1 - e1^2/2 = x^3/3 - x^4/4 + 7x^5/60 - ...
        phi_x2 = x * (1.0 / 3.0 - x * (0.25 - x * (7.0 / 60.0 - x / 24.0)))
        gam = 1.0 - x * (0.5 - x * (1.0 / 6.0 - x / 24.0))
    else:
        phi_x2 = (x - e1 - 0.5 * e1 * e1) / (x * x)
        gam = e1 / x
    return 1.0 - e1, gam, phi_x2, e1 * e1 / x, e2


@njit(cache=True)
def step_factors(params, dt):
    """Each branch's step coefficients from ``_factors(dt / tau_i)``, (5, N): exp(-x),
    2 G_i (1 - exp(-x)) / x and the three dissipation factors 2 G_i phi/x^2, E1^2/x,
    E2 / (2 G_i) (0 for G_i = 0); the same at every point of a step, so a batch computes them
    once."""
    G0 = params[1]; N = int(params[3])
    out = np.zeros((5, N))
    for i in range(N):
        ex, gam, phi_x2, e1sq_x, e2 = _factors(dt / params[4 + N + i])
        Gi = G0 * params[4 + i]
        out[0, i] = ex
        out[1, i] = 2.0 * Gi * gam
        if Gi > 0.0:
            out[2, i] = 2.0 * Gi * phi_x2; out[3, i] = e1sq_x; out[4, i] = e2 / (2.0 * Gi)
    return out


@njit(cache=True)
def update(params, F_new, F_old, dt, sigma, hist):
    """One Prony step at one point (in place on sigma, hist); see the module docstring."""
    update_prepared(params, step_factors(params, dt), F_new, F_old, sigma, hist)


@njit(cache=True, fastmath={"reassoc", "contract"})
def update_prepared(params, fac, F_new, F_old, sigma, hist):
    """``update`` with the step's branch constants ``fac = step_factors(params, dt)``; the loop
    over the branches has no branch of its own and runs on whole vectors (reassociated sums).

    Dissipation of branch i over the step, with a = rotated h_i(n), c = deviatoric De, x = dt/tau:
    2 G_i c:c phi/x^2 + a:c E1^2/x + a:a E2 / (2 G_i), the exact integral of h:h/(2 G_i tau)."""
    K = params[0]; G0 = params[1]; ginf = params[2]; N = int(params[3])
    de, q, jm = kinematics(F_new, F_old)
    rotate_voigt(q, sigma, 0)
    tr = de[0] + de[1] + de[2]
    mean = (sigma[0] + sigma[1] + sigma[2]) / 3.0
    c0 = de[0] - tr / 3.0; c1 = de[1] - tr / 3.0; c2 = de[2] - tr / 3.0
    c3 = de[3]; c4 = de[4]; c5 = de[5]
    cc = c0 * c0 + c1 * c1 + c2 * c2 + 2.0 * (c3 * c3 + c4 * c4 + c5 * c5)
    # long-term deviator s_inf = dev(sigma) - sum a_i + 2 G0 g_inf c; then + sum h_i
    two_g = 2.0 * G0 * ginf
    s0 = sigma[0] - mean + two_g * c0; s1 = sigma[1] - mean + two_g * c1
    s2 = sigma[2] - mean + two_g * c2; s3 = sigma[3] + two_g * c3
    s4 = sigma[4] + two_g * c4; s5 = sigma[5] + two_g * c5
    q0, q1, q2, q3, q4, q5, q6, q7, q8 = q
    diss = 0.0
    for i in range(N):
        k = 1 + 6 * i
        # a = Q h_i Q^T (``rotate_voigt``, inline)
        x00 = hist[k]; x11 = hist[k + 1]; x22 = hist[k + 2]
        x12 = hist[k + 3]; x02 = hist[k + 4]; x01 = hist[k + 5]
        t00 = q0 * x00 + q1 * x01 + q2 * x02
        t01 = q0 * x01 + q1 * x11 + q2 * x12
        t02 = q0 * x02 + q1 * x12 + q2 * x22
        t10 = q3 * x00 + q4 * x01 + q5 * x02
        t11 = q3 * x01 + q4 * x11 + q5 * x12
        t12 = q3 * x02 + q4 * x12 + q5 * x22
        t20 = q6 * x00 + q7 * x01 + q8 * x02
        t21 = q6 * x01 + q7 * x11 + q8 * x12
        t22 = q6 * x02 + q7 * x12 + q8 * x22
        a0 = t00 * q0 + t01 * q1 + t02 * q2
        a1 = t10 * q3 + t11 * q4 + t12 * q5
        a2 = t20 * q6 + t21 * q7 + t22 * q8
        a3 = t10 * q6 + t11 * q7 + t12 * q8
        a4 = t00 * q6 + t01 * q7 + t02 * q8
        a5 = t00 * q3 + t01 * q4 + t02 * q5
        ex = fac[0, i]; b = fac[1, i]
        ac = a0 * c0 + a1 * c1 + a2 * c2 + 2.0 * (a3 * c3 + a4 * c4 + a5 * c5)
        aa = a0 * a0 + a1 * a1 + a2 * a2 + 2.0 * (a3 * a3 + a4 * a4 + a5 * a5)
        diss += cc * fac[2, i] + ac * fac[3, i] + aa * fac[4, i]
        h0 = ex * a0 + b * c0; h1 = ex * a1 + b * c1; h2 = ex * a2 + b * c2
        h3 = ex * a3 + b * c3; h4 = ex * a4 + b * c4; h5 = ex * a5 + b * c5
        hist[k] = h0; hist[k + 1] = h1; hist[k + 2] = h2
        hist[k + 3] = h3; hist[k + 4] = h4; hist[k + 5] = h5
        s0 += h0 - a0; s1 += h1 - a1; s2 += h2 - a2
        s3 += h3 - a3; s4 += h4 - a4; s5 += h5 - a5
    mean += K * tr
    sigma[0] = s0 + mean; sigma[1] = s1 + mean; sigma[2] = s2 + mean
    sigma[3] = s3; sigma[4] = s4; sigma[5] = s5
    hist[0] += jm * max(diss, 0.0)


@njit(parallel=True, cache=True)
def update_batch(params, F_new, F_old, dt, sigma, hist):
    """``update`` over n points: F_new, F_old (n,3,3), sigma (n,6), hist (n, 1+6N), in place."""
    fac = step_factors(params, dt)
    for i in prange(F_new.shape[0]):
        update_prepared(params, fac, F_new[i], F_old[i], sigma[i], hist[i])


point_kernels(Prony, update, update_batch)
