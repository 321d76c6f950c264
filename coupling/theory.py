"""Analytical relations for a soft body striking a rigid target (Wilbeck 1977; [Cwiklak2022],
[Zhou2019]; ``docs/models.md``, section "Rigid-target theory").

* Hugoniot pressure P_H = rho0 Us u0, Us = c0 + k u0 (water: c0 = 1483 m/s, k = 2);
* stagnation pressure P_S = rho0 u0^2 / 2, steady force F = rho0 A u0^2;
* impact duration t_d = L / u0; impulse on a rigid target ~ m u0.
"""
from __future__ import annotations

import math

from projectile.eos import pressure_sound

WATER_C0 = 1483.0
WATER_K = 2.0


def hugoniot_pressure_water(rho0, u0):
    """P_H [Pa] from the water shock relation of the reference, at the bird's density."""
    return rho0 * (WATER_C0 + WATER_K * u0) * u0


def hugoniot_pressure_eos(eos, rho_init, u0, p_cut=0.0):
    """P_H [Pa] of the bird's own EOS: the state on its Hugoniot behind a shock that stops material
    arriving at u0, i.e. P(rho, e) = rho_i u0^2 rho / (rho - rho_i) with e = u0^2 / 2 (Rankine-Hugoniot,
    mass and energy jumps), solved by bisection."""
    def f(rho):
        p, _ = pressure_sound(eos.eos_id, eos.params(), rho, 0.5 * u0 * u0)
        return max(p, p_cut) - rho_init * u0 * u0 * rho / (rho - rho_init)
    lo, hi = rho_init * (1 + 1e-12), rho_init * 4.0
    if f(hi) < 0:
        return float("nan")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
    rho = 0.5 * (lo + hi)
    return rho_init * u0 * u0 * rho / (rho - rho_init)


def stagnation_force(rho0, diameter, u0):
    """Steady-flow force rho0 A u0^2 [N]."""
    return rho0 * math.pi * diameter ** 2 / 4 * u0 * u0
