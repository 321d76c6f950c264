"""The Structure API the coupling loop uses (issue 5): stable step without linear stiffness and
its refresh, the mass-change API, the energy account (kinetic + stored + dissipated = external
work), after-step hooks (erosion during stepping), the parents of the contact sub-quads, and the
two-phase predict/correct step with its trapezoidal impulse."""
import numpy as np
import pytest
from helpers import FIXED, box_mesh, quarter_disc

import meshes
from structure import Rayleigh, Structure, build
from structure.analysis.springback import face_load, relax
from structure.failure.erosion import Erosion
from structure.materials.johnson_cook import JohnsonCook
from structure.materials.polycarbonate import PlasticKinematic

JC = JohnsonCook.aluminium_2024_t3()


pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.fixture(scope="module")
def tube_mesh():
    return meshes.tube(length=0.4, end_plates=False, n_circ=8, axial_size=0.05)


def end_force(s, amplitude):
    """(n_nodes, 3) axial force of total ``amplitude`` [N] spread over the impact face."""
    f = np.zeros((s.n_nodes, 3))
    face = s.surface_nodes("impact_face")
    f[face, 2] = amplitude / len(face)
    return f


def imbalance(s):
    """|kinetic + stored + dissipated - external work| [J]."""
    e = s.energies()
    return abs(e["kinetic_J"] + e["internal_J"] + e["dissipated_J"] - e["external_work_J"])


# -- 1. stable step ----------------------------------------------------------------------
def test_stable_dt_without_linear_stiffness_and_refresh():
    """Every region nonlinear: K is empty, the step is the contributor's (no Lanczos, no
    priming by build); a 50 % compression halves the contributor's step, which the cached
    ``stable_dt`` keeps until ``refresh_stable_dt``; a mass-only model without any stiffness
    has an unbounded step."""
    s, cs = build(box_mesh(2, 1, 1, 2e-3, 1e-3, 1e-3), {"solid": JC}, element="hex1")
    c = cs["solid"]
    assert s.K.nnz == 0 and s._dt_stable is None           # nothing primed by build
    dt0 = s.stable_dt()
    assert dt0 == s.safety * c.stable_dt() and np.isfinite(dt0)
    u = np.zeros((s.n_nodes, 3))
    u[:, 2] = -0.5 * s.X[:, 2]
    s.set_state(u=u)
    assert s.stable_dt() == dt0                             # cached
    assert s.refresh_stable_dt() == pytest.approx(0.5 * dt0, rel=1e-9)
    s.invalidate_stable_dt()
    assert s.stable_dt() == pytest.approx(0.5 * dt0, rel=1e-9)
    bare = Structure(box_mesh(1, 1, 1, 1e-3, 1e-3, 1e-3), {"solid": JC})
    assert bare.stable_dt() == np.inf
    bare.step(1e-6)                                         # free flight, no force
    assert np.all(bare.u == 0)


# -- 2. mass changes ---------------------------------------------------------------------
def test_remove_mass_and_freeze_nodes_keep_the_arrays_consistent(tube_mesh):
    s = Structure(tube_mesh, {"tube": "al6060_t66"})
    rng = np.random.default_rng(3)
    s.set_state(v=rng.normal(size=(s.n_nodes, 3)))
    dt0 = s.stable_dt()
    ke0, m0 = s.energies()["kinetic_J"], s.node_mass.sum()
    nodes = np.array([0, 1, 1, 5])                          # repeats add up
    dm = 0.2 * s.node_mass[nodes]
    v = s.v.copy()
    ke = s.remove_mass(nodes, dm)
    assert ke == pytest.approx(0.5 * (dm * (v[nodes] ** 2).sum(1)).sum(), rel=1e-12)
    assert s.energies()["kinetic_J"] == pytest.approx(ke0 - ke, rel=1e-12)
    assert s.energies()["removed_kinetic_J"] == ke
    assert s.node_mass.sum() == pytest.approx(m0 - dm.sum(), rel=1e-14)
    assert np.array_equal(s.mass, np.repeat(s.node_mass, 3))
    assert np.allclose(s.minv * s.mass, s.free, rtol=1e-14, atol=0)
    assert s.stable_dt() < dt0                              # lighter nodes: re-estimated
    # all of a node's mass: exactly zero, frozen
    ke_b = s.energies()["kinetic_J"]
    k = s.remove_mass([7], s.node_mass[7])
    assert s.node_mass[7] == 0 and np.all(s.mass[21:24] == 0) and np.all(s.minv[21:24] == 0)
    assert np.all(s.free[21:24] == 0) and np.all(s.v[7] == 0)
    assert s.energies()["kinetic_J"] == pytest.approx(ke_b - k, rel=1e-12)
    # freezing a node with mass books its kinetic energy and fixes it in place
    ke_b = s.energies()["kinetic_J"]
    k = s.freeze_nodes([9])
    assert k > 0 and s.energies()["kinetic_J"] == pytest.approx(ke_b - k, rel=1e-12)
    assert np.all(s.v[9] == 0) and np.all(s.minv[27:30] == 0) and s.node_mass[9] > 0
    u9 = s.u[[7, 9]].copy()
    for _ in range(10):
        s.step(s.stable_dt())
    assert np.array_equal(s.u[[7, 9]], u9)
    for bad in (([0], [2 * s.node_mass[0]]), ([0], [-1.0]), ([s.n_nodes], [0.0])):
        with pytest.raises(ValueError, match=r"^remove_mass\.") as e:
            s.remove_mass(*bad)
        assert "\n" not in str(e.value)


