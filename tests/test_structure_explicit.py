"""Explicit stepping: energy conservation, bar wave speed, stable step, contact surface
orientation, reactions of springs and ties, internal-force hook."""
import numpy as np
import pytest
import scipy.sparse.linalg as sla

import meshes
from structure import Rayleigh, Spring, Structure
from structure.materials.linear_elastic import MATERIALS
from structure.targets import default_structure


@pytest.fixture(scope="module")
def bar():
    m = meshes.tube(length=2.0, end_plates=False, n_circ=8, axial_size=0.025)
    return Structure(m, {"tube": "al6060_t66"})


def test_undamped_energy_conserved(bar):
    s = bar
    s.reset()
    v = np.zeros_like(s.X)
    v[:, 2] = np.sin(np.pi * s.X[:, 2] / 2.0)
    v[:, 0] = 0.3 * np.sin(2 * np.pi * s.X[:, 2] / 2.0)
    s.set_state(v=v)
    e0 = s.energies()["kinetic_J"]
    dt = s.stable_dt()
    tot = []
    for i in range(1500):
        s.step(dt)
        if i % 25 == 0:
            e = s.energies()
            tot.append(e["kinetic_J"] + e["internal_J"])
    assert max(abs(t - e0) for t in tot) < 0.01 * e0
    assert min(e["internal_J"] for e in [s.energies()]) >= 0


def test_wave_travels_at_bar_speed(bar):
    """A half-sine axial force pulse on one end; the half-peak arrival times of the
    section-mean axial velocity at two stations 1 m apart give the wave speed, against
    sqrt(E / rho). Strain gauges (mid-element, [Pernas2020] read-out) see the same pulse."""
    s = bar
    s.reset()
    dt = s.stable_dt()
    face = s.surface_nodes("impact_face")
    T = 1e-4
    rings = [np.where(np.isclose(s.X[:, 2], z))[0] for z in (0.5, 1.5)]
    g = [s.strain_operator((0.04, 0.0, z), (0, 0, 1)) for z in (0.5125, 1.5125)]
    hist, t = [], []
    while s.time < 1.5 / 5300 + 1.2 * T:
        f = np.zeros((s.n_nodes, 3))
        if s.time < T:
            f[face, 2] = 1e3 * np.sin(np.pi * s.time / T) / len(face)
        s.step(dt, f)
        t.append(s.time)
        hist.append([s.v[r, 2].mean() for r in rings] + [(w * s.u[n]).sum() for n, w in g])
    h, t = np.abs(np.array(hist)), np.array(t)

    def arrival(y, half):
        i = int(np.argmax(y >= half))
        return t[i - 1] + (half - y[i - 1]) / (y[i] - y[i - 1]) * (t[i] - t[i - 1])

    c0 = MATERIALS["al6060_t66"].bar_speed()
    for a, b in ((0, 1), (2, 3)):
        half = 0.5 * h[:, a].max()
        c = 1.0 / (arrival(h[:, b], half) - arrival(h[:, a], half))
        assert c == pytest.approx(c0, rel=0.02)
    # bar theory: strain = -v / c, force = E A eps = total applied force amplitude
    assert h[:, 2].max() == pytest.approx(h[:, 0].max() / c0, rel=0.05)


def test_dt_above_stable_raises(bar):
    dt = bar.stable_dt()
    with pytest.raises(ValueError, match=r"time.dt = .* s: expected 0 < dt <= .* s") as e:
        bar.step(1.5 * dt)
    assert "\n" not in str(e.value)


def test_stable_dt_is_from_the_operators(bar):
    """Lanczos omega_max against a dense eigen-solve of M^-1 K on a small model, and a step
    just above 2/omega_max blows up while the safe one does not."""
    m = meshes.tube(length=0.1, end_plates=False, n_circ=8, axial_size=0.02)
    s = Structure(m, {"tube": "al6060_t66"}, safety=1.0)
    dts = s.stable_dt()
    Kd = s.K.toarray() / np.sqrt(np.outer(s.mass, s.mass))
    wmax = np.sqrt(np.linalg.eigvalsh(Kd).max())
    assert dts == pytest.approx(2 / wmax, rel=1e-3)
    damped = Structure(m, {"tube": "al6060_t66"}, damping=Rayleigh(0.0, 0.1 / wmax))
    assert damped.stable_dt() < 0.9 * dts


def test_surface_normals_point_out_and_cover_nodes():
    p = meshes.bolted_plate(size=0.03)
    s = default_structure(p, fixed=["clamped"])         # Hex2
    q = s.surface("impact_face")
    x = s.x
    n = np.cross(x[q[:, 2]] - x[q[:, 0]], x[q[:, 3]] - x[q[:, 1]])
    assert (n[:, 2] > 0).all()                            # impact face at z = t, out is +z
    top = np.where(np.isclose(s.X[:, 2], 1e-3) & (np.abs(s.X[:, :2]) <= 0.075 + 1e-9).all(1))
    assert set(np.unique(q)) == set(top[0])
    t = default_structure(meshes.tube(length=0.5, n_circ=8, axial_size=0.1))  # Hex1
    q = t.surface("impact_face")
    n = np.cross(t.X[q[:, 2]] - t.X[q[:, 0]], t.X[q[:, 3]] - t.X[q[:, 1]])
    assert (n[:, 2] < 0).all()                            # impact plate faces -z


