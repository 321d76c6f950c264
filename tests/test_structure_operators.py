"""Operators: lumped mass, stiffness against scikit-fem's form, free-free rigid modes, bar
modes n c / 2L, clamped-plate bending against Kirchhoff, cantilever against beam theory."""
import math

import numpy as np
import pytest
import scipy.sparse.linalg as sla

import meshes
from structure import ElasticMaterial, Fixed, Structure, eigenmodes, modal_analysis
from structure.discretisation.assembly import Discretization
from structure.materials.linear_elastic import MATERIALS
from structure.targets import default_structure


@pytest.mark.parametrize("element", ["hex1", "hex2"])
def test_lumped_mass_sums_to_region_mass(element):
    m = meshes.laminate(size=0.04)
    s = default_structure(m, element=element)
    assert (s.node_mass > 0).all()
    vol = m.hex_volumes()
    for r, idx in m.regions.items():
        assert s.region_mass(r) == pytest.approx(s.materials[r].rho * vol[idx].sum(),
                                                 rel=1e-10)


@pytest.mark.parametrize("element", ["hex1", "hex2"])
def test_stiffness_equals_scikit_fem_linear_elasticity(element):
    m = meshes.tube(length=0.2, n_circ=8, axial_size=0.05)
    d = Discretization(m, element)
    el = m.regions["end_plate_impact"]
    K1, K2 = d.stiffness(el, MATERIALS["steel"]), d.stiffness_skfem(el, MATERIALS["steel"])
    assert abs(K1 - K2).max() < 1e-12 * abs(K2).max()


def test_free_free_has_six_zero_modes():
    s = default_structure(meshes.tube(length=0.5, n_circ=8, axial_size=0.05))
    f, _ = eigenmodes(s.K, s.mass, 10)
    assert np.all(np.abs(f[:6]) < 1e-3 * f[6])
    assert f[6] > 1.0


def test_free_free_bar_longitudinal_modes_near_n_c_over_2L():
    L = 1.0
    m = meshes.tube(length=L, end_plates=False, n_circ=8, axial_size=0.02)
    s = Structure(m, {"tube": "al6060_t66"})
    modes, _ = modal_analysis(s, 40)
    lon = [x["frequency_hz"] for x in modes if x["kind"] == "longitudinal"][:3]
    c = MATERIALS["al6060_t66"].bar_speed()
    assert len(lon) == 3
    for n, f in enumerate(lon, 1):
        assert f == pytest.approx(n * c / (2 * L), rel=0.02)


@pytest.mark.parametrize("thin", [[], ["plate"]], ids=["full_rule", "thin_layer_rule"])
def test_clamped_plate_first_bending_frequency_kirchhoff(thin):
    """[Zhou2019] 150 x 150 x 1 mm 2024-T3 span clamped between frames, default resolution
    (Hex2, 10 mm, one layer; the full rule and the thin-layer rule): f1 = 35.985 / (2 pi a^2)
    sqrt(D / (rho h)) (Leissa 1969)."""
    m = meshes.bolted_plate()
    s = Structure(m, {"plate": "al2024_t3"}, fixed=[Fixed("clamped")], thin_layers=thin)
    f, _ = eigenmodes(s.K, s.mass, 2, s.free)
    mat, h, a = MATERIALS["al2024_t3"], 1e-3, 0.15
    D = mat.E * h ** 3 / (12 * (1 - mat.nu ** 2))
    f_th = 35.985 / (2 * math.pi * a ** 2) * math.sqrt(D / (mat.rho * h))
    print(f"clamped plate f1 {f[0]:.1f} Hz, Kirchhoff {f_th:.1f} Hz, error {f[0] / f_th - 1:+.2%}")
    assert f[0] == pytest.approx(f_th, rel=0.03)


def test_cantilever_tip_displacement_beam_theory():
    """Square 10 x 10 mm section, 300 mm long, Hex2, tip load P: delta = P L^3 / (3 E I)
    + P L / (kappa G A) (Timoshenko shear term, kappa = 5/6)."""
    L, b = 0.3, 0.01
    m = meshes.bolted_plate(length=L, width=b, thickness=b, free_span=None, holes=None,
                            size=0.01)
    edges = m.surface("edges")
    x = m.points[edges][:, :, 0]
    m.surfaces["root"] = edges[np.all(np.isclose(x, -L / 2), axis=1)]
    m.surfaces["tip"] = edges[np.all(np.isclose(x, L / 2), axis=1)]
    mat = ElasticMaterial(70e9, 0.3, 2700.0)
    s = Structure(m, {"plate": mat}, fixed=[Fixed("root")], element="hex2")
    tip = s.surface_nodes("tip")
    P = 10.0
    f = np.zeros((s.n_nodes, 3))
    # consistent load of a uniform traction on the 9-node tip face(s) (sub-quad areas)
    from structure.boundary.conditions import tributary_area
    w = tributary_area(s.X, s.surface("tip"), s.n_nodes)[tip]
    f[tip, 2] = P * w / w.sum()
    free = np.where(s.free > 0)[0]
    u = np.zeros(3 * s.n_nodes)
    u[free] = sla.spsolve(s.K[free][:, free].tocsc(), f.ravel()[free])
    s.set_state(u=u.reshape(-1, 3))
    delta = s.displacement_at((L / 2, 0.0, b / 2))[2]
    I, A, G = b ** 4 / 12, b * b, mat.E / (2 * (1 + mat.nu))
    theory = P * L ** 3 / (3 * mat.E * I) + P * L / (5 / 6 * G * A)
    print(f"cantilever tip {delta:.6e} m, theory {theory:.6e} m, error {delta / theory - 1:+.2%}")
    assert delta == pytest.approx(theory, rel=0.03)
    # equilibrium: the clamp carries the load
    # equilibrium: the structure pushes the clamp with the applied load
    assert s.reaction("root")[2] == pytest.approx(P, rel=1e-6)


@pytest.mark.parametrize("element", ["hex1", "hex2"])
def test_stepping_matvec_of_node_blocks_equals_the_assembled_stiffness(element):
    """The step's internal force K (u + beta v) from K's 3 x 3 node blocks (``NodeBlocks``: the
    upper triangle of the symmetric K, parallel) plus, for Hex2, the matrix-free product of the
    elastic regions equals scipy's product with the assembled CSR K to round-off, ties
    included; and the node-major blocks of K add few zeros to it."""
    s = default_structure(meshes.tube(length=0.2, n_circ=8, axial_size=0.05), element=element)
    assert (s.matrix_free is not None) == (element == "hex2")
    rng = np.random.default_rng(3)
    u, v = rng.standard_normal(3 * s.n_nodes), rng.standard_normal(3 * s.n_nodes)
    out = np.empty_like(u)
    s.K_blocks.product(u, v, 0.25, out)
    if s.matrix_free is not None:
        s.matrix_free.add_product(u + 0.25 * v, out)
    ref = s.K @ (u + 0.25 * v)
    assert np.abs(out - ref).max() <= 1e-12 * np.abs(ref).max()
    assert s.K_blocks.symmetric and s.K_blocks.n_blocks > 0
    assert s.K.tobsr(blocksize=(3, 3)).nnz <= 1.05 * s.K.nnz   # few zeros added (ties: 1.9 % here)
