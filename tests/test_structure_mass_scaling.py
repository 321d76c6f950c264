"""Selective mass scaling of thin plates (structure/stepping/mass_scaling.py): the closed-form inverse and
kinetic energy against the assembled M_s, momentum unchanged, the stable step against the
generalised eigenproblem, the clamped plate's fundamental and a Johnson-Cook plate's pulse
response against the unscaled plate."""
import math

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as sla

import meshes
from structure import Fixed, Structure, build
from structure.analysis.springback import face_load
from structure.materials.johnson_cook import JohnsonCook

BETA = 24.0


pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.fixture(scope="module")
def plate_mesh():
    return meshes.bolted_plate(size=0.02)     # [Zhou2019] plate, 150 mm span, 1 mm, Hex2


def scaled(mesh, beta=BETA, components="xyz"):
    s = Structure(mesh, {"plate": "al2024_t3"}, fixed=[Fixed("clamped")])
    sms = s.scale_mass(beta, components=components)
    return s, sms, sms.matrix(s.node_mass, s.free)


@pytest.mark.parametrize("components", ["xyz", "z"])
def test_blend_is_the_inverse_and_energy_momentum_are_exact(plate_mesh, components):
    s, sms, Ms = scaled(plate_mesh, components=components)
    fd = np.nonzero(s.free)[0]
    rng = np.random.default_rng(3)
    f = rng.standard_normal(3 * s.n_nodes) * s.free
    a = f * s.minv
    sms.blend(a, s.node_mass, s.free)
    ref = np.zeros_like(a)
    ref[fd] = sla.spsolve(Ms[fd][:, fd].tocsc(), f[fd])
    assert np.abs(a - ref).max() < 1e-10 * np.abs(ref).max()
    # momentum: sum M_s a = sum m a = sum f (the added mass moves no column's centre)
    ma = (s.mass * a).reshape(-1, 3).sum(axis=0)
    assert np.allclose(ma, f.reshape(-1, 3).sum(axis=0), rtol=1e-10, atol=1e-12)
    v = rng.standard_normal(3 * s.n_nodes) * s.free
    assert sms.kinetic_energy(v, s.node_mass, s.free) == pytest.approx(0.5 * v @ (Ms @ v),
                                                                      rel=1e-12)
    # a clamp holds the whole thickness: every node of a clamped column is fixed
    clamped = np.unique(sms.column_of[s.surface_nodes("clamped")])
    assert not s.free.reshape(-1, 3)[np.isin(sms.column_of, clamped)].any()
    assert sms.n_columns > 0
    # the operator of the stable step: B^-1/2 D^-1/2 M_s D^-1/2 B^-1/2 = I on the free DOFs
    d = 1.0 / np.sqrt(s.mass)
    y = v / np.linalg.norm(v)
    z = sms.inverse_sqrt(d * (Ms @ (d * sms.inverse_sqrt(y, s.node_mass, s.free))),
                         s.node_mass, s.free)
    assert np.abs(z - y).max() < 1e-10


def test_stable_step_and_fundamental_against_the_generalised_eigenproblem(plate_mesh):
    s0 = Structure(plate_mesh, {"plate": "al2024_t3"}, fixed=[Fixed("clamped")])
    s0.scale_mass(0.0)                      # same boundary (whole clamped columns) unscaled
    s, _, Ms = scaled(plate_mesh)
    fd = np.nonzero(s.free)[0]
    Kf, Mf, M0 = s.K[fd][:, fd], Ms[fd][:, fd].tocsc(), s0.K[fd][:, fd]
    lam_max = sla.eigsh(Kf, k=1, M=Mf, which="LA", tol=1e-6, return_eigenvectors=False)[0]
    assert s.stable_dt() == pytest.approx(0.9 * 2 / math.sqrt(lam_max), rel=2e-3)
    ratio = s.stable_dt() / s0.stable_dt()
    f = np.sqrt(sla.eigsh(Kf, k=1, M=Mf, sigma=0, return_eigenvectors=False))
    f0 = np.sqrt(sla.eigsh(M0, k=1, M=sp.diags(s0.mass[fd]).tocsc(), sigma=0,
                           return_eigenvectors=False))
    print(f"stable step x{ratio:.2f}; f1 {f[0] / 2 / math.pi:.1f} Hz scaled, "
          f"{f0[0] / 2 / math.pi:.1f} Hz unscaled ({f[0] / f0[0] - 1:+.2%})")
    assert ratio > 4.0
    assert f[0] == pytest.approx(f0[0], rel=5e-3)


