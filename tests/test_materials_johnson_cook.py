"""Johnson-Cook material point: uniaxial stress-strain against the closed-form law, plastic work,
adiabatic option, bad input. Names carry 'johnson' for `pytest -k "johnson or prony or mooney"`."""
import numpy as np
import pytest

from structure.materials import johnson_cook as jc
from structure.materials.material_point import drive, drive_diagonal, von_mises

AL = jc.JohnsonCook.aluminium_2024_t3()


def closed_form(m, eps_p, rate, tstar=0.0):
    """(A + B eps_p^n)(1 + C ln eps_dot*)(1 - T*^m), eps_dot* clamped at 1 (module docstring)."""
    return ((m.A + m.B * eps_p ** m.n) * (1.0 + m.C * np.log(np.maximum(rate / m.eps_dot0, 1.0)))
            * (1.0 - tstar ** m.m))


def uniaxial(m, rate, eps_max=0.15, steps=300):
    eps = np.linspace(0.0, eps_max, steps + 1)       # true (log) axial strain
    t = eps / rate
    stretch = np.ones((steps + 1, 3))
    stretch[:, 0] = np.exp(eps)
    sig, hist, lam = drive_diagonal(m.update, m.params(), stretch, t, m.n_history)
    return eps, sig, hist, lam


@pytest.mark.parametrize("rate", [1.0, 1.0e3])
def test_johnson_uniaxial_closed_form_two_rates(rate):
    eps, sig, hist, lam = uniaxial(AL, rate)
    ep = hist[:, 0]
    # uniaxial stress state: lateral and shear stresses vanish
    assert np.max(np.abs(sig[:, 1:])) <= 1e-8 * np.max(np.abs(sig[:, 0]))
    # elastic branch: sigma = E eps (hypoelastic log-strain increments)
    el = (ep == 0.0) & (eps > 0.0)
    assert el.sum() > 3
    np.testing.assert_allclose(sig[el, 0], AL.E * eps[el], rtol=1e-6)
    # plastic branch against the closed form at the applied rate: the plastic rate differs from
    # the applied one by the elastic part (a few % early on), C ln(0.96) ~ 6e-4 -> rtol 2e-3
    pl = ep > 0.005
    assert pl.sum() > 100 and ep[-1] > 0.1
    np.testing.assert_allclose(sig[pl, 0], closed_form(AL, ep[pl], rate), rtol=2e-3)
    # and exactly with the plastic rate of each step (consistent viscoplastic return)
    np.testing.assert_allclose(sig[pl, 0], closed_form(AL, ep[pl], hist[pl, 3]), rtol=1e-9)
    # plastic incompressibility: ln J = tr(eps) comes from the elastic pressure only
    J = lam[:, 0] * lam[:, 1] * lam[:, 2]
    np.testing.assert_allclose(np.log(J[pl]), sig[pl, 0] / (3 * AL.bulk_modulus()), rtol=1e-3)


def test_johnson_return_is_consistent_at_first_yield_and_in_flow():
    """One step at 2000 random points (virgin at first yield, where the hardening slope
    n B ep^(n-1) is unbounded; hardened; steps from 1 ns to 1 us, plastic rates below and above
    eps_dot0; warm starts right and wrong): wherever the point yields, the returned von Mises
    stress is the flow stress at the new plastic strain and plastic rate (rtol 1e-10), and the
    increment is positive."""
    rng = np.random.default_rng(3)
    p = AL.params()
    plastic = 0
    for _ in range(2000):
        ep0 = 0.0 if rng.random() < 0.3 else 10 ** rng.uniform(-6, -1)
        dt = 10 ** rng.uniform(-9, -6)
        h = np.array([ep0, 0.0, 0.0, 0.0 if rng.random() < 0.3 else 10 ** rng.uniform(-1, 4),
                      AL.B * ep0 ** AL.n])
        n = rng.normal(size=3)
        n -= n.mean()
        n /= np.linalg.norm(n)
        s0 = np.zeros(6)
        s0[:3] = n * closed_form(AL, ep0, 1.0) * np.sqrt(2 / 3) * rng.uniform(0.98, 1.0)
        F_new = np.diag(1.0 + n * 10 ** rng.uniform(-6, -2))
        sigma = s0.copy()
        jc.update(p, F_new, np.eye(3), dt, sigma, h)
        if h[0] > ep0:
            plastic += 1
            assert von_mises(sigma) == pytest.approx(closed_form(AL, h[0], h[3]), rel=1e-10)
    assert plastic > 1000


