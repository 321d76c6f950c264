"""Points located in the mesh: the element and reference coordinates of a point, the shape
functions and their gradients there, and the nodes at given positions.

A point x is located by Newton's method on the trilinear geometry map of the nearest elements
(by centroid), x(xi) = sum_a N_a(xi) X_a with xi in scikit-fem's reference cube [0, 1]^3 (12
candidates, 12 iterations, xi clipped to the cube: a point slightly outside the mesh gets the
nearest element). At xi the element's own shape functions (Hex1 or Hex2) give the
interpolation weights N_a and the physical gradients dN_a/dX = dN_a/dxi J^-1, J = dx/dxi of the
geometry map. Units: SI.

``PointLocation`` is a mixin of ``assembly.Discretization``; it uses the host's ``mesh``
(scikit-fem MeshHex), ``scalar_element``, ``conn`` and ``X``.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree
from skfem import ElementHex1


class PointLocation:
    """Point location and interpolation over a ``Discretization`` (module docstring)."""

    def nodes_at(self, pts, tol):
        """Indices of the nodes at positions ``pts`` (n, 3) [m], each within ``tol``."""
        if getattr(self, "_tree", None) is None:
            self._tree = cKDTree(self.X)
        d, i = self._tree.query(pts)
        if (d > tol).any():
            raise RuntimeError("internal: surface node lookup failed")
        return i

    def locate(self, point):
        """(element, reference coordinates in [0, 1]^3) of a point (nearest element if the
        point lies slightly outside the mesh)."""
        point = np.asarray(point, float)
        p = self.mesh.p[:, self.mesh.t]                          # (3, 8, nel)
        cen = p.mean(axis=1).T
        order = np.argsort(np.linalg.norm(cen - point, axis=1))[:12]
        best = None
        for e in order:
            xi, dist = self._invert(e, point)
            if best is None or dist < best[2] - 1e-14:
                best = (int(e), xi, dist)
            if dist < 1e-12:
                break
        return best[0], best[1]

    def _invert(self, e, point):
        geo = ElementHex1()
        P = self.mesh.p[:, self.mesh.t[:, e]]                    # (3, 8)
        xi = np.full((3, 1), 0.5)
        for _ in range(12):
            phi = np.array([geo.lbasis(xi, i)[0][0] for i in range(8)])
            dphi = np.array([geo.lbasis(xi, i)[1][:, 0] for i in range(8)])   # (8, 3)
            x = P @ phi
            J = P @ dphi
            xi = np.clip(xi + np.linalg.solve(J, point - x)[:, None], 0.0, 1.0)
        phi = np.array([geo.lbasis(xi, i)[0][0] for i in range(8)])
        return xi, float(np.linalg.norm(P @ phi - point))

    def interpolation(self, point):
        """(node indices, N values, dN/dX (nne, 3)) at a point."""
        e, xi = self.locate(point)
        el = self.scalar_element
        n = self.conn.shape[1]
        N = np.array([el.lbasis(xi, i)[0][0] for i in range(n)])
        dN = np.array([el.lbasis(xi, i)[1][:, 0] for i in range(n)])       # (nne, 3) ref
        geo = ElementHex1()
        P = self.mesh.p[:, self.mesh.t[:, e]]
        J = P @ np.array([geo.lbasis(xi, i)[1][:, 0] for i in range(8)])
        return self.conn[e], N, dN @ np.linalg.inv(J)
