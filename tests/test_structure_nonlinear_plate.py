"""Clamped circular plate with the large-deformation contributor (issue 4, sec. 1, 3, 4):
membrane stiffening against Timoshenko's large-deflection relation, Johnson-Cook springback
after a large and a small pressure pulse, energy conservation of an undamped elastic run.

Model: a quarter of a clamped disc (radius a = 50 mm, h = 2.5 mm, a/h = 20) with symmetry
planes, one Hex2 element through the thickness, built directly as a TargetMesh (O-grid).
"""
import math

import numpy as np
import pytest
import scipy.sparse.linalg as spl
from scipy.integrate import solve_bvp

from structure import Structure, build
from structure.analysis.springback import face_load, relax, residual_deflection_lines, springback
from structure.materials.johnson_cook import JohnsonCook
from structure.materials.linear_elastic import ElasticMaterial

from helpers import FIXED, quarter_disc

A_R, H = 0.05, 2.5e-3
V0 = 180.0
pytestmark = pytest.mark.usefixtures("one_thread")


def von_karman_centre_deflection(Q, nu, steps=3):
    """w0/h of the clamped circular plate (immovable edge) under uniform pressure from the
    axisymmetric von Karman equations (Timoshenko & Woinowsky-Krieger 1959, sec. 96), solved
    as a boundary-value problem (scipy solve_bvp, load continuation). Q = q a^4 / (D h);
    unknowns theta = (a/h) dw/dr, U = a u / h^2 over rho = r/a:
        theta'' = Q rho/2 + 12 n theta - theta'/rho + theta/rho^2,  n = U' + theta^2/2 + nu U/rho,
        U'' = -U'/rho + U/rho^2 - theta theta' - (1 - nu) theta^2 / (2 rho),
    theta = U = 0 at rho = 0 and 1; w0/h = -int_0^1 theta d rho (linear limit Q / 64)."""
    rho = np.linspace(1e-3, 1.0, 101)
    y = np.zeros((4, rho.size))
    bc = lambda ya, yb: np.array([ya[0], ya[2], yb[0], yb[2]])
    for Qk in np.linspace(Q / steps, Q, steps):
        def rhs(r, y, Qk=Qk):
            t, dt, U, dU = y
            n = dU + 0.5 * t * t + nu * U / r
            return np.vstack([dt, Qk * r / 2 + 12 * n * t - dt / r + t / r ** 2, dU,
                              -dU / r + U / r ** 2 - t * dt - (1 - nu) * t * t / (2 * r)])
        sol = solve_bvp(rhs, bc, rho, y, tol=1e-6, max_nodes=20000)
        assert sol.success, sol.message
        y = sol.sol(rho)
    r = np.linspace(1e-3, 1.0, 4001)
    return -np.trapezoid(sol.sol(r)[0], r)


def centre_deflection(s):
    return -s.u[s.nearest_node([0.0, 0.0, 0.0]), 2]


