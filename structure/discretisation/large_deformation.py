"""Total-Lagrangian internal force of a nonlinear region (geometric + material nonlinearity).

With shape-function gradients dN_a/dX and weights w = detJ0 * w_gauss at the quadrature points
of the *reference* configuration (taken once from scikit-fem, ``Structure.quadrature_data``),
each step computes at every quadrature point (Belytschko, Liu & Moran 2014, "Nonlinear Finite
Elements", sec. 4.9, Box 4.3; Bathe 2014, sec. 6.2.3)

    F = I + sum_a u_a (x) dN_a/dX,                      (deformation gradient)
    sigma = material update (F_new, F_old, dt)          (Cauchy stress, objective rate)
    P = J sigma F^-T,                                   (first Piola-Kirchhoff stress)
    f_a = sum_qp P dN_a/dX w,                           (nodal internal force)

so a rigid rotation (F = R, sigma = 0) gives no force, and membrane stiffening of a thin plate
at deflections of many thicknesses follows from F. The library's models (Johnson-Cook,
plastic-kinematic, Prony, Mooney-Rivlin) run all of it in one pass per element
(``element_loop``: reference-element gradients times each point's inverse Jacobian, the
material's point update inline, per-element force blocks summed per node in element order;
Johnson-Cook, Prony and Mooney-Rivlin in ``column_pass``, the same pass with an element's points
side by side).
Any other model with ``update_batch`` runs the unfused path below: F of every point, the batch
update, P and the element forces from the stored gradients dN/dX, then a serial scatter.

Energy: the internal work per unit reference volume is integrated at every point with the
trapezoidal rule, dW = (P_old + P_new) : (F_new - F_old) / 2, which is exactly the work of the
nodal forces with the trapezoidal rule the stepper uses (``kernels.py``: W_int). ``energy()``
returns this total internal work (stored elastic + dissipated) of the live elements [J];
``dissipation()`` integrates the material's dissipation column (J-C: plastic work; plastic
kinematic: plastic work; Prony: viscous dissipation) and ``stored_energy()`` is the difference.
``Structure.energies()`` books ``stored_energy()`` as internal_J and ``dissipation()`` in
dissipated_J (the optional ``ForceContributor.dissipation``).

Stable step: the largest eigenvalue of M_r^-1 K_r of the region linearised at the reference
state (K_r the small-strain stiffness with the material's initial G and K, M_r the region's own
lumped mass, Lanczos), dt = 2 / omega_max, times the smallest principal stretch of the live
quadrature points (``current_stable_dt``: compressed elements are shorter). No artificial bulk
viscosity, no stiffness-proportional damping (``beta`` of Rayleigh acts on the linear K only).

Use: give the region a mass-only material in ``Structure`` (the material model itself: it has
``rho``), then ``structure.add_contributor(LargeDeformation(structure, region, material))``, or
let ``structure.build`` do both for every nonlinear region.
Units: SI.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange
from scipy.sparse.linalg import eigsh

from ..materials.johnson_cook import JohnsonCook
from ..materials.linear_elastic import ElasticMaterial
from . import column_pass, element_loop

# hist column of each model's dissipated energy density (J/m^3 of reference volume)
DISSIPATION_COLUMN = {"JohnsonCook": 1, "PlasticKinematic": 1, "Prony": 0}
# hist column of the equivalent plastic strain
PLASTIC_STRAIN_COLUMN = {"JohnsonCook": 0, "PlasticKinematic": 0}


@njit(parallel=True, cache=True)
def deformation_gradients(u, conn, dN, alive, F):
    """F[e*nq + q] = I + sum_a u_a (x) dN[e, q, a] for live elements (dead ones keep F)."""
    ne, nq, nn = dN.shape[0], dN.shape[1], dN.shape[2]
    for e in prange(ne):
        if alive[e] == 0:
            continue
        ue = np.empty((nn, 3))
        for a in range(nn):
            c = 3 * conn[e, a]
            ue[a, 0] = u[c]; ue[a, 1] = u[c + 1]; ue[a, 2] = u[c + 2]
        for q in range(nq):
            f00 = 1.0; f01 = 0.0; f02 = 0.0; f10 = 0.0; f11 = 1.0; f12 = 0.0
            f20 = 0.0; f21 = 0.0; f22 = 1.0
            for a in range(nn):
                g0 = dN[e, q, a, 0]; g1 = dN[e, q, a, 1]; g2 = dN[e, q, a, 2]
                u0 = ue[a, 0]; u1 = ue[a, 1]; u2 = ue[a, 2]
                f00 += u0 * g0; f01 += u0 * g1; f02 += u0 * g2
                f10 += u1 * g0; f11 += u1 * g1; f12 += u1 * g2
                f20 += u2 * g0; f21 += u2 * g1; f22 += u2 * g2
            k = e * nq + q
            F[k, 0, 0] = f00; F[k, 0, 1] = f01; F[k, 0, 2] = f02
            F[k, 1, 0] = f10; F[k, 1, 1] = f11; F[k, 1, 2] = f12
            F[k, 2, 0] = f20; F[k, 2, 1] = f21; F[k, 2, 2] = f22


@njit(parallel=True, cache=True)
def piola_forces(F_new, F_old, sigma, dN, w, alive, P, wint, fe):
    """P = J sigma F^-T at every live point, dW += (P_old + P_new):(F_new - F_old)/2 into
    wint (per reference volume; P holds P_old on entry), and element forces
    fe[e, a, i] = sum_q P_ij dN[e, q, a, j] w[e, q]."""
    ne, nq, nn = dN.shape[0], dN.shape[1], dN.shape[2]
    for e in prange(ne):
        acc = np.zeros((nn, 3))
        if alive[e] == 0:
            fe[e] = acc
            continue
        for q in range(nq):
            k = e * nq + q
            f = F_new[k]
            p = element_loop.first_piola_of(f, sigma[k])    # P = sigma cof(F), cof(F) = J F^-T
            p00, p01, p02 = p[0]
            p10, p11, p12 = p[1]
            p20, p21, p22 = p[2]
            g = F_old[k]
            pk = P[k]
            dw = ((pk[0, 0] + p00) * (f[0, 0] - g[0, 0]) + (pk[0, 1] + p01) * (f[0, 1] - g[0, 1])
                  + (pk[0, 2] + p02) * (f[0, 2] - g[0, 2]) + (pk[1, 0] + p10) * (f[1, 0] - g[1, 0])
                  + (pk[1, 1] + p11) * (f[1, 1] - g[1, 1]) + (pk[1, 2] + p12) * (f[1, 2] - g[1, 2])
                  + (pk[2, 0] + p20) * (f[2, 0] - g[2, 0]) + (pk[2, 1] + p21) * (f[2, 1] - g[2, 1])
                  + (pk[2, 2] + p22) * (f[2, 2] - g[2, 2]))
            wint[k] += 0.5 * dw
            pk[0, 0] = p00; pk[0, 1] = p01; pk[0, 2] = p02
            pk[1, 0] = p10; pk[1, 1] = p11; pk[1, 2] = p12
            pk[2, 0] = p20; pk[2, 1] = p21; pk[2, 2] = p22
            wq = w[e, q]
            for a in range(nn):
                d0 = dN[e, q, a, 0] * wq; d1 = dN[e, q, a, 1] * wq; d2 = dN[e, q, a, 2] * wq
                acc[a, 0] += p00 * d0 + p01 * d1 + p02 * d2
                acc[a, 1] += p10 * d0 + p11 * d1 + p12 * d2
                acc[a, 2] += p20 * d0 + p21 * d1 + p22 * d2
        fe[e] = acc


@njit(cache=True)
def scatter(conn, fe, alive, f_int):
    """f_int[3 conn[e, a] + i] += fe[e, a, i] over live elements (serial: no write races)."""
    for e in range(conn.shape[0]):
        if alive[e] == 0:
            continue
        for a in range(conn.shape[1]):
            c = 3 * conn[e, a]
            f_int[c] += fe[e, a, 0]
            f_int[c + 1] += fe[e, a, 1]
            f_int[c + 2] += fe[e, a, 2]


def initial_moduli(material) -> tuple[float, float]:
    """(shear G, bulk K) [Pa] of a material model at its reference state."""
    if isinstance(material, ElasticMaterial):
        lam, mu = material.lame
        return mu, lam + 2.0 * mu / 3.0
    M = material.dilatational_modulus()
    if hasattr(material, "instantaneous_shear_modulus"):
        G = material.instantaneous_shear_modulus()
    elif hasattr(material, "shear_modulus"):
        G = material.shear_modulus()
    else:                                   # unknown model: nu = 0.3 from the P-wave modulus
        G = M * (1.0 - 2.0 * 0.3) / (2.0 * (1.0 - 0.3))
    return G, M - 4.0 * G / 3.0


class LargeDeformation:
    """Total-Lagrangian ``ForceContributor`` of region ``region`` of ``structure`` with a
    material model (``johnson_cook``, ``prony``, ``mooney_rivlin``, ``polycarbonate``: anything
    with ``params()``, ``n_history``, ``update_batch``, ``rho``, ``dilatational_modulus()``).

    State (numpy arrays, per quadrature point k = e * nqp + q): ``F`` (n, 3, 3), ``sigma``
    (n, 6) Cauchy Voigt, ``hist`` (n, n_history), ``P`` (n, 3, 3) first Piola (None in the
    column pass, which forms the old P from sigma and F), ``wint`` (n,) internal work per
    reference volume; per element ``alive`` (nel,) uint8 (erosion).
    ``fused=False`` runs the unfused path even for a model the fused loop knows (tests,
    benchmarks)."""

    def __init__(self, structure, region: str, material, name: str | None = None,
                 fused: bool = True):
        for attr in ("params", "n_history", "update_batch", "rho"):
            if not hasattr(material, attr):
                raise ValueError(f"large_deformation.material = {type(material).__name__}: "
                                 f"expected a material model with '{attr}'")
        has_linear_k = isinstance(structure.materials.get(region), ElasticMaterial)
        if has_linear_k:
            raise ValueError(f"large_deformation.region = '{region}': it already has a linear "
                             "stiffness in the Structure, expected a mass-only material there "
                             "(the material model itself; see structure.build)")
        self.structure, self.region, self.material = structure, region, material
        self.name = name or region
        self.elements = np.asarray(structure.mesh.region(region))
        self.params = np.ascontiguousarray(material.params(), dtype=np.float64)
        self.material_id = element_loop.material_id(material) if fused else -1
        self.columns = False
        if self.material_id >= 0:
            b = structure.disc.region_basis(self.elements, vector=False)
            self.columns = (self.material_id in (element_loop.JOHNSON_COOK, element_loop.PRONY,
                                                 element_loop.MOONEY_RIVLIN)
                            and b.X.shape[1] <= column_pass.NQ)
            if self.columns:
                self.Gm, self.Ms, self.wq = column_pass.column_gradients(b)
                self.GmT = np.ascontiguousarray(self.Gm.T)
                self.cols = column_pass.width(self.Ms.shape[2])
            else:
                self.G, self.GT, self.M = element_loop.reference_gradients(b)
            self.w = np.ascontiguousarray(b.dx)
            self.conn = np.ascontiguousarray(b.element_dofs.T)
        else:
            self.dN, self.w, self.conn = structure.quadrature_data(region)
            self._update = material.update_batch
        ne, nq = self.w.shape
        self.n_elements, self.n_qp = ne, nq
        n = ne * nq
        self.alive = np.ones(ne, dtype=np.uint8)
        self.F = np.tile(np.eye(3), (n, 1, 1))
        self._F_new = self.F.copy() if self.material_id < 0 else None
        self.P = None if self.columns else np.zeros((n, 3, 3))    # the column pass needs none
        self.sigma = np.zeros((n, 6))
        self.hist = np.zeros((n, material.n_history))
        self.wint = np.zeros(n)
        nn = self.conn.shape[1]
        self._fe = np.zeros((ne, 3, nn) if self.material_id >= 0 else (ne, nn, 3))
        self.dissipation_column = DISSIPATION_COLUMN.get(type(material).__name__)
        self.plastic_strain_column = PLASTIC_STRAIN_COLUMN.get(type(material).__name__)
        self._dt0 = None
        self._K0 = None

    # -- ForceContributor ---------------------------------------------------------------
    def add_force(self, u, v, dt, f_int) -> None:
        """Add the region's nodal internal forces at displacement u (flat) into f_int."""
        if self.columns:
            column_pass.run(self, u, float(dt), f_int)
            return
        if self.material_id >= 0:
            element_loop.run_fused(self, u, float(dt), f_int)
            return
        deformation_gradients(u, self.conn, self.dN, self.alive, self._F_new)
        self._update(self.params, self._F_new, self.F, float(dt), self.sigma, self.hist)
        piola_forces(self._F_new, self.F, self.sigma, self.dN, self.w, self.alive, self.P,
                     self.wint, self._fe)
        scatter(self.conn, self._fe, self.alive, f_int)
        self.F, self._F_new = self._F_new, self.F       # swap: F is now the new state

    def energy(self) -> float:
        """Internal work of the live elements [J]: stored elastic + dissipated energy."""
        return float(self.element_values(self.wint)[self.alive == 1].sum())

    def stable_dt(self) -> float:
        return self.current_stable_dt()

    # -- read-outs ----------------------------------------------------------------------
    def kill(self, local) -> None:
        """Mark elements (local indices) dead: no force, no energy, zero stress; their points
        are reset to F = I so the material kernels see zero increments from then on."""
        for e in np.atleast_1d(np.asarray(local, dtype=np.int64)):
            self.alive[e] = 0
            pts = slice(e * self.n_qp, (e + 1) * self.n_qp)
            self.sigma[pts] = 0.0
            if self.P is not None:
                self.P[pts] = 0.0
            self.F[pts] = np.eye(3)
            if self._F_new is not None:
                self._F_new[pts] = np.eye(3)

    def element_values(self, per_point) -> np.ndarray:
        """Integral over each element of a per-point density (per reference volume), (nel,)."""
        return (np.asarray(per_point).reshape(self.w.shape) * self.w).sum(axis=1)

    def dissipation(self) -> float:
        """Dissipated energy (plastic work / viscous dissipation) of the live elements [J]."""
        if self.dissipation_column is None:
            return 0.0
        live = self.alive == 1
        return float(self.element_values(self.hist[:, self.dissipation_column])[live].sum())

    def plastic_work(self) -> float:
        """Alias of ``dissipation`` for plastic models [J]."""
        return self.dissipation()

    def stored_energy(self) -> float:
        """Recoverable (elastic) energy of the live elements [J] = internal work - dissipation."""
        return self.energy() - self.dissipation()

    def plastic_strain(self) -> np.ndarray | None:
        """Equivalent plastic strain per point (n,), or None for non-plastic models."""
        c = self.plastic_strain_column
        return None if c is None else self.hist[:, c]

    def volume(self) -> float:
        """Reference volume of the live elements [m^3]."""
        return float(self.w.sum(axis=1)[self.alive == 1].sum())

    def linearised_stiffness(self):
        """Small-strain stiffness of the region at the reference state (the material's initial
        G and K), global (3 n_nodes square) CSR, cached."""
        if self._K0 is None:
            self._lin = linearised_material(self.material)
            self._K0 = self.structure.disc.stiffness(self.elements, self._lin).tocsr()
        return self._K0

    def reference_stable_dt(self) -> float:
        """2 / omega_max of the region linearised at the reference state [s] (cached)."""
        if self._dt0 is None:
            self._dt0 = region_stable_dt(self.structure.disc, self.elements,
                                         self.linearised_stiffness(), self._lin.rho)
        return self._dt0

    def stretch_factor(self) -> float:
        """Smallest principal stretch of the live points, at most 1 (compressed elements are
        shorter: the step shrinks with it); 1 with no live point."""
        live = np.repeat(self.alive.astype(bool), self.n_qp)
        if not live.any():
            return 1.0
        return min(1.0, float(np.linalg.svd(self.F[live], compute_uv=False).min()))

    def current_stable_dt(self) -> float:
        """Reference step times the smallest principal stretch of the live points [s]."""
        if not self.alive.any():
            return math.inf
        return self.reference_stable_dt() * self.stretch_factor()


