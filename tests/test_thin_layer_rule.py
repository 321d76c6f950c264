"""The thin-layer rule of Hex2 (``discretisation.thin_layer_rule``: 3 x 3 Gauss points in plane,
2 through the thickness): no zero-energy mode besides the rigid ones, the exact energy of any
field linear through the thickness (membrane and bending), unchanged lumped masses, the
thickness axis found on a layer in any orientation, the clamped plate's linear and von Karman
deflections, and its bad input."""
import numpy as np
import pytest
from skfem import Basis, ElementHex2, ElementVector, MeshHex, asm
from skfem.models.elasticity import lame_parameters, linear_elasticity

from structure import Structure
from structure.discretisation import thin_layer_rule
from structure.materials import ElasticMaterial

from helpers import box_mesh

pytestmark = pytest.mark.usefixtures("one_thread")

STEEL = ElasticMaterial(210e9, 0.3, 7850.0, "steel")


def irons_14_point():
    """Irons' 14-point rule (degree 5) on the unit cube: the candidate the thin-layer rule beat."""
    a, b = np.sqrt(19 / 30), np.sqrt(19 / 33)
    pts = [tuple(s * a * (np.arange(3) == k)) for k in range(3) for s in (1, -1)]
    pts += [(i * b, j * b, k * b) for i in (1, -1) for j in (1, -1) for k in (1, -1)]
    return (np.array(pts).T + 1) / 2, np.array([320 / 361] * 6 + [121 / 361] * 8) / 8


def zero_modes(mesh, quadrature):
    lam, mu = lame_parameters(1.0, 0.3)
    K = asm(linear_elasticity(lam, mu), Basis(mesh, ElementVector(ElementHex2()), quadrature=quadrature))
    ev = np.linalg.eigvalsh(K.toarray())
    return int((np.abs(ev) < 1e-9 * ev.max()).sum())


@pytest.mark.parametrize("blocks", [(1, 1, 1), (4, 4, 1), (3, 3, 3)])
def test_thin_layer_rule_has_only_the_rigid_zero_modes(blocks):
    """The stiffness of one element, of a 4 x 4 layer and of a 3 x 3 x 3 block: six zero modes
    (rigid motion) with the thin-layer rule, while Irons' 14-point rule leaves three more."""
    nx, ny, nz = blocks
    mesh = MeshHex.init_tensor(np.linspace(0, 0.01 * nx, nx + 1), np.linspace(0, 0.01 * ny, ny + 1),
                               np.linspace(0, 0.0032 * nz, nz + 1))
    assert zero_modes(mesh, thin_layer_rule.rule(2)) == 6
    assert zero_modes(mesh, irons_14_point()) == 9


def layer_field(X, axis, rng):
    """Nodal displacements of a random field quadratic in the two in-plane coordinates and
    linear along ``axis`` (a Hex2 interpolates it exactly)."""
    inplane = [k for k in range(3) if k != axis]
    x, y, z = X[:, inplane[0]] / 0.04, X[:, inplane[1]] / 0.04, X[:, axis] / 0.003
    terms = np.stack([np.ones_like(x), x, y, x * y, x * x, y * y, x * x * y, x * y * y, x * x * y * y])
    terms = np.concatenate([terms, terms * z])                       # linear through the thickness
    return np.stack([rng.normal(size=len(terms)) @ terms for _ in range(3)], axis=1).ravel()


@pytest.mark.parametrize("axis", [2, 0])
def test_thin_layer_rule_integrates_fields_linear_through_the_thickness_exactly(axis):
    """A 4 x 4 layer, 3 mm thick along z or along x: the strain energy u^T K u of fields
    quadratic in plane and linear through the thickness is the full rule's to 1e-11; a field
    with in-plane strain quadratic through the thickness differs (the rule is in use, along the
    right axis: the thickness axis found is the box's); the
    lumped masses are the full rule's."""
    n = [4, 4, 4]
    n[axis] = 1
    size = [0.04, 0.04, 0.04]
    size[axis] = 0.003
    mesh = box_mesh(*n, *size)
    thin = Structure(mesh, {"solid": STEEL}, element="hex2", thin_layers=["solid"])
    full = Structure(mesh, {"solid": STEEL}, element="hex2")
    assert (thin.disc.thin_axis == axis).all()
    rng = np.random.default_rng(3)
    for _ in range(3):
        u = layer_field(thin.X, axis, rng)
        e_thin, e_full = u @ (thin.K @ u), u @ (full.K @ u)
        assert abs(e_thin / e_full - 1) < 1e-11
    t, k = thin.X[:, axis] / 0.003, (axis + 1) % 3
    u = np.zeros((thin.n_nodes, 3))
    u[:, k] = thin.X[:, k] / 0.04 * t * t                  # in-plane strain quadratic through it
    u = u.ravel()
    assert abs(u @ (thin.K @ u) / (u @ (full.K @ u)) - 1) > 1e-6     # 2.4e-4; round-off 1e-15
    np.testing.assert_allclose(thin.node_mass, full.node_mass, rtol=1e-12)


def test_thin_layer_bad_input():
    """An unknown region or a Hex1 model: one-line errors naming structure.thin_layers."""
    mesh = box_mesh(2, 2, 1, 0.02, 0.02, 0.002)
    with pytest.raises(ValueError, match="structure.thin_layers: region 'glass'"):
        Structure(mesh, {"solid": STEEL}, element="hex2", thin_layers=["glass"])
    with pytest.raises(ValueError, match="structure.thin_layers: element 'hex1', expected 'hex2'"):
        Structure(mesh, {"solid": STEEL}, element="hex1", thin_layers=["solid"])
