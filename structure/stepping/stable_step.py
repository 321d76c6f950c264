"""The critical time step of the explicit structure, from its operators.

    dt_c = 2 / omega_max (sqrt(1 + xi^2) - xi),   xi = alpha / (2 omega_max) + beta omega_max / 2

(central differences with Rayleigh damping C = alpha M + beta K, Belytschko et al. 2014,
"Nonlinear Finite Elements for Continua and Structures", sec. 6.3), omega_max^2 the largest
eigenvalue of M^-1 K found by Lanczos (scipy ``eigsh``) on the symmetric M^-1/2 K M^-1/2 over the
free DOFs. With selective mass scaling (``mass_scaling.py``) M is the scaled mass and the
contributors that offer a linearised stiffness join K in the same Lanczos, their step scaled by
their stretch factor; the other contributors bring their own steps. No linear K at all: the
contributors' steps alone, no Lanczos. Units: SI.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.sparse.linalg import LinearOperator, eigsh


def critical_step(K, mass, free, damping, contributors=(), mass_scaling=None, node_mass=None):
    """(dt_c [s], omega_max [rad/s]) for the stiffness ``K`` (sparse, DOFs), the lumped DOF
    ``mass`` [kg], the ``free`` DOF mask (0/1), Rayleigh ``damping`` (alpha, beta) and the
    internal-force ``contributors``; ``mass_scaling`` and the per-node ``node_mass`` when the
    mass is selectively scaled. dt_c is ``inf`` and omega_max 0 when nothing is stiff."""
    dt, w = math.inf, 0.0
    others, stretch = list(contributors), 1.0
    if mass_scaling is not None:   # one Lanczos over K + the contributors' linearised K, M_s
        lin = [c for c in contributors if hasattr(c, "linearised_stiffness")]
        for c in lin:
            K = K + c.linearised_stiffness()
            stretch = min(stretch, c.stretch_factor())
        others = [c for c in contributors if c not in lin]
    live = mass > 0
    s = np.zeros_like(mass)
    s[live] = 1.0 / np.sqrt(mass[live])
    sf = s * free

    def sim(y):   # the similarity that makes M_s^-1 K symmetric (identity when lumped)
        return y if mass_scaling is None else mass_scaling.inverse_sqrt(y, node_mass, free)

    def op(y):
        return sim(sf * (K @ (sf * sim(np.ravel(y)))))
    v0 = np.random.default_rng(0).random(K.shape[0]) * free
    if K.nnz and np.any(K.data) and np.any(op(v0)):
        A = LinearOperator(K.shape, dtype=float, matvec=op)
        lam = eigsh(A, k=1, which="LA", tol=1e-4, return_eigenvectors=False, v0=v0)[0]
        w = math.sqrt(max(lam, 1e-300))
        xi = damping.alpha / (2 * w) + damping.beta * w / 2
        dt = 2.0 / w * (math.sqrt(1 + xi * xi) - xi) * stretch
    for c in others:
        dt = min(dt, c.stable_dt())
    if w == 0.0 and math.isfinite(dt):
        w = 2.0 / dt
    return dt, w
