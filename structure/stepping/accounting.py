"""Mass changes and the energy account of the explicit structure (``structure.Structure``).

Energy account (``energies()``, J), from rest (energy balance check, Belytschko et al. 2014,
ch. 6):

    kinetic_J + internal_J + dissipated_J = external_work_J

    kinetic_J       = 1/2 v.M v            (M_s with selective mass scaling)
    internal_J      = 1/2 u.K u + sum_c (c.energy() - c.dissipation())          (STORED energy)
    dissipated_J    = damping_work_J + stiffness_damping_work_J + contributor_dissipation_J
                      + removed_kinetic_J + losses_J
    external_work_J = sum_n (wp f_ext_n + wc f_ext_{n+1}) . du_n                 (trapezoidal)

- external_work_J: trapezoidal work of f_ext, weights (wp, wc) = (1, 0) for ``step``'s held
  force (exact), (1/2, 1/2) for ``predict``/``correct``;
- damping_work_J: mass-damping work sum alpha v.M v dt (kernels);
- stiffness_damping_work_J: Rayleigh beta work, the trapezoidal work of K (u + beta v) minus
  1/2 u.K u (tracked only when beta != 0; beta acts on the linear K only);
- contributor_dissipation_J: sum_c c.dissipation() (plastic, viscous; absent means 0);
- removed_kinetic_J: kinetic energy 1/2 dm |v|^2 of mass removed (``remove_mass``) or frozen
  (``freeze_nodes``);
- losses_J: registered sources (``add_energy_loss``: erosion's internal work, springback);
- internal_work_J: the stepper's trapezoidal work of f_int (stored + beta + contributor work).

The identity is exact up to the O(dt^2) shadow term of velocity Verlet and the O(dt) error of
the mass-damping quadrature. A state set by ``set_state`` adds its energy without any work.

Mass changes keep ``node_mass``, ``mass`` = repeat(node_mass, 3), ``minv`` = free / mass (0 where
the mass is 0), ``free`` and ``v`` consistent and invalidate the cached stable step.

``MassEnergyAccount`` is a mixin of ``structure.Structure``; it uses the host's ``n_nodes``, ``node_mass``,
``_node_mass0``, ``mass``, ``minv``, ``free``, ``state`` (u, v), ``v``, the step's K (``K_blocks``,
``matrix_free``), ``damping``, ``contributors``, ``_losses`` and ``_dt_stable``. Units: SI.
"""
from __future__ import annotations

import numpy as np

from .kernels import DAMPING_WORK, EXTERNAL_WORK, INTERNAL_WORK