# -- 3. energy account -------------------------------------------------------------------
@pytest.mark.parametrize("damped", [False, True])
def test_energy_identity_elastic(tube_mesh, damped):
    """From rest, an axial half-sine end load (20 us) then free: kinetic + stored +
    dissipated = external work within 1 % all along (undamped: nothing dissipated; damped,
    alpha = 2000 /s and beta = 0.5 / omega_max: the mass and the stiffness-proportional parts
    both remove energy, the latter equal to sum beta v.K v dt within 1 %)."""
    damping = None
    if damped:
        omega_max = 2.0 / Structure(tube_mesh, {"tube": "al6060_t66"}, safety=1.0).stable_dt()
        damping = Rayleigh(alpha=2000.0, beta=0.5 / omega_max)
    s = Structure(tube_mesh, {"tube": "al6060_t66"}, damping=damping)
    dt = s.stable_dt()
    f = end_force(s, 1e4)
    worst, w_max, w_beta = 0.0, 0.0, 0.0
    for k in range(600):
        t = s.time
        s.step(dt, f * np.sin(np.pi * t / 2e-5) if t < 2e-5 else None)
        w_beta += s.damping.beta * dt * float(s.v.ravel() @ (s.K @ s.v.ravel()))
        e = s.energies()
        w_max = max(w_max, e["external_work_J"])
        worst = max(worst, imbalance(s))
    e = s.energies()
    worst /= w_max                          # relative to the largest external work
    assert worst < 0.01, worst
    print(f"energy identity (damped={damped}): worst {worst:.2e}, dissipated "
          f"{e['dissipated_J'] / w_max:.3f} W_ext, beta part {e['stiffness_damping_work_J']:.3g} J")
    if damping is None:
        assert e["dissipated_J"] == 0.0
        assert e["internal_J"] == pytest.approx(e["internal_work_J"], rel=1e-9)
    else:
        assert e["damping_work_J"] > 0.05 * w_max and e["stiffness_damping_work_J"] > 0.05 * w_max
        assert e["stiffness_damping_work_J"] == pytest.approx(w_beta, rel=0.01)
        assert e["dissipated_J"] == pytest.approx(e["damping_work_J"]
                                                  + e["stiffness_damping_work_J"], rel=1e-12)
        assert e["internal_work_J"] == pytest.approx(e["internal_J"]
                                                     + e["stiffness_damping_work_J"], rel=1e-9)


def test_energy_identity_johnson_cook_plate_pulse():
    """Clamped J-C quarter plate, 4 MPa for 0.1 ms then free to 0.25 ms, then kinetic
    springback: kinetic + stored + dissipated (plastic work) = external work within 1 %, the
    plastic work is a large part of it, the stored energy stays non-negative, and the kinetic
    energy springback removes is booked too (the balance holds after relaxation)."""
    s, cs = build(quarter_disc(0.05, 2.5e-3, n=2), {"plate": JC}, fixed=FIXED, element="hex2")
    c = cs["plate"]
    dt = s.stable_dt()
    fe = face_load(s, "impact_face", 4e6)
    worst, w_max, diss = 0.0, 0.0, 0.0
    while s.time < 2.5e-4:
        s.step(dt, fe if s.time < 1e-4 else None)
        e = s.energies()
        w_max = max(w_max, e["external_work_J"])
        worst = max(worst, imbalance(s))
        assert e["internal_J"] >= 0 and e["dissipated_J"] >= diss - 1e-12 * w_max
        diss = e["dissipated_J"]
    worst /= w_max                          # relative to the largest external work
    assert worst < 0.01, worst
    print(f"J-C plate: worst {worst:.2e}, plastic {e['dissipated_J'] / w_max:.3f} W_ext")
    assert e["contributor_dissipation_J"] == pytest.approx(c.plastic_work(), rel=1e-12)
    assert e["dissipated_J"] > 0.3 * e["external_work_J"]
    r = relax(s, dt=dt, tol=1e-5)
    assert r.converged and s.energies()["kinetic_J"] < 1e-4 * w_max
    print(f"after springback ({r.steps} steps): {imbalance(s) / w_max:.2e}")
    assert imbalance(s) < 0.01 * w_max