def linearised_material(material) -> ElasticMaterial:
    """The small-strain elastic material with a model's initial shear and bulk moduli
    (``initial_moduli``) and its density."""
    G, K = initial_moduli(material)
    E = 9.0 * K * G / (3.0 * K + G)
    nu = (3.0 * K - 2.0 * G) / (2.0 * (3.0 * K + G))
    return ElasticMaterial(E, nu, float(material.rho), "linearised")


def region_stable_dt(disc, elements, K_region, rho: float) -> float:
    """2 / omega_max [s] of a region's own stiffness ``K_region`` (global DOFs, CSR) on its own
    row-sum lumped mass of density ``rho`` (Lanczos on M_r^-1/2 K_r M_r^-1/2)."""
    m = np.repeat(disc.lumped_mass(elements, rho), 3)
    used = m > 0
    s = np.zeros_like(m)
    s[used] = 1.0 / np.sqrt(m[used])
    A = (K_region.multiply(s[:, None]).multiply(s[None, :])).tocsr()
    lam = eigsh(A, k=1, which="LA", tol=1e-4, return_eigenvectors=False,
                v0=np.random.default_rng(0).random(A.shape[0]) * used)[0]
    return 2.0 / math.sqrt(lam)


def hypoelastic(material: ElasticMaterial):
    """The elastic material as a large-deformation model: Hughes-Winget Jaumann hypoelasticity
    (the Johnson-Cook kernel with a yield stress that is never reached)."""
    return JohnsonCook(E=material.E, nu=material.nu, rho=material.rho, A=1e300, B=0.0, n=1.0,
                       C=0.0)
