"""Surface and volume groups of the explicit structure and what is read out of it.

Groups: a surface group's faces as outward quads (Hex2: each face split into 4 sub-quads over its
9 nodes), their parent faces and owning elements, a group's nodes and a region's mass. Read-outs:
displacement and velocity interpolated at a point or a named gauge, the engineering normal strain
eps_dd = d . sym(grad u) d along a direction (and its operator, to read a gauge every step), and
the force on a support (spring or bolt group, tie, or fixed group: f_ext - f_int over its held
DOFs).

``GroupsAndReadouts`` is a mixin of ``explicit.Structure``; it uses the host's mesh, disc, element, X, u, v, _u, _readers, mass_regions, mass_scaling, free, _fext and _fint. Units: SI.
"""
from __future__ import annotations

import numpy as np

from .assembly import HEX_FACES


class GroupsAndReadouts:
    # -- groups -------------------------------------------------------------------------
    def surface(self, name: str) -> np.ndarray:
        """Faces of surface group ``name`` as (n_faces, 4) node indices, ordered so that
        (x2 - x0) x (x3 - x1) points out of the solid (towards a projectile). Hex1: the mesh
        faces; Hex2: each face split into 4 sub-quads covering all its 9 nodes (rows a n_faces
        + i: the sub-quad at corner a of face i). ``surface_parents`` gives each quad's mesh
        face and owning element."""
        if not hasattr(self, "_surf_cache"):
            self._surf_cache = {}
        if name not in self._surf_cache:
            self._surf_cache[name] = self.disc.surface_quads(self.mesh.surface(name))
        return self._surf_cache[name]

    def surface_parents(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(parent, owner) for the quads of ``surface(name)``, (n,) each: ``parent`` the row of
        the mesh face (``mesh.surface(name)``) the quad belongs to (Hex1: itself; Hex2: quad
        k is the (k // n_faces)-th corner sub-quad of face k % n_faces), ``owner`` the mesh
        element (global hex index) whose face it is and whose outward normal it follows (for a
        face shared by two elements, the lower index). E.g. drop eroded elements' quads."""
        if not hasattr(self, "_parent_cache"):
            self._parent_cache, self._face_owner = {}, None
        if name not in self._parent_cache:
            faces = np.asarray(self.mesh.surface(name))
            if self._face_owner is None:
                fo = {}
                for e, h in enumerate(self.mesh.hexes):
                    for f in HEX_FACES:
                        fo.setdefault(tuple(sorted(h[f])), e)
                self._face_owner = fo
            own = np.array([self._face_owner[tuple(sorted(q))] for q in faces], dtype=np.int64)
            parent = np.tile(np.arange(len(faces)), 1 if self.element == "hex1" else 4)
            self._parent_cache[name] = (parent, own[parent])
        p, o = self._parent_cache[name]
        return p.copy(), o.copy()

    def surface_nodes(self, name: str) -> np.ndarray:
        """Node indices of a surface (all its nodes, Hex2 included) or volume group."""
        if name in self.mesh.surfaces:
            return np.unique(self.surface(name))
        return np.unique(self.disc.conn[self.mesh.region(name)])

    def region_mass(self, name: str) -> float:
        """Lumped mass of a region [kg]."""
        self.mesh.region(name)
        return float(self.mass_regions[name].sum())

    # -- read-outs ----------------------------------------------------------------------
    def nearest_node(self, point) -> int:
        return int(np.argmin(np.linalg.norm(self.X - np.asarray(point, float), axis=1)))

    def _point(self, point_or_gauge):
        if isinstance(point_or_gauge, str):
            return self.mesh.gauge(point_or_gauge)
        return np.asarray(point_or_gauge, float)

    def displacement_at(self, point) -> np.ndarray:
        """Interpolated displacement (3,) [m] at a point or a named gauge."""
        nodes, N, _ = self.disc.interpolation(self._point(point))
        return N @ self.u[nodes]

    def strain_operator(self, point, direction):
        """(nodes, weights (nne, 3)) with strain = sum(weights * u[nodes]) along ``direction``
        at ``point``: eps_dd = d . sym(grad u) d. Precompute for gauges read every step."""
        d = np.asarray(direction, float)
        d = d / np.linalg.norm(d)
        nodes, _, dN = self.disc.interpolation(self._point(point))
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

    def quadrature_data(self, region: str):
        """dN/dX (nel, nqp, nne, 3), detJ*w (nel, nqp), connectivity (nel, nne) of a region."""
        return self.disc.quadrature_data(self.mesh.region(region))
