"""Time integration of the SPH bird: kick-drift-kick leapfrog with one force evaluation per step.

    v^{n+1/2} = v^n + dt/2 a^n,   x^{n+1} = x^n + dt v^{n+1/2},
    rho, e, s advanced with their rates at n,
    a^{n+1} = a(x^{n+1}, v^{n+1/2} + dt/2 a^n, ...) + f_ext^{n+1} / m,   v^{n+1} = v^{n+1/2} + dt/2 a^{n+1}.

The external (contact) force enters between ``drift`` and ``kick``, which is how a partitioned
coupling loop drives it. Stable step (Monaghan 1992): dt = min(cfl h / max(c_eff + |v|),
0.25 sqrt(h / max|a|)), with c_eff^2 = c^2 + 4 G / (3 rho) for an elastic-plastic bird.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numba
import numpy as np
from numba import njit, prange

from . import kernels, leapfrog
from .eos import pressure_sound
from .interactions import (BATCH, BUF_WIDTH, C, FLUID_BUF_WIDTH, FLUID_OUT_WIDTH, FLUID_REC_WIDTH, IRHO,
                           OUT_WIDTH, PR2, REC_WIDTH, RHO, S, SCRATCH_ROWS, V, VOL, interact, pair_params)
from .neighbours import cell_sort, half_lists
from .renewal import REACH, boxes, spread, unlisted_pair_within
from .state import ParticleState
from .strength import FLUID, IEPH, update_deviatoric

MAX_ROWS = 50_000_000  # grid rows (ny nz) of the cell list
SKIN = 0.3             # Verlet-list skin [h]: lists hold the pairs within 2.3 h


BYTES_PER_PARTICLE = 2000  # measured 1.2 kB (peak RSS, 2 000 against 32 000 particles), with margin


def memory_estimate(n: int) -> float:
    """Memory [bytes] a bird of ``n`` particles needs: state, neighbour lists, worker buffers."""
    return float(n) * BYTES_PER_PARTICLE + 300e6  # + the interpreter, numba and the libraries


class Divergence(RuntimeError):
    """The run produced NaN or lost particles; the state at the failure is kept by the caller."""


@dataclass(frozen=True)
class Numerics:
    """SPH numerical parameters.

    kernel: "cubic_spline" or "wendland_c2"; hdx: h / particle spacing; alpha, beta: Monaghan
    artificial viscosity; delta: density-diffusion coefficient; artificial_stress: Monaghan 2000
    epsilon; tension_cutoff [Pa]: lowest pressure (<= 0); cfl: Courant number; density_floor:
    the lowest density as a fraction of the initial one. A particle torn from its neighbours at
    high relative speed sees the continuity equation drive its density to zero within a few steps;
    below the floor it is fragmented material whose pressure sits at the cut-off anyway, so it is
    held there (the floor must lie below the density at which the EOS reaches the cut-off).
    """
    kernel: str = "cubic_spline"
    hdx: float = 1.2
    alpha: float = 0.5
    beta: float = 1.0
    delta: float = 0.1
    artificial_stress: float = 0.2
    tension_cutoff: float = 0.0
    cfl: float = 0.3
    density_floor: float = 0.5

    def __post_init__(self):
        kernels.kernel_id(self.kernel)
        checks = (("hdx", self.hdx > 0.5, "(dimensionless)", "a value above 0.5"),
                  ("alpha", self.alpha >= 0, "(dimensionless)", ">= 0"),
                  ("beta", self.beta >= 0, "(dimensionless)", ">= 0"),
                  ("delta", self.delta >= 0, "(dimensionless)", ">= 0"),
                  ("artificial_stress", self.artificial_stress >= 0, "(dimensionless)", ">= 0"),
                  ("tension_cutoff", self.tension_cutoff <= 0, "Pa", "a value <= 0"),
                  ("cfl", 0 < self.cfl <= 1, "(dimensionless)", "a Courant number in (0, 1]"),
                  ("density_floor", 0 < self.density_floor < 1, "(fraction of the initial density)",
                   "a value in (0, 1)"))
        for name, ok, unit, what in checks:
            if not ok:
                raise ValueError(f"projectile.numerics.{name} = {getattr(self, name)!r} {unit}: expected {what}")


@njit(parallel=True, cache=True)
def pack(fields, eos, p_cut, rec, p, c):
    """Pressure and sound speed (into ``p``, ``c``) from the EOS (``eos`` = (id, params); P held
    at the tension cut-off ``p_cut``) of the particles' ``fields`` = (v, m, rho, e, s), and each
    particle's record for the pair loop (``interactions``: v, rho, P/rho^2, c, m/rho, 1/rho and,
    for a bird with strength, whose records are REC_WIDTH wide, s/rho^2). (Arrays a prange loop
    writes are passed on their own, not in a tuple: docs/architecture.md, "Numba kernels".)"""
    v, m, rho, e, s = fields
    eos_id, eos_params = eos
    strength = rec.shape[1] == REC_WIDTH
    for i in prange(v.shape[0]):
        P, ci = pressure_sound(eos_id, eos_params, rho[i], e[i])
        if P < p_cut:
            P = p_cut
        p[i] = P
        c[i] = ci
        irho = 1.0 / rho[i]
        ir2 = irho * irho
        for d in range(3):
            rec[i, V + d] = v[i, d]
        rec[i, RHO] = rho[i]
        rec[i, PR2] = P * ir2
        rec[i, C] = ci
        rec[i, VOL] = m[i] * irho
        rec[i, IRHO] = irho
        if strength:
            for k in range(6):
                rec[i, S + k] = s[i, k] * ir2


@njit(cache=True)
def first_bad(x, v, rho, centre, radius):
    """Index of the first particle that is not finite or is farther than ``radius``; -1 if none."""
    r2 = radius * radius
    for i in range(x.shape[0]):
        d2 = 0.0
        for k in range(3):
            if not (math.isfinite(x[i, k]) and math.isfinite(v[i, k])):
                return i
            d2 += (x[i, k] - centre[k]) ** 2
        if not math.isfinite(rho[i]) or rho[i] <= 0.0 or d2 > r2:
            return i
    return -1


@njit(cache=True)
def max_signal(c, v, a, rho, shear, c0):
    """max(c_eff + |v|) [m/s] and max |a| [m/s^2]; c_eff^2 = max(c^2, c0^2) + 4 G / (3 rho)."""
    speed = 0.0
    amax = 0.0
    for i in range(c.shape[0]):
        c2 = max(c[i] * c[i], c0 * c0) + 4.0 * shear / (3.0 * rho[i])
        speed = max(speed, math.sqrt(c2) + math.sqrt(v[i, 0] ** 2 + v[i, 1] ** 2 + v[i, 2] ** 2))
        amax = max(amax, math.sqrt(a[i, 0] ** 2 + a[i, 1] ** 2 + a[i, 2] ** 2))
    return speed, amax


class SPHSolver:
    """Advances a ``ParticleState`` of one bird with a given EOS, strength model and numerics."""

    def __init__(self, state: ParticleState, eos, strength, numerics: Numerics, spacing: float,
                 lost_radius: float):
        self.state = state
        self.eos_id, self.eos_params = eos.eos_id, eos.params()
        self.c0 = pressure_sound(self.eos_id, self.eos_params, eos.rho0, 0.0)[1]
        self.strength_id, self.strength_params = strength.model_id, strength.params()
        self.num = numerics
        self.kid = kernels.kernel_id(numerics.kernel)
        self.spacing = spacing
        self.h = numerics.hdx * spacing
        # Verlet lists of reach rc = (2 + SKIN) h, built from cubic cells rc/2 wide (rc spans
        # two cells each way), renewed once the particles have moved towards each other by the skin
        self.skin = SKIN * self.h
        self.rc = 2.0 * self.h + self.skin
        self.reach = (2, 2)
        self.cell = np.full(3, 0.5 * self.rc)
        self._x_ref = np.empty_like(state.x)       # positions at the last list build
        self._boxes = None                          # their boxes (``renewal``), None: sparse grid
        self._cur, self._dev = np.empty_like(state.x), np.empty(state.n)    # its work space
        self._identity = np.arange(state.n)       # the permutation between builds
        self._lists = np.zeros((state.n, 64), np.int32)
        self._count = np.zeros(state.n, np.int64)
        self._inner = np.zeros(state.n, np.int64)
        self.rebuilds = 0
        self.w_dp = kernels.w(self.kid, spacing, self.h)
        self._pair_params = pair_params(self.h, self.kid, numerics.alpha, numerics.beta,
                                        self.strength_params[0] if self.strength_id == FLUID else 0.0, self.w_dp)
        self.lost_radius = lost_radius
        self.centre = state.x.mean(axis=0)
        self.rho_floor = numerics.density_floor * float(state.rho.min())
        p_floor = pressure_sound(self.eos_id, self.eos_params, self.rho_floor, 0.0)[0]
        if p_floor > numerics.tension_cutoff:
            raise ValueError(f"projectile.numerics.density_floor = {numerics.density_floor}: the EOS "
                             f"pressure there ({p_floor:.4g} Pa) is above the tension cut-off "
                             f"({numerics.tension_cutoff:.4g} Pa); expected a lower floor")
        self.pairs = 0
        self._strong = strong = self.strength_id == IEPH    # a deviatoric stress in the pair loop
        self._out = np.zeros((state.n, OUT_WIDTH if strong else FLUID_OUT_WIDTH))
        self._rec = np.zeros((state.n, REC_WIDTH if strong else FLUID_REC_WIDTH))
        workers = numba.get_num_threads()
        self._bufs = np.zeros((workers, state.n, BUF_WIDTH if strong else FLUID_BUF_WIDTH))
        self._scratch = np.zeros((workers, SCRATCH_ROWS * BATCH))
        self._x_old = np.empty_like(state.x)
        self._a_other = np.empty_like(state.x)
        self.evaluate()

    # -- rates ---------------------------------------------------------------------------------
    def evaluate(self):
        """Compute a, drho/dt, de/dt and grad v at the current state; first re-sort by cell and
        rebuild the neighbour lists if the particles have moved by half the skin. Returns the
        permutation applied (the identity between rebuilds)."""
        st = self.state
        self.check()
        if self.rebuilds == 0 or self._lists_expired():
            perm = self._rebuild()
        else:
            perm = self._identity
        pack((st.v, st.m, st.rho, st.e, st.s), (self.eos_id, self.eos_params), self.num.tension_cutoff, self._rec,
             st.p, st.c)
        t0 = time.perf_counter()
        self.pairs = interact(self._rec, st.x, (self._lists, self._count, self._inner), self._pair_params,
                              self.num.delta * self.h * self.c0 if self.num.delta > 0 else None,
                              self.num.artificial_stress if self.num.artificial_stress > 0 else None,
                              self._bufs, self._scratch, self._out)
        self.last_pair_time = time.perf_counter() - t0
        out = self._out
        st.drho, st.de = out[:, 0], out[:, 4]           # views, valid until the next call
        if self._strong:
            st.gradv = out[:, 5:14]                     # (else not computed: zeros)
        leapfrog.accelerations(out, st.f_ext, st.m, st.a)
        return perm

    def _lists_expired(self):
        """Whether a pair not in the lists has come within 2h (``renewal``: the global bound, then
        the box bound and the exact test where it is open)."""
        st = self.state
        s = spread(st.x, self._x_ref)
        if 2.0 * s <= self.skin:
            return False
        if self._boxes is None or 2.0 * s >= REACH * self.rc - 2.0 * self.h:
            return True
        boxes_, mu, rad, bbox = self._boxes
        return unlisted_pair_within(st.x, boxes_, self.h, self.rc, self._cur, self._dev, mu, rad, bbox)

    def _rebuild(self):
        """Sort the particles by cell and build the half lists of reach 2h + skin."""
        st = self.state
        perm, start, cc, nx, ny, nz, _, dense = cell_sort(st.x, self.cell, MAX_ROWS)
        if len(perm) != st.n:
            raise Divergence(f"particles spread over more than {MAX_ROWS} rows of cells of {self.cell[1]:.3g} m "
                             f"at t = {st.t:.6g} s")
        st.permute(perm)
        while True:     # pairs built closer than 2h - skin stay within 2h until the next renewal
            largest = half_lists(st.x, (start, dense, cc, nx, ny, nz), self.reach, (self.rc, 2.0 * self.h - self.skin),
                                 16 * numba.get_num_threads(), self._lists, self._count, self._inner)
            if largest <= self._lists.shape[1]:
                break
            self._lists = np.zeros((st.n, int(1.25 * largest) + 8), np.int32)
        self._x_ref[:] = st.x
        self._boxes = None
        if dense:       # boxes of 2 x 2 x 2 cells (rc wide) for the renewal test
            boxes_ = boxes(cc, nx, ny, nz, st.x, self.h, self.rc)
            nbox = len(boxes_[0]) - 1
            self._boxes = (boxes_, np.empty((nbox, 3)), np.empty(nbox), np.empty((nbox, 6)))
        self.rebuilds += 1
        return perm

    def check(self):
        st = self.state
        bad = first_bad(st.x, st.v, st.rho, self.centre, self.lost_radius)
        if bad >= 0:
            what = ("non-finite values" if not np.all(np.isfinite(st.x[bad]))
                    or not np.all(np.isfinite(st.v[bad])) or not np.isfinite(st.rho[bad])
                    else "a particle beyond the lost-particle radius "
                    f"({self.lost_radius:.3g} m)" if st.rho[bad] > 0 else "a non-positive density")
            raise Divergence(f"SPH diverged at t = {st.t:.6g} s, step {st.step}: {what} "
                             f"(particle {st.ids[bad]})")

    # -- stepping ------------------------------------------------------------------------------
    def stable_dt(self):
        st = self.state
        shear = self.strength_params[0] if self.strength_id == IEPH else 0.0
        speed, amax = max_signal(st.c, st.v, st.a, st.rho, shear, self.c0)
        dt = self.num.cfl * self.h / speed
        if amax > 0:
            dt = min(dt, 0.25 * math.sqrt(self.h / amax))
        return dt

    def drift(self, dt):
        """First half kick, drift, and the density / energy / stress update; leaves the predicted
        velocity v^{n+1/2} + dt/2 a^n in ``state.v`` for the force evaluation."""
        st = self.state
        leapfrog.drift(st.x, st.v, st.a, st.rho, st.drho, st.e, st.de, dt, self._x_old, self.rho_floor)
        update_deviatoric(self.strength_id, self.strength_params, st.gradv, dt, st.s, st.eps_p)
        st.t += dt
        st.step += 1

    def kick(self, dt, f_ext=None):
        """Evaluate forces at the new positions with the external force ``f_ext`` (n, 3) [N] (in the
        particle order of ``drift``) and complete the step. Accumulates the external work
        (trapezoidal rule, exact for a linear penalty spring)."""
        st = self.state
        f_new = np.zeros_like(st.x) if f_ext is None else np.ascontiguousarray(f_ext, dtype=float)
        st.external_work += leapfrog.trapezoid_work(st.f_ext, f_new, st.x, self._x_old)
        st.f_ext = f_new
        a_old = st.a
        st.a, self._a_other = self._a_other, a_old  # evaluate writes the new a in place
        perm = self.evaluate()
        leapfrog.finish_kick(st.v, st.a, a_old, perm, dt)


def warmup(eos, strength, numerics: Numerics):
    """Compile (or load from numba's cache) every kernel a run will call, on a tiny block, so that
    a run can report its compile time apart from its stepping time. Returns the seconds spent."""
    t0 = time.perf_counter()
    dx = 0.01
    g = (np.arange(3) + 0.5) * dx
    x = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T.copy()
    n = len(x)
    st = ParticleState(x=x, v=np.zeros_like(x), m=np.full(n, eos.rho0 * dx ** 3), rho=np.full(n, eos.rho0))
    s = SPHSolver(st, eos, strength, numerics, dx, lost_radius=1.0)
    dt = s.stable_dt()
    s.drift(dt)
    s.kick(dt, np.zeros_like(x))
    return time.perf_counter() - t0
