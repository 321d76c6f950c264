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

hist layout (n_history = 5):
    0  equivalent plastic strain eps_p (-)
    1  plastic work density W_p = sum J q d (J/m^3 of reference volume, >= 0, all dissipated
       as heat)
    2  temperature rise above T_room (K); stays 0 when isothermal
    3  equivalent plastic strain rate of the last step (1/s)
    4  hardening stress B eps_p^n (Pa), kept with eps_p so that a point above A is checked
       against its yield stress without a pow; the return's Newton steps take the hardening and
       the log of the rate by series from the step's first evaluation (``hardening``,
       ``_log_rate``): one pow and one log a yielding point, not five
params layout: G, K, A, B, n, C, eps_dot0, m, T_room, T_melt, taylor_quinney, rho, cp, and the
binomial series' coefficients (n - k) / (k + 1), k = 1 .. 4 (``_binomial``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from meshes.validation import number

from .material_point import IsotropicElastic, hooke_increment, hughes_winget, point_kernels, rotated, rows9

N_HISTORY = 5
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
        n = self.n
        return np.array([self.shear_modulus(), self.bulk_modulus(), self.A, self.B, n, self.C,
                         self.eps_dot0, self.m, self.T_room, self.T_melt, self.taylor_quinney,
                         self.rho, self.cp, (n - 1.0) / 2.0, (n - 2.0) / 3.0, (n - 3.0) / 4.0,
                         (n - 4.0) / 5.0], dtype=np.float64)


SERIES = 1e-3             # a step of relative size below this is taken by series, not pow/log
BINOMIAL = 13             # params[13:17]: the binomial series' coefficients (n - k) / (k + 1)


@njit(cache=True, inline="always")
def _binomial(p, x):
    """(1 + x)^n for |x| < SERIES: the binomial series to its x^5 term (the rest is below
    1e-18 of it: round-off, and no pow), its coefficients from ``params``."""
    c = BINOMIAL
    return 1.0 + p[4] * x * (1.0 + p[c] * x * (1.0 + p[c + 1] * x * (
        1.0 + p[c + 2] * x * (1.0 + p[c + 3] * x))))


@njit(cache=True, inline="always")
def _log1p(x):
    """ln(1 + x) for |x| < SERIES: the series to its x^5 term (the rest is below 2e-19)."""
    return x * (1.0 - x * (0.5 - x * (1.0 / 3.0 - x * (0.25 - x * 0.2))))


@njit(cache=True, inline="always")
def hardening(p, ep, d, ref):
    """B (ep + d)^n from ``ref`` = (d_r, B (ep + d_r)^n, 1 / (ep + d_r) or 0), the hardening
    at an increment d_r already known: by ``_binomial`` where d is within SERIES of d_r
    relative to ep + d_r, else the pow itself."""
    if abs(d - ref[0]) < SERIES * (ep + ref[0]):
        return ref[1] * _binomial(p, (d - ref[0]) * ref[2])
    return p[3] * (ep + d) ** p[4]


@njit(cache=True, inline="always")
def _log_rate(rate, d, ref):
    """ln(rate) at increment d, rate > 1, from ``ref`` = (d_r, ln rate_r, 1 / d_r) (d_r = 0:
    none yet): by ``_log1p`` where d is within SERIES of d_r relative to it, else the log."""
    if abs(d - ref[0]) < SERIES * ref[0]:
        return ref[1] + _log1p((d - ref[0]) * ref[2])
    return math.log(rate)


@njit(cache=True)
def _flow(p, ep, d, per_rate, theta, hard, log_rate):
    """Flow stress at ep + d and its derivative with respect to the plastic increment d (d > 0;
    ``per_rate`` = 1 / (dt eps_dot0), 0 for dt = 0), and the references for the next
    evaluation (``hardening``'s, ``_log_rate``'s): a Newton step moves d little, so only the
    first evaluation of a point pays for a pow and a log, and each pays one division for
    1 / d and 1 / (ep + d)."""
    C = p[5]
    bp = hardening(p, ep, d, hard)
    h = p[2] + bp
    r = 1.0 / (d * (ep + d))
    inv_d = (ep + d) * r
    inv_b = d * r
    dh = p[4] * bp * inv_b
    rate = d * per_rate
    if rate > 1.0:
        lr = _log_rate(rate, d, log_rate)
        f = 1.0 + C * lr
        return h * f * theta, (dh * f + h * C * inv_d) * theta, (d, bp, inv_b), (d, lr, inv_d)
    return h * theta, dh * theta, (d, bp, inv_b), log_rate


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
    """The plastic corrector at one point, from its history h = (eps_p, W_p, dT, rate, B eps_p^n)
    (a tuple: no array views in the element loop): (f, new history), f the factor that scales
    the trial deviator (sigma = mean + f s_tr; 1 where the point stays elastic)."""
    theta = yield_softening(params, qtr, h)
    if theta < 0.0:
        return 1.0, elastic_history(h)
    d, bp = _plastic_increment(params, dt, qtr, h[0], h[4], theta, h[3] * dt)
    return plastic_history(params, dt, qtr, jm, h, d, bp)


