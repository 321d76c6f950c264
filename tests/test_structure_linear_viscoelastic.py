"""The small-strain Prony region (``discretisation.linear_viscoelastic``): the relaxation of a held
shear against the closed form, the forces and energies against the large-deformation Prony pass
at small strain, the energy account of a free vibration, and its bad input."""
import numpy as np
import pytest

from structure import build
from structure.materials.johnson_cook import JohnsonCook
from structure.materials.prony import Prony

from helpers import box_mesh

pytestmark = pytest.mark.usefixtures("one_thread")

TPU = Prony.tpu_krystalflex_pe499()
L, T = 0.02, 0.004                                # box side and thickness [m]


def tpu_box(small_strain=True, distort=0.0, element="hex2", material=TPU, **kw):
    """A 2 x 2 x 1 box of the TPU (optionally with its nodes shaken by ``distort`` of an
    element), as (structure, contributor)."""
    mesh = box_mesh(2, 2, 1, L, L, T)
    if distort:
        rng = np.random.default_rng(2)
        mesh.points[:] += distort * 0.5 * T * rng.uniform(-1, 1, mesh.points.shape) * np.array([1, 1, 0.3])
    mesh.regions = {"tpu": np.arange(len(mesh.hexes))}
    s, c = build(mesh, {"tpu": material}, small_strain=["tpu"] if small_strain else (), element=element, **kw)
    return s, c["tpu"]


def test_held_shear_relaxes_as_the_prony_series():
    """Simple shear u_x = gamma z ramped over one step dt and then held: the shear stress, read as
    the top face's nodal force over its area, is the exact solution of each Maxwell branch for
    that ramp, G_inf gamma + sum_i G_i gamma (tau_i / dt)(1 - exp(-dt / tau_i)) exp(-(t - dt) / tau_i),
    to 1e-12 relative, at steps from 1e-10 s to 10 s (branches far below and far above dt)."""
    s, c = tpu_box()
    X = s.X
    gamma, dt = 1e-4, 1e-6
    u = np.zeros((s.n_nodes, 3))
    u[:, 0] = gamma * X[:, 2]
    top = np.flatnonzero(np.isclose(X[:, 2], T))
    g, tau = np.array(TPU.g), np.array(TPU.tau)
    t, steps = dt, [dt] + [10.0 ** k for k in range(-10, 2)]
    for i, h in enumerate(steps):
        f = np.zeros(3 * s.n_nodes)
        c.add_force(u.ravel(), u.ravel(), h, f)
        if i > 0:
            t += h
        tau_xz = f.reshape(-1, 3)[top, 0].sum() / (L * L)
        exact = TPU.G0 * gamma * (TPU.g_inf + np.sum(g * (tau / dt) * -np.expm1(-dt / tau)
                                                    * np.exp(-(t - dt) / tau)))
        assert tau_xz == pytest.approx(exact, rel=1e-12)


def test_max_gradient_of_a_homogeneous_field():
    """u = H X with a known H: ``max_gradient`` is |H| (Frobenius), to round-off."""
    s, c = tpu_box(distort=0.3)
    H = np.array([[1e-3, 2e-3, -1e-3], [0.0, 5e-4, 3e-3], [-2e-3, 1e-3, 0.0]])
    u = s.X @ H.T
    assert c.max_gradient(u.ravel()) == pytest.approx(np.linalg.norm(H), rel=1e-12)


def test_agrees_with_the_large_deformation_pass_at_small_strain():
    """A random displacement field of amplitude 1e-6 of the thickness, cycled over 200 steps on
    distorted Hex2 elements: the forces of the small-strain path and the large-deformation Prony
    pass differ by less than 1e-4 of the largest (the difference is of the order of the
    gradient, 3e-5 here), and the work, the stored energy and the dissipation agree to 1e-3."""
    (sa, large), (sb, small) = tpu_box(False, 0.3), tpu_box(True, 0.3)
    shape = np.random.default_rng(1).normal(size=3 * sa.n_nodes) * 1e-6 * T
    worst = 0.0
    for n in range(1, 200):
        u = shape * np.sin(2 * np.pi * n / 150)
        fa, fb = np.zeros_like(u), np.zeros_like(u)
        large.add_force(u, u, 1e-7, fa)
        small.add_force(u, u, 1e-7, fb)
        worst = max(worst, np.abs(fa - fb).max() / np.abs(fa).max())
    assert worst < 1e-4
    assert small.max_gradient(u) < 1e-4
    assert small.energy() == pytest.approx(large.energy(), rel=1e-3)
    assert small.stored_energy() == pytest.approx(large.stored_energy(), rel=1e-3)
    assert small.dissipation() == pytest.approx(large.dissipation(), rel=1e-3)
    assert small.dissipation() > 0.0


