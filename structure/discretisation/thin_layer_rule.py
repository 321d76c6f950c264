"""The thin-layer quadrature of a Hex2 element: 3 x 3 Gauss points in plane, 2 through the thickness.

A layer meshed with one 27-node element through its thickness carries bending as strains that
vary linearly through it. With the element's thickness along reference axis k, the full rule
(3 x 3 x 3 Gauss, exact for degree 5 along each axis) spends a third of its points on that
variation; the thin-layer rule takes 2 Gauss points along k (exact for degree 3 along it) and 3
along the other two:

    int_e f dV  ~=  sum_(i, j = 1..3) sum_(l = 1, 2)  w_i w_j w_l  f(xi_i, eta_j, zeta_l) det J,

18 points instead of 27. The energy of a strain field linear through the thickness (membrane
plus bending of an affine element) is integrated exactly, as by the full rule; terms of higher
degree along k (through-thickness stretch, the transverse shear of a quadratic mode) are
under-integrated, as the reduced rules of solid-shell elements do. The rule keeps the rank:
the stiffness of one element, of a layer of them and of a block of 3 x 3 x 3 elements has the
six rigid-body modes as its only zero modes (``tests/test_thin_layer_rule.py``), so it needs no
hourglass control; the 2 x 2 x 2 rule and Irons' 14-point rule (Irons 1971, "Quadrature rules
for brick based finite elements", IJNME 3) leave 33-81 and 3 spurious zero modes on Hex2.
Row-sum lumped masses are unchanged: N_a is quadratic along k, and 2 Gauss points integrate it
exactly. Gauss-Legendre points and weights: Abramowitz & Stegun 1964, table 25.4.

The thickness axis of an element is the reference axis along which it is shortest (the distance
between the centres of the two faces normal to that axis). Units: SI (m).
"""
from __future__ import annotations

import numpy as np

THICKNESS_POINTS = 2          # Gauss points through the thickness
IN_PLANE_POINTS = 3           # Gauss points along each in-plane axis


def gauss_points(n: int):
    """n-point Gauss-Legendre points and weights on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(n)
    return (x + 1.0) / 2.0, w / 2.0


def rule(axis: int):
    """(X (3, 18), W (18,)) of the thin-layer rule on scikit-fem's unit cube [0, 1]^3 with the
    thickness along reference axis ``axis`` (0, 1 or 2)."""
    counts = [IN_PLANE_POINTS] * 3
    counts[axis] = THICKNESS_POINTS
    (x, wx), (y, wy), (z, wz) = (gauss_points(n) for n in counts)
    X = np.array(np.meshgrid(x, y, z, indexing="ij")).reshape(3, -1)
    W = np.einsum("i,j,k->ijk", wx, wy, wz).ravel()
    return X, W


def thickness_axes(mesh, elements) -> np.ndarray:
    """(ne,) the reference axis (0, 1, 2) of each element's thickness: the axis along which the
    centres of its two opposite faces are closest; ``mesh`` a scikit-fem MeshHex."""
    elements = np.asarray(elements)
    mapping = mesh.mapping()
    half = np.full((3, 1), 0.5)
    extents = []
    for k in range(3):
        lo, hi = half.copy(), half.copy()
        lo[k], hi[k] = 0.0, 1.0
        a = mapping.F(lo, tind=elements)[:, :, 0]
        b = mapping.F(hi, tind=elements)[:, :, 0]
        extents.append(np.linalg.norm(b - a, axis=0))
    return np.argmin(np.stack(extents), axis=0)
