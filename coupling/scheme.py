"""The partitioned scheme: the bird and the target advanced together, one contact exchange a step.

One step of size dt (the bird's stable step, or a whole number of the target's where that costs
less, ``step_plan``; or the case's fixed step; cut at the end time):

1. drift: the bird's particles move to t + dt (``SPHSolver.drift``, the first half of its
   kick-drift-kick leapfrog);
2. predict: a target whose own stable step is not shorter than dt moves to t + dt too
   (``Target.predict``), so that the contact sees both sides at the same time;
3. contact: the penalty contact of the particles on the target's current surface
   (``ContactSurface.penalty``), renewed first when the surface changed (erosion), with the
   penalty stiffness taken from the lighter of the particle and the lightest face node, so that
   the contact spring stays stable on thin, light structures too;
4. kick: the contact force completes the bird's step (``SPHSolver.kick``);
5. correct or subcycle: a lockstep target completes its step under the new nodal forces
   (``Target.correct``), so that both sides receive the same impulse dt (f^n + f^{n+1}) / 2; a
   stiffer target (a thin plate) takes equal substeps of at most its stable step with the contact
   force held (``Target.advance``), so the impulses differ within a step by the half-step lag
   dt (f^{n+1} - f^n) / 2, which cancels over the impact;
6. account: the impulse the target received (trapezoidal in the force), the first contact, the
   peak force and the worst force balance (particles against nodes: zero to round-off).

``CouplingState`` carries what one step hands the next; the time and the particles are the bird
solver's own state, the structure's is the target's.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from .config import ContactConfig
from . import step_plan
from .contact import ContactResult, ContactSurface
from .target import Target


@dataclass
class CouplingState:
    """The coupling's state between steps: the contact surface and its last result, the last step
    dt [s], the contact impulse [N s] and force [N] on the target (the bird's are their negatives),
    and the running figures of the run."""
    surface: ContactSurface
    contact: ContactResult
    dt: float
    impulse: np.ndarray = field(default_factory=lambda: np.zeros(3))
    force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    first_contact_s: float | None = None
    peak_force_N: float = 0.0
    peak_force_time_s: float = 0.0
    force_balance_N: float = 0.0
    pair_evaluations: int = 0
    target_steps: int = 0
    time_split_s: dict = field(default_factory=lambda: dict(sph_s=0.0, contact_s=0.0, structure_s=0.0))


class _Clock:
    """Adds the seconds spent in a ``with`` block to ``split[key]``."""

    def __init__(self, split, key):
        self.split, self.key = split, key

    def __enter__(self):
        self.t0 = time.perf_counter()

    def __exit__(self, *exc):
        self.split[self.key] += time.perf_counter() - self.t0


class PartitionedScheme:
    """The step of the coupled bird (``solver``, an ``SPHSolver``) and ``target`` (a ``Target``)
    with penalty contact of thickness ``d0`` [m]; ``dt_ref`` [s] is the bird's first stable step
    (the penalty's time scale and the largest step), ``dt_fixed`` [s] a fixed step (0: automatic)."""

    def __init__(self, solver, target: Target, contact: ContactConfig, d0: float, dt_ref: float,
                 dt_fixed: float = 0.0):
        self.solver, self.target, self.cfg = solver, target, contact
        self.d0, self.dt_ref, self.dt_fixed = d0, dt_ref, dt_fixed
        self._target_ns = step_plan.target_cost(target.step_counts())

    def start(self) -> CouplingState:
        """The state before the first step; a bird that starts inside the contact zone is an error."""
        surface = ContactSurface(self.target.nodes, self.target.tris, self.d0)
        s = CouplingState(surface=surface, contact=None, dt=self.dt_ref)
        s.contact = self._contact(s)
        if np.any(s.contact.face >= 0):
            raise ValueError("projectile.standoff: particles start inside the target's contact zone")
        return s

    def running(self, t_end: float, max_steps: int = 0) -> bool:
        st = self.solver.state
        return st.t < t_end * (1 - 1e-12) and (max_steps == 0 or st.step < max_steps)

    def step(self, s: CouplingState, t_end: float) -> None:
        """One step of the scheme (the module docstring's steps 1-6)."""
        dt = self._step_size(t_end)
        lockstep = self._substeps(dt) == 1
        split = s.time_split_s
        with _Clock(split, "sph_s"):
            self.solver.drift(dt)
        if lockstep:
            with _Clock(split, "structure_s"):
                self.target.predict(dt)
        with _Clock(split, "contact_s"):
            s.contact = self._contact(s)
        with _Clock(split, "sph_s"):
            self.solver.kick(dt, s.contact.particle_force)
        with _Clock(split, "structure_s"):
            if lockstep:
                self.target.correct(dt, s.contact.node_force)
                s.target_steps += 1
            else:
                s.target_steps += self._subcycle(dt, s.contact.node_force)
        self._account(s, dt)

    def _step_size(self, t_end):
        dt = self.dt_fixed
        if not dt:
            dt = step_plan.bird_step(min(self.solver.stable_dt(), self.dt_ref), self.target.stable_dt(),
                                     step_plan.bird_cost(self.solver.pairs), self._target_ns)
        return min(dt, t_end - self.solver.state.t)

    def _substeps(self, dt):
        """Target steps within a bird step: 1 (lockstep) unless the target is the stiffer side."""
        return max(1, math.ceil(dt / self.target.stable_dt() * (1 - 1e-12)))

    def _contact(self, s):
        st, target = self.solver.state, self.target
        if target.refresh_surface(st.t):                     # eroded: new faces, new grid
            s.surface = ContactSurface(target.nodes, target.tris, self.d0)
        elif target.moves:
            s.surface.update(target.nodes)
        k = self.cfg.penalty / self.dt_ref ** 2 * np.minimum(st.m, target.contact_mass)
        return s.surface.penalty(st.x, st.v, st.m, k, self.cfg.damping, target.velocities)

    def _subcycle(self, dt, node_force):
        """Equal substeps under the held force, re-planned when the target's step changes
        (erosion); returns their number."""
        left, n = dt, 0
        while left > 1e-12 * dt:
            h = left / self._substeps(left)
            self.target.advance(h, node_force)
            left -= h
            n += 1
        return n

    def _account(self, s, dt):
        c, t = s.contact, self.solver.state.t
        f = total_force(c.node_force)
        s.force_balance_N = max(s.force_balance_N, float(np.abs(total_force(c.particle_force) + f).max()))
        s.impulse += 0.5 * dt * (s.force + f)
        s.force = f
        s.dt = dt
        s.pair_evaluations += self.solver.pairs
        fn = -float(f @ self.target.normal)
        if s.first_contact_s is None and fn > 0:
            s.first_contact_s = t
        if fn > s.peak_force_N:
            s.peak_force_N, s.peak_force_time_s = fn, t


@njit(cache=True)
def total_force(f) -> np.ndarray:
    """The sum of the per-point forces f (n, 3) [N], row by row: numpy's own order for
    ``f.sum(axis=0)`` (the same bits), at about a twentieth of its time (numpy reduces the
    three-number rows one at a time through its general loop: 0.35 ms for 15 872 particles,
    twice a step)."""
    a = 0.0
    b = 0.0
    c = 0.0
    for i in range(f.shape[0]):
        a += f[i, 0]
        b += f[i, 1]
        c += f[i, 2]
    return np.array([a, b, c])