@pytest.mark.parametrize("element", ["hex1", "hex2"])
def test_free_vibration_energy_balance(element):
    """A box released from a smooth velocity field: kinetic + stored + dissipated stays equal to
    the initial kinetic energy (no external work) to 1e-3 over 400 steps of a quarter of the
    stable step, and the dissipation grows (the branches relax)."""
    s, c = tpu_box(element=element, distort=0.2)
    x, y = s.X[:, 0] / L, s.X[:, 1] / L
    s.set_state(v=0.1 * np.stack([np.sin(np.pi * y), x * y, np.sin(np.pi * x) * np.sin(np.pi * y)], 1))
    e0 = s.energies()["kinetic_J"]
    dt = 0.25 * s.stable_dt()
    dissipated = []
    for n in range(400):
        s.step(dt)
        if n % 100 == 99:
            e = s.energies()
            assert e["kinetic_J"] + e["internal_J"] + e["dissipated_J"] == pytest.approx(e0, rel=1e-3)
            dissipated.append(e["contributor_dissipation_J"])
    assert 0.0 < dissipated[0] < dissipated[-1]


def test_stable_step_is_the_large_deformation_regions():
    """The small-strain region's own step is the large-deformation region's at the reference
    state (the same instantaneous moduli and mass), and the step counts name its work."""
    (sa, large), (sb, small) = tpu_box(False), tpu_box(True)
    assert small.stable_dt() == pytest.approx(large.stable_dt(), rel=1e-3)
    counts = sb.step_counts()
    assert counts["matrix_free_point"] == 2 * 4 * 27 and counts["branch_dof"] == 3 * sb.n_nodes * TPU.n_terms


def test_bad_input():
    """A small-strain region that is not Prony, or not in the mesh: a one-line error naming it."""
    jc = JohnsonCook.aluminium_2024_t3()
    with pytest.raises(ValueError, match="structure.small_strain: region 'tpu' has a JohnsonCook material"):
        tpu_box(material=jc)
    mesh = box_mesh(1, 1, 1, L, L, T)
    with pytest.raises(ValueError, match="structure.small_strain: region 'glass' has no material"):
        build(mesh, {"solid": TPU}, small_strain=["glass"], element="hex2")


def test_target_records_the_gradient_and_warns_above_the_limit(capsys):
    """A structure target with a small-strain region has its |grad u| as a history column, its
    largest value among the summary figures, and a one-line warning above SMALL_STRAIN_LIMIT."""
    from coupling.fe_target import SMALL_STRAIN_LIMIT, StructureTarget
    s, c = tpu_box()
    target = StructureTarget(s, face="z1")
    assert "small_strain_gradient_tpu" in target.columns
    H = np.diag([1.5, -1.0, 0.5]) * SMALL_STRAIN_LIMIT       # |H| = 1.87 x the limit
    s.set_state(u=s.X @ H.T)
    row = target.readings(None, None, None)
    assert row["small_strain_gradient_tpu"] == pytest.approx(np.linalg.norm(H), rel=1e-12)
    s.set_state(u=np.zeros_like(s.X))
    assert target.readings(None, None, None)["small_strain_gradient_tpu"] == 0.0
    figures = target.figures()
    assert figures["small_strain_gradient_tpu_max"] == pytest.approx(np.linalg.norm(H), rel=1e-12)
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1 and out[0].startswith("warning: target.small_strain: tpu reached |grad u| = 0.374")
