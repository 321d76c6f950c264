"""Johnson-Cook plasticity (hypoelastic, Jaumann rate, radial return) for 2024-T3 aluminium.

Flow stress (Johnson & Cook 1983, 7th Int. Symp. Ballistics; constants of [Zhou2019])::

    sigma_y = (A + B eps_p^n) (1 + C ln eps_dot*) (1 - T*^m),
    eps_dot* = max(eps_dot_p / eps_dot0, 1),     T* = (T - T_room) / (T_melt - T_room) in [0, 1].

Elasticity is hypoelastic, sigma_rot = Q sigma Q^T + lambda tr(D dt) I + 2 G D dt (Hughes-Winget
Jaumann update, see ``material_point``); J2 plasticity by radial return (Simo & Hughes 1998,
ch. 3): with the trial von Mises stress q_tr the plastic increment d solves

    q_tr - 3 G d = sigma_y(eps_p + d, d / dt)

by a bracketed Newton iteration started from the last step's plastic rate, so the rate term
uses the *plastic* strain rate of the step (consistent viscoplastic form). Below the reference
rate eps_dot0 (1 /s, **assumed**) the rate factor is 1: the usual clamp that keeps ln from going
negative.

Temperature: isothermal by default (``taylor_quinney = 0``: T = T_room, T* = 0, factor 1, as the
reference allows). With 0 < taylor_quinney <= 1 the point heats adiabatically,
dT = taylor_quinney * dW_p / (rho cp) (W_p and rho per reference volume), and the softening of
the step uses T from the start of the step (staggered). T_melt = 775 K and cp = 875 J/(kg K) are
**assumed** handbook values for 2024.

hist layout (n_history = 4):
    0  equivalent plastic strain eps_p (-)
    1  plastic work density W_p = sum J q d (J/m^3 of reference volume, >= 0, all dissipated
       as heat)
    2  temperature rise above T_room (K); stays 0 when isothermal
    3  equivalent plastic strain rate of the last step (1/s)
params layout: G, K, A, B, n, C, eps_dot0, m, T_room, T_melt, taylor_quinney, rho, cp.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from meshes.validation import number

from .material_point import IsotropicElastic, hooke_increment, hughes_winget, point_kernels, rotated, rows9

N_HISTORY = 4
_OWNER = "JohnsonCook"


@dataclass(frozen=True)
class JohnsonCook(IsotropicElastic):
    """Johnson-Cook constants after E, nu and rho (``IsotropicElastic``), SI units (Pa, K, kg/m^3,
    J/(kg K), 1/s)."""

    A: float | None = None            # initial yield stress, Pa
    B: float | None = None            # hardening modulus, Pa
    n: float | None = None            # hardening exponent, -
    C: float | None = None            # strain-rate coefficient, -
    eps_dot0: float = 1.0             # reference strain rate, 1/s (assumed)
    m: float = 1.0                    # thermal softening exponent, -
    T_room: float = 293.15            # K
    T_melt: float = 775.0             # K (assumed)
    taylor_quinney: float = 0.0       # fraction of plastic work to heat; 0 = isothermal
    cp: float = 875.0                 # specific heat, J/(kg K) (assumed)

    def __post_init__(self):
        pos = lambda v: v > 0  # noqa: E731
        c = lambda name, *a: number(f"{_OWNER}.{name}", *a)  # noqa: E731
        c("E", self.E, "Pa", "a positive Young's modulus", pos)
        c("nu", self.nu, "-", "a Poisson's ratio in (-1, 0.5)", lambda v: -1.0 < v < 0.5)
        c("rho", self.rho, "kg/m^3", "a positive density", pos)
        c("A", self.A, "Pa", "a positive initial yield stress A", pos)
        c("B", self.B, "Pa", "a hardening modulus B >= 0", lambda v: v >= 0)
        c("n", self.n, "-", "a hardening exponent n in (0, 1]", lambda v: 0 < v <= 1)
        c("C", self.C, "-", "a strain-rate coefficient C >= 0", lambda v: v >= 0)
        c("eps_dot0", self.eps_dot0, "1/s", "a positive reference strain rate", pos)
        c("m", self.m, "-", "a positive thermal softening exponent", pos)
        c("T_room", self.T_room, "K", "a positive room temperature", pos)
        c("T_melt", self.T_melt, "K", "a melting temperature above T_room", lambda v: v > self.T_room)
        c("taylor_quinney", self.taylor_quinney, "-", "a heat fraction in [0, 1] (0 = isothermal)",
          lambda v: 0 <= v <= 1)
        c("cp", self.cp, "J/(kg K)", "a positive specific heat", pos)

    @classmethod
    def aluminium_2024_t3(cls, adiabatic: bool = False, **overrides) -> "JohnsonCook":
        """2024-T3 of [Zhou2019]: A = 265 MPa, B = 426 MPa, n = 0.34, C = 0.015, m = 1; E, nu, rho
        handbook values (assumed); isothermal unless ``adiabatic`` (Taylor-Quinney 0.9)."""
        kw = dict(E=73.1e9, nu=0.33, rho=2780.0, A=265e6, B=426e6, n=0.34, C=0.015,
                  eps_dot0=1.0, m=1.0, taylor_quinney=0.9 if adiabatic else 0.0)
        kw.update(overrides)
        return cls(**kw)

    @property
    def n_history(self) -> int:
        return N_HISTORY

    def params(self) -> np.ndarray:
        return np.array([self.shear_modulus(), self.bulk_modulus(), self.A, self.B, self.n, self.C,
                         self.eps_dot0, self.m, self.T_room, self.T_melt, self.taylor_quinney,
                         self.rho, self.cp], dtype=np.float64)


@njit(cache=True, inline="always")
def _hardening(p, ep0, bp0, d):
    """B (ep0 + d)^n from bp0 = B ep0^n: for d < 1e-3 ep0 the binomial series of
    (1 + d/ep0)^n to its x^5 term (the rest is below 1e-18 of it: round-off, and no pow),
    else the pow itself."""
    n = p[4]
    if d < 1e-3 * ep0:
        x = d / ep0
        return bp0 * (1.0 + n * x * (1.0 + (n - 1.0) / 2.0 * x * (1.0 + (n - 2.0) / 3.0 * x * (
            1.0 + (n - 3.0) / 4.0 * x * (1.0 + (n - 4.0) / 5.0 * x)))))
    return p[3] * (ep0 + d) ** n


@njit(cache=True)
def _flow(p, ep0, bp0, d, dt, theta):
    """Flow stress at ep0 + d and its derivative with respect to the plastic increment d
    (d > 0), bp0 = B ep0^n."""
    C = p[5]
    bp = _hardening(p, ep0, bp0, d)
    h = p[2] + bp
    dh = p[4] * bp / (ep0 + d)
    rate = d / (dt * p[6]) if dt > 0.0 else 0.0
    if rate > 1.0:
        r = 1.0 + C * math.log(rate)
        return h * r * theta, (dh * r + h * C / d) * theta
    return h * theta, dh * theta


@njit(cache=True, inline="always")
def trial(params, fn, fo, s):
    """The elastic predictor: the start-of-step stress s (Voigt 6-tuple) rotated by the
    Hughes-Winget Q of F_old -> F_new (row-major 9-tuples ``fn``, ``fo``) plus Hooke's increment;
    returns (trial stress 6-tuple, its von Mises stress q_tr, J). Straight-line code (the
    element loop runs it over an element's points at once)."""
    de, q, jm = hughes_winget(fn, fo)
    a = hooke_increment(params[0], params[1], de, rotated(q, s))
    mean = (a[0] + a[1] + a[2]) / 3.0
    s0 = a[0] - mean; s1 = a[1] - mean; s2 = a[2] - mean
    qtr = math.sqrt(1.5 * (s0 * s0 + s1 * s1 + s2 * s2 + 2.0 * (a[3] ** 2 + a[4] ** 2 + a[5] ** 2)))
    return a, qtr, jm


@njit(cache=True, inline="always")
def radial_return(params, dt, qtr, jm, h):
    """The plastic corrector at one point, from its history h = (eps_p, W_p, dT, rate) (a
    tuple: no array views in the element loop): (f, new history), f the factor that scales the
    trial deviator (sigma = mean + f s_tr; 1 where the point stays elastic)."""
    G = params[0]
    ep = h[0]
    if qtr <= params[2] and h[2] == 0.0:       # below A and unheated: elastic, no pow needed
        return 1.0, (ep, h[1], h[2], 0.0)
    # the same values as the general expressions, without their pow where the base is 0
    # (isothermal or unheated: theta = 1 - 0^m = 1; virgin point: B 0^n = 0)
    theta = 1.0
    if h[2] != 0.0:
        tstar = min(max(h[2] / (params[9] - params[8]), 0.0), 1.0)
        theta = 1.0 - tstar ** params[7]
    bp0 = params[3] * ep ** params[4] if ep != 0.0 else 0.0
    if qtr <= (params[2] + bp0) * theta:
        return 1.0, (ep, h[1], h[2], 0.0)
    d = _plastic_increment(params, dt, qtr, ep, bp0, theta, h[3] * dt)
    qn = qtr - 3.0 * G * d
    dw = jm * qn * d             # per reference volume: J sigma : D_p dt
    heat = params[10] * dw / (params[11] * params[12]) if params[10] > 0.0 else 0.0
    return qn / qtr, (ep + d, h[1] + dw, h[2] + heat, d / dt if dt > 0.0 else 0.0)


@njit(cache=True)
def _plastic_increment(params, dt, qtr, ep, bp0, theta, d):
    """Bracketed Newton on g(d) = qtr - 3 G d - sigma_y(ep + d, d/dt) (g decreasing, g(hi) <= 0),
    warm-started at ``d`` (the previous step's plastic rate times dt: a continuing flow barely
    changes it). Stops when |g| is below 1e-11 q_tr, the bracket has closed, or a Newton step
    moves d by under 1e-7 d and the stress 3 G d by under 1e-9 q_tr: the step's own error,
    quadratic in it, is then below the residual test's (and that saves its evaluation). Both
    bounds: near a virgin point the hardening slope n B ep^(n-1) is unbounded, so a step small
    in stress alone can still be far from the root."""
    G = params[0]
    lo = 0.0
    hi = (qtr - (params[2] + bp0) * theta) / (3.0 * G)
    if not 0.0 < d < hi:
        d = hi
    for _ in range(60):
        sy, dsy = _flow(params, ep, bp0, d, dt, theta)
        g = qtr - 3.0 * G * d - sy
        if g > 0.0:
            lo = d
        else:
            hi = d
        if abs(g) <= 1e-11 * qtr or hi - lo <= 1e-16 * hi:
            break
        dn = d + g / (3.0 * G + dsy)
        if dn <= lo or dn >= hi:
            dn = 0.5 * (lo + hi)
        elif abs(dn - d) <= 1e-7 * d and 3.0 * G * abs(dn - d) <= 1e-9 * qtr:
            return dn
        d = dn
    return d


@njit(cache=True, inline="always")
def scale_deviator(s, f):
    """mean + f (s - mean) of a Voigt 6-tuple."""
    mean = (s[0] + s[1] + s[2]) / 3.0
    return ((s[0] - mean) * f + mean, (s[1] - mean) * f + mean, (s[2] - mean) * f + mean,
            s[3] * f, s[4] * f, s[5] * f)


@njit(cache=True)
def update(params, F_new, F_old, dt, sigma, hist):
    """One Johnson-Cook step at one point (in place on sigma, hist): ``trial``, then
    ``radial_return``; see the module docstring."""
    a, qtr, jm = trial(params, rows9(F_new), rows9(F_old),
                       (sigma[0], sigma[1], sigma[2], sigma[3], sigma[4], sigma[5]))
    f, h = radial_return(params, dt, qtr, jm, (hist[0], hist[1], hist[2], hist[3]))
    if f != 1.0:
        a = scale_deviator(a, f)
    for i in range(6):
        sigma[i] = a[i]
    for i in range(4):
        hist[i] = h[i]


@njit(parallel=True, cache=True)
def update_batch(params, F_new, F_old, dt, sigma, hist):
    """``update`` over n points: F_new, F_old (n,3,3), sigma (n,6), hist (n,4), in place."""
    for i in prange(F_new.shape[0]):
        update(params, F_new[i], F_old[i], dt, sigma[i], hist[i])


point_kernels(JohnsonCook, update, update_batch)
