"""Faces and groups of the discretised mesh: which element owns a face, surface quads oriented
out of the solid, Hex2 faces split over their 9 nodes, and the node sets of named groups.

Faces are keyed by their sorted vertex indices; ``face_table`` lists, for each face of the
hexahedra (``meshes.target.HEX_FACES``, Gmsh/VTK vertex order, outward), the elements that have
it in element order with the face's row in HEX_FACES (one element on the boundary, two inside).
A surface quad is re-ordered as the face of its owner (the first element with it), so that
(x2 - x0) x (x3 - x1) points out of the solid. Hex1 contact quads are the faces themselves;
Hex2 splits each face into 4 sub-quads [corner a, mid-edge a, centre, mid-edge a-1] over its 9
nodes (rows a n_faces + i: the sub-quad at corner a of face i). Units: SI.

``SurfaceQuads`` is a mixin of ``assembly.Discretization`` (it uses ``tmesh``, ``element``,
``X`` and ``nodes_at``); ``SurfaceGroups`` a mixin of ``structure.Structure`` (it uses
``mesh``, ``disc``, ``element`` and ``mass_regions``).
"""
from __future__ import annotations

import numpy as np

from meshes.target import HEX_FACES  # the hexahedron's faces in the mesh's (Gmsh/VTK) vertex order


def face_table(hexes) -> dict:
    """{sorted face vertices: [(element, row of HEX_FACES), ...]} over all faces of ``hexes``
    (nel, 8), elements in increasing order."""
    table = {}
    for e, h in enumerate(hexes):
        for k, f in enumerate(HEX_FACES):
            table.setdefault(tuple(sorted(h[f])), []).append((e, k))
    return table


class SurfaceQuads:
    """Oriented surface quads of a ``Discretization`` (module docstring)."""

    def faces(self) -> dict:
        """``face_table`` of the mesh (built once)."""
        if getattr(self, "_faces", None) is None:
            self._faces = face_table(self.tmesh.hexes)
        return self._faces

    def oriented_quads(self, quads):
        """Quads of mesh vertices re-ordered so (p2 - p0) x (p3 - p1) points out of the solid."""
        hexes, table = self.tmesh.hexes, self.faces()
        out = quads.copy()
        for i, q in enumerate(quads):
            hit = table.get(tuple(sorted(q)))
            if hit is None:
                raise ValueError(f"surface face {list(q)}: not a face of any hexahedron, "
                                 "expected boundary faces of the volume mesh")
            e, k = hit[0]
            out[i] = hexes[e][HEX_FACES[k]]
        return out

    def surface_quads(self, quads):
        """Oriented contact quads: Hex1 the faces themselves; Hex2 each face split into 4
        sub-quads through its edge-midpoint and centre nodes (covering all surface nodes)."""
        q = self.oriented_quads(np.asarray(quads))
        if self.element == "hex1":
            return q
        P = self.X[q]                                            # (nf, 4, 3) corners
        mid = 0.5 * (P + np.roll(P, -1, axis=1))                 # edge a -> a+1
        cen = P.mean(axis=1)
        tol = 1e-6 * np.abs(self.X).max()
        m = self.nodes_at(mid.reshape(-1, 3), tol).reshape(-1, 4)
        c = self.nodes_at(cen, tol)
        sub = [np.column_stack([q[:, a], m[:, a], c, m[:, (a - 1) % 4]]) for a in range(4)]
        return np.vstack(sub)


class SurfaceGroups:
    """Surface and volume groups of ``Structure``: faces, their owners, nodes, mass."""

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
            self._parent_cache = {}
        if name not in self._parent_cache:
            faces = np.asarray(self.mesh.surface(name))
            table = self.disc.faces()
            own = np.array([table[tuple(sorted(q))][0][0] for q in faces], dtype=np.int64)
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

    def quadrature_data(self, region: str):
        """dN/dX (nel, nqp, nne, 3), detJ*w (nel, nqp), connectivity (nel, nne) of a region."""
        return self.disc.quadrature_data(self.mesh.region(region))
