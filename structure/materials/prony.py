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

hist layout (n_history = 10 + 6 N):
    0                dissipated energy density (J/m^3 of reference volume), >= 0
    1 ... 9          R - I, the frame the branch stresses are kept in (row-major; ``update_prepared``)
    10 + m N + i     Voigt component m of the deviatoric stress of branch i in that frame
                     (Pa), i = 0 .. N-1 (component-major: a component of all branches is a vector)
                     (``branch_stresses`` gives them in the current frame)
params layout: K, G0, g_inf, N, g_1..g_N, tau_1..tau_N.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from meshes.validation import fail, number

from .material_point import WaveSpeed, hughes_winget, point_kernels, rotated, rows9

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
        return 10 + 6 * self.n_terms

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
    """Each branch's step coefficients from ``_factors(dt / tau_i)``, (7, max(N, 2)): exp(-x),
    2 G_i (1 - exp(-x)) / x and the three dissipation factors 2 G_i phi/x^2, E1^2/x,
    E2 / (2 G_i) (0 for G_i = 0); row 5 holds the sums of rows 2 and 1 (in columns 0 and 1),
    row 6 exp(-x) - 1 (from expm1: its digits where x is small). The same at every point of a
    step, so a batch computes them once."""
    G0 = params[1]; N = int(params[3])
    out = np.zeros((7, max(N, 2)))
    for i in range(N):
        x = dt / params[4 + N + i]
        ex, gam, phi_x2, e1sq_x, e2 = _factors(x)
        Gi = G0 * params[4 + i]
        out[0, i] = ex
        out[1, i] = 2.0 * Gi * gam
        if Gi > 0.0:
            out[2, i] = 2.0 * Gi * phi_x2; out[3, i] = e1sq_x; out[4, i] = e2 / (2.0 * Gi)
        out[5, 0] += out[2, i]; out[5, 1] += out[1, i]
        out[6, i] = math.expm1(-x) if x > 0.0 else 0.0
    return out


@njit(cache=True)
def update(params, F_new, F_old, dt, sigma, hist):
    """One Prony step at one point (in place on sigma, hist); see the module docstring."""
    update_prepared(params, step_factors(params, dt), F_new, F_old, sigma, hist)


@njit(cache=True, inline="always")
def turned_frame(q, dr):
    """R_new = Q R_old (row-major 9-tuples) of the branches' frame, from dr = R_old - I (the
    history stores R - I: a zero history is the identity frame, and small turns keep their
    digits)."""
    r = frame(dr)
    return (q[0] * r[0] + q[1] * r[3] + q[2] * r[6], q[0] * r[1] + q[1] * r[4] + q[2] * r[7],
            q[0] * r[2] + q[1] * r[5] + q[2] * r[8], q[3] * r[0] + q[4] * r[3] + q[5] * r[6],
            q[3] * r[1] + q[4] * r[4] + q[5] * r[7], q[3] * r[2] + q[4] * r[5] + q[5] * r[8],
            q[6] * r[0] + q[7] * r[3] + q[8] * r[6], q[6] * r[1] + q[7] * r[4] + q[8] * r[7],
            q[6] * r[2] + q[7] * r[5] + q[8] * r[8])


@njit(cache=True, inline="always")
def frame(dr):
    """R (row-major 9-tuple) from the stored R - I."""
    return (1.0 + dr[0], dr[1], dr[2], dr[3], 1.0 + dr[4], dr[5], dr[6], dr[7], 1.0 + dr[8])


@njit(cache=True, inline="always")
def frame_offset(r):
    """R - I, as the history stores it, from R (row-major 9-tuples)."""
    return (r[0] - 1.0, r[1], r[2], r[3], r[4] - 1.0, r[5], r[6], r[7], r[8] - 1.0)


@njit(cache=True, inline="always")
def transposed(r):
    """R^T of a row-major 9-tuple."""
    return (r[0], r[3], r[6], r[1], r[4], r[7], r[2], r[5], r[8])


@njit(cache=True, inline="always")
def predictor(params, fac, fn, fo, s, dr):
    """Everything of a step but the branches, from F_new, F_old (row-major 9-tuples), the old
    stress s (Voigt) and the old frame dr = R - I: (sigma without the branches' change, the new
    frame R, the deviatoric De in that frame cf, the branches' c:c dissipation, J).
    sigma here is Q s Q^T + (2 G0 g_inf + sum_i b_i) c + K tr(De) I. Straight-line code (the
    column pass runs it over an element's points at once)."""
    K = params[0]; two_g = 2.0 * params[1] * params[2] + fac[5, 1]
    de, q, jm = hughes_winget(fn, fo)
    a = rotated(q, s)
    r = turned_frame(q, dr)
    tr = de[0] + de[1] + de[2]
    c = (de[0] - tr / 3.0, de[1] - tr / 3.0, de[2] - tr / 3.0, de[3], de[4], de[5])
    cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + 2.0 * (c[3] * c[3] + c[4] * c[4] + c[5] * c[5])
    p = K * tr
    sigma = (a[0] + two_g * c[0] + p, a[1] + two_g * c[1] + p, a[2] + two_g * c[2] + p,
             a[3] + two_g * c[3], a[4] + two_g * c[4], a[5] + two_g * c[5])
    return sigma, r, rotated(transposed(r), c), cc * fac[5, 0], jm


