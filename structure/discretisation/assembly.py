"""Assembly of the structural operators with scikit-fem, done once per model.

Galerkin linear elasticity on hexahedra, K = sum_e int B^T C B dV (scikit-fem
``linear_elasticity``), consistent mass M = int rho N^T N dV lumped by row sums
(M_ii = sum_j M_ij). Elements: ``hex1`` (8-node trilinear, 2x2x2 Gauss) or ``hex2`` (27-node
triquadratic Lagrange, 3x3x3 Gauss, on the linear hexahedral geometry; the elements of thin
layers may take ``thin_layer_rule``'s 3 x 3 x 2). Full-integration Hex1
locks in thin-plate bending; Hex2 with one element per layer does not (measured in
``docs/models.md``), and its row-sum lumped mass stays positive (the 20-node serendipity
element's does not). Nodes are scikit-fem's DOF points: mesh vertices first (same indices as the
TargetMesh points), then for Hex2 edge midpoints, face centres, element centres; DOF 3 k + c
is component c of node k.

``Discretization`` holds the scikit-fem mesh and bases and assembles the operators (this
module); the element checks run before (``mesh_checks.py``), point location and interpolation
(``location.py``) and the oriented surface quads (``surfaces.py``) are its mixins.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from skfem import Basis, BilinearForm, ElementHex1, ElementHex2, ElementVector, MeshHex, asm
from skfem.models.elasticity import lame_parameters, linear_elasticity

from . import thin_layer_rule
from .location import PointLocation
from .mesh_checks import check_corners, check_quadrature_points
from .surfaces import SurfaceQuads

# TargetMesh (Gmsh/VTK) vertex order -> scikit-fem MeshHex1 order
GMSH_TO_SKFEM = [0, 4, 3, 1, 7, 5, 2, 6]
ELEMENTS = {"hex1": (ElementHex1, 2), "hex2": (ElementHex2, 4)}


@BilinearForm
def _unit_mass(u, v, w):
    return u * v


class Discretization(PointLocation, SurfaceQuads):
    """scikit-fem mesh and bases of a TargetMesh for one element kind."""

    def __init__(self, tmesh, element: str = "hex1", thin_elements=()):
        if element not in ELEMENTS:
            raise ValueError(f"structure.element = '{element}': expected one of "
                             f"{sorted(ELEMENTS)}")
        thin_elements = np.asarray(thin_elements, dtype=np.int64)
        if len(thin_elements) and element != "hex2":
            raise ValueError(f"structure.thin_layers: element '{element}', expected 'hex2' "
                             "(the thin-layer rule is a Hex2 rule)")
        self.tmesh, self.element = tmesh, element
        check_corners(tmesh)
        self.mesh = MeshHex(np.ascontiguousarray(tmesh.points.T),
                            np.ascontiguousarray(tmesh.hexes[:, GMSH_TO_SKFEM].T))
        cls, self.intorder = ELEMENTS[element]
        self.scalar_element = cls()
        self.sbasis = Basis(self.mesh, cls(), intorder=self.intorder)
        self.n_nodes = self.sbasis.N
        self.X = np.ascontiguousarray(self.sbasis.doflocs.T)          # (n_nodes, 3)
        self.conn = np.ascontiguousarray(self.sbasis.element_dofs.T)  # (nel, nne)
        check_quadrature_points(tmesh, self.sbasis)
        self.thin_axis = np.full(self.mesh.t.shape[1], -1)       # -1: the full rule
        self.thin_axis[thin_elements] = thin_layer_rule.thickness_axes(self.mesh, thin_elements)

    # -- operators --------------------------------------------------------------------
    def region_basis(self, elements, vector=True):
        """The basis of an element set, with the full rule or, for elements of thin layers,
        the thin-layer rule (``thin_layer_rule``); the set must share one of them."""
        cls = ELEMENTS[self.element][0]
        e = ElementVector(cls()) if vector else cls()
        elements = np.asarray(elements)
        axes = np.unique(self.thin_axis[elements])
        if len(axes) > 1:
            raise ValueError(f"structure.thin_layers: an element set mixes rules (thickness axes "
                             f"{axes.tolist()}, -1 the full rule), expected one rule per region: "
                             "a thin layer meshed by extrusion has one thickness axis")
        if len(axes) == 0 or axes[0] < 0:
            return Basis(self.mesh, e, intorder=self.intorder, elements=elements)
        return Basis(self.mesh, e, quadrature=thin_layer_rule.rule(int(axes[0])), elements=elements)

    def rule_groups(self, elements) -> list:
        """The positions in ``elements`` of each set that shares a quadrature rule (in order)."""
        axes = self.thin_axis[np.asarray(elements)]
        return [np.flatnonzero(axes == a) for a in np.unique(axes)]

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