def test_johnson_rate_term_raises_flow_stress():
    _, s1, h1, _ = uniaxial(AL, 1.0, eps_max=0.08, steps=160)
    _, s2, h2, _ = uniaxial(AL, 1.0e3, eps_max=0.08, steps=160)
    ratio = s2[-1, 0] / np.interp(h2[-1, 0], h1[:, 0], s1[:, 0])
    assert ratio == pytest.approx(1.0 + AL.C * np.log(h2[-1, 3]), rel=1e-4)
    # below the reference rate the factor is clamped to 1
    _, s0, h0, _ = uniaxial(AL, 1e-3, eps_max=0.08, steps=160)
    np.testing.assert_allclose(s0[-1, 0], closed_form(AL, h0[-1, 0], 1.0), rtol=1e-9)


def test_johnson_adiabatic_heating_softens():
    m = jc.JohnsonCook.aluminium_2024_t3(adiabatic=True)
    eps, sig, hist, _ = uniaxial(m, 1.0e3, eps_max=0.3, steps=300)
    # temperature rise is the Taylor-Quinney share of the plastic work
    np.testing.assert_allclose(hist[:, 2], m.taylor_quinney * hist[:, 1] / (m.rho * m.cp),
                               rtol=1e-12)
    pl = hist[:, 0] > 0.01
    tstar = hist[:, 2] / (m.T_melt - m.T_room)
    # staggered: the step uses T* from its start, which lags by one step (tolerance 1e-3)
    np.testing.assert_allclose(sig[pl, 0], closed_form(m, hist[pl, 0], hist[pl, 3], tstar[pl]),
                               rtol=1e-3)
    assert hist[-1, 2] > 10.0


def random_path(n, amp, seed):
    rng = np.random.default_rng(seed)
    F = [np.eye(3)]
    for k in range(n):
        A = rng.normal(size=(3, 3)) * amp
        F.append((np.eye(3) + A) @ F[-1])
    return np.array(F)


def test_johnson_plastic_work_non_negative_cyclic():
    F = random_path(400, 4e-3, seed=1)
    t = np.arange(len(F)) * 1e-6
    sig, hist = drive(AL.update, AL.params(), F, t, AL.n_history)
    dw = np.diff(hist[:, 1])
    dep = np.diff(hist[:, 0])
    assert (dw >= 0).all() and (dep >= 0).all()
    assert (dep > 0).sum() > 50                       # the path does yield, repeatedly
    assert np.all(von_mises(sig) <= closed_form(AL, hist[:, 0], np.maximum(hist[:, 3], 1)) * (1 + 1e-9))


def test_johnson_kept_hardening_stress_follows_the_plastic_strain():
    """The history's hardening stress (column 4, carried from step to step by series in the
    return) stays B eps_p^n of the plastic strain beside it, over a cyclic path of 400 steps
    and over the uniaxial pull of 300 steps at 1e3 /s (rtol 1e-13: round-off, not the series'
    truncation)."""
    F = random_path(400, 4e-3, seed=1)
    _, hist = drive(AL.update, AL.params(), F, np.arange(len(F)) * 1e-6, AL.n_history)
    _, _, pull, _ = uniaxial(AL, 1.0e3)
    for h in (hist, pull):
        assert (h[:, 0] > 0).sum() > 50
        np.testing.assert_allclose(h[:, 4], AL.B * h[:, 0] ** AL.n, rtol=1e-13, atol=0)


@pytest.mark.parametrize("field,value,match", [
    ("A", -1.0, r"JohnsonCook\.A = -1\.0 Pa: expected"),
    ("E", None, r"JohnsonCook\.E is missing"),
    ("n", 0.0, r"JohnsonCook\.n = 0\.0 -"),
    ("nu", 0.5, r"JohnsonCook\.nu = 0.5 -"),
    ("C", -0.01, r"JohnsonCook\.C = -0.01 -"),
    ("eps_dot0", 0.0, r"JohnsonCook\.eps_dot0 = 0\.0 1/s"),
    ("T_melt", 200.0, r"JohnsonCook\.T_melt = 200\.0 K"),
    ("rho", float("nan"), r"JohnsonCook\.rho = nan kg/m\^3"),
])
def test_johnson_bad_input(field, value, match):
    with pytest.raises(ValueError, match=match) as e:
        jc.JohnsonCook.aluminium_2024_t3(**{field: value})
    assert "\n" not in str(e.value)


def test_johnson_missing_constant_names_field():
    with pytest.raises(ValueError, match=r"JohnsonCook\.B is missing: expected .* in Pa"):
        jc.JohnsonCook(E=73.1e9, nu=0.33, rho=2780.0, A=265e6, n=0.34, C=0.015)
