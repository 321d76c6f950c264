"""The matrix-free product of the linear-elastic Hex2 regions (``discretisation.matrix_free``)
against the assembled K: the same K x to round-off, and the same explicit steps."""
import numpy as np
import pytest

from structure import Structure
from structure.boundary import Fixed, Rayleigh
from structure.discretisation.matrix_free import MatrixFreeElastic
from structure.materials import ElasticMaterial

from helpers import box_mesh

pytestmark = pytest.mark.usefixtures("one_thread")

GLASS = ElasticMaterial(71.7e9, 0.21, 2500.0, "glass")
STEEL = ElasticMaterial(210e9, 0.3, 7850.0, "steel")


def two_region_box():
    """A distorted 4 x 3 x 2 box whose lower layer is glass and upper layer steel."""
    mesh = box_mesh(4, 3, 2, 0.04, 0.03, 0.006)
    rng = np.random.default_rng(2)
    mesh.points[:] += 0.1 * 0.003 * rng.uniform(-1, 1, mesh.points.shape) * np.array([1, 1, 0.3])
    z = mesh.points[mesh.hexes].mean(axis=1)[:, 2]
    mesh.regions = {"lower": np.flatnonzero(z < 0.003), "upper": np.flatnonzero(z >= 0.003)}
    return mesh


def test_matrix_free_product_equals_the_assembled_stiffness():
    """K x of two Hex2 regions of different materials on distorted elements, for random x: the
    matrix-free product equals (K_lower + K_upper) x to 1e-12 of its largest entry."""
    mesh = two_region_box()
    s = Structure(mesh, {"lower": GLASS, "upper": STEEL}, element="hex2", matrix_free=False)
    assert s.matrix_free is None
    mf = MatrixFreeElastic(s.disc, mesh, {"lower": GLASS, "upper": STEEL})
    rng = np.random.default_rng(0)
    for _ in range(3):
        x = rng.normal(size=3 * s.n_nodes)
        f = np.zeros_like(x)
        mf.add_product(x, f)
        ref = (s.K_regions["lower"] + s.K_regions["upper"]) @ x
        assert np.abs(f - ref).max() <= 1e-12 * np.abs(ref).max()


def test_matrix_free_product_with_a_thin_layer_region():
    """The lower layer on the thin-layer rule, the upper on the full rule: the matrix-free
    product takes the two groups and equals the assembled K x (built with the same rules) to
    1e-12; K differs from the all-full-rule model's (the rule is in use); the step counts hold
    18 and 27 points per element."""
    mesh = two_region_box()
    mats = {"lower": GLASS, "upper": STEEL}
    s = Structure(mesh, mats, element="hex2", thin_layers=["lower"])
    assert len(s.matrix_free.groups) == 2
    x = np.random.default_rng(1).normal(size=3 * s.n_nodes)
    f = np.zeros_like(x)
    s.matrix_free.add_product(x, f)
    ref = s.K @ x
    assert np.abs(f - ref).max() <= 1e-12 * np.abs(ref).max()
    full = Structure(mesh, mats, element="hex2")
    assert np.abs(full.K @ x - ref).max() > 1e-6 * np.abs(ref).max()
    n = {r: len(mesh.region(r)) for r in mats}        # the step plan's count: no padding points
    assert s.step_counts()["matrix_free_point"] == 18 * n["lower"] + 27 * n["upper"]


def test_matrix_free_steps_equal_the_assembled_ones():
    """200 explicit steps of the clamped two-region box under a face load with Rayleigh damping
    (beta acts on K (u + beta v)): displacements and energies of the matrix-free and the
    assembled step agree to 1e-9; the stepping K of the matrix-free model holds no region."""
    mesh = two_region_box()
    kw = dict(fixed=[Fixed("x0")], damping=Rayleigh(alpha=50.0, beta=2e-8), element="hex2")
    runs = {}
    for mf in (True, False):
        s = Structure(mesh, {"lower": GLASS, "upper": STEEL}, matrix_free=mf, **kw)
        dt = s.stable_dt()
        f = np.zeros((s.n_nodes, 3))
        f[s.surface_nodes("x1"), 2] = -5.0
        for _ in range(200):
            s.step(dt, f)
        runs[mf] = (s.u.copy(), s.energies(), s.K_blocks.n_blocks)
    (u1, e1, nnz1), (u0, e0, nnz0) = runs[True], runs[False]
    assert np.abs(u0).max() > 0 and nnz1 == 0 and nnz0 > 0
    assert np.abs(u1 - u0).max() <= 1e-9 * np.abs(u0).max()
    for k, v in e0.items():
        assert e1[k] == pytest.approx(v, rel=1e-9, abs=1e-12 * max(abs(x) for x in e0.values())), k
