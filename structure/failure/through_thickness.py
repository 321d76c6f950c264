"""Through-thickness failure rule: an element is cut only when every point through it has failed.

A thin plate meshed with one (or a few) solid elements through its thickness carries bending
in its outer quadrature layers and membrane force in all of them. Shell codes delete a shell
element only when the integration points through the thickness have failed, so that the outer
fibres of a bending dent, which reach the failure strain first, do not cut the plate while its
mid-surface still carries the membrane load: LS-DYNA's shell erosion (Hallquist, LS-DYNA
Theory Manual, "element deletion", and the NUMFIP parameter of *MAT_PLASTIC_KINEMATIC and
*MAT_ADD_EROSION: the number of failed through-thickness points that deletes a shell, all of
them by default for solid-like behaviour) and Radioss's shell failure (Altair Radioss Theory
Manual, "element deletion": a shell is deleted when all its layers have failed, IOFF = 1 of
/FAIL). The same rule for a solid element: the points of a Hex2 (3 x 3 x 3 Gauss) or Hex1
(2 x 2 x 2) element are grouped into in-plane *stations*, each a stack of points along the
element's thickness axis, and

    the element is cut  <=>  at some station, every point of the stack has failed.

The thickness axis of an element is the reference axis (xi, eta or zeta) along which its
quadrature-point stacks are shortest in the reference configuration; for a plate element that
is the plate's normal, for a chunky element any axis (the rule then asks for a crack across it).

``Stations`` also gives each element's characteristic sizes for the failure-strain
regularisation (``regularisation.py``): its thickness t_e (extent along the thickness axis)
and its in-plane size h_e = sqrt(V_e / t_e), the width of the band a crack through the plate
localises in (the crack band of Bazant & Oh 1983). Units: SI (m).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Stations:
    """Through-thickness stacks of an element set: ``stacks`` (3, n_stations, stack) point
    indices per reference axis, ``axis`` (ne,) each element's thickness axis,
    ``thickness`` (ne,) and ``in_plane_size`` (ne,) in m."""

    stacks: np.ndarray
    axis: np.ndarray
    thickness: np.ndarray
    in_plane_size: np.ndarray

    def cut(self, failed: np.ndarray) -> np.ndarray:
        """Whether each element is cut through: ``failed`` (ne, nq) per point."""
        through = np.stack([failed[:, s].all(axis=2).any(axis=1) for s in self.stacks])
        return through[self.axis, np.arange(len(self.axis))]


def reference_stacks(X_ref: np.ndarray) -> np.ndarray:
    """(3, n_stations, stack) indices of the points of a tensor-product rule, reference
    coordinates ``X_ref`` (3, nq): for axis k, the points sharing the other two coordinates,
    ordered along k."""
    X = np.round(np.asarray(X_ref, float), 10)
    out = []
    for k in range(3):
        others = [j for j in range(3) if j != k]
        keys = {}
        for q in np.lexsort((X[k], X[others[1]], X[others[0]])):
            keys.setdefault((X[others[0], q], X[others[1], q]), []).append(q)
        stacks = list(keys.values())
        if len({len(s) for s in stacks}) != 1 or len(stacks) * len(stacks[0]) != X.shape[1]:
            raise ValueError("through_thickness: expected a tensor-product quadrature rule")
        out.append(np.array(stacks, dtype=np.int64))
    return np.stack(out)


def stations(X_ref: np.ndarray, x: np.ndarray, volumes: np.ndarray) -> Stations:
    """Stations of elements whose points have reference coordinates ``X_ref`` (3, nq), physical
    reference positions ``x`` (3, ne, nq) [m] and volumes ``volumes`` (ne,) [m^3]; the
    reference element is scikit-fem's unit cube [0, 1]^3, so the thickness is the stack length
    over the stack's span in reference coordinates (affine along the axis)."""
    stacks = reference_stacks(X_ref)
    ends = np.stack([np.linalg.norm(x[:, :, s[:, -1]] - x[:, :, s[:, 0]], axis=0).mean(axis=1)
                     for s in stacks])                       # (3, ne): stack lengths
    axis = ends.argmin(axis=0)
    X = np.asarray(X_ref, float)
    span = X[axis, stacks[axis, 0, -1]] - X[axis, stacks[axis, 0, 0]]   # of the unit cube
    thickness = ends[axis, np.arange(len(axis))] / span
    return Stations(stacks, axis, thickness, np.sqrt(volumes / thickness))