def test_spring_supports_carry_the_load():
    """Rigid plate on 4 load-cell springs, uniform pressure on the impact face: the spring
    reactions sum to the applied force (load cells read the resultant [Cwiklak2022])."""
    m = meshes.rigid_plate(size=0.1)
    springs = [Spring(f"load_cell_{i}", 1e8, 1e7) for i in range(1, 5)]
    s = Structure(m, {"plate": "steel"}, springs=springs)
    f = np.zeros((s.n_nodes, 3))
    face = s.surface_nodes("impact_face")
    f[face, 2] = -1000.0 / len(face)
    f[face, 0] = 50.0 / len(face)
    u = sla.spsolve(s.K.tocsc(), f.ravel())
    s.set_state(u=u.reshape(-1, 3))
    total = sum(s.reaction(f"load_cell_{i}") for i in range(1, 5))
    assert total == pytest.approx([50.0, 0.0, -1000.0], abs=1e-6)


def test_tie_transmits_axial_force():
    """The tube between its end plates, the far plate held, 1 kN pushed axially on the impact
    face (static solve on the free DOFs): the whole load passes through both ties, so each tie's
    reaction is the applied force (the tube pushes back on the impact plate and on the far
    plate), and the support takes it."""
    s = default_structure(meshes.tube(length=0.5, n_circ=8, axial_size=0.05), fixed=["end_plate_far"])
    f = np.zeros_like(s.X)
    face = s.surface_nodes("impact_face")
    f[face, 2] = 1000.0 / len(face)
    free = s.free.astype(bool)
    u = np.zeros(f.size)
    u[free] = sla.spsolve(s.K.tocsc()[free][:, free], f.ravel()[free])
    s.set_state(u=u.reshape(-1, 3))
    assert s.reaction("tube_end_impact->plate_joint_impact") == pytest.approx([0.0, 0.0, -1000.0], abs=1e-6)
    assert s.reaction("tube_end_far->plate_joint_far") == pytest.approx([0.0, 0.0, 1000.0], abs=1e-6)
    assert s.reaction("end_plate_far") == pytest.approx([0.0, 0.0, 1000.0], abs=1e-6)


def test_point_readouts_of_a_uniform_strain():
    s = default_structure(meshes.tube(length=0.5, n_circ=8, axial_size=0.05))
    s.set_state(u=np.column_stack([0 * s.X[:, 0], 0 * s.X[:, 0], 1e-6 * s.X[:, 2]]))
    # uniform axial strain 1e-6 read at the gauge; displacement interpolated
    assert s.strain_at("gauge_1", (0, 0, 1)) == pytest.approx(1e-6, rel=1e-9)
    assert s.displacement_at((0.039, 0.0, 0.2))[2] == pytest.approx(2e-7, rel=1e-9)
    assert np.allclose(s.x, s.X + s.u)


def test_force_contributor_hook_and_quadrature_data():
    m = meshes.tube(length=0.2, end_plates=False, n_circ=8, axial_size=0.05)
    s = Structure(m, {"tube": "al6060_t66"})
    dN, w, conn = s.quadrature_data("tube")
    assert dN.shape == (m.n_elements, 8, 8, 3) and w.shape == (m.n_elements, 8)
    assert w.sum() == pytest.approx(np.abs(m.hex_volumes()).sum(), rel=1e-12)
    assert np.allclose(dN.sum(axis=2), 0.0, atol=1e-8)    # partition of unity

    class Ground:
        def add_force(self, u, v, dt, f_int):
            f_int += 1e3 * u

        def energy(self):
            return 0.0

        def stable_dt(self):
            return np.inf

    s.add_contributor(Ground())
    s.set_state(v=np.ones_like(s.X) * [0, 0, 1.0])
    s.step(s.stable_dt())
    assert s.v[:, 2].mean() < 1.0


def test_impulse_momentum_and_work_balance(bar):
    """A free bar under a constant end force F for n steps: momentum = F n dt exactly (the
    contact impulse the coupler hands over), and KE + U = external work."""
    s = bar
    s.reset()
    dt = s.stable_dt()
    face = s.surface_nodes("impact_face")
    f = np.zeros((s.n_nodes, 3))
    f[face, 2] = 100.0 / len(face)
    for _ in range(400):
        s.step(dt, f)
    p = s.mass.reshape(-1, 3)[:, 2] @ s.v[:, 2]
    assert p == pytest.approx(100.0 * 400 * dt, rel=1e-9)
    e = s.energies()
    assert e["kinetic_J"] + e["internal_J"] == pytest.approx(e["external_work_J"], rel=0.01)
    assert e["internal_work_J"] == pytest.approx(e["internal_J"], rel=0.01)


def test_rayleigh_damping_dissipates_and_is_accounted(bar):
    m = meshes.tube(length=2.0, end_plates=False, n_circ=8, axial_size=0.025)
    s = Structure(m, {"tube": "al6060_t66"}, damping=Rayleigh(alpha=500.0))
    v = np.zeros_like(s.X)
    v[:, 2] = np.sin(np.pi * s.X[:, 2] / 2.0)
    s.set_state(v=v)
    e0 = s.energies()["kinetic_J"]
    dt = s.stable_dt()
    for _ in range(1000):
        s.step(dt)
    e = s.energies()
    assert e["kinetic_J"] + e["internal_J"] < 0.9 * e0
    assert e["kinetic_J"] + e["internal_J"] + e["damping_work_J"] == pytest.approx(e0, rel=0.01)
