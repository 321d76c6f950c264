"""Element-size regularisation of a failure strain (crack band).

Once a plate's strain localises, it concentrates in one row of elements, whatever their size,
so a failure strain reached in an element of in-plane size h corresponds to a crack opening
of about (eps_f - eps_loc) h. Holding that opening (and with it the energy the crack
dissipates per unit area) independent of the mesh is the crack-band argument of Bazant & Oh
(Mater. Struct. 16, 1983, 155-177), which LS-DYNA applies to failure strains through the
element-size curves of *MAT_ADD_EROSION (LCREGD) and GISSMO (Andrade, Feucht, Haufe & Neukamm,
Int. J. Fract. 200, 2016, 127-150):

    eps_f(h) = eps_loc + (eps_f,ref - eps_loc) * h_ref / h,

with eps_f,ref the card's failure strain at the reference element size h_ref and eps_loc the
strain reached uniformly before the strain localises (0: all of it localises; the law then
keeps eps_f * h constant). A finer mesh than h_ref gets a larger failure strain, a coarser one
a smaller one, floored at eps_loc.

``apply`` writes each quadrature point's regularised failure strain into the material's
failure-strain history column (``PlasticKinematic``: column 10), from the elements' in-plane
sizes (``through_thickness.Stations.in_plane_size``). A material with ``failure_size = 0`` is
left as it is (the card's strain everywhere). Units: SI.
"""
from __future__ import annotations

import numpy as np


def failure_strain(eps_ref: float, eps_loc: float, h_ref: float, h) -> np.ndarray:
    """Regularised failure strain at element size(s) ``h`` [m] (see the module docstring)."""
    return eps_loc + (eps_ref - eps_loc) * h_ref / np.asarray(h, float)


def apply(contributor, in_plane_size: np.ndarray, column: int) -> np.ndarray | None:
    """Write the regularised failure strain of each element's points into ``hist[:, column]``
    of ``contributor`` (a ``LargeDeformation`` of a material with ``failure_strain``,
    ``failure_size`` and ``localisation_strain``); returns the per-element strains, or None
    when the material's ``failure_size`` is 0 (no regularisation)."""
    m = contributor.material
    if m.failure_size == 0:
        return None
    eps = failure_strain(m.failure_strain, m.localisation_strain, m.failure_size, in_plane_size)
    contributor.hist[:, column] = np.repeat(eps, contributor.n_qp)
    return eps
