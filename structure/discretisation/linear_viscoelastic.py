"""Small-strain linear viscoelasticity of a Prony region, stepped through two linear operators.

The small-strain form of ``materials.prony`` (the same recursion with the rotation Q = I):

    sigma = K tr(eps) I + 2 G_inf dev(eps) + sum_i h_i,     G_inf = G0 g_inf,
    h_i(n+1) = exp(-x_i) h_i(n) + 2 G_i (1 - exp(-x_i)) / x_i  dev(eps(n+1) - eps(n)),

G_i = G0 g_i, x_i = dt / tau_i. The strain eps = sym(grad u) is linear in the nodal
displacements, so every branch stress is the deviatoric strain of a nodal field z_i with the
same shape functions (the anelastic displacement fields of Lesieutre & Bianchini 1995, "Time
domain modeling of linear viscoelasticity using anelastic displacement fields", J. Vib. Acoust.
117, 424-430):

    h_i = 2 dev eps(z_i),     z_i(n+1) = exp(-x_i) z_i(n) + G_i (1 - exp(-x_i)) / x_i  (u(n+1) - u(n)),

exactly (by induction from z_i = 0 at rest), and the nodal forces are

    f = K_vol u + K_dev (G_inf u + sum_i z_i),

K_vol = int B^T K (I x I) B and K_dev = int B^T 2 P_dev B (unit shear modulus: Lame parameters
(-2/3, 1)), both in one element-by-element pass (``MatrixFreeElastic.add_pair_product``: the
two gradients, one stress, one force product). A step costs that pass and N multiply-adds per
DOF of the region, against the large-deformation pass's deformation
gradient, rotations and 6 N-branch history at every point (``prony`` in ``column_pass``).

When it holds: strains and rotations small, |grad u| << 1. The small strain differs from the
Green-Lagrange strain by (grad u)^T grad u / 2, so ``max_gradient`` (the largest |grad u|,
Frobenius, over the region's points) bounds the neglected part by max_gradient^2 / 2. A
laminate whose glass plies are linear elastic (small strain) is kinematically consistent with
its interlayer only if the interlayer is small-strain too (a large-deformation interlayer
between small-strain plies sees the plies' rotation as stretch).

Energy: ``energy()`` is the work of the region's nodal forces by the trapezoidal rule (the
stepper's rule, ``stepping.kernels``); ``stored_energy()`` = u.K_vol u / 2 + G_inf u.K_dev u / 2
+ sum_i z_i.K_dev z_i / (2 G_i) (the branch energy int h_i:h_i / (4 G_i)), and
``dissipation()`` the difference. Stable step: the region's own, of its instantaneous
small-strain stiffness (K, G0 (g_inf + sum g_i)) on its own lumped mass. Units: SI.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..materials.prony import Prony
from .column_materials import F_NEW, NQ, column9
from .column_pass import NB, _scratch, block_gradients, deformation, lead_block
from .element_loop import chunk_count
from .large_deformation import linearised_material, region_stable_dt
from .matrix_free import MatrixFreeElastic


@njit(cache=True)
def branch_factors(params, dt):
    """(exp(-x_i), G_i (1 - exp(-x_i)) / x_i) of each branch, x_i = dt / tau_i, from Prony's
    ``params`` (K, G0, g_inf, N, g_1..g_N, tau_1..tau_N); x = 0 gives (1, G_i)."""
    G0 = params[1]; N = int(params[3])
    a = np.empty(N); c = np.empty(N)
    for i in range(N):
        x = dt / params[4 + N + i]
        e1 = -math.expm1(-x)
        a[i] = 1.0 - e1
        c[i] = G0 * params[4 + i] * (e1 / x if x > 1e-12 else 1.0 - 0.5 * x)
    return a, c


@njit(parallel=True, cache=True)
def advance_branches(z, a, c, u, u_old, du, dofs, g_inf, y, f):
    """z[k, i] <- a_i z[k, i] + c_i du_k, du_k = (u - u_old)[dofs[k]], for the region's DOFs k
    (z (m, N)); y[dofs[k]] = G_inf u + sum_i z[k, i], the field K_dev multiplies; u_old <- u
    and f <- 0 on the region (the forces' buffer)."""
    for k in prange(dofs.shape[0]):
        d = dofs[k]
        du[k] = u[d] - u_old[k]
        s = 0.0
        for i in range(z.shape[1]):
            zi = a[i] * z[k, i] + c[i] * du[k]
            z[k, i] = zi
            s += zi
        y[d] = g_inf * u[d] + s
        u_old[k] = u[d]
        f[d] = 0.0


@njit(cache=True)
def add_region_forces(f, dofs, f_old, du, f_int):
    """f_int += the region's forces f (on its DOFs); returns their work over the step by the
    trapezoidal rule, (f_old + f).du / 2, and keeps f in f_old."""
    w = 0.0
    for k in range(dofs.shape[0]):
        fk = f[dofs[k]]
        w += (f_old[k] + fk) * du[k]
        f_old[k] = fk
        f_int[dofs[k]] += fk
    return 0.5 * w


@njit(cache=True, error_model="numpy")
def _deviatoric_square(S, w, e, cols):
    """sum_q w |dev sym(g)|^2 over the element's points, g the gradient in the F_NEW rows."""
    acc = 0.0
    for q in range(len(cols)):
        g = column9(S, F_NEW, q)
        m = (g[0] + g[4] + g[8]) / 3.0
        a, b, c = g[0] - m, g[4] - m, g[8] - m
        x, y, z = 0.5 * (g[1] + g[3]), 0.5 * (g[2] + g[6]), 0.5 * (g[5] + g[7])
        acc += w[e, q] * (a * a + b * b + c * c + 2.0 * (x * x + y * y + z * z))
    return acc


@njit(parallel=True, cache=True, error_model="numpy")
def branch_energy(elements, conn, Z, weight, nchunk):
    """sum_i weight_i int |dev eps(z_i)|^2 dV over the elements, ``Z`` (N, m) the branches' fields
    on the region's DOFs (row i flat over its nodes, ``conn`` the elements' nodes in that
    numbering); the gradients as in ``column_pass`` (one matrix product a block and field)."""
    _, Gm, _, Ms, w, nq, cols = elements
    nblocks = (conn.shape[0] + NB - 1) // NB
    part = np.zeros(nchunk)
    for ch in prange(nchunk):
        U, Hb, _, S = _scratch(conn.shape[1], nq, len(cols))
        for blk in range(lead_block(ch, nchunk), nblocks, nchunk):
            for i in range(Z.shape[0]):
                e0, nb = block_gradients(U, Hb, Z[i], conn, Gm, blk)
                for e in range(e0, e0 + nb):
                    deformation(S, Hb, e - e0, Ms, e, cols, 0.0)
                    part[ch] += weight[i] * _deviatoric_square(S, w, e, cols)
    return part.sum()


def gradient_norm_max(elements, u) -> float:
    """The largest |grad u| (Frobenius) at the points of ``elements`` = (conn, Gm, Gm^T, Ms, w,
    nq, cols) of ``column_pass.column_gradients`` (the padding columns left out), u flat."""
    conn, Gm, _, Ms, w, _, _ = elements
    ne, nc = conn.shape[0], Ms.shape[2]
    U = np.asarray(u).reshape(-1, 3)[conn]                                   # (e, a, i)
    Hr = np.matmul(U.transpose(0, 2, 1), Gm).reshape(ne, 3, 3, nc)           # (e, i, k, q)
    M = Ms.reshape(ne, 3, 3, nc)                                             # (e, k, j, q)
    H = sum(Hr[:, :, k, None, :] * M[:, None, k, :, :] for k in range(3))    # (e, i, j, q)
    norm = np.sqrt((H * H).sum(axis=(1, 2)))
    return float(norm[w > 0].max()) if norm.size else 0.0


class LinearViscoelastic:
    """Small-strain ``ForceContributor`` of a Prony region ``region`` of ``structure`` (a Hex2 or
    Hex1 ``Structure`` whose material for the region is mass-only: the ``Prony`` itself).

    State: ``z`` (m, N), the branches' nodal fields on the region's m DOFs ``dofs``; the region's
    last displacement ``u_old`` (m,) and nodal forces ``f_old`` (m,); ``work`` [J]."""

    def __init__(self, structure, region: str, material: Prony):
        if not isinstance(material, Prony):
            raise ValueError(f"structure.small_strain: region '{region}' has a "
                             f"{type(material).__name__} material, expected a Prony one (the "
                             "small-strain path is the linear viscoelastic one)")
        self.structure, self.region, self.material, self.name = structure, region, material, region
        self.elements = np.asarray(structure.mesh.region(region))
        self.params = np.ascontiguousarray(material.params(), dtype=np.float64)
        disc, ne = structure.disc, len(self.elements)
        self.bulk = MatrixFreeElastic.with_moduli(disc, self.elements,
                                                  np.tile([material.K, 0.0], (ne, 1)), region)
        self._moduli = (float(material.K), 0.0, -2.0 / 3.0, 1.0)
        nodes = np.unique(disc.conn[self.elements])
        self.dofs = (3 * nodes[:, None] + np.arange(3)).ravel()
        self._local_conn = [np.ascontiguousarray(np.searchsorted(nodes, data[0]))
                            for data, *_ in self.bulk.groups]        # the groups' nodes, numbered in the region
        m = len(self.dofs)
        self.z = np.zeros((m, material.n_terms))
        self.u_old, self.f_old, self._du = np.zeros(m), np.zeros(m), np.zeros(m)
        self.work = 0.0
        self._y = np.zeros(3 * structure.n_nodes)     # G_inf u + sum z_i on the region
        self._f = np.zeros(3 * structure.n_nodes)     # the region's forces
        self._lin = linearised_material(material)
        self._K0 = self._dt0 = self._stored = None

    # -- ForceContributor ---------------------------------------------------------------
    def add_force(self, u, v, dt, f_int) -> None:
        """Advance the branches to displacement u (flat) over dt, add the region's nodal forces
        into f_int and book their work (trapezoidal rule)."""
        a, c = branch_factors(self.params, float(dt))
        advance_branches(self.z, a, c, u, self.u_old, self._du, self.dofs,
                         self.material.G0 * self.material.g_inf, self._y, self._f)
        self.bulk.add_pair_product(u, self._y, self._moduli, self._f)
        self.work += add_region_forces(self._f, self.dofs, self.f_old, self._du, f_int)
        self._stored = None

    def energy(self) -> float:
        """Work done on the region [J]: stored + dissipated."""
        return self.work

    def stored_energy(self) -> float:
        """Elastic energy of the equilibrium spring and the branches at the last displacement
        the region was given [J] (module docstring; one product for the spring, the branches'
        gradients in one pass, ``branch_energy``; kept until the next step)."""
        if self._stored is None:
            self._stored = self._stored_now()
        return self._stored

    def _stored_now(self) -> float:
        x = np.zeros(3 * self.structure.n_nodes)
        x[self.dofs] = self.u_old
        f = np.zeros_like(x)
        G0 = self.material.G0
        self.bulk.add_pair_product(x, G0 * self.material.g_inf * x, self._moduli, f)
        e = 0.5 * float(self.u_old @ f[self.dofs])
        g = np.asarray(self.material.g)
        weight = np.divide(1.0, G0 * g, out=np.zeros_like(g), where=g > 0)   # int h:h / (4 G_i)
        Z = np.ascontiguousarray(self.z.T)
        for (data, _, alive, _), conn in zip(self.bulk.groups, self._local_conn):
            e += branch_energy(data, conn, Z, weight, chunk_count(len(alive)))
        return e

    def dissipation(self) -> float:
        """Viscous dissipation [J]: the work less the stored energy."""
        return self.work - self.stored_energy()

    def stable_dt(self) -> float:
        """The region's own step [s]: its instantaneous small-strain stiffness on its lumped mass."""
        if self._dt0 is None:
            self._dt0 = region_stable_dt(self.structure.disc, self.elements,
                                         self.linearised_stiffness(), self._lin.rho)
        return self._dt0

    def linearised_stiffness(self):
        """The instantaneous small-strain stiffness (K, G0 (g_inf + sum g_i)), global CSR, cached."""
        if self._K0 is None:
            self._K0 = self.structure.disc.stiffness(self.elements, self._lin).tocsr()
        return self._K0

    def stretch_factor(self) -> float:
        """1: small strain does not shorten the elements."""
        return 1.0

    # -- read-outs ----------------------------------------------------------------------
    def max_gradient(self, u=None) -> float:
        """The largest |grad u| (Frobenius) at the region's quadrature points (module
        docstring: the neglected strain is at most its square / 2)."""
        u = self.structure.state.u if u is None else u
        return max(gradient_norm_max(data, u) for data, *_ in self.bulk.groups)

    def step_counts(self) -> dict:
        """What one step works through: the points of the two products, the branch DOFs."""
        return {"matrix_free_point": 2 * self.bulk.points(), "branch_dof": self.z.size}