# -- 4. after-step hooks -----------------------------------------------------------------
@pytest.mark.parametrize("how", ["add_after_step", "attach"])
def test_registered_erosion_erodes_during_stepping(how):
    """The polycarbonate bar of the erosion test, with ``Erosion.update`` registered as an
    after-step hook and never called by hand: elements erode while stepping (also through
    predict/correct), and the energy account holds across the erosion."""
    L = 12e-3
    pc = PlasticKinematic.polycarbonate_cwiklak2024()
    s, cs = build(box_mesh(12, 1, 1, L, 1e-3, 1e-3), {"solid": pc}, element="hex1")
    er = Erosion(s, cs["solid"], attach=how == "attach")
    if how == "add_after_step":
        s.add_after_step(er.update)
    calls = []
    s.add_after_step(lambda: calls.append(s.time))
    v = np.zeros((s.n_nodes, 3))
    v[:, 0] = -120.0 * np.cos(np.pi * s.X[:, 0] / L)
    s.set_state(v=v)
    e0 = s.energies()["kinetic_J"]
    dt = 0.5 * s.stable_dt()
    for k in range(1000):
        if k % 2:
            s.step(dt)
        else:
            s.predict(dt)
            s.correct(dt)
        if er.eroded:
            break
    e = s.energies()
    print(f"hook erosion: step {k + 1}, {len(er.eroded)} elements, balance "
          f"{abs(e['kinetic_J'] + e['internal_J'] + e['dissipated_J'] - e0) / e0:.2e}")
    assert len(calls) == k + 1 and calls[-1] == s.time
    assert len(er.eroded) >= 1 and er.times[0] == s.time and cs["solid"].alive.sum() < 12
    assert (s.node_mass == 0).sum() == 0 or np.all(s.v[s.node_mass == 0] == 0)
    e = s.energies()
    assert abs(e["kinetic_J"] + e["internal_J"] + e["dissipated_J"] - e0) < 0.01 * e0
    with pytest.raises(ValueError, match=r"^structure\.after_step"):
        s.add_after_step(3)


# -- 5. surface parents ------------------------------------------------------------------
@pytest.mark.parametrize("element", ["hex1", "hex2"])
def test_surface_parents_give_parent_face_and_owner(element):
    m = box_mesh(3, 2, 1, 3e-3, 2e-3, 1e-3)
    s = Structure(m, {"solid": PlasticKinematic.polycarbonate_cwiklak2024()}, element=element)
    q = s.surface("z1")
    parent, owner = s.surface_parents("z1")
    faces = m.surface("z1")
    assert parent.shape == owner.shape == (len(q),)
    assert np.array_equal(np.bincount(parent), np.full(len(faces), 1 if element == "hex1" else 4))
    for k in range(len(q)):
        assert np.isin(q[k], s.disc.conn[owner[k]]).all()      # the quad lies on its owner
        assert set(faces[parent[k]]) <= set(s.disc.conn[owner[k]][:8])
        assert set(faces[parent[k]]) & set(q[k])                # it holds a parent corner
        x = s.X[q[k]].mean(axis=0)                              # and lies inside the parent
        lo, hi = m.points[faces[parent[k]]].min(0), m.points[faces[parent[k]]].max(0)
        assert np.all(x >= lo - 1e-12) and np.all(x <= hi + 1e-12)


# -- 6. two-phase step -------------------------------------------------------------------
def test_predict_correct_equals_step_for_constant_force(tube_mesh):
    s1 = Structure(tube_mesh, {"tube": "al6060_t66"}, damping=Rayleigh(500.0, 1e-8))
    s2 = Structure(tube_mesh, {"tube": "al6060_t66"}, damping=Rayleigh(500.0, 1e-8))
    dt = s1.stable_dt()
    f = end_force(s1, 5e3)
    s1.step(dt, f)
    s2.step(dt, f)                          # sets the "last force" of s2 to f
    for _ in range(200):
        s1.step(dt, f)
        s2.predict(dt)
        s2.correct(dt, f)
    e1, e2 = s1.energies(), s2.energies()
    print("step vs predict/correct: max |du|", np.abs(s1.u - s2.u).max(), "max |dv|",
          np.abs(s1.v - s2.v).max(), "W_ext rel", e2["external_work_J"] / e1["external_work_J"] - 1)
    assert np.array_equal(s1.u, s2.u) and np.array_equal(s1.v, s2.v)
    assert s1.time == s2.time
    e1, e2 = s1.energies(), s2.energies()
    for key in e1:
        assert e2[key] == pytest.approx(e1[key], rel=1e-10, abs=1e-14)


