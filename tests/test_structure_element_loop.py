"""The fused element loops (``element_loop``; Johnson-Cook's ``column_pass``) against the unfused
path (stored gradients dN/dX, the material's ``update_batch``, serial scatter): the two must agree to
round-off for every material, on distorted Hex1 and Hex2 elements (Hex2 also with the thin-layer
rule's 18 points), through yielding, failure
and the killing of elements, in forces, stress, history and internal work."""
import numpy as np
import pytest

from structure import Structure
from structure.discretisation.column_pass import column_gradients
from structure.discretisation.element_loop import reference_gradients
from structure.discretisation.large_deformation import LargeDeformation
from structure.materials.johnson_cook import JohnsonCook
from structure.materials.mooney_rivlin import MooneyRivlin
from structure.materials.polycarbonate import PlasticKinematic
from structure.materials.prony import Prony

from helpers import box_mesh

pytestmark = pytest.mark.usefixtures("one_thread")

L = (1e-2, 2e-2, 3e-3)
MATERIALS = {
    "johnson_cook": (JohnsonCook.aluminium_2024_t3(), 0.02),
    "polycarbonate": (PlasticKinematic.polycarbonate_cwiklak2024(), 0.06),
    "prony": (Prony.tpu_krystalflex_pe499(), 0.3),
    "mooney_rivlin": (MooneyRivlin.gasket_zhou2019(), 0.5),
}


def distorted_box():
    mesh = box_mesh(3, 2, 2, *L)
    rng = np.random.default_rng(1)
    mesh.points[:] += 0.08 * 5e-3 * rng.uniform(-1, 1, mesh.points.shape) * np.array([1, 1, 0.3])
    return mesh


def test_reference_gradients_times_inverse_jacobian_are_the_gradients():
    """dN/dX = G M on distorted Hex2 elements, as scikit-fem's own gradients to round-off, in
    both layouts: the point pass's (G (nq, 3, nn'), M (nel, nq, 3, 3)) and the column pass's
    (Gm[a, i NQ + q], Ms[e, 3 i + j, q], zero padding columns)."""
    mesh = distorted_box()
    s = Structure(mesh, {"solid": MATERIALS["johnson_cook"][0]}, element="hex2")
    elements = np.asarray(mesh.region("solid"))
    dN, _, _ = s.disc.quadrature_data(elements)
    basis = s.disc.region_basis(elements, vector=False)
    G, _, M = reference_gradients(basis)
    G = G[:, :, :dN.shape[2]]                                   # padded node axis
    assert np.abs(np.einsum("qia,eqij->eqaj", G, M) - dN).max() < 1e-12 * np.abs(dN).max()
    Gm, Ms, w = column_gradients(basis)
    nq, NQ = dN.shape[1], Ms.shape[2]
    G = Gm.reshape(-1, 3, NQ)[:, :, :nq]                          # (nn, 3, nq), padding cut
    M = Ms.reshape(-1, 3, 3, NQ)[..., :nq]                        # (nel, 3, 3, nq)
    assert np.abs(np.einsum("aiq,eijq->eqaj", G, M) - dN).max() < 1e-12 * np.abs(dN).max()
    assert not Gm.reshape(-1, 3, NQ)[:, :, nq:].any() and not w[:, nq:].any()


@pytest.mark.parametrize("element", ["hex1", "hex2", "hex2_thin_layer"])
@pytest.mark.parametrize("name", sorted(MATERIALS))
def test_fused_loop_equals_unfused_path(name, element):
    """40 steps of a growing bending-and-stretching field with a rotation (plastic models yield,
    polycarbonate fails at some points), two elements killed half way: forces, sigma, hist, P
    (where the fused pass keeps it: the column pass forms it from sigma and F), wint and the
    energies of the two paths agree to round-off (at the live points: the unfused
    path still updates the dead ones with zero increments, the fused loop skips them)."""
    mat, amp = MATERIALS[name]
    mesh = distorted_box()
    thin = ["solid"] if element.endswith("thin_layer") else []
    s = Structure(mesh, {"solid": mat}, element=element[:4], thin_layers=thin)
    fused = LargeDeformation(s, "solid", mat)
    assert fused.n_qp == (18 if thin else 27 if element == "hex2" else 8)
    plain = LargeDeformation(s, "solid", mat, fused=False)
    assert fused.material_id >= 0 and plain.material_id == -1
    X = s.X
    for k in range(1, 41):
        t = k / 40
        ang = 0.4 * t
        R = np.array([[np.cos(ang), -np.sin(ang), 0], [np.sin(ang), np.cos(ang), 0], [0, 0, 1]])
        x = X.copy()
        x[:, 2] += amp * t * L[0] * (X[:, 0] / L[0]) ** 2
        x[:, 0] *= 1 + 0.5 * amp * t
        u = (x @ R.T - X).ravel()
        fa, fb = np.zeros(3 * s.n_nodes), np.zeros(3 * s.n_nodes)
        fused.add_force(u, 0 * u, 1e-6, fa)
        plain.add_force(u, 0 * u, 1e-6, fb)
        scale = np.abs(fb).max()
        assert np.abs(fa - fb).max() <= 1e-9 * scale
        if k == 20:
            fused.kill([0, 5])
            plain.kill([0, 5])
    live = np.repeat(fused.alive == 1, fused.n_qp)    # dead points: the fused loop skips them
    for a in ("sigma", "hist", "wint", "F") + (("P",) if fused.P is not None else ()):
        va, vb = getattr(fused, a)[live], getattr(plain, a)[live]
        assert np.abs(va - vb).max() <= 1e-8 * max(np.abs(vb).max(), 1e-300), a
    assert abs(fused.energy() - plain.energy()) <= 1e-9 * abs(plain.energy())
    assert abs(fused.dissipation() - plain.dissipation()) <= 1e-8 * max(plain.energy(), 1e-300)
    if name in ("johnson_cook", "polycarbonate"):
        assert fused.dissipation() > 0


def test_fused_kernel_is_recompiled_when_a_material_module_changes():
    """The fused kernel compiles the materials' point updates into itself: its disk-cache stamp
    must hold each material module's (mtime, size), or an edited material would stay cached."""
    import os

    from structure.discretisation import element_loop
    from structure.materials import johnson_cook, mooney_rivlin, polycarbonate, prony
    stamp = element_loop.fused_forces._cache._cache_file._source_stamp
    for m in (johnson_cook, polycarbonate, prony, mooney_rivlin):
        st = os.stat(m.__file__)
        assert (st.st_mtime, st.st_size) in stamp[1], m.__name__
