"""Elastic-plastic solid with linear mixed (kinematic/isotropic) hardening and a failure strain.

LS-DYNA *MAT_PLASTIC_KINEMATIC (MAT_003; Hallquist, LS-DYNA Theory Manual, sec. "Plastic
kinematic"), used by [Cwiklak2024] for polycarbonate. With the plastic hardening modulus
E_p = E E_t / (E - E_t) and the hardening parameter beta (0 = purely kinematic, 1 = purely
isotropic; LS-DYNA convention):

    yield:       sqrt(3/2 xi:xi) = sigma_y,   xi = s - alpha,   sigma_y = sigma0 + beta E_p eps_p,
    back stress: d alpha = (2/3) (1 - beta) E_p d eps_p_tensor            (Prager),
    radial return (Simo & Hughes 1998, sec. 3.3): d eps_p = (q_tr - sigma_y) / (3 G + E_p).

The reference's "hardening parameter 0.5" is beta = 0.5: half kinematic, half isotropic (not
purely kinematic). Elasticity is hypoelastic with the Hughes-Winget Jaumann update; the back
stress rotates with Q as well. Failure: when eps_p reaches the point's failure strain the point is marked failed; from that
step on it carries no deviatoric stress and no tension: only a compressive pressure, updated
from the volumetric strain increment, p = max(p + K tr(D dt), 0) (a cracked point closes under
compression; the deviatoric part and the tension are dropped as LS-DYNA does for a failed
integration point of MAT_003). Removing the element when the plate is cut through is the
erosion's job (``through_thickness.py``). The failure strain is that of the card (0.025
[Cwiklak2024], 0.067 [Cwiklak2022]) at the card's reference element size ``failure_size``; a
point whose hist column 10 is positive uses that value instead, written there by the
element-size regularisation (``regularisation.py``) when the element is built.
No strain-rate scaling
(LS-DYNA's optional Cowper-Symonds SRC/SRP are not given by the study).
**Assumed**: sigma0 = 60 MPa (the reference's exponent is garbled) and E_t = 100 MPa (not given).

hist layout (n_history = 11):
    0  effective plastic strain eps_p (-)
    1  plastic work density  integral J sigma : d eps_p (J/m^3 of reference volume);
       cumulatively >= 0 (energy balance)
    2  dissipated energy density integral J sigma_y d eps_p (J/m^3 of reference volume); >= 0
    3  failed flag (0.0 / 1.0)
    4..9  back stress alpha, Voigt (Pa)
    10 the point's failure strain (-), 0: the card's failure_strain
params layout: G, K, sigma0, E_p, beta, failure_strain.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from meshes.validation import number

from .material_point import IsotropicElastic, elastic_increment, kinematics, point_kernels, rotate_voigt

N_HISTORY = 11
FAILED = 3                     # hist column of the failed flag
FAILURE_STRAIN = 10            # hist column of the point's own failure strain
_OWNER = "PlasticKinematic"


@dataclass(frozen=True)
class PlasticKinematic(IsotropicElastic):
    """MAT_PLASTIC_KINEMATIC constants after E, nu and rho (``IsotropicElastic``), SI units (Pa, kg/m^3)."""

    sigma_y: float | None = None          # initial yield stress, Pa
    E_t: float | None = None              # tangent modulus, Pa (0 <= E_t < E)
    beta: float | None = None             # hardening parameter: 0 kinematic, 1 isotropic
    failure_strain: float | None = None   # effective plastic strain at failure (inf: none)
    failure_size: float = 0.0             # element size the failure strain belongs to, m (0: any)
    localisation_strain: float = 0.0      # strain reached before the strain localises, -

    def __post_init__(self):
        c = lambda name, *a, **kw: number(f"{_OWNER}.{name}", *a, **kw)  # noqa: E731
        c("E", self.E, "Pa", "a positive Young's modulus", lambda v: v > 0)
        c("nu", self.nu, "-", "a Poisson's ratio in (-1, 0.5)", lambda v: -1.0 < v < 0.5)
        c("rho", self.rho, "kg/m^3", "a positive density", lambda v: v > 0)
        c("sigma_y", self.sigma_y, "Pa", "a positive yield stress", lambda v: v > 0)
        c("E_t", self.E_t, "Pa", f"a tangent modulus in [0, E = {self.E:g} Pa)",
          lambda v: 0 <= v < self.E)
        c("beta", self.beta, "-", "a hardening parameter in [0, 1] (0 kinematic, 1 isotropic)",
          lambda v: 0 <= v <= 1)
        c("failure_strain", self.failure_strain, "-",
          "a positive effective plastic failure strain (inf for none)", lambda v: v > 0, finite=False)
        c("failure_size", self.failure_size, "m",
          "a reference element size of the failure strain (0: no regularisation)", lambda v: v >= 0)
        c("localisation_strain", self.localisation_strain, "-",
          f"a strain in [0, failure_strain = {self.failure_strain:g})",
          lambda v: 0 <= v < self.failure_strain)

    @classmethod
    def polycarbonate_cwiklak2024(cls, failure_strain: float = 0.025,
                                  **overrides) -> "PlasticKinematic":
        """Polycarbonate of [Cwiklak2024]: E = 3.2 GPa, nu = 0.35, rho = 1190, beta = 0.5,
        failure strain 0.025 (0.067 for [Cwiklak2022]); sigma_y = 60 MPa and E_t = 100 MPa are
        assumptions."""
        kw = dict(E=3.2e9, nu=0.35, rho=1190.0, sigma_y=60e6, E_t=100e6, beta=0.5,
                  failure_strain=failure_strain)
        kw.update(overrides)
        return cls(**kw)

    @property
    def n_history(self) -> int:
        return N_HISTORY

    def hardening_modulus(self) -> float:
        """Plastic hardening modulus E_p = E E_t / (E - E_t) (Pa)."""
        return self.E * self.E_t / (self.E - self.E_t)

    def params(self) -> np.ndarray:
        return np.array([self.shear_modulus(), self.bulk_modulus(), self.sigma_y,
                         self.hardening_modulus(), self.beta, self.failure_strain],
                        dtype=np.float64)


@njit(cache=True)
def failed_update(K, de, sigma):
    """A failed point: no deviatoric stress, no tension; the pressure follows the volumetric
    increment, mean stress = min(mean + K tr(D dt), 0)."""
    mean = min((sigma[0] + sigma[1] + sigma[2]) / 3.0 + K * (de[0] + de[1] + de[2]), 0.0)
    for i in range(3):
        sigma[i] = mean
        sigma[i + 3] = 0.0


@njit(cache=True)
def update(params, F_new, F_old, dt, sigma, hist):
    """One plastic-kinematic step at one point (in place on sigma, hist); see the docstring."""
    G = params[0]; K = params[1]; sy0 = params[2]; Ep = params[3]; beta = params[4]
    de, q, jm = kinematics(F_new, F_old)
    if hist[FAILED] != 0.0:
        failed_update(K, de, sigma)
        return
    rotate_voigt(q, sigma, 0)
    rotate_voigt(q, hist, 4)
    elastic_increment(G, K, de, sigma)
    mean = (sigma[0] + sigma[1] + sigma[2]) / 3.0
    x0 = sigma[0] - mean - hist[4]; x1 = sigma[1] - mean - hist[5]; x2 = sigma[2] - mean - hist[6]
    x3 = sigma[3] - hist[7]; x4 = sigma[4] - hist[8]; x5 = sigma[5] - hist[9]
    qtr = math.sqrt(1.5 * (x0 * x0 + x1 * x1 + x2 * x2 + 2.0 * (x3 * x3 + x4 * x4 + x5 * x5)))
    ep = hist[0]
    sy = sy0 + beta * Ep * ep
    if qtr <= sy:
        return
    d = (qtr - sy) / (3.0 * G + Ep)
    n0 = x0 / qtr; n1 = x1 / qtr; n2 = x2 / qtr; n3 = x3 / qtr; n4 = x4 / qtr; n5 = x5 / qtr
    ds = 3.0 * G * d              # deviatoric stress correction along n
    da = (1.0 - beta) * Ep * d    # back-stress increment along n
    sigma[0] -= ds * n0; sigma[1] -= ds * n1; sigma[2] -= ds * n2
    sigma[3] -= ds * n3; sigma[4] -= ds * n4; sigma[5] -= ds * n5
    hist[4] += da * n0; hist[5] += da * n1; hist[6] += da * n2
    hist[7] += da * n3; hist[8] += da * n4; hist[9] += da * n5
    syn = sy + beta * Ep * d      # = q_new, the updated yield radius
    # sigma : d eps_p_tensor with d eps_p_tensor = 3/2 d n and n deviatoric
    mean = (sigma[0] + sigma[1] + sigma[2]) / 3.0
    sn = ((sigma[0] - mean) * n0 + (sigma[1] - mean) * n1 + (sigma[2] - mean) * n2
          + 2.0 * (sigma[3] * n3 + sigma[4] * n4 + sigma[5] * n5))
    hist[0] = ep + d
    hist[1] += jm * 1.5 * d * sn
    hist[2] += jm * syn * d
    if hist[0] >= (hist[FAILURE_STRAIN] if hist[FAILURE_STRAIN] > 0.0 else params[5]):
        hist[FAILED] = 1.0
        failed_update(K, (0.0, 0.0, 0.0), sigma)


@njit(parallel=True, cache=True)
def update_batch(params, F_new, F_old, dt, sigma, hist):
    """``update`` over n points: F_new, F_old (n,3,3), sigma (n,6), hist (n,10), in place."""
    for i in prange(F_new.shape[0]):
        update(params, F_new[i], F_old[i], dt, sigma[i], hist[i])


point_kernels(PlasticKinematic, update, update_batch)