class MassEnergyAccount:
    """Mass-change API and energy account of ``Structure`` (module docstring)."""

    def _reset_account(self):
        """Zero the works and removed kinetic energy (not the registered losses)."""
        n = self.n_nodes
        self.work = np.zeros(3)          # [J], indexed by kernels.EXTERNAL/INTERNAL/DAMPING_WORK
        self._fK = np.zeros(3 * n)       # K (u + beta v) of the last force update (beta != 0)
        self._fK_prev = np.zeros(3 * n)
        self._wK = 0.0                   # trapezoidal work of K (u + beta v) [J]
        self._wK0 = 0.0                  # stored K energy put in by set_state [J]
        self.removed_kinetic = 0.0       # kinetic energy of removed / frozen mass [J]

    def add_energy_loss(self, source) -> None:
        """Register ``source()`` -> cumulative energy [J] that left the structure outside its
        forces (e.g. erosion's internal work of removed elements); it joins ``dissipated_J``."""
        if not callable(source):
            raise ValueError(f"structure.energy_loss = {source!r}: expected a callable "
                             "returning J")
        self._losses.append(source)

    # -- mass changes -------------------------------------------------------------------
    def remove_mass(self, nodes, masses) -> float:
        """Remove ``masses`` [kg] from ``nodes`` (same shape, or a scalar; repeats add up). A
        node left with no mass (<= 1e-12 of its initial mass) gets mass exactly 0 and is
        frozen. Keeps ``node_mass``, ``mass``, ``minv``, ``free``, ``v`` consistent,
        invalidates the stable step and books the kinetic energy the removed mass carried
        (returned, J) in ``dissipated_J`` (removed_kinetic_J)."""
        nodes = np.asarray(nodes, dtype=np.int64)
        dm = np.broadcast_to(np.asarray(masses, dtype=float), nodes.shape).ravel()
        nodes = nodes.ravel()
        if len(nodes) and (nodes.min() < 0 or nodes.max() >= self.n_nodes):
            raise ValueError(f"remove_mass.nodes: index out of range, expected 0 <= node < "
                             f"{self.n_nodes}")
        if not (np.isfinite(dm).all() and (dm >= 0).all()):
            raise ValueError("remove_mass.masses: expected finite non-negative masses in kg")
        new = self.node_mass.copy()
        np.subtract.at(new, nodes, dm)
        un = np.unique(nodes)
        tol = 1e-12 * self._node_mass0[un]
        if (new[un] < -tol).any():
            i = un[np.argmin(new[un] + tol)]
            raise ValueError(f"remove_mass.masses: node {i} would have {new[i]:.3g} kg, "
                             "expected at most its mass removed")
        sms = getattr(self, "mass_scaling", None)
        ke0 = self.kinetic_energy() if sms is not None else 0.0
        ke = 0.5 * float(dm @ (self.v[nodes] ** 2).sum(axis=1))
        empty = un[new[un] <= tol]
        new[empty] = 0.0
        self.node_mass[un] = new[un]
        dofs = (3 * un[:, None] + np.arange(3)).ravel()
        self.mass[dofs] = np.repeat(self.node_mass[un], 3)
        self._set_minv(dofs)
        if sms is not None:      # the exact drop of 1/2 v.M_s v (columns couple the nodes)
            ke = ke0 - self.kinetic_energy()
        self.removed_kinetic += ke
        self._dt_stable = None
        if len(empty):
            self.freeze_nodes(empty)
        return ke

    def freeze_nodes(self, nodes) -> float:
        """Fix ``nodes`` where they are (free = 0, minv = 0, v = 0); books and returns the
        kinetic energy they carried [J]; invalidates the stable step."""
        nodes = np.unique(np.asarray(nodes, dtype=np.int64).ravel())
        if len(nodes) and (nodes.min() < 0 or nodes.max() >= self.n_nodes):
            raise ValueError(f"freeze_nodes.nodes: index out of range, expected 0 <= node < "
                             f"{self.n_nodes}")
        dofs = (3 * nodes[:, None] + np.arange(3)).ravel()
        ke = 0.5 * float(self.mass[dofs] @ (self.state.v[dofs] ** 2))
        ke0 = self.kinetic_energy() if getattr(self, "mass_scaling", None) is not None else None
        self.state.v[dofs] = 0.0
        self.free[dofs] = 0.0
        self._set_minv(dofs)
        if ke0 is not None:
            ke = ke0 - self.kinetic_energy()
        self.removed_kinetic += ke
        self._dt_stable = None
        return ke

    def _set_minv(self, dofs):
        m = self.mass[dofs]
        live = m > 0
        self.minv[dofs] = np.where(live, self.free[dofs] / np.where(live, m, 1.0), 0.0)

    # -- energy account -----------------------------------------------------------------
    def kinetic_energy(self) -> float:
        """1/2 v.M v [J] (the selectively scaled M_s when ``mass_scaling`` is on)."""
        sms = getattr(self, "mass_scaling", None)
        if sms is None:
            return 0.5 * float(self.mass @ (self.state.v * self.state.v))
        return sms.kinetic_energy(self.state.v, self.node_mass, self.free)

    def _stored_K(self, u) -> float:
        """u.K u / 2 [J] through the step's two parts of K (the node blocks and the matrix-free
        regions: K itself to round-off, in a third of the time of the whole CSR K on the tube)."""
        f = np.empty_like(u)
        self.K_blocks.product(u, u, 0.0, f)
        if self.matrix_free is not None:
            self.matrix_free.add_product(u, f)
        return 0.5 * float(u @ f)

    def external_work(self) -> float:
        """Work of the external forces [J] (``energies()["external_work_J"]``, without the rest
        of the account)."""
        return float(self.work[EXTERNAL_WORK])

    def energies(self) -> dict:
        """Energy account [J] (module docstring): kinetic_J, internal_J (stored),
        dissipated_J, external_work_J, internal_work_J, damping_work_J (mass damping), and the
        parts of dissipated_J: stiffness_damping_work_J, contributor_dissipation_J,
        removed_kinetic_J, losses_J."""
        ke = self.kinetic_energy()
        ek = self._stored_K(self.state.u)
        diss = sum(float(c.dissipation()) if hasattr(c, "dissipation") else 0.0
                   for c in self.contributors)
        stored = ek + sum(float(c.energy()) for c in self.contributors) - diss
        beta = self._wK - ek + self._wK0 if self.damping.beta != 0.0 else 0.0
        losses = sum(float(f()) for f in self._losses)
        wd = float(self.work[DAMPING_WORK])
        return {"kinetic_J": ke, "internal_J": stored,
                "dissipated_J": wd + beta + diss + self.removed_kinetic + losses,
                "external_work_J": self.external_work(),
                "internal_work_J": float(self.work[INTERNAL_WORK]),
                "damping_work_J": wd, "stiffness_damping_work_J": beta,
                "contributor_dissipation_J": diss, "removed_kinetic_J": self.removed_kinetic,
                "losses_J": losses}
