"""Mooney-Rivlin material point: uniaxial and equibiaxial Cauchy stress against the incompressible
analytic expressions, stress/energy consistency, bad input. Names carry 'mooney'.

Tolerance of the incompressible comparison: with a finite bulk modulus K the point changes volume
by J - 1 = sigma_m / K (sigma_m = k sigma / 3 for k loaded axes), and sigma = f(lambda J^(-1/3)) / J
moves by the relative amount  -(J - 1) (1 + E_t / (3 sigma)),  E_t = lambda df/dlambda the tangent
modulus. So the first-order error is  k (sigma + E_t / 3) / (3 K)  relative: mu0 / (3K) = 3e-4 at
small strain and 0.4 % at lambda = 3 for the preset K = 2000 (C10 + C01). We allow 1.5 times
that estimate; with K a thousand times larger the error is below 1e-5. The exact compressible
identity sigma_11 = f(lambda_bar) / J is checked to solver precision.
"""
import numpy as np
import pytest

from structure.materials import mooney_rivlin as mr
from structure.materials.material_point import drive, drive_diagonal

GASKET = mr.MooneyRivlin.gasket_zhou2019()
C10, C01 = GASKET.C10, GASKET.C01


def uniaxial_analytic(lam):
    return 2.0 * (lam ** 2 - 1.0 / lam) * (C10 + C01 / lam)


def equibiaxial_analytic(lam):
    return 2.0 * (lam ** 2 - lam ** -4) * (C10 + C01 * lam ** 2)


def tolerance(f, lam, k, K, h=1e-6):
    """Relative first-order compressibility error k (sigma + E_t/3) / (3K) (module docstring)."""
    Et = lam * (f(lam * (1 + h)) - f(lam * (1 - h))) / (2 * h * lam)
    return 1.5 * k * np.abs(f(lam) + Et / 3.0) / (3.0 * K) + 1e-9


def run(model, lam_path, axes):
    stretch = np.ones((len(lam_path), 3))
    for a in axes:
        stretch[:, a] = lam_path
    free = tuple(a for a in range(3) if a not in axes)
    t = np.arange(len(lam_path)) * 1e-6
    return drive_diagonal(model.update, model.params(), stretch, t, model.n_history, free=free)


@pytest.mark.parametrize("lam_end", [3.0, 0.5])
def test_mooney_uniaxial_against_incompressible_analytic(lam_end):
    lam = np.linspace(1.0, lam_end, 41)
    for model, rtol_expect in ((GASKET, None), (mr.MooneyRivlin.gasket_zhou2019(K=1000 * GASKET.K), 1e-5)):
        sig, hist, st = run(model, lam, (0,))
        s = sig[1:, 0]
        J = np.prod(st[1:], axis=1)
        assert np.max(np.abs(sig[:, 1:])) <= 1e-9 * np.max(np.abs(s))
        # exact compressible identity with the isochoric stretch lambda_bar = lambda J^(-1/3)
        lb = lam[1:] * J ** (-1.0 / 3.0)
        np.testing.assert_allclose(s, uniaxial_analytic(lb) / J, rtol=1e-8)
        # incompressible limit, tolerance from the volume change (module docstring)
        ana = uniaxial_analytic(lam[1:])
        assert np.all(np.abs(s / ana - 1) <= tolerance(uniaxial_analytic, lam[1:], 1, model.K))
        if rtol_expect:
            np.testing.assert_allclose(s, ana, rtol=rtol_expect)


@pytest.mark.parametrize("lam_end", [2.5, 0.7])
def test_mooney_equibiaxial_against_incompressible_analytic(lam_end):
    lam = np.linspace(1.0, lam_end, 31)
    for model in (GASKET, mr.MooneyRivlin.gasket_zhou2019(K=1000 * GASKET.K)):
        sig, hist, st = run(model, lam, (0, 1))
        s = sig[1:, 0]
        J = np.prod(st[1:], axis=1)
        np.testing.assert_allclose(sig[1:, 1], s, rtol=1e-12)
        assert np.max(np.abs(sig[:, 2:])) <= 1e-9 * np.max(np.abs(s))
        lb = lam[1:] * J ** (-1.0 / 3.0)
        np.testing.assert_allclose(s, equibiaxial_analytic(lb) / J, rtol=1e-8)
        ana = equibiaxial_analytic(lam[1:])
        assert np.all(np.abs(s / ana - 1) <= tolerance(equibiaxial_analytic, lam[1:], 2, model.K))


def test_mooney_error_falls_as_one_over_bulk_modulus():
    lam = np.linspace(1.0, 2.0, 21)
    errs = []
    for f in (1.0, 10.0, 100.0):
        sig, _, _ = run(mr.MooneyRivlin.gasket_zhou2019(K=f * GASKET.K), lam, (0,))
        errs.append(abs(sig[-1, 0] / uniaxial_analytic(2.0) - 1.0))
    assert errs[0] / errs[1] == pytest.approx(10.0, rel=0.05)
    assert errs[1] / errs[2] == pytest.approx(10.0, rel=0.05)


