"""Prony (generalised Maxwell) material point: relaxation modulus over twelve decades, storage and
loss moduli and the energy lost per cycle, bad input. Names carry 'prony'."""
import numpy as np
import pytest

from structure.materials import prony as pr
from structure.materials.material_point import drive, from_voigt, kinematics

TPU = pr.Prony.tpu_krystalflex_pe499(G0=1.0e9)
G = np.array(TPU.g)
TAU = np.array(TPU.tau)


def shear(gam):
    """Simple shear F = I + gamma e_x (x) e_y for each gamma (isochoric: tr D = 0 exactly)."""
    F = np.broadcast_to(np.eye(3), (len(gam), 3, 3)).copy()
    F[:, 0, 1] = gam
    return F


def test_prony_relaxation_modulus_twelve_decades():
    g0, t_r = 1e-4, 1e-14                       # a 1e-14 s ramp, then hold
    t_s = np.logspace(-10, 2, 49)               # 4 samples per decade, one exact step each
    t = np.concatenate([[0.0, t_r], t_r + t_s])
    gam = np.full(len(t), g0)
    gam[0] = 0.0
    sig, hist = drive(TPU.update, TPU.params(), shear(gam), t, TPU.n_history)
    Gnum = sig[2:, 5] / g0                      # sigma_xy = G gamma in simple shear
    # exact response to the ramp (the exponential update is exact for piecewise-linear strain)
    ramp = TPU.G0 * (TPU.g_inf + np.sum(G * TAU / t_r * -np.expm1(-t_r / TAU)
                                        * np.exp(-t_s[:, None] / TAU), axis=1))
    np.testing.assert_allclose(Gnum, ramp, rtol=1e-7)
    # and the relaxation modulus itself, G0 (g_inf + sum g_i exp(-t/tau_i)); the ramp differs by
    # ~ t_r / (2 tau_1) = 5e-5
    analytic = TPU.G0 * (TPU.g_inf + np.sum(G * np.exp(-(t_r + t_s)[:, None] / TAU), axis=1))
    np.testing.assert_allclose(Gnum, analytic, rtol=2e-4)
    np.testing.assert_allclose(Gnum, TPU.relaxation_modulus(t_r + t_s), rtol=2e-4)
    assert Gnum[0] / Gnum[-1] > 200             # it does relax: 708 MPa -> 2.8 MPa
    assert np.max(np.abs(sig[:, :3])) < 1e-6 * np.max(np.abs(sig[:, 5]))   # no pressure


@pytest.mark.parametrize("omega", [1.0, 1e3, 1e6, 1e9])
def test_prony_storage_and_loss_moduli(omega):
    g0, per, n_per = 1e-5, 256, 10
    T = 2 * np.pi / omega
    t = np.linspace(0.0, n_per * T, n_per * per + 1)
    sig, hist = drive(TPU.update, TPU.params(), shear(g0 * np.sin(omega * t)), t, TPU.n_history)
    last = slice((n_per - 1) * per, n_per * per)    # last period, periodic rectangle rule
    s, tt = sig[last, 5], t[last]
    Gp = 2.0 / (g0 * per) * np.sum(s * np.sin(omega * tt))
    Gpp = 2.0 / (g0 * per) * np.sum(s * np.cos(omega * tt))
    wt = omega * TAU
    Gp_a = TPU.G0 * (TPU.g_inf + np.sum(G * wt ** 2 / (1 + wt ** 2)))
    Gpp_a = TPU.G0 * np.sum(G * wt / (1 + wt ** 2))
    # piecewise-linear strain over 256 steps per period: error ~ (pi/256)^2 / 3 = 5e-5
    assert Gp == pytest.approx(Gp_a, rel=1e-3)
    assert Gpp == pytest.approx(Gpp_a, rel=1e-3)
    # energy dissipated per cycle and unit volume: pi G'' gamma0^2, from the exact branch integral
    w_cycle = hist[n_per * per, 0] - hist[(n_per - 1) * per, 0]
    assert w_cycle == pytest.approx(np.pi * Gpp_a * g0 ** 2, rel=1e-3)
    assert np.all(np.diff(hist[:, 0]) >= 0.0)