@njit(cache=True, inline="always", fastmath={"reassoc", "contract"})
def _component(hist, k, N, fac, cm):
    """One Voigt component of all N branches, hist[k:k+N], in place: a -> exp(-x) a + b cm (one
    vector loop over the branches); returns sum a E1^2/x, sum a^2 E2/(2 G_i) and
    sum (exp(-x) - 1) a of the old values."""
    s3 = 0.0; s4 = 0.0; dm = 0.0
    for i in range(N):
        a = hist[k + i]
        s3 += a * fac[3, i]; s4 += a * a * fac[4, i]; dm += fac[6, i] * a
        hist[k + i] = fac[0, i] * a + fac[1, i] * cm
    return s3, s4, dm


@njit(cache=True, inline="always", fastmath={"reassoc", "contract"})
def branches(hist, N, fac, cf):
    """The branch update of one point's history row in place, given the deviatoric De in the
    frame cf: (the branches' a:c and a:a dissipation, sum_i (exp(-x_i) - 1) hf_i(n) in the frame)."""
    s30, s40, d0 = _component(hist, 10, N, fac, cf[0])
    s31, s41, d1 = _component(hist, 10 + N, N, fac, cf[1])
    s32, s42, d2 = _component(hist, 10 + 2 * N, N, fac, cf[2])
    s33, s43, d3 = _component(hist, 10 + 3 * N, N, fac, cf[3])
    s34, s44, d4 = _component(hist, 10 + 4 * N, N, fac, cf[4])
    s35, s45, d5 = _component(hist, 10 + 5 * N, N, fac, cf[5])
    diss = (cf[0] * s30 + cf[1] * s31 + cf[2] * s32 + s40 + s41 + s42
            + 2.0 * (cf[3] * s33 + cf[4] * s34 + cf[5] * s35 + s43 + s44 + s45))
    return diss, (d0, d1, d2, d3, d4, d5)


@njit(cache=True, inline="always")
def relaxed(sigma, r, d):
    """sigma + R d R^T: the predictor's stress plus the branches' change, turned out of the frame."""
    t = rotated(r, d)
    return (sigma[0] + t[0], sigma[1] + t[1], sigma[2] + t[2], sigma[3] + t[3], sigma[4] + t[4],
            sigma[5] + t[5])


@njit(cache=True)
def update_prepared(params, fac, F_new, F_old, sigma, hist):
    """``update`` with the step's branch constants ``fac = step_factors(params, dt)``:
    ``predictor``, ``branches``, ``relaxed``.

    The branch stresses are kept in a frame R that turns with the material (R_{n+1} = Q R_n, Q
    the step's Hughes-Winget rotation): h_i = R hf_i R^T. Then Q h_i Q^T = R_{n+1} hf_i R_{n+1}^T,
    and the recursion of the module docstring becomes, with cf = R_{n+1}^T c R_{n+1},

        hf_i(n+1) = exp(-x) hf_i(n) + 2 G0 g_i (1 - exp(-x)) / x  cf,

    the same numbers as rotating every branch every step, for two rotations per point instead
    of one per branch. The deviator is s(n+1) = dev(Q sigma Q^T) + 2 G0 g_inf c
    + R [sum_i (exp(-x_i) - 1) hf_i(n)] R^T + (sum_i b_i) c.

    Dissipation of branch i over the step, with a = hf_i(n), c = cf (the inner products are the
    same in either frame), x = dt/tau: 2 G_i c:c phi/x^2 + a:c E1^2/x + a:a E2 / (2 G_i), the
    exact integral of h:h/(2 G_i tau)."""
    s, r, cf, diss0, jm = predictor(params, fac, rows9(F_new), rows9(F_old),
                                    (sigma[0], sigma[1], sigma[2], sigma[3], sigma[4], sigma[5]),
                                    (hist[1], hist[2], hist[3], hist[4], hist[5], hist[6], hist[7],
                                     hist[8], hist[9]))
    dr = frame_offset(r)
    for m in range(9):
        hist[1 + m] = dr[m]
    diss, d = branches(hist, int(params[3]), fac, cf)
    t = relaxed(s, r, d)
    for i in range(6):
        sigma[i] = t[i]
    hist[0] += jm * max(diss0 + diss, 0.0)


def branch_stresses(hist) -> np.ndarray:
    """The branch stresses h_i = R hf_i R^T (Voigt, Pa) of one point's history row, (N, 6)."""
    hist = np.asarray(hist, dtype=np.float64)
    R = np.reshape(frame(hist[1:10]), (3, 3))
    hf = hist[10:].reshape(6, -1).T                           # (N, 6)
    idx = ((0, 5, 4), (5, 1, 3), (4, 3, 2))
    t = R @ hf[:, idx] @ R.T                                  # (N, 3, 3)
    return np.stack([t[:, 0, 0], t[:, 1, 1], t[:, 2, 2], t[:, 1, 2], t[:, 0, 2], t[:, 0, 1]], 1)


@njit(parallel=True, cache=True)
def update_batch(params, F_new, F_old, dt, sigma, hist):
    """``update`` over n points: F_new, F_old (n,3,3), sigma (n,6), hist (n, 1+6N), in place."""
    fac = step_factors(params, dt)
    for i in prange(F_new.shape[0]):
        update_prepared(params, fac, F_new[i], F_old[i], sigma[i], hist[i])


point_kernels(Prony, update, update_batch)