def test_predict_correct_impulse_is_trapezoidal(tube_mesh):
    """A free bar driven through predict/correct by a varying force f_n: its momentum after N
    steps is dt sum (f_{n-1} + f_n) / 2 (f_0 = 0, the last force after reset), the impulse a
    leapfrog particle feels from the same forces, and the external work is the trapezoidal
    sum (f_{n-1} + f_n) / 2 . (u_n - u_{n-1}), with the energy identity."""
    s = Structure(tube_mesh, {"tube": "al6060_t66"})
    dt = s.stable_dt()
    unit = end_force(s, 1.0)
    f_prev, impulse, work = 0.0, 0.0, 0.0
    worst, w_max = 0.0, 0.0
    face = s.surface_nodes("impact_face")
    for n in range(1, 301):
        u0 = s.u[face, 2].mean()
        s.predict(dt)
        amp = 1e4 * np.sin(2 * np.pi * n / 120.0) ** 2          # known only after the drift
        s.correct(dt, amp * unit)
        impulse += 0.5 * dt * (f_prev + amp)
        work += 0.5 * (f_prev + amp) * (s.u[face, 2].mean() - u0)
        f_prev = amp
        e = s.energies()
        w_max = max(w_max, abs(e["external_work_J"]))
        worst = max(worst, imbalance(s))
    p = s.mass.reshape(-1, 3)[:, 2] @ s.v[:, 2]
    print(f"predict/correct: momentum/impulse - 1 = {p / impulse - 1:.1e}, work/trapezoid - 1 "
          f"= {s.energies()['external_work_J'] / work - 1:.1e}, balance {worst / w_max:.1e}")
    assert p == pytest.approx(impulse, rel=1e-10)
    assert s.energies()["external_work_J"] == pytest.approx(work, rel=1e-9)
    worst /= w_max                          # relative to the largest external work
    assert worst < 0.01, worst
    with pytest.raises(ValueError, match=r"^structure\.correct"):
        s.correct(dt, None)
    s.predict(dt)
    for call in (lambda: s.step(dt), lambda: s.predict(dt), lambda: s.correct(0.5 * dt),
                 lambda: s.set_state(v=s.v)):
        with pytest.raises(ValueError, match=r"^structure\."):
            call()
    s.correct(dt)


def test_predict_correct_with_a_leapfrog_body_conserves_momentum(tube_mesh):
    """A 50 g point mass (the bird) stepped by kick-drift-kick hits the free tube's impact
    face through a penalty spring evaluated at the drifted positions: the structure goes
    predict -> contact force -> correct, so both sides receive dt (F_n + F_{n+1}) / 2 and the
    total momentum is conserved to round-off through contact and separation."""
    s = Structure(tube_mesh, {"tube": "al6060_t66"})
    dt = s.stable_dt()
    face = s.surface_nodes("impact_face")
    unit = end_force(s, 1.0)
    m_b, v_b, z_b, k_c = 0.05, 50.0, -1e-4, 5e7             # kg, m/s, m, N/m
    F = 0.0                                                 # force on the structure, +z
    p0 = m_b * v_b
    drift = []
    for _ in range(400):
        v_b -= 0.5 * dt * F / m_b                           # bird: half kick with F_n
        z_b += dt * v_b
        s.predict(dt)                                       # structure: half kick, drift
        gap = s.u[face, 2].mean() - z_b                     # face at z = 0 + u
        F = k_c * max(0.0, -gap)
        s.correct(dt, F * unit)                             # F_{n+1} on both sides
        v_b -= 0.5 * dt * F / m_b
        p = m_b * v_b + s.mass.reshape(-1, 3)[:, 2] @ s.v[:, 2]
        drift.append(abs(p - p0) / p0)
    print(f"leapfrog body + predict/correct: max momentum drift {max(drift):.1e}, bird "
          f"velocity {v_b:.2f} m/s")
    assert v_b < 45.0                                       # it did hit and transfer momentum
    assert max(drift) < 1e-10
