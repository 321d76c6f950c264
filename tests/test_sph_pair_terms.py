"""The batched, branchless pair loop gives the rates of the equations in ``interactions`` (its
docstring), evaluated here pair by pair with numpy over every pair within 2h: continuity with
density diffusion, momentum with Monaghan viscosity, Monaghan 2000 artificial stress, Morris
viscosity and the deviatoric stress, the energy equation and the velocity gradient. The clouds are
disordered, with random velocities, densities above and below rho0 (pressures of both signs past a
negative tension cut-off) and random deviatoric stresses; the large-h cloud gives over a hundred
neighbours per particle, so that a particle's pairs span several batches."""
import numpy as np
import pytest

from projectile import kernels
from projectile.eos import Polynomial
from projectile.interactions import BATCH
from projectile.solver import Numerics, SPHSolver
from projectile.state import ParticleState
from projectile.strength import ElasticPlasticHydro, Fluid

DX = 0.004


def reference(st, s, eta):
    """drho/dt, a, de/dt, grad v of every particle, pair by pair."""
    h, kid = s.h, s.kid
    n = st.n
    p2 = st.p / st.rho ** 2
    sr2 = st.s / st.rho[:, None] ** 2
    eps2 = 0.01 * h * h
    out = np.zeros((n, 14))
    for i in range(n):
        r = st.x[i] - st.x
        d2 = np.einsum("ij,ij->i", r, r)
        j = np.flatnonzero((d2 < 4 * h * h) & (np.arange(n) != i))
        r, d2 = r[j], d2[j]
        d = np.sqrt(d2)
        fac = np.array([kernels.dw_dr(kid, q, h) for q in d]) / d
        g = fac[:, None] * r
        v = st.v[i] - st.v[j]
        vr = np.einsum("ij,ij->i", v, r)
        rho_j, m_j = st.rho[j], st.m[j]
        vol_j = m_j / rho_j
        mu = h * np.minimum(vr, 0.0) / (d2 + eps2)
        pi = (-s.num.alpha * 0.5 * (st.c[i] + st.c[j]) * mu + s.num.beta * mu ** 2) / (0.5 * (st.rho[i] + rho_j))
        f = np.array([kernels.w(kid, q, h) for q in d]) / s.w_dp
        ras = s.num.artificial_stress * (max(-p2[i], 0.0) + np.maximum(-p2[j], 0.0)) * f ** 4
        scal = p2[i] + p2[j] + pi + ras
        k = 2 * eta * fac * d2 / (st.rho[i] * rho_j * (d2 + eps2))
        sig = sr2[i] + sr2[j]                       # xx yy zz yz xz xy
        fs = np.column_stack([sig[:, 0] * g[:, 0] + sig[:, 5] * g[:, 1] + sig[:, 4] * g[:, 2],
                              sig[:, 5] * g[:, 0] + sig[:, 1] * g[:, 1] + sig[:, 3] * g[:, 2],
                              sig[:, 4] * g[:, 0] + sig[:, 3] * g[:, 1] + sig[:, 2] * g[:, 2]])
        t = scal[:, None] * g - k[:, None] * v - fs
        out[i, 0] = np.sum(m_j * np.einsum("ij,ij->i", v, g))
        out[i, 0] += s.num.delta * h * s.c0 * np.sum(-vol_j * 2 * (rho_j - st.rho[i]) * fac)
        out[i, 1:4] = -np.sum(m_j[:, None] * t, axis=0)
        out[i, 4] = 0.5 * np.sum(m_j * np.einsum("ij,ij->i", v, t))
        out[i, 5:14] = -np.einsum("k,ki,kj->ij", vol_j, v, g).ravel()
    return out


def cloud(n, hdx, strength, kernel, seed=3, plain=False):
    """A disordered cloud; ``plain``: without density diffusion and artificial stress (the pair
    loop then compiles those terms out)."""
    rng = np.random.default_rng(seed)
    side = DX * round(n ** (1 / 3))
    x = rng.random((n, 3)) * side
    st = ParticleState(x=x, v=rng.normal(0, 20.0, (n, 3)), m=np.full(n, 1000.0 * DX ** 3),
                       rho=rng.uniform(960.0, 1040.0, n))
    num = Numerics(kernel=kernel, hdx=hdx, tension_cutoff=-5e7, artificial_stress=0.0 if plain else 0.3,
                   delta=0.0 if plain else 0.1, density_floor=0.5)
    s = SPHSolver(st, Polynomial.linear(1000.0, 2.25e9), strength, num, DX, lost_radius=10.0)
    if strength.model_id == ElasticPlasticHydro.model_id:   # give every particle a deviatoric stress
        st.s[:] = rng.normal(0, 3e6, (n, 6))
        st.s[:, :3] -= st.s[:, :3].mean(axis=1, keepdims=True)
        s.evaluate()
    return st, s


@pytest.mark.parametrize("hdx, strength, kernel, plain", [
    (1.3, Fluid(0.5), "cubic_spline", False),
    (1.3, ElasticPlasticHydro(), "wendland_c2", False),
    (2.6, Fluid(0.5), "wendland_c2", False),
    (2.6, ElasticPlasticHydro(), "cubic_spline", False),
    (1.3, Fluid(0.5), "cubic_spline", True),
    (1.3, ElasticPlasticHydro(), "cubic_spline", True),
])
def test_rates_equal_pair_by_pair_evaluation(hdx, strength, kernel, plain):
    st, s = cloud(900, hdx, strength, kernel, plain=plain)
    eta = strength.viscosity if isinstance(strength, Fluid) else 0.0
    ref = reference(st, s, eta)
    got = np.column_stack([st.drho, st.a, st.de, st.gradv])
    assert np.any(st.p < 0) and np.any(st.p > 0)   # the artificial stress acts somewhere
    if hdx > 2:
        assert s.pairs / st.n > 2 * BATCH          # several batches per particle
    cols = [slice(0, 1), slice(1, 4), slice(4, 5)]
    if isinstance(strength, ElasticPlasticHydro):
        cols.append(slice(5, 14))
    # a bird without strength takes its pair terms in single precision (``interactions``): each term
    # then carries a relative rounding of a few 2^-24 (~1e-7) and a rate, a sum of up to a hundred
    # such terms of both signs, ~1e-6 of the largest (measured 0.6-4.6e-7); 1e-5 leaves a margin
    # while a wrong term shows at 1e-2 and more. The strength path is double precision throughout.
    tol = 1e-9 if isinstance(strength, ElasticPlasticHydro) else 1e-5
    for c in cols:
        scale = np.abs(ref[:, c]).max()
        assert np.abs(got[:, c] - ref[:, c]).max() <= tol * scale, c