def each_branch_rotated(F, t):
    """The recursion of the module docstring as written, in numpy: every branch stress turned by
    the step's Hughes-Winget Q, then h_i = exp(-x) Q h_i Q^T + 2 G0 g_i (1 - exp(-x))/x dev(De);
    returns sigma (m, 3, 3) and the branch stresses (m, N, 3, 3)."""
    h = np.zeros((len(G), 3, 3))
    sig, hs = [np.zeros((3, 3))], [h]
    for k in range(1, len(t)):
        de, q, _ = kinematics(F[k], F[k - 1])
        Q, D = np.reshape(q, (3, 3)), from_voigt(np.array(de))
        c = D - np.trace(D) / 3 * np.eye(3)
        x = (t[k] - t[k - 1]) / TAU
        a = Q @ h @ Q.T
        h = np.exp(-x)[:, None, None] * a + (2 * TPU.G0 * G * -np.expm1(-x) / x)[:, None, None] * c
        sig.append(Q @ sig[-1] @ Q.T + 2 * TPU.G0 * TPU.g_inf * c + (h - a).sum(0)
                   + TPU.K * np.trace(D) * np.eye(3))
        hs.append(h)
    return np.array(sig), np.array(hs)


def test_prony_branch_frame_equals_turning_every_branch():
    """The kernel keeps the branch stresses in a frame that turns with the material (two
    rotations a point instead of one a branch); over 300 steps of stretch, shear and 2.4 rad of
    turning, the stress and every branch stress equal the plain recursion's to round-off."""
    from scipy.spatial.transform import Rotation
    rng = np.random.default_rng(3)
    t = np.cumsum(np.r_[0.0, rng.uniform(1e-8, 3e-7, 300)])
    A = np.array([[1.0, 0.3, 0.0], [0.3, -0.5, 0.1], [0.0, 0.1, -0.4]])
    F = np.array([Rotation.from_rotvec([0.3 * np.sin(k / 30), 0.008 * k, -0.004 * k]).as_matrix()
                  @ (np.eye(3) + 0.05 * np.sin(k / 40) * A) for k in range(len(t))])
    sig, hist = drive(TPU.update, TPU.params(), F, t, TPU.n_history)
    ref, h_ref = each_branch_rotated(F, t)
    scale = np.abs(ref).max()
    assert scale > 1e8
    np.testing.assert_allclose(from_voigt(sig), ref, atol=1e-12 * scale)
    for k in (100, 200, 300):
        np.testing.assert_allclose(from_voigt(pr.branch_stresses(hist[k])), h_ref[k],
                                   atol=1e-12 * np.abs(h_ref).max())


def test_prony_bulk_from_poisson_and_time_step_modulus():
    Gi = TPU.instantaneous_shear_modulus()
    assert TPU.K == pytest.approx(2 * Gi * 1.485 / (3 * 0.03), rel=1e-12)
    assert TPU.dilatational_modulus() == pytest.approx(TPU.K + 4 * Gi / 3, rel=1e-12)
    # a volumetric step gives the bulk response without relaxation
    F = np.array([np.eye(3), np.eye(3) * (1 + 1e-6)])
    sig, _ = drive(TPU.update, TPU.params(), F, np.array([0.0, 1.0]), TPU.n_history)
    assert sig[1, 0] == pytest.approx(3e-6 * TPU.K, rel=1e-5)
    # G0 scales the deviatoric response linearly
    other = pr.Prony.tpu_krystalflex_pe499(G0=0.5e9, K=TPU.K)
    assert other.relaxation_modulus(1e-6) == pytest.approx(0.5 * TPU.relaxation_modulus(1e-6))


@pytest.mark.parametrize("kw,match", [
    (dict(g=(0.6, 0.5), tau=(1e-3, 1.0)), r"Prony\.g sums to 1\.1 \(-\): expected the Prony weights"),
    (dict(g=(0.6, 0.3), tau=(1e-3, 1.0), g_inf=0.2), r"Prony\.g_inf = 0\.2 -: expected"),
    (dict(g=(0.5, 0.3), tau=(1e-3, -1.0)), r"Prony\.tau\[1\] = -1\.0 s"),
    (dict(g=(0.5, -0.1), tau=(1e-3, 1.0)), r"Prony\.g\[1\] = -0\.1 -"),
    (dict(g=(0.5, 0.3), tau=(1e-3,)), r"Prony\.tau has 1 entries"),
    (dict(G0=None), r"Prony\.G0 is missing: expected .* in Pa"),
    (dict(G0=-1e9), r"Prony\.G0 = -1e\+09 Pa"),
    (dict(K=None, nu=0.5), r"Prony\.nu = 0\.5 -"),
    (dict(K=-1.0), r"Prony\.K = -1\.0 Pa"),
])
def test_prony_bad_input(kw, match):
    with pytest.raises(ValueError, match=match) as e:
        if "g" in kw:
            kw = dict(dict(g_inf=None), **kw)
        pr.Prony.tpu_krystalflex_pe499(**kw)
    assert "\n" not in str(e.value)


def test_prony_missing_series():
    with pytest.raises(ValueError, match=r"Prony\.g is missing"):
        pr.Prony(G0=1e9, rho=1070.0, K=3e9)