def test_johnson_cook_pulse_response_matches_the_unscaled_plate(plate_mesh):
    """A 1 MPa, 0.1 ms pressure pulse on the J-C plate (large deformation): the centre
    deflection history with the mass scaled follows the unscaled one, and the energy balance
    holds (the kinetic energy is 1/2 v.M_s v)."""
    def run(beta):
        s, _ = build(plate_mesh, {"plate": JohnsonCook.aluminium_2024_t3()},
                     fixed=[Fixed("clamped")])
        if beta:
            s.scale_mass(beta)
        f = face_load(s, "impact_face", 1.0e6)
        dt = s.stable_dt()
        centre = s.nearest_node([0.0, 0.0, 0.0])
        w, t = [], 0.0
        while t < 0.2e-3:
            s.step(dt, f if t < 1e-4 else None)
            t += dt
            w.append((t, -s.u[centre, 2]))
        e = s.energies()
        return np.array(w), dt, (e["kinetic_J"] + e["internal_J"] + e["dissipated_J"]
                                 - e["external_work_J"]) / e["external_work_J"]
    w0, dt0, err0 = run(0.0)
    w1, dt1, err1 = run(BETA)
    w1_at = np.interp(w0[:, 0], w1[:, 0], w1[:, 1])
    peak = np.abs(w0[:, 1]).max()
    dev = np.abs(w1_at - w0[:, 1]).max() / peak
    print(f"steps {len(w0)} -> {len(w1)} (dt x{dt1 / dt0:.2f}); peak {peak * 1e3:.3f} mm, "
          f"largest difference {dev:.2%} of it; energy error {err0:.1e} / {err1:.1e}")
    assert dt1 > 3 * dt0
    assert dev < 0.02
    assert abs(err1) < 1e-3


def test_radial_columns_through_a_tube_wall():
    """[Pernas2020] tube (Hex1, one element through the 2 mm wall): radial columns of the tube's
    nodes only (two each, same angle and axial position), the step grows, momentum is kept."""
    from structure.targets import default_structure
    s = default_structure(meshes.tube(length=0.5, n_circ=8, axial_size=0.05))
    dt0 = s.stable_dt()
    sms = s.scale_mass(8.0, radial=True, region="tube")
    sizes = np.diff(sms.start)
    tube = set(s.surface_nodes("tube"))
    for c in np.nonzero(sizes > 1)[0]:
        nd = sms.nodes[sms.start[c]:sms.start[c + 1]]
        assert len(nd) == 2 and set(nd) <= tube
        X = s.X[nd]
        assert np.isclose(X[0, 2], X[1, 2])
        assert np.isclose(X[0, 0] * X[1, 1] - X[0, 1] * X[1, 0], 0.0, atol=1e-12)
    assert sms.n_columns == len(tube) // 2
    f = np.random.default_rng(5).standard_normal(3 * s.n_nodes)
    a = f * s.minv
    sms.blend(a, s.node_mass, s.free)
    assert np.allclose((s.mass * a).reshape(-1, 3).sum(0), f.reshape(-1, 3).sum(0), rtol=1e-10)
    print(f"tube step {dt0:.3g} -> {s.stable_dt():.3g} s")
    assert s.stable_dt() > 2 * dt0
