"""All four material models: objectivity under rigid rotation, batch kernel = point kernel, time-step
modulus = kernel stiffness, and the Hughes-Winget / polar helpers. Test ids carry the model names
(johnson_cook, prony, mooney_rivlin, polycarbonate) so `pytest -k` selects them per model."""
import numpy as np
import pytest

from structure.materials import johnson_cook as jc, mooney_rivlin as mr, polycarbonate as pc, prony as pr
from structure.materials.material_point import (MaterialModel, drive, from_voigt, kinematics,
                                      polar_decomposition, pressure, von_mises)

MODELS = {
    "johnson_cook": (jc.JohnsonCook.aluminium_2024_t3(), [0, 1, 2, 3], []),
    "prony": (pr.Prony.tpu_krystalflex_pe499(), [0], "branches"),
    "mooney_rivlin": (mr.MooneyRivlin.gasket_zhou2019(), [0], []),
    "polycarbonate": (pc.PlasticKinematic.polycarbonate_cwiklak2024(failure_strain=1.0), [0, 1, 2, 3], [4]),
}
IDS = list(MODELS)


def tensors_of(name, hist):
    """The symmetric tensors of each history row in the current frame, (rows, k, 6): the back
    stress; Prony's branch stresses (kept in a frame of their own, ``prony.branch_stresses``)."""
    cols = MODELS[name][2]
    if cols == "branches":
        return np.array([pr.branch_stresses(h) for h in hist])
    return np.array([[h[j:j + 6] for j in cols] for h in hist]).reshape(len(hist), len(cols), 6)


def rotation(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


F0 = np.array([[1.06, 0.02, 0.0], [0.0, 0.97, 0.03], [0.01, 0.0, 0.985]])   # yields J-C and PC


def histories(n_load=20, n_rot=40, turn=1.5 * np.pi):
    load = [np.eye(3) + (F0 - np.eye(3)) * k / n_load for k in range(n_load + 1)]
    Rs = [rotation([1.0, 2.0, -0.5], turn * k / n_rot) for k in range(1, n_rot + 1)]
    t = np.concatenate([np.linspace(0, 2e-5, n_load + 1), 2e-5 + np.arange(1, n_rot + 1) * 2e-6])
    return np.array(load + [F0] * n_rot), np.array(load + [R @ F0 for R in Rs]), Rs, t


@pytest.mark.parametrize("name", IDS)
def test_objectivity_rigid_rotation(name):
    model, scalars, _ = MODELS[name]
    assert isinstance(model, MaterialModel)
    Fh, Fr, Rs, t = histories()
    sh, hh = drive(model.update, model.params(), Fh, t, model.n_history)
    sr, hr = drive(model.update, model.params(), Fr, t, model.n_history)
    n0 = len(t) - len(Rs)
    th, tr = tensors_of(name, hh), tensors_of(name, hr)
    scale = np.abs(sh).max()
    assert scale > 1e5
    for k, R in enumerate(Rs):
        i = n0 + k
        # stress rotates with the body; invariants and scalar history are unchanged
        np.testing.assert_allclose(from_voigt(sr[i]), R @ from_voigt(sh[i]) @ R.T,
                                   atol=1e-12 * scale)
        assert von_mises(sr[i]) == pytest.approx(von_mises(sh[i]), rel=1e-12, abs=1e-9 * scale)
        assert pressure(sr[i]) == pytest.approx(pressure(sh[i]), rel=1e-12, abs=1e-9 * scale)
        np.testing.assert_allclose(hr[i, scalars], hh[i, scalars], rtol=1e-11, atol=1e-300)
        for j in range(th.shape[1]):   # back stress, Prony branch stresses rotate too
            hs = np.abs(th[:, j]).max() + 1e-300
            np.testing.assert_allclose(from_voigt(tr[i, j]), R @ from_voigt(th[i, j]) @ R.T,
                                       atol=1e-12 * hs)
    if name in ("johnson_cook", "polycarbonate"):
        assert hh[n0, 0] > 0.0          # the pre-stress is plastic
    # a rigid rotation of a virgin point produces no stress at all
    Fv = np.array([np.eye(3)] + [R for R in Rs])
    sv, hv = drive(model.update, model.params(), Fv, t[: len(Fv)], model.n_history)
    assert np.abs(sv).max() <= 1e-9 * scale
    assert np.abs(hv[:, scalars]).max() <= 1e-9 * max(scale, 1.0)
    assert np.abs(tensors_of(name, hv)).max(initial=0.0) <= 1e-9 * max(scale, 1.0)


@pytest.mark.parametrize("name", IDS)
def test_batch_kernel_matches_point_kernel(name):
    model = MODELS[name][0]
    rng = np.random.default_rng(7)
    n = 64
    F_old = np.eye(3) + 0.02 * rng.normal(size=(n, 3, 3))
    F_new = F_old + 0.004 * rng.normal(size=(n, 3, 3))
    sig = 1e6 * rng.normal(size=(n, 6)) * (name != "mooney_rivlin")
    hist = np.zeros((n, model.n_history))
    s1, h1 = sig.copy(), hist.copy()
    model.update_batch(model.params(), F_new, F_old, 1e-6, s1, h1)
    for i in range(n):
        s, h = sig[i].copy(), hist[i].copy()
        model.update(model.params(), F_new[i], F_old[i], 1e-6, s, h)
        np.testing.assert_array_equal(s, s1[i])
        np.testing.assert_array_equal(h, h1[i])


@pytest.mark.parametrize("name", IDS)
def test_dilatational_modulus_is_kernel_stiffness(name):
    """A tiny uniaxial-strain step (dt = 0: instantaneous) gives sigma_xx = (K + 4G/3) eps."""
    model = MODELS[name][0]
    F = np.array([np.eye(3), np.diag([1.0 + 1e-8, 1.0, 1.0])])
    sig, _ = drive(model.update, model.params(), F, np.array([0.0, 0.0]), model.n_history)
    assert sig[1, 0] / 1e-8 == pytest.approx(model.dilatational_modulus(), rel=1e-6)
    assert model.wave_speed() == pytest.approx(np.sqrt(model.dilatational_modulus() / model.rho))


def test_hughes_winget_rotation_and_polar_helpers():
    rng = np.random.default_rng(2)
    F_old = np.eye(3) + 0.1 * rng.normal(size=(3, 3))
    R = rotation([0.3, -1.0, 0.2], 0.7)
    de, q, jm = kinematics(R @ F_old, F_old)
    Q = np.array(q).reshape(3, 3)
    np.testing.assert_allclose(Q, R, atol=1e-14)                # exact incremental rotation
    np.testing.assert_allclose(de, 0.0, atol=1e-15)             # no deformation
    F_new = F_old + 0.05 * rng.normal(size=(3, 3))
    de, q, jm = kinematics(F_new, F_old)
    Q = np.array(q).reshape(3, 3)
    np.testing.assert_allclose(Q @ Q.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(Q) == pytest.approx(1.0, abs=1e-14)
    assert jm == pytest.approx(0.5 * (np.linalg.det(F_new) + np.linalg.det(F_old)), rel=1e-13)
    Rp, U = polar_decomposition(F_new)
    np.testing.assert_allclose(Rp @ U, F_new, atol=1e-13)
    np.testing.assert_allclose(Rp @ Rp.T, np.eye(3), atol=1e-13)
    np.testing.assert_allclose(U, U.T, atol=1e-14)
    assert np.all(np.linalg.eigvalsh(U) > 0)