def test_mooney_stress_is_derivative_of_stored_energy():
    lam = np.linspace(1.0, 3.0, 401)
    sig, hist, st = run(GASKET, lam, (0,))
    J = np.prod(st, axis=1)
    # uniaxial stress: dW/dlambda = P_11 = J sigma_11 / lambda (first Piola-Kirchhoff)
    dW = np.gradient(hist[:, 0], lam)
    P = J * sig[:, 0] / lam
    np.testing.assert_allclose(dW[1:-1], P[1:-1], rtol=1e-4, atol=1e-3 * P.max())
    assert hist[0, 0] == 0.0 and np.all(hist[1:, 0] > 0)


def test_mooney_small_strain_moduli_and_inversion():
    mu0 = GASKET.shear_modulus()
    F = np.array([np.eye(3), np.eye(3)])
    F[1, 0, 1] = 1e-6
    sig, _ = drive(GASKET.update, GASKET.params(), F, np.array([0.0, 1.0]), 1)
    assert sig[1, 5] == pytest.approx(mu0 * 1e-6, rel=1e-5)
    F[1] = np.diag([1 + 1e-7, 1, 1])
    sig, _ = drive(GASKET.update, GASKET.params(), F, np.array([0.0, 1.0]), 1)
    assert sig[1, 0] == pytest.approx(GASKET.dilatational_modulus() * 1e-7, rel=1e-5)
    F[1] = np.diag([-1.0, 1, 1])                       # inverted: NaN, not a silent number
    sig, _ = drive(GASKET.update, GASKET.params(), F, np.array([0.0, 1.0]), 1)
    assert np.all(np.isnan(sig[1]))


@pytest.mark.parametrize("kw,match", [
    (dict(C10=-1.0), r"MooneyRivlin\.C10 = -1\.0 Pa"),
    (dict(C01=None), r"MooneyRivlin\.C01 is missing"),
    (dict(C10=0.0, C01=0.0), r"MooneyRivlin\.C10 \+ C01 = 0\.0 Pa"),
    (dict(K=0.0), r"MooneyRivlin\.K = 0\.0 Pa"),
    (dict(nu=0.5), r"MooneyRivlin\.nu = 0\.5 -"),
    (dict(rho=-1060.0), r"MooneyRivlin\.rho = -1060\.0 kg/m\^3"),
])
def test_mooney_bad_input(kw, match):
    with pytest.raises(ValueError, match=match) as e:
        mr.MooneyRivlin.gasket_zhou2019(**kw)
    assert "\n" not in str(e.value)


def test_mooney_missing_bulk_modulus():
    with pytest.raises(ValueError, match=r"MooneyRivlin\.K is missing: expected .* in Pa"):
        mr.MooneyRivlin(C10=0.69e6, C01=0.17e6, rho=1060.0)


def test_mooney_rivlin_column_stage_equals_point_update_inside_and_outside_the_cube_root_range():
    """The column pass's stage (J^(-2/3) by Newton steps, side by side) equals the point update
    (pow) to round-off: inside the Newton range, outside it (compressed to J = 0.3, stretched to
    J = 2.6: done again with pow) and for an inverted point (NaN)."""
    from structure.discretisation import column_materials as cm
    from structure.materials.mooney_rivlin import CUBE_ROOT_RANGE, inverse_cube_root_squared
    J = np.linspace(*CUBE_ROOT_RANGE, 2001)
    assert np.abs(np.array([inverse_cube_root_squared(j) for j in J]) / J ** (-2 / 3) - 1).max() < 2e-15
    model = mr.MooneyRivlin.gasket_zhou2019()
    rng = np.random.default_rng(5)
    scales = [1.0, 0.95, 1.1, 0.3 ** (1 / 3), 2.6 ** (1 / 3), -1.0]
    F = np.array([s * (np.eye(3) + 0.05 * rng.normal(size=(3, 3))) for s in scales])
    S = np.zeros(cm.ROWS * cm.NQ)
    for q, f in enumerate(F):
        for i in range(9):
            S[(cm.F_NEW + i) * cm.NQ + q] = f.ravel()[i]
    hist = np.zeros((len(F), 1))
    cm.mooney_rivlin_points(model.params(), S, hist, 0, len(F), (0,) * cm.NQ)
    for q, f in enumerate(F):
        sig, h = np.zeros(6), np.zeros(1)
        mr.update(model.params(), f, f, 0.0, sig, h)
        got = np.array([S[(cm.SIGMA + i) * cm.NQ + q] for i in range(6)])
        if np.linalg.det(f) <= 0:
            assert np.isnan(got).all() and np.isnan(hist[q, 0])
            continue
        np.testing.assert_allclose(got, sig, rtol=1e-12, atol=1e-12 * np.abs(sig).max())
        assert hist[q, 0] == pytest.approx(h[0], rel=1e-12)
