"""What is read out of the explicit structure: the displacement interpolated at a point or a
named gauge, the engineering normal strain eps_dd = d . sym(grad u) d along a
direction (and its operator, to read a gauge every step), and the force on a support (spring
or bolt group, tie, or fixed group: f_ext - f_int over its held DOFs).

``Readouts`` is a mixin of ``structure.Structure``; it uses the host's ``mesh``, ``disc``
(``interpolation``), ``X``, ``u``, ``state``, ``free``, ``_readers``, ``mass_scaling`` and
``surface_nodes``. Units: SI.
"""
from __future__ import annotations

import numpy as np


class Readouts:
    """Point, gauge and support read-outs of ``Structure`` (module docstring)."""

    def nearest_node(self, point) -> int:
        return int(np.argmin(np.linalg.norm(self.X - np.asarray(point, float), axis=1)))

    def _point(self, point_or_gauge):
        if isinstance(point_or_gauge, str):
            return self.mesh.gauge(point_or_gauge)
        return np.asarray(point_or_gauge, float)

    def interpolation_at(self, point):
        """(node indices, N values, dN/dX (nne, 3)) at a point or a named gauge."""
        return self.disc.interpolation(self._point(point))

    def displacement_at(self, point) -> np.ndarray:
        """Interpolated displacement (3,) [m] at a point or a named gauge."""
        nodes, N, _ = self.interpolation_at(point)
        return N @ self.u[nodes]

    def strain_operator(self, point, direction):
        """(nodes, weights (nne, 3)) with strain = sum(weights * u[nodes]) along ``direction``
        at ``point``: eps_dd = d . sym(grad u) d. Precompute for gauges read every step."""
        d = np.asarray(direction, float)
        d = d / np.linalg.norm(d)
        nodes, _, dN = self.interpolation_at(point)
        return nodes, (dN @ d)[:, None] * d[None, :]

    def strain_at(self, point, direction) -> float:
        """Engineering normal strain along ``direction`` at a point or gauge."""
        nodes, w = self.strain_operator(point, direction)
        return float((w * self.u[nodes]).sum())

    def reaction(self, name: str) -> np.ndarray:
        """Force (3,) [N] the structure applies on a support: a spring/bolt group, a tie
        ('slave->master': the force the slave side applies on the master), or a fixed group
        (f_ext - f_int summed over its nodes' fixed DOFs; with mass scaling over the nodes of
        their columns, which the clamp holds too)."""
        if name in self._readers:
            G, D = self._readers[name]
            return (D @ (G @ self.state.u)).reshape(-1, 3).sum(axis=0)
        nodes = self.surface_nodes(name)
        if self.mass_scaling is not None:       # the clamp holds the group's whole columns
            sms = self.mass_scaling
            nodes = np.nonzero(np.isin(sms.column_of, sms.column_of[nodes]))[0]
        held = (1.0 - self.free) * (self.state.f_ext - self.state.f_int)     # fixed DOFs only
        return held.reshape(-1, 3)[nodes].sum(axis=0)