@pytest.mark.parametrize("thin", [[], ["plate"]], ids=["full_rule", "thin_layer_rule"])
def test_membrane_stiffening_clamped_circular_plate(thin):
    """Clamped circular plate, uniform pressure q, nu = 0.3 (the reference's nu).

    Linear: w0 = q a^4 / (64 D) (1 + 16 D / (kappa G h a^2)) -- Kirchhoff plus the
    Reissner-Mindlin shear deflection q a^2 / (4 kappa G h), kappa = 5/6 -- with a the
    area-equivalent radius of the faceted mesh. Large deflection (w0 ~ 1.9 h, 3 x below the
    linear value): the von Karman solution (``von_karman_centre_deflection``, 3 %) and
    Timoshenko & Woinowsky-Krieger 1959, sec. 97, approximate (one-term energy) relation for
    nu = 0.3, w0/h + 0.488 (w0/h)^3 = q a^4 / (64 D h) (6 %: it is 5 % softer than von Karman
    at this load). Static states by dynamic relaxation (kinetic damping) of the explicit model.
    Both with the full 3 x 3 x 3 rule and the thin-layer rule (3 x 3 x 2: neither locks nor
    hourglasses here)."""
    mesh = quarter_disc(A_R, H, n=4)
    mat = ElasticMaterial(73.1e9, 0.3, 2780.0, "al_nu03")
    E, nu = mat.E, mat.nu
    D = E * H ** 3 / (12 * (1 - nu ** 2))
    lin = Structure(mesh, {"plate": mat}, fixed=FIXED, element="hex2", thin_layers=thin)
    area = -face_load(lin, "impact_face", 1.0)[:, 2].sum() * 4
    a = math.sqrt(area / math.pi)                       # area-equivalent radius
    shear = 1 + 16 * D / (5 / 6 * E / (2 * (1 + nu)) * H * a ** 2)
    w_linear = lambda q: q * a ** 4 / (64 * D) * shear
    q_big = 1.6e7                                       # Timoshenko: w0/h ~ 2
    # (a) linear small-strain model (the Structure's K, static solve) against linear theory
    f = face_load(lin, "impact_face", q_big).ravel()
    free = lin.free.astype(bool)
    u = np.zeros_like(f)
    u[free] = spl.spsolve(lin.K[free][:, free].tocsc(), f[free])
    lin.set_state(u=u.reshape(-1, 3))
    err_lin = centre_deflection(lin) / w_linear(q_big) - 1
    assert abs(err_lin) < 0.03, err_lin                 # measured -1.5 % (n = 4; thin-layer rule -1.4 %)
    # (b) large-deformation model at a small load: linear theory
    s, _ = build(mesh, {"plate": mat}, nonlinear=["plate"], fixed=FIXED, element="hex2",
                 thin_layers=thin)
    q_small = 1e4
    r = relax(s, f_ext=face_load(s, "impact_face", q_small), tol=1e-7)
    assert r.converged
    err_small = centre_deflection(s) / w_linear(q_small) - 1
    assert abs(err_small) < 0.03, err_small             # measured -1.5 % (thin-layer -1.4 %)
    # (c) large deflection: stiffer than linear theory, close to Timoshenko
    s, _ = build(mesh, {"plate": mat}, nonlinear=["plate"], fixed=FIXED, element="hex2",
                 thin_layers=thin)
    r = relax(s, f_ext=face_load(s, "impact_face", q_big), tol=1e-7)
    assert r.converged
    x = centre_deflection(s) / H
    rhs = q_big * a ** 4 / (64 * D * H)
    x_tim = next(z.real for z in np.roots([0.488, 0, 1, -rhs]) if abs(z.imag) < 1e-9)
    x_vk = von_karman_centre_deflection(rhs * 64, mat.nu)
    assert x < 0.4 * w_linear(q_big) / H               # membrane stiffening (~ x 3 here)
    assert abs(x / x_vk - 1) < 0.03, (x, x_vk)          # measured +1.4 % (both rules)
    assert abs(x / x_tim - 1) < 0.06, (x, x_tim)        # measured -3.9 % (both rules)


def pulse_run(q, t_pulse=2e-4, t_end=4e-4, **relax_kw):
    """J-C plate, pressure pulse q for t_pulse then free, then springback (default: kinetic
    relaxation)."""
    mesh = quarter_disc(A_R, H, n=3)
    s, cs = build(mesh, {"plate": JohnsonCook.aluminium_2024_t3()}, fixed=FIXED, element="hex2")
    c = cs["plate"]
    dt = s.stable_dt()
    fe = face_load(s, "impact_face", q)
    peak, wp = 0.0, [0.0]
    for k in range(int(t_end / dt)):
        s.step(dt, fe if s.time < t_pulse else None)
        peak = max(peak, centre_deflection(s))
        if k % 25 == 0:
            wp.append(c.plastic_work())
    sb = springback(s, "back_face", (0.0, 0.0, 1.0), tol=1e-6, **relax_kw)
    wp.append(c.plastic_work())
    return s, c, sb, peak, np.array(wp)


@pytest.fixture(scope="module")
def large_pulse():
    return pulse_run(4e6)


