"""Element-level checks of the large-deformation contributor (issue 4, sec. 1, 4):
objectivity (rigid rotation gives no stress and no force), homogeneous stretch gives the
material's stress times the current face area, internal energy of a hyperelastic element equals
its stored energy, stable step against the element's own eigenvalue."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from structure import build
from structure.materials.johnson_cook import JohnsonCook
from structure.materials.mooney_rivlin import MooneyRivlin
from structure.materials.polycarbonate import PlasticKinematic
from structure.materials.prony import Prony

from helpers import box_mesh

L = (1e-2, 2e-2, 3e-2)


pytestmark = pytest.mark.usefixtures("one_thread")


MATERIALS = {
    "johnson_cook": JohnsonCook.aluminium_2024_t3(),
    "prony": Prony.tpu_krystalflex_pe499(),
    "mooney_rivlin": MooneyRivlin.gasket_zhou2019(),
    "polycarbonate": PlasticKinematic.polycarbonate_cwiklak2024(),
}


def single(material, element):
    s, cs = build(box_mesh(1, 1, 1, *L), {"solid": material}, element=element)
    return s, cs["solid"]


def homogeneous(s, F):
    return (s.X @ np.asarray(F).T - s.X).ravel()


@pytest.mark.parametrize("element", ["hex1", "hex2"])
@pytest.mark.parametrize("name", sorted(MATERIALS))
def test_rigid_rotation_no_stress_no_force(name, element):
    """270 deg about a skew axis in 30 steps, then a single 90 deg step: sigma and f_int stay
    at round-off (relative to the modulus and modulus x area)."""
    mat = MATERIALS[name]
    s, c = single(mat, element)
    M = mat.dilatational_modulus()
    axis = np.array([0.3, 1.2, -0.7]) / np.linalg.norm([0.3, 1.2, -0.7])
    f = np.zeros(3 * s.n_nodes)
    angles = list(np.linspace(0, 1.5 * np.pi, 31)[1:]) + [2.0 * np.pi]
    for ang in angles:
        f[:] = 0.0
        R = Rotation.from_rotvec(axis * ang).as_matrix()
        c.add_force(homogeneous(s, R), np.zeros_like(f), 1e-6, f)
        assert np.abs(c.sigma).max() < 1e-11 * M
        assert np.abs(f).max() < 1e-11 * M * L[0] * L[1]
    assert abs(c.energy()) < 1e-11 * M * c.volume()


@pytest.mark.parametrize("element", ["hex1", "hex2"])
@pytest.mark.parametrize("name", ["johnson_cook", "mooney_rivlin"])
def test_homogeneous_stretch_face_force_is_stress_times_area(name, element):
    """A homogeneous F (stretch, shear and rotation; elastic for J-C, lambda up to 1.4 for
    Mooney-Rivlin) applied in 20 steps: every point carries the material-point stress of the
    same F path, and the nodal forces on each face sum to J sigma F^-T N A0 (Nanson: the
    Cauchy traction times the current area)."""
    mat = MATERIALS[name]
    big = name == "mooney_rivlin"
    U = np.array([[1.4, 0.1, 0.0], [0.1, 0.8, 0.05], [0.0, 0.05, 1.1]]) if big else \
        np.array([[1.002, 0.0004, 0.0], [0.0004, 0.9993, 0.0002], [0.0, 0.0002, 1.0009]])
    R = Rotation.from_rotvec([0.2, -0.4, 0.5]).as_matrix()
    s, c = single(mat, element)
    f = np.zeros(3 * s.n_nodes)
    sig, hist = np.zeros(6), np.zeros(mat.n_history)
    F_old = np.eye(3)
    for k in range(1, 21):
        t = k / 20
        F = Rotation.from_rotvec(Rotation.from_matrix(R).as_rotvec() * t).as_matrix() @ (
            np.eye(3) + t * (U - np.eye(3)))
        f[:] = 0.0
        c.add_force(homogeneous(s, F), np.zeros_like(f), 1e-6, f)
        mat.update(mat.params(), F, F_old, 1e-6, sig, hist)
        F_old = F
    scale = np.abs(sig).max()
    assert np.abs(c.sigma - sig).max() < 1e-9 * scale
    S = np.array([[sig[0], sig[5], sig[4]], [sig[5], sig[1], sig[3]], [sig[4], sig[3], sig[2]]])
    P = np.linalg.det(F) * S @ np.linalg.inv(F).T
    fr = f.reshape(-1, 3)
    for face, N, A0 in (("x1", [1, 0, 0], L[1] * L[2]), ("y1", [0, 1, 0], L[0] * L[2]),
                        ("z0", [0, 0, -1], L[0] * L[1])):
        nodes = s.surface_nodes(face)
        expect = P @ np.array(N, float) * A0
        assert np.abs(fr[nodes].sum(axis=0) - expect).max() < 1e-9 * scale * A0
    assert np.abs(fr.sum(axis=0)).max() < 1e-9 * scale * L[0] * L[1]   # self-equilibrated


@pytest.mark.parametrize("element", ["hex1", "hex2"])
def test_mooney_element_internal_work_equals_stored_energy(element):
    """Mooney-Rivlin element stretched to lambda = 1.6 (uniaxial-like, J ~ 1) and back half
    way: the trapezoidal internal work of the nodal forces equals sum W w (the material's
    stored energy) to O(1/n^2); no dissipation."""
    mat = MATERIALS["mooney_rivlin"]
    s, c = single(mat, element)
    f = np.zeros(3 * s.n_nodes)
    lam = np.concatenate([np.linspace(1, 1.6, 101), np.linspace(1.6, 1.3, 51)[1:]])
    for lm in lam[1:]:
        f[:] = 0.0
        c.add_force(homogeneous(s, np.diag([lm, lm ** -0.5, lm ** -0.5])), 0 * f, 1e-6, f)
    W = float(c.element_values(c.hist[:, 0]).sum())
    assert W > 0
    assert abs(c.energy() / W - 1) < 1e-4             # measured 7.7e-6
    assert c.dissipation() == 0.0 and c.stored_energy() == c.energy()


@pytest.mark.parametrize("element", ["hex1", "hex2"])
def test_stable_dt_is_element_eigenvalue_bound(element):
    """The contributor's step is 2/omega_max of the region linearised at the reference state:
    for J-C it must equal the Structure's own estimate for the same region as linear elastic
    (the linear operator route, Lanczos), and scale with the smallest principal stretch."""
    from structure import Structure
    from structure.materials.linear_elastic import ElasticMaterial
    mat = MATERIALS["johnson_cook"]
    mesh = box_mesh(2, 1, 1, *L)
    s, cs = build(mesh, {"solid": mat}, element=element)
    lin = Structure(mesh, {"solid": ElasticMaterial(mat.E, mat.nu, mat.rho)}, element=element)
    assert abs(cs["solid"].reference_stable_dt() * lin.safety / lin.stable_dt() - 1) < 1e-3
    assert abs(s.stable_dt() / lin.stable_dt() - 1) < 1e-3
    c = cs["solid"]
    c.add_force(homogeneous(s, np.diag([1.0, 1.0, 0.5])), np.zeros(3 * s.n_nodes), 1e-6,
                np.zeros(3 * s.n_nodes))
    assert abs(c.current_stable_dt() / c.reference_stable_dt() - 0.5) < 1e-12


def test_region_with_linear_stiffness_is_refused():
    """A region that already has a linear K in the Structure would be counted twice."""
    from structure import Structure
    from structure.discretisation.large_deformation import LargeDeformation
    s = Structure(box_mesh(1, 1, 1, *L), {"solid": "al2024_t3"})
    with pytest.raises(ValueError, match="linear stiffness"):
        LargeDeformation(s, "solid", MATERIALS["johnson_cook"])
