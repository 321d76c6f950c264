"""Equations of state for bird substitutes, P(rho, e), with their sound speeds.

mu = rho/rho0 - 1, eta = 1 - rho0/rho; e is the specific internal energy [J/kg]; LS-DYNA forms use
the energy per unit reference volume E = rho0 e. The sound speed is
c^2 = dP/drho|_e + (P / rho^2) dP/de|_rho  (isentropic derivative).

* polynomial  [Delsart2017, Cwiklak2022] (LS-DYNA *EOS_LINEAR_POLYNOMIAL):
      P = C0 + C1 mu + C2 mu^2 + C3 mu^3 + (C4 + C5 mu + C6 mu^2) E,  C2 = C3 = 0 in tension.
  ``linear`` (P = C1 mu, [Pernas2020] A1/B1) and ``cubic`` (from Us = c0 + k Up:
  C1 = rho0 c0^2, C2 = (2k - 1) C1, C3 = (k - 1)(3k - 1) C1) are presets of it.
* murnaghan  [Pernas2020] (Tait form): P = k0 ((rho/rho0)^gamma - 1).
* mie_gruneisen_usup  [Zhou2019] (Abaqus *EOS TYPE=USUP):
      P = rho0 c0^2 eta / (1 - s eta)^2 (1 - Gamma0 eta / 2) + Gamma0 rho0 e.
* mie_gruneisen  [Cwiklak2022, Cwiklak2024] (LS-DYNA *EOS_GRUNEISEN), compressed (mu > 0):
      P = rho0 C^2 mu [1 + (1 - g0/2) mu - a/2 mu^2] / [1 - (S1-1) mu - S2 mu^2/(mu+1) - S3 mu^3/(mu+1)^2]^2
          + (g0 + a mu) E,
  expanded: P = rho0 C^2 mu + (g0 + a mu) E.

Porosity [Cwiklak2022, after Wilbeck]: give the projectile an initial density below the EOS
reference density rho0 (e.g. 950 for 10 %); the tension cut-off then holds P at the cut-off until
the pores close.

Each EOS is a frozen dataclass (``params()`` -> float64 array, ``rho0`` first) and one numba function
``pressure_sound(eos_id, params, rho, e) -> (P, c)`` dispatches on the id.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from meshes.validation import number

POLYNOMIAL, MURNAGHAN, MG_USUP, MG_LSDYNA = 0, 1, 2, 3


def positive(v) -> bool:
    return v > 0


class _EOS:
    """What every EOS dataclass shares: its checks (``CHECKS``: field, unit, what is expected,
    predicate) before any use, and ``params()``, its constants in ``PARAMS`` order as the
    float64 array the kernels read."""
    CHECKS: tuple = ()
    PARAMS: tuple = ()

    def __post_init__(self):
        for name, unit, expected, ok in self.CHECKS:
            number(f"projectile.eos.{name}", getattr(self, name), unit, expected, ok)

    def params(self):
        return np.array([getattr(self, name) for name in self.PARAMS], dtype=np.float64)


RHO0 = ("rho0", "kg/m^3", "a positive reference density", positive)


@dataclass(frozen=True)
class Polynomial(_EOS):
    """Linear polynomial EOS (LS-DYNA form). ``rho0`` [kg/m^3], C0, C1, C2, C3 [Pa], C4..C6 [-]."""
    rho0: float
    C1: float
    C0: float = 0.0
    C2: float = 0.0
    C3: float = 0.0
    C4: float = 0.0
    C5: float = 0.0
    C6: float = 0.0
    eos_id = POLYNOMIAL
    CHECKS = (RHO0, ("C1", "Pa", "a positive bulk modulus", positive))
    PARAMS = ("rho0", "C0", "C1", "C2", "C3", "C4", "C5", "C6")

    @classmethod
    def linear(cls, rho0, C1):
        """P = C1 mu [Pernas2020] (model A1/B1: C1 = 2.25 GPa)."""
        return cls(rho0=rho0, C1=C1)

    @classmethod
    def cubic_from_usup(cls, rho0, c0, k):
        """Cubic polynomial matching the shock Hugoniot Us = c0 + k Up to third order in mu."""
        number("projectile.eos.c0", c0, "m/s", "a positive sound speed", lambda v: v > 0)
        c1 = rho0 * c0 * c0
        return cls(rho0=rho0, C1=c1, C2=(2 * k - 1) * c1, C3=(k - 1) * (3 * k - 1) * c1)


@dataclass(frozen=True)
class Murnaghan(_EOS):
    """Murnaghan / Tait EOS. ``rho0`` [kg/m^3], ``k0`` [Pa], ``gamma`` [-]."""
    rho0: float
    k0: float
    gamma: float
    eos_id = MURNAGHAN
    CHECKS = (RHO0, ("k0", "Pa", "a positive bulk modulus", positive),
              ("gamma", "(dimensionless)", "a positive exponent", positive))
    PARAMS = ("rho0", "k0", "gamma")


@dataclass(frozen=True)
class MieGruneisenUsUp(_EOS):
    """Mie-Grueneisen, linear Us-Up Hugoniot (Abaqus form). c0 [m/s], s [-], Gamma0 [-]."""
    rho0: float
    c0: float
    s: float = 0.0
    Gamma0: float = 0.0
    eos_id = MG_USUP
    CHECKS = (RHO0, ("c0", "m/s", "a positive sound speed", positive),
              ("s", "(dimensionless)", "s >= 0", lambda v: v >= 0))
    PARAMS = ("rho0", "c0", "s", "Gamma0")


@dataclass(frozen=True)
class MieGruneisen(_EOS):
    """Mie-Grueneisen (LS-DYNA form). C [m/s], S1..S3 [-], gamma0 [-], a [-]."""
    rho0: float
    C: float
    S1: float = 0.0
    S2: float = 0.0
    S3: float = 0.0
    gamma0: float = 0.0
    a: float = 0.0
    eos_id = MG_LSDYNA
    CHECKS = (RHO0, ("C", "m/s", "a positive sound speed", positive))
    PARAMS = ("rho0", "C", "S1", "S2", "S3", "gamma0", "a")


EOS_KINDS = {"polynomial": Polynomial, "murnaghan": Murnaghan,
             "mie_gruneisen_usup": MieGruneisenUsUp, "mie_gruneisen": MieGruneisen}


@njit(cache=True)
def _polynomial(p, rho, e):
    rho0 = p[0]
    mu = rho / rho0 - 1.0
    big_e = rho0 * e
    c2, c3 = (p[3], p[4]) if mu > 0.0 else (0.0, 0.0)
    pe = p[5] + p[6] * mu + p[7] * mu * mu
    P = p[1] + p[2] * mu + c2 * mu * mu + c3 * mu * mu * mu + pe * big_e
    dp_drho = (p[2] + 2.0 * c2 * mu + 3.0 * c3 * mu * mu + (p[6] + 2.0 * p[7] * mu) * big_e) / rho0
    return P, dp_drho, pe * rho0


@njit(cache=True)
def _murnaghan(p, rho, e):
    x = rho / p[0]
    g = int(p[2])
    xg = _int_power(x, g) if g == p[2] else x ** p[2]   # Tait's gamma = 7: 4 products, not pow
    return p[1] * (xg - 1.0), p[1] * p[2] * xg / rho, 0.0


@njit(cache=True, inline="always")
def _int_power(x, g):
    """x^g for an integer g >= 0 by repeated squaring."""
    r = 1.0
    while g > 0:
        if g & 1:
            r *= x
        x *= x
        g >>= 1
    return r


@njit(cache=True)
def _mg_usup(p, rho, e):
    rho0, c0, s, g0 = p[0], p[1], p[2], p[3]
    eta = 1.0 - rho0 / rho
    d = 1.0 - s * eta
    f = eta / (d * d)
    df = (1.0 + s * eta) / (d * d * d)
    k = rho0 * c0 * c0
    P = k * f * (1.0 - 0.5 * g0 * eta) + g0 * rho0 * e
    dp_deta = k * (df * (1.0 - 0.5 * g0 * eta) - 0.5 * g0 * f)
    return P, dp_deta * rho0 / (rho * rho), g0 * rho0


@njit(cache=True)
def _mg_lsdyna(p, rho, e):
    rho0, C, S1, S2, S3, g0, a = p[0], p[1], p[2], p[3], p[4], p[5], p[6]
    mu = rho / rho0 - 1.0
    big_e = rho0 * e
    k = rho0 * C * C
    if mu > 0.0:
        b = 1.0 - 0.5 * g0
        num = mu * (1.0 + b * mu - 0.5 * a * mu * mu)
        dnum = 1.0 + 2.0 * b * mu - 1.5 * a * mu * mu
        m1 = mu + 1.0
        den = 1.0 - (S1 - 1.0) * mu - S2 * mu * mu / m1 - S3 * mu * mu * mu / (m1 * m1)
        dden = -(S1 - 1.0) - S2 * mu * (mu + 2.0) / (m1 * m1) - S3 * mu * mu * (mu + 3.0) / (m1 * m1 * m1)
        ph = k * num / (den * den)
        dph = k * (dnum * den - 2.0 * num * dden) / (den * den * den)
    else:
        ph = k * mu
        dph = k
    P = ph + (g0 + a * mu) * big_e
    return P, (dph + a * big_e) / rho0, (g0 + a * mu) * rho0


@njit(cache=True)
def pressure_sound(eos_id, params, rho, e):
    """Pressure [Pa] and isentropic sound speed [m/s] at density ``rho`` and specific energy ``e``."""
    if eos_id == POLYNOMIAL:
        P, dpr, dpe = _polynomial(params, rho, e)
    elif eos_id == MURNAGHAN:
        P, dpr, dpe = _murnaghan(params, rho, e)
    elif eos_id == MG_USUP:
        P, dpr, dpe = _mg_usup(params, rho, e)
    else:
        P, dpr, dpe = _mg_lsdyna(params, rho, e)
    c2 = dpr + P / (rho * rho) * dpe
    return P, math.sqrt(c2) if c2 > 0.0 else 0.0
