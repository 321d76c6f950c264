"""Deviatoric (strength) models of the bird substitute, with an objective stress rate.

* ``none``: inviscid fluid (only artificial viscosity acts).
* ``fluid`` [Pernas2020]: Newtonian viscosity, s = 2 eta dev(D), D = sym(grad v); the pair loop
  applies it directly as the SPH Laplacian of Morris, Fox & Zhu 1997 (``interactions``), so no
  deviatoric stress is stored for it.
* ``ieph`` [Pernas2020, Cwiklak2024] isotropic elastic-plastic hydrodynamic (LS-DYNA
  *MAT_ELASTIC_PLASTIC_HYDRO): hypo-elastic deviatoric stress with the Jaumann rate
      ds/dt = 2 G dev(D) + W s - s W,   W = skew(grad v),
  and a von Mises yield surface sigma_y = sigma0 + Eh eps_p with radial return
  (Wilkins 1964; Simo & Hughes 1998 Box 3.2): d eps_p = (sigma_vm - sigma_y) / (3 G + Eh).

Stress is stored per particle as s = (xx, yy, zz, yz, xz, xy) [Pa]; the velocity gradient
L_ab = dv_a / dx_b as 9 values, row major.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from meshes.validation import number

NONE, FLUID, IEPH = 0, 1, 2


@dataclass(frozen=True)
class Inviscid:
    """No deviatoric stress."""
    model_id = NONE

    def params(self):
        return np.zeros(3)


@dataclass(frozen=True)
class Fluid:
    """Newtonian viscosity ``viscosity`` [Pa s] ([Pernas2020]: 1e-3)."""
    viscosity: float = 1e-3
    model_id = FLUID

    def __post_init__(self):
        number("projectile.strength.viscosity", self.viscosity, "Pa s", "a viscosity >= 0", lambda v: v >= 0)

    def params(self):
        return np.array([self.viscosity, 0.0, 0.0])


@dataclass(frozen=True)
class ElasticPlasticHydro:
    """IEPH: shear modulus [Pa], initial yield stress [Pa], plastic hardening modulus [Pa]."""
    shear_modulus: float = 2.07e9
    yield_stress: float = 0.02e6
    hardening_modulus: float = 0.001e6
    model_id = IEPH

    def __post_init__(self):
        number("projectile.strength.shear_modulus", self.shear_modulus, "Pa", "a positive shear modulus",
               lambda v: v > 0)
        number("projectile.strength.yield_stress", self.yield_stress, "Pa", "a yield stress >= 0",
               lambda v: v >= 0)
        number("projectile.strength.hardening_modulus", self.hardening_modulus, "Pa",
               "a hardening modulus >= 0", lambda v: v >= 0)

    def params(self):
        return np.array([self.shear_modulus, self.yield_stress, self.hardening_modulus])


STRENGTH_KINDS = {"none": Inviscid, "fluid": Fluid, "ieph": ElasticPlasticHydro}


@njit(cache=True)
def update_deviatoric(model_id, params, gradv, dt, s, eps_p):
    """Advance the deviatoric stress ``s`` (n, 6) over ``dt`` from the velocity gradient (n, 9)."""
    if model_id != IEPH:  # the fluid model acts in the pair loop (Morris 1997)
        return
    for i in range(s.shape[0]):
        L = gradv[i]
        dxx, dyy, dzz = L[0], L[4], L[8]
        tr = (dxx + dyy + dzz) / 3.0
        dyz = 0.5 * (L[5] + L[7])
        dxz = 0.5 * (L[2] + L[6])
        dxy = 0.5 * (L[1] + L[3])
        G, sy0, eh = params[0], params[1], params[2]
        # spin W = (L - L^T)/2: w_xy, w_xz, w_yz
        wxy = 0.5 * (L[1] - L[3])
        wxz = 0.5 * (L[2] - L[6])
        wyz = 0.5 * (L[5] - L[7])
        sxx, syy, szz, syz, sxz, sxy = s[i, 0], s[i, 1], s[i, 2], s[i, 3], s[i, 4], s[i, 5]
        # (W s - s W) components, W antisymmetric: W = [[0, wxy, wxz], [-wxy, 0, wyz], [-wxz, -wyz, 0]]
        rxx = 2.0 * (wxy * sxy + wxz * sxz)
        ryy = 2.0 * (-wxy * sxy + wyz * syz)
        rzz = 2.0 * (-wxz * sxz - wyz * syz)
        ryz = -wxy * sxz + wyz * szz - wxz * sxy - wyz * syy
        rxz = wxy * syz + wxz * szz - sxx * wxz - sxy * wyz
        rxy = wxy * syy + wxz * syz - sxx * wxy + sxz * wyz
        sxx += dt * (2.0 * G * (dxx - tr) + rxx)
        syy += dt * (2.0 * G * (dyy - tr) + ryy)
        szz += dt * (2.0 * G * (dzz - tr) + rzz)
        syz += dt * (2.0 * G * dyz + ryz)
        sxz += dt * (2.0 * G * dxz + rxz)
        sxy += dt * (2.0 * G * dxy + rxy)
        m = (sxx + syy + szz) / 3.0  # keep the trial stress deviatoric
        sxx -= m
        syy -= m
        szz -= m
        j2 = 0.5 * (sxx * sxx + syy * syy + szz * szz) + syz * syz + sxz * sxz + sxy * sxy
        svm = math.sqrt(3.0 * j2)
        sy = sy0 + eh * eps_p[i]
        scale = 1.0
        if svm > sy:
            dep = (svm - sy) / (3.0 * G + eh)
            eps_p[i] += dep
            scale = (sy + eh * dep) / svm
        s[i, 0] = scale * sxx
        s[i, 1] = scale * syy
        s[i, 2] = scale * szz
        s[i, 3] = scale * syz
        s[i, 4] = scale * sxz
        s[i, 5] = scale * sxy
