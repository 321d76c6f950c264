"""Assembly of the structural operators with scikit-fem, done once per model.

Galerkin linear elasticity on hexahedra, K = sum_e int B^T C B dV (scikit-fem
``linear_elasticity``), consistent mass M = int rho N^T N dV lumped by row sums
(M_ii = sum_j M_ij). Elements: ``hex1`` (8-node trilinear, 2x2x2 Gauss) or ``hex2`` (27-node
triquadratic Lagrange, 3x3x3 Gauss, on the linear hexahedral geometry). Full-integration Hex1
locks in thin-plate bending; Hex2 with one element per layer does not (measured in
``docs/models.md``), and its row-sum lumped mass stays positive (the 20-node serendipity
element's does not). Nodes are scikit-fem's DOF points: mesh vertices first (same indices as the
TargetMesh points), then for Hex2 edge midpoints, face centres, element centres; DOF 3 k + c
is component c of node k.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree
from skfem import Basis, BilinearForm, ElementHex1, ElementHex2, ElementVector, MeshHex, asm
from skfem.models.elasticity import lame_parameters, linear_elasticity

from meshes.target import HEX_FACES  # the hexahedron's faces in the mesh's (Gmsh/VTK) vertex order

# TargetMesh (Gmsh/VTK) vertex order -> scikit-fem MeshHex1 order
GMSH_TO_SKFEM = [0, 4, 3, 1, 7, 5, 2, 6]
ELEMENTS = {"hex1": (ElementHex1, 2), "hex2": (ElementHex2, 4)}


@BilinearForm
def _unit_mass(u, v, w):
    return u * v


_CORNERS = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1],
                     [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]], dtype=float)


def corner_jacobians(points, hexes):
    """det of the trilinear map's Jacobian at the 8 corners of each hexahedron (Gmsh/VTK
    order), (nel, 8) [m^3 per reference volume 8]."""
    P = points[hexes]                                               # (nel, 8, 3)
    out = np.empty((len(hexes), 8))
    c = _CORNERS
    for k, xi in enumerate(c):
        f = 1.0 + c * xi                                            # (8, 3)
        dN = np.stack([c[:, 0] * f[:, 1] * f[:, 2], c[:, 1] * f[:, 0] * f[:, 2],
                       c[:, 2] * f[:, 0] * f[:, 1]], axis=1) / 8.0  # (8 nodes, 3)
        J = np.einsum("eni,nj->eij", P, dN)
        out[:, k] = np.linalg.det(J)
    return out


class Discretization:
    """scikit-fem mesh and bases of a TargetMesh for one element kind."""

    def __init__(self, tmesh, element: str = "hex1"):
        if element not in ELEMENTS:
            raise ValueError(f"structure.element = '{element}': expected one of "
                             f"{sorted(ELEMENTS)}")
        self.tmesh, self.element = tmesh, element
        self.check_corners()
        self.mesh = MeshHex(np.ascontiguousarray(tmesh.points.T),
                            np.ascontiguousarray(tmesh.hexes[:, GMSH_TO_SKFEM].T))
        cls, self.intorder = ELEMENTS[element]
        self.scalar_element = cls()
        self.sbasis = Basis(self.mesh, cls(), intorder=self.intorder)
        self.n_nodes = self.sbasis.N
        self.X = np.ascontiguousarray(self.sbasis.doflocs.T)          # (n_nodes, 3)
        self.conn = np.ascontiguousarray(self.sbasis.element_dofs.T)  # (nel, nne)
        self._tree = None
        self.check_jacobians()

    # -- checks -----------------------------------------------------------------------
    def _bad_element(self, bad, value, where):
        e = int(bad[0])
        reg = next((k for k, v in self.tmesh.regions.items() if e in set(v.tolist())), "?")
        return ValueError(f"mesh element {e} (region '{reg}'): Jacobian determinant "
                          f"{value:.3g} m^3 (per reference volume) at {where}, expected "
                          f"positive (inverted or degenerate element; {len(bad)} such)")

    def check_corners(self):
        d = corner_jacobians(self.tmesh.points, self.tmesh.hexes)
        scale = np.abs(d).mean()
        bad = np.where(d.min(axis=1) <= 1e-9 * scale)[0]
        if len(bad):
            raise self._bad_element(bad, d[bad[0]].min(), "a corner")

    def check_jacobians(self):
        # scikit-fem's reference hexahedron is mirrored: a well-ordered element has detDF < 0
        detj = -self.sbasis.mapping.detDF(self.sbasis.X)              # (nel, nqp)
        vol = self.sbasis.dx.sum(axis=1)
        scale = np.abs(vol).max()
        bad = np.where(detj.min(axis=1) <= 1e-9 * scale)[0]
        if len(bad):
            raise self._bad_element(bad, detj[bad[0]].min(), "a quadrature point")

    # -- operators --------------------------------------------------------------------
    def region_basis(self, elements, vector=True):
        cls = ELEMENTS[self.element][0]
        e = ElementVector(cls()) if vector else cls()
        return Basis(self.mesh, e, intorder=self.intorder, elements=np.asarray(elements))

    def stiffness_skfem(self, elements, mat):
        """K of the elements by scikit-fem's ``linear_elasticity`` form (reference; slow for
        Hex2: 81 x 81 Python-level form calls)."""
        lam, mu = lame_parameters(mat.E, mat.nu)
        return asm(linear_elasticity(lam, mu), self.region_basis(elements)).tocsr()

    def stiffness(self, elements, mat, chunk: int = 2000):
        """K of the elements, the same bilinear form as ``linear_elasticity``,
        int lambda div u div v + 2 mu eps(u):eps(v), contracted with batched matmuls on
        scikit-fem's shape-function gradients and quadrature weights (equal to
        ``stiffness_skfem`` to round-off, tested; ~50x faster for Hex2)."""
        lam, mu = lame_parameters(mat.E, mat.nu)
        elements = np.asarray(elements)
        n3 = 3 * self.n_nodes
        rows, cols, vals = [], [], []
        for c0 in range(0, len(elements), chunk):
            dN, w, conn = self.quadrature_data(elements[c0:c0 + chunk])
            ne, nq, nn, _ = dN.shape
            G = (dN * np.sqrt(w)[:, :, None, None]).reshape(ne, nq, 3 * nn)
            T = np.matmul(G.transpose(0, 2, 1), G).reshape(ne, nn, 3, nn, 3)  # e a i b j
            S = np.einsum("eakbk->eab", T)
            Ke = lam * T + mu * T.transpose(0, 1, 4, 3, 2)
            Ke += mu * S[:, :, None, :, None] * np.eye(3)[None, None, :, None, :]
            dofs = (3 * conn[:, :, None] + np.arange(3)).reshape(ne, 3 * nn)
            rows.append(np.repeat(dofs, 3 * nn, axis=1).ravel())
            cols.append(np.tile(dofs, (1, 3 * nn)).ravel())
            vals.append(Ke.reshape(ne, -1))
        K = sp.coo_matrix((np.concatenate(vals).ravel(), (np.concatenate(rows),
                                                            np.concatenate(cols))),
                          shape=(n3, n3)).tocsr()
        K.sum_duplicates()
        return K

    def lumped_mass(self, elements, rho):
        """Row-sum lumped nodal mass of the elements [kg] (per node, shape (n_nodes,))."""
        M = asm(_unit_mass, self.region_basis(elements, vector=False))
        return rho * np.asarray(M.sum(axis=1)).ravel()

    def quadrature_data(self, elements):
        """Shape-function gradients dN/dX (nel, nqp, nne, 3) [1/m], detJ * w (nel, nqp) [m^3]
        and connectivity (nel, nne) node indices, for an element subset (issue 4 hook)."""
        b = self.region_basis(elements, vector=False)
        g = np.stack([b.basis[i][0].grad for i in range(b.Nbfun)])   # (nne, 3, nel, nqp)
        return (np.ascontiguousarray(g.transpose(2, 3, 0, 1)), np.ascontiguousarray(b.dx),
                np.ascontiguousarray(b.element_dofs.T))

    # -- node sets and surfaces ---------------------------------------------------------
    def nodes_at(self, pts, tol):
        if self._tree is None:
            self._tree = cKDTree(self.X)
        d, i = self._tree.query(pts)
        if (d > tol).any():
            raise RuntimeError("internal: surface node lookup failed")
        return i

    def oriented_quads(self, quads):
        """Quads of mesh vertices re-ordered so (p2 - p0) x (p3 - p1) points out of the solid."""
        hexes = self.tmesh.hexes
        keys = {}
        for e, h in enumerate(hexes):
            for f in HEX_FACES:
                keys.setdefault(tuple(sorted(h[f])), (e, h[f]))
        out = quads.copy()
        for i, q in enumerate(quads):
            hit = keys.get(tuple(sorted(q)))
            if hit is None:
                raise ValueError(f"surface face {list(q)}: not a face of any hexahedron, "
                                 "expected boundary faces of the volume mesh")
            out[i] = hit[1]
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

    # -- point interpolation --------------------------------------------------------------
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