def test_johnson_plate_large_pulse_leaves_residual_deflection(large_pulse):
    """4 MPa for 0.2 ms (~ half the first period) on a plate whose static first-yield load
    is 0.75 q a^2/h^2 = A -> q = 0.88 MPa: a permanent dent remains after springback."""
    s, c, sb, peak, wp = large_pulse
    assert sb.relax.converged
    w_res = centre_deflection(s)
    assert peak > H                                     # measured 2.1 h
    assert 0.3 * peak < w_res < peak                    # measured 0.66 peak
    assert np.all(np.diff(wp) >= -1e-12 * wp[-1]) and wp[-1] > 0
    assert np.all(c.hist[:, 1] >= 0)
    assert c.plastic_work() < s.energies()["external_work_J"]
    (_, w1), (_, w2) = sb.lines
    assert np.allclose(sb.point[:2], 0.0)               # maximum at the centre
    for sl, wl in sb.lines:                             # both lines: w(0) = residual, w(a) = 0
        assert len(sl) > 50 and abs(-wl[0] - w_res) < 1e-3 * w_res
        assert abs(wl[-1]) < 1e-3 * w_res and np.all(np.diff(-wl) <= 1e-6 * w_res)
    assert np.allclose(w1, w2, atol=0.03 * w_res)       # axisymmetric dent
    (s1, r1), _ = residual_deflection_lines(s, "back_face", (0.0, 0.0, 1.0))
    assert np.array_equal(r1, w1) and len(s1) == len(w1)


def test_johnson_plate_residual_same_with_mass_damping(large_pulse):
    """[Delsart2017]-type relaxation (mass-proportional damping, alpha = 4e4 /s ~ 1.25 x
    critical for the linear fundamental, 2.55 kHz) gives the same residual dent as kinetic
    damping (1 %, measured 0.07 %) and removes the remaining kinetic energy."""
    s, c, sb, _, _ = pulse_run(4e6, method="mass", alpha=4e4)
    assert sb.relax.converged and sb.relax.damping_work > 0
    w_kin = centre_deflection(large_pulse[0])
    assert abs(centre_deflection(s) / w_kin - 1) < 0.01
    assert abs(c.plastic_work() / large_pulse[1].plastic_work() - 1) < 0.01


def test_johnson_plate_small_pulse_springs_back_to_zero():
    """0.1 MPa pulse: elastic (peak edge stress ~ 60 MPa): no plastic work, back to zero."""
    s, c, sb, peak, _ = pulse_run(1e5)
    assert sb.relax.converged
    assert c.plastic_work() == 0.0 and np.all(c.hist[:, 0] == 0.0)
    assert abs(centre_deflection(s)) < 0.01 * peak      # measured 0.2 %
    assert np.abs(sb.w).max() < 0.01 * peak


def test_energy_conserved_undamped_elastic_large_deflection():
    """Free vibration from v_z = v0 (1 - r^2/a^2)^2 to a deflection of ~ 2.5 h and back:
    kinetic + internal energy stays at the initial kinetic energy within 1 %; the internal
    energy of the contributor equals the stepper's internal work (same trapezoidal rule)."""
    mesh = quarter_disc(A_R, H, n=3)
    s, _ = build(mesh, {"plate": ElasticMaterial(73.1e9, 0.33, 2780.0)}, nonlinear=["plate"],
                  fixed=FIXED, element="hex2")
    r2 = (s.X[:, 0] ** 2 + s.X[:, 1] ** 2) / A_R ** 2
    v = np.zeros((s.n_nodes, 3))
    v[:, 2] = V0 * (1 - r2) ** 2
    s.set_state(v=v)
    e0 = s.energies()["kinetic_J"]
    dt = s.stable_dt()
    peak, worst = 0.0, 0.0
    for _ in range(1200):                               # past the first maximum
        s.step(dt)
        e = s.energies()
        worst = max(worst, abs(e["kinetic_J"] + e["internal_J"] - e0) / e0)
        peak = max(peak, s.u[:, 2].max())
    assert peak > 2 * H
    assert worst < 0.01, worst                          # measured 1.4e-4
    assert abs(e["internal_J"] - e["internal_work_J"]) < 1e-9 * e0
