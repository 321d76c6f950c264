"""Plastic-kinematic (polycarbonate) material point: hardening slope, Bauschinger shift, failure
flag, plastic work and dissipation, bad input.

These names carry 'polycarbonate', not johnson/prony/mooney: run them with
`pytest -k "johnson or prony or mooney or polycarbonate"` (or `pytest tests/test_materials_*.py`).
"""
import numpy as np
import pytest

from structure.materials import polycarbonate as pc
from structure.materials.material_point import drive, drive_diagonal

PC = pc.PlasticKinematic.polycarbonate_cwiklak2024()


def uniaxial_cycle(m, eps_path):
    t = np.arange(len(eps_path)) * 1e-6
    stretch = np.ones((len(eps_path), 3))
    stretch[:, 0] = np.exp(eps_path)
    return drive_diagonal(m.update, m.params(), stretch, t, m.n_history)


@pytest.mark.parametrize("beta", [0.0, 0.5, 1.0])
def test_polycarbonate_hardening_slope_and_bauschinger(beta):
    m = pc.PlasticKinematic.polycarbonate_cwiklak2024(beta=beta, failure_strain=np.inf)
    up = np.linspace(0.0, 0.04, 401)
    down = np.linspace(0.04, -0.04, 801)[1:]
    eps = np.concatenate([up, down])
    sig, hist, _ = uniaxial_cycle(m, eps)
    s = sig[:, 0]
    ep = hist[:, 0]
    # forward plastic slope d sigma / d eps = E_t (uniaxial tangent of E_p = E E_t / (E - E_t))
    fw = np.nonzero(ep[:401] > 0)[0]
    slope = np.diff(s[fw[5]:401]) / np.diff(eps[fw[5]:401])
    np.testing.assert_allclose(slope, m.E_t, rtol=1e-5)
    # the uniaxial back stress a = 3/2 alpha_xx; on the yield surface s - a = +- sigma_y(eps_p)
    a = 1.5 * hist[:, 4]
    sy = m.sigma_y + beta * m.hardening_modulus() * ep
    pl = np.nonzero(np.diff(ep) > 0)[0] + 1
    np.testing.assert_allclose(np.abs(s[pl] - a[pl]), sy[pl], rtol=1e-9)
    # reverse yield: first plastic step after the turn is at a - sigma_y (Bauschinger shift)
    k = 401 + np.nonzero(np.diff(ep[400:]) > 0)[0][0]
    smax, a_max, sy_max = s[400], a[400], sy[400]
    assert s[k] == pytest.approx(a[k] - sy[k], rel=1e-9)
    # the elastic range at the turn is exactly 2 sigma_y: reverse yield near smax - 2 sy
    de_step = abs(eps[1] - eps[0]) * m.E
    assert abs(s[k] - (smax - 2 * sy_max)) <= de_step
    assert a_max == pytest.approx((1 - beta) * m.hardening_modulus() * ep[400], rel=1e-9)
    if beta < 1.0:
        assert abs(s[k]) < smax - 1e-3 * smax     # reverse yield below the forward flow stress


def test_polycarbonate_failure_flag_exactly_at_failure_strain():
    for fs in (0.025, 0.067):
        m = pc.PlasticKinematic.polycarbonate_cwiklak2024(failure_strain=fs)
        eps = np.linspace(0.0, 0.12, 601)
        sig, hist, _ = uniaxial_cycle(m, eps)
        ep, failed = hist[:, 0], hist[:, 3]
        assert np.all((failed == 1.0) == (ep >= fs))
        k = np.argmax(failed)
        assert k > 0 and ep[k - 1] < fs <= ep[k]
        # from then on the point carries no stress and its history is frozen
        assert np.all(sig[k:] == 0.0)
        assert np.all(hist[k:] == hist[k])
        assert np.max(np.abs(sig[k - 1])) > 50e6


def random_path(n, amp, seed):
    rng = np.random.default_rng(seed)
    F = [np.eye(3)]
    for _ in range(n):
        F.append((np.eye(3) + rng.normal(size=(3, 3)) * amp) @ F[-1])
    return np.array(F)


def test_polycarbonate_plastic_work_and_dissipation_non_negative_cyclic():
    m = pc.PlasticKinematic.polycarbonate_cwiklak2024(failure_strain=np.inf, beta=0.0, E_t=1.0e9)
    F = random_path(600, 4e-3, seed=3)
    sig, hist = drive(m.update, m.params(), F, np.arange(len(F)) * 1e-6, m.n_history)
    wp, diss, alpha = hist[:, 1], hist[:, 2], hist[:, 4:10]
    assert (np.diff(hist[:, 0]) > 0).sum() > 50
    assert np.all(np.diff(diss) >= 0.0)
    # plastic work = dissipation + energy stored in the back stress, 3/(4 H_k) alpha:alpha >= 0
    Hk = (1 - m.beta) * m.hardening_modulus()
    aa = np.sum(alpha[:, :3] ** 2, axis=1) + 2 * np.sum(alpha[:, 3:] ** 2, axis=1)
    assert np.all(wp >= 0.0)
    assert np.all(wp - diss >= 0.75 * aa / Hk * (1 - 1e-9) - 1e-9 * wp.max())


@pytest.mark.parametrize("kw,match", [
    (dict(failure_strain=0.0), r"PlasticKinematic\.failure_strain = 0\.0 -: expected a positive"),
    (dict(failure_strain=None), r"PlasticKinematic\.failure_strain is missing"),
    (dict(sigma_y=-60e6), r"PlasticKinematic\.sigma_y = -6e\+07 Pa"),
    (dict(E_t=3.2e9), r"PlasticKinematic\.E_t = 3\.2e\+09 Pa: expected a tangent modulus in \[0, E"),
    (dict(beta=1.5), r"PlasticKinematic\.beta = 1\.5 -"),
    (dict(E=-3.2e9), r"PlasticKinematic\.E = -3\.2e\+09 Pa"),
])
def test_polycarbonate_bad_input(kw, match):
    with pytest.raises(ValueError, match=match) as e:
        pc.PlasticKinematic.polycarbonate_cwiklak2024(**kw)
    assert "\n" not in str(e.value)