@njit(cache=True, inline="always")
def yield_softening(params, qtr, h):
    """The thermal factor theta = 1 - T*^m of a point whose trial stress q_tr is above its
    yield stress (A + B eps_p^n) theta, -1 where it stays elastic. The same values as the
    general expressions, without their pow where the base is 0 (unheated: theta = 1)."""
    if qtr <= params[2] and h[2] == 0.0:       # below A and unheated: elastic, no pow needed
        return -1.0
    theta = 1.0
    if h[2] != 0.0:
        tstar = min(max(h[2] / (params[9] - params[8]), 0.0), 1.0)
        theta = 1.0 - tstar ** params[7]
    return theta if qtr > (params[2] + h[4]) * theta else -1.0


@njit(cache=True, inline="always")
def elastic_history(h):
    """The history after an elastic step: the plastic rate 0, the rest as it was."""
    return (h[0], h[1], h[2], 0.0, h[4])


@njit(cache=True, inline="always")
def plastic_history(params, dt, qtr, jm, h, d, bp):
    """(f, new history) after the plastic increment d, bp = B (eps_p + d)^n: f = q / q_tr, the
    plastic work J q d per reference volume and its Taylor-Quinney share as heat."""
    qn = qtr - 3.0 * params[0] * d
    dw = jm * qn * d             # per reference volume: J sigma : D_p dt
    heat = params[10] * dw / (params[11] * params[12]) if params[10] > 0.0 else 0.0
    return qn / qtr, (h[0] + d, h[1] + dw, h[2] + heat, d / dt if dt > 0.0 else 0.0, bp)


@njit(cache=True, inline="always")
def rate_factor(params, dt):
    """1 / (dt eps_dot0), the plastic rate's scale of an increment; 0 for dt = 0."""
    return 1.0 / (dt * params[6]) if dt > 0.0 else 0.0


@njit(cache=True)
def _plastic_increment(params, dt, qtr, ep, bp0, theta, d):
    """(d, B (ep + d)^n) by the bracketed Newton of ``newton_start`` and ``newton_step``."""
    per_rate = rate_factor(params, dt)
    state = newton_start(params, qtr, ep, bp0, theta, d)
    for _ in range(60):
        done, state = newton_step(params, per_rate, qtr, ep, theta, state)
        if done:
            break
    return state[0], hardening(params, ep, state[0], state[3])


@njit(cache=True, inline="always")
def newton_start(params, qtr, ep, bp0, theta, d):
    """The start of the bracketed Newton on g(d) = qtr - 3 G d - sigma_y(ep + d, d/dt) (g
    decreasing, g(hi) <= 0): the state (d, lo, hi, hardening reference, log reference), warm
    at ``d`` (the previous step's plastic rate times dt: a continuing flow barely changes it)."""
    hi = (qtr - (params[2] + bp0) * theta) / (3.0 * params[0])
    if not 0.0 < d < hi:
        d = hi
    return d, 0.0, hi, (0.0, bp0, 1.0 / ep if ep > 0.0 else 0.0), (0.0, 0.0, 0.0)


@njit(cache=True, inline="always")
def newton_step(params, per_rate, qtr, ep, theta, state):
    """One step of the bracketed Newton: (done, state), d = state[0] the increment when done.
    Done when |g| is below 1e-11 q_tr, the bracket has closed, or a Newton step moves d by
    under 1e-7 d and the stress 3 G d by under 1e-9 q_tr: the step's own error, quadratic in
    it, is then below the residual test's (and that saves its evaluation). Both bounds: near a
    virgin point the hardening slope n B ep^(n-1) is unbounded, so a step small in stress
    alone can still be far from the root."""
    G = params[0]
    d, lo, hi, hard, log_rate = state
    sy, dsy, hard, log_rate = _flow(params, ep, d, per_rate, theta, hard, log_rate)
    g = qtr - 3.0 * G * d - sy
    if g > 0.0:
        lo = d
    else:
        hi = d
    if abs(g) <= 1e-11 * qtr or hi - lo <= 1e-16 * hi:
        return True, (d, lo, hi, hard, log_rate)
    dn = d + g / (3.0 * G + dsy)
    if dn <= lo or dn >= hi:
        dn = 0.5 * (lo + hi)
    elif abs(dn - d) <= 1e-7 * d and 3.0 * G * abs(dn - d) <= 1e-9 * qtr:
        return True, (dn, lo, hi, hard, log_rate)
    return False, (dn, lo, hi, hard, log_rate)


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
    f, h = radial_return(params, dt, qtr, jm, (hist[0], hist[1], hist[2], hist[3], hist[4]))
    if f != 1.0:
        a = scale_deviator(a, f)
    for i in range(6):
        sigma[i] = a[i]
    for i in range(N_HISTORY):
        hist[i] = h[i]


@njit(parallel=True, cache=True)
def update_batch(params, F_new, F_old, dt, sigma, hist):
    """``update`` over n points: F_new, F_old (n,3,3), sigma (n,6), hist (n,4), in place."""
    for i in prange(F_new.shape[0]):
        update(params, F_new[i], F_old[i], dt, sigma[i], hist[i])


point_kernels(JohnsonCook, update, update_batch)
