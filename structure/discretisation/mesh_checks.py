"""Element checks of a hexahedral mesh before any operator is assembled.

An element is valid when the Jacobian determinant of its map is positive everywhere in it:
checked at the 8 corners of the trilinear map (Gmsh/VTK vertex order; a corner of an inverted
or collapsed element is where a bad determinant shows first) and at every quadrature point of
the chosen element's basis (what the operators integrate with). A failing element is a one-line
``ValueError`` naming the element, its region and the determinant. Units: SI (m^3 per
reference volume).
"""
from __future__ import annotations

import numpy as np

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


def _bad_element(tmesh, bad, value, where):
    e = int(bad[0])
    reg = next((k for k, v in tmesh.regions.items() if e in set(v.tolist())), "?")
    return ValueError(f"mesh element {e} (region '{reg}'): Jacobian determinant "
                      f"{value:.3g} m^3 (per reference volume) at {where}, expected "
                      f"positive (inverted or degenerate element; {len(bad)} such)")


def check_corners(tmesh) -> None:
    """Raise for the first element of ``tmesh`` (a TargetMesh) with a non-positive corner
    Jacobian (relative to the mean)."""
    d = corner_jacobians(tmesh.points, tmesh.hexes)
    scale = np.abs(d).mean()
    bad = np.where(d.min(axis=1) <= 1e-9 * scale)[0]
    if len(bad):
        raise _bad_element(tmesh, bad, d[bad[0]].min(), "a corner")


def check_quadrature_points(tmesh, basis) -> None:
    """Raise for the first element with a non-positive Jacobian at a quadrature point of the
    scikit-fem ``basis`` (relative to the largest element volume)."""
    # scikit-fem's reference hexahedron is mirrored: a well-ordered element has detDF < 0
    detj = -basis.mapping.detDF(basis.X)                              # (nel, nqp)
    vol = basis.dx.sum(axis=1)
    scale = np.abs(vol).max()
    bad = np.where(detj.min(axis=1) <= 1e-9 * scale)[0]
    if len(bad):
        raise _bad_element(tmesh, bad, detj[bad[0]].min(), "a quadrature point")
