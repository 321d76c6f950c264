"""The explicit step of the structure: the state and how it advances.

    M a + C v + f_int(u) = f_ext,   C = alpha M + beta K,   f_int = K u + sum_c f_c(u, v)

M the row-sum lumped mass, K the linear-elastic stiffness of the elastic regions plus ties and
springs, f_c the internal-force contributors (nonlinear regions, issue 4), stepped by velocity
Verlet (``kernels.py``). The stable step is estimated from the operators (``stable_step.py``:
the largest eigenvalue of M^-1 K by Lanczos, with damping, and the contributors' own steps),
times ``safety``.

Two ways to advance: ``step(dt, f)`` holds f over the step (impulse f dt); the two-phase
``predict(dt)`` (half kick with the last step's forces, drift) + ``correct(dt, f_new)`` (internal
force at the new displacement, half kick with f_new) gives the impulse dt (f_n + f_{n+1}) / 2, the
one a leapfrog SPH bird receives for the same contact forces. For constant f both are the same.
Rayleigh beta acts on the linear K only (not on contributors); alpha acts on all the mass.
With selective mass scaling on (``mass_scaling.py``) the kernels take the acceleration
M_s^-1 (f_ext - f_int) this module solves for.

``ExplicitStepping`` is a mixin of ``structure.Structure`` (whose ``model.py`` assembles the
operators and boundary conditions once); it uses the host's ``K``, ``K_blocks`` and
``matrix_free`` (the step's K in two parts), ``mass``, ``minv``, ``free``,
``node_mass``, ``damping``, ``safety``, ``contributors``, ``mass_scaling``, ``n_nodes``, ``X``,
``_after_step`` and the energy account's ``work``, ``_fK``, ``_fK_prev``, ``_wK``, ``_wK0``,
``_stored_K``, ``kinetic_energy`` and ``_reset_account`` (``accounting.py``).

Units: SI. Node arrays are (n_nodes, 3); ``x = X + u``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from . import kernels
from .stable_step import critical_step

_NO_ACC = np.empty(0)    # "no precomputed acceleration" for the step kernels

class ForceContributor(Protocol):
    """An internal-force term (e.g. a nonlinear region, issue 4).

    ``add_force(u, v, dt, f_int)`` adds its nodal internal forces (flat, 3 n_nodes) into
    ``f_int`` given displacement ``u`` and velocity ``v`` (flat); ``energy()`` returns the work
    done on it [J] (stored + dissipated); ``stable_dt()`` its own critical step [s] (or
    ``inf``). Optional: ``dissipation()`` [J], the dissipated part of ``energy()`` (plastic +
    viscous work; absent means 0, all stored)."""

    def add_force(self, u, v, dt, f_int) -> None: ...

    def energy(self) -> float: ...

    def stable_dt(self) -> float: ...

    # optional: def dissipation(self) -> float: ...


@dataclass
class StructureState:
    """The stepped state, flat over the 3 n_nodes DOFs: displacement ``u`` [m], velocity ``v``
    [m/s], internal and external nodal forces ``f_int``, ``f_ext`` [N] (f_int of the current
    u and v), the acceleration ``acc`` [m/s^2] a selective mass scaling solves for, and the time
    [s]."""
    u: np.ndarray
    v: np.ndarray
    f_int: np.ndarray
    f_ext: np.ndarray
    acc: np.ndarray
    time: float = 0.0

    @classmethod
    def at_rest(cls, n_nodes: int) -> "StructureState":
        return cls(*(np.zeros(3 * n_nodes) for _ in range(5)))


class ExplicitStepping:
    """State, stable step and velocity-Verlet stepping of ``Structure`` (module docstring)."""

    # -- state ------------------------------------------------------------------------
    def reset(self):
        self.state = StructureState.at_rest(self.n_nodes)
        self._x_mf = np.zeros(3 * self.n_nodes)    # u + beta v for the matrix-free product
        self._dt_stable = None
        self._pending = None             # dt of a predict() awaiting its correct()
        self._reset_account()            # works, beta-work state, removed kinetic energy

    @property
    def time(self) -> float:
        """The structure's time [s]."""
        return self.state.time

    @property
    def u(self) -> np.ndarray:
        """Displacement (n_nodes, 3) [m] (a view: writing into it changes the state)."""
        return self.state.u.reshape(-1, 3)

    @property
    def v(self) -> np.ndarray:
        """Velocity (n_nodes, 3) [m/s] at the current time."""
        return self.state.v.reshape(-1, 3)

    @property
    def x(self) -> np.ndarray:
        """Current positions X + u (n_nodes, 3) [m]."""
        return self.X + self.u

    def set_state(self, u=None, v=None):
        """Set displacement and/or velocity (n_nodes, 3); fixed DOFs are zeroed."""
        self._no_pending("set_state")
        e_old = self._stored_K(self.state.u) if self.damping.beta != 0.0 else 0.0
        if u is not None:
            self.state.u[:] = np.asarray(u, float).ravel() * self.free
        if v is not None:
            self.state.v[:] = np.asarray(v, float).ravel() * self.free
        if self.damping.beta != 0.0:             # a set state is no work: beta work unchanged
            self._wK0 += self._stored_K(self.state.u) - e_old
        self._update_internal_force(0.0)

    def add_after_step(self, hook) -> None:
        """Call ``hook()`` (no arguments) at the end of every ``step`` and ``correct``, e.g.
        ``Erosion.update``; hooks run in the order they were added."""
        if not callable(hook):
            raise ValueError(f"structure.after_step = {hook!r}: expected a callable")
        self._after_step.append(hook)

    # -- stepping ---------------------------------------------------------------------
    def stable_dt(self) -> float:
        """Stable time step [s] from the operators (``stable_step.critical_step`` times
        ``safety``), cached until ``invalidate_stable_dt`` (or a mass change); ``inf`` with no
        stiffness at all."""
        if self._dt_stable is None:
            dt, w = critical_step(self.K, self.mass, self.free, self.damping, self.contributors,
                                  self.mass_scaling, self.node_mass)
            self._dt_stable = self.safety * dt
            self.omega_max = w
        return self._dt_stable

    def invalidate_stable_dt(self) -> None:
        """Drop the cached stable step: the next ``stable_dt()`` re-estimates it (e.g. after
        large compression, erosion, a mass change)."""
        self._dt_stable = None

    def refresh_stable_dt(self) -> float:
        """Re-estimate the stable step now and return it [s]."""
        self._dt_stable = None
        return self.stable_dt()

    def _update_internal_force(self, dt):
        """f_int = K (u + beta v) + contributors: one matvec of K's 3 x 3 blocks and the
        matrix-free product of the elastic Hex2 regions, into the state's buffer."""
        b = self.damping.beta
        self.K_blocks.product(self.state.u, self.state.v, b, self.state.f_int)
        if self.matrix_free is not None:
            x = self.state.u
            if b != 0.0:
                x = self._x_mf
                np.multiply(self.state.v, b, out=x)
                x += self.state.u
            self.matrix_free.add_product(x, self.state.f_int)
        if b != 0.0:
            self._fK, self._fK_prev = self._fK_prev, self._fK
            self._fK[:] = self.state.f_int
        for c in self.contributors:
            c.add_force(self.state.u, self.state.v, dt, self.state.f_int)

    def _check_dt(self, dt):
        dts = self.stable_dt()
        if not dt > 0 or dt > dts * (1 + 1e-9):
            raise ValueError(f"time.dt = {dt:.4g} s: expected 0 < dt <= {dts:.4g} s, the stable "
                             "step of the structure")

    def _set_fext(self, f_ext):
        if f_ext is None:
            self.state.f_ext[:] = 0.0
            return
        fe = np.asarray(f_ext, dtype=np.float64)
        if fe.shape != (self.n_nodes, 3):
            raise ValueError(f"f_ext: shape {fe.shape}, expected ({self.n_nodes}, 3) "
                             "nodal forces in N")
        self.state.f_ext[:] = fe.ravel()

    def _no_pending(self, what):
        if self._pending is not None:
            raise ValueError(f"structure.{what}: a predict(dt) is waiting for its correct(dt, "
                             "f_ext), expected correct first")

    def _new_force_and_kick(self, dt, wext):
        self._update_internal_force(dt)
        if self.damping.beta != 0.0:
            self._wK += 0.5 * dt * float((self._fK_prev + self._fK) @ self.state.v)
        alpha = self.damping.alpha
        if self.mass_scaling is not None and alpha != 0.0:   # mass-damping work alpha v.M_s v dt
            self.work[kernels.DAMPING_WORK] += 2.0 * alpha * dt * self.kinetic_energy()
        kernels.corrector(self.state.v, self.state.f_ext, self.state.f_int, self.minv, self.free, alpha, dt,
                          self.mass, self.work, wext, self._acceleration())
        for hook in self._after_step:
            hook()

    def _acceleration(self):
        """M_s^-1 (f_ext - f_int) into the buffer with selective mass scaling on; without it an
        empty array (the kernels then use the lumped ``minv``)."""
        if self.mass_scaling is None:
            return _NO_ACC
        a = self.state.acc
        np.subtract(self.state.f_ext, self.state.f_int, out=a)
        a *= self.minv
        self.mass_scaling.blend(a, self.node_mass, self.free)
        return a

    def _predictor(self, dt, wext):
        kernels.predictor(self.state.u, self.state.v, self.state.f_ext, self.state.f_int, self.minv, self.free,
                          self.damping.alpha, dt, self.work, wext, self._acceleration())

    def step(self, dt: float, f_ext: np.ndarray | None = None) -> None:
        """Advance by dt [s] under external nodal forces f_ext (n_nodes, 3) [N], held over
        the step (its impulse is f_ext dt), then run the after-step hooks."""
        self._no_pending("step")
        self._check_dt(dt)
        self._set_fext(f_ext)
        self._predictor(dt, 1.0)
        self.state.time += dt
        self._new_force_and_kick(dt, 0.0)

    def predict(self, dt: float) -> None:
        """Phase 1 of the two-phase step: half kick with the forces of the last step (f_ext of
        the last ``step``/``correct``, zero after ``reset``), drift to u_{n+1}; ``x`` and
        ``time`` are then at t + dt, ``v`` at the half step."""
        self._no_pending("predict")
        self._check_dt(dt)
        self._predictor(dt, 0.5)
        self.state.time += dt
        self._pending = dt

    def correct(self, dt: float, f_ext: np.ndarray | None = None) -> None:
        """Phase 2: internal force at u_{n+1}, half kick with the new external force f_ext
        (n_nodes, 3) [N], then the after-step hooks. Impulse over the step: dt (f_n + f_ext)/2;
        external work by the trapezoidal rule."""
        if self._pending is None or dt != self._pending:
            raise ValueError(f"structure.correct: dt = {dt:.4g} s, expected the dt of the "
                             f"preceding predict ({self._pending} s)")
        self._set_fext(f_ext)
        self._pending = None
        self._new_force_and_kick(dt, 0.5)
