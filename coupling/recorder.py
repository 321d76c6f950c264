"""The run's recorder: history rows, peaks and the schedules of field snapshots and VTK frames.

A history row (one per ``time.output_interval``) holds the contact force and impulse along the
target normal, the energies of both sides and the contact's, the energy error of the whole
balance

    E0 = KE_bird + IE_bird + KE_target + IE_target + D_target + E_contact,
    E_contact = -(W_bird + W_target),

(E_contact the work the contact forces did on both sides: stored in the penalty springs and
dissipated by the contact damper; W_target as the target's step accounts it), the total momentum
of bird and target (conserved for a free-free target), the bird's kinematics [Pernas2020] and the
target's sensors. Field snapshots (``target.fields``) and VTU frames (``time.vtk_interval``, in
``vtk/``) keep their own schedules; a run without VTU output that is to be reported keeps
2 x ``report.frames`` frames in ``snapshots/`` instead. A run stopped early writes its last state
beside the history.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .build import frame
from .config import CaseConfig
from .outputs import History, VTKSeries, particle_fields, write_field
from .scheme import CouplingState
from .target import Target

COLUMNS = ["time_s", "contact_force_N", "impulse_Ns", "kinetic_energy_J", "internal_energy_J",
           "target_kinetic_energy_J", "target_internal_energy_J", "contact_energy_J", "energy_error",
           "momentum_x_Ns", "momentum_y_Ns", "momentum_z_Ns", "contact_particles",
           "bird_momentum_Ns", "target_momentum_Ns", "back_end_velocity_m_s", "spread_diameter_m",
           "dt_s"]


def bird_readings(solver, target, direction):
    """The bird's kinematics [Pernas2020]: the velocity of its back end along the flight direction
    and the diameter of the sheet it spreads into along the target (particles within 2h of the
    face plane, on its front side)."""
    st = solver.state
    rear = solver.rear[st.ids]
    rel = st.x - target.centre
    gap = rel @ target.normal
    on_face = (gap < 2.0 * solver.h) & (gap > -solver.h)
    radial = np.linalg.norm(rel[on_face] - np.outer(gap[on_face], target.normal), axis=1)
    return dict(back_end_velocity_m_s=float((st.v[rear] @ direction).mean()),
                spread_diameter_m=2.0 * float(radial.max()) if on_face.any() else 0.0)


class Peaks:
    """Largest absolute value of every history column and the time it occurred."""

    def __init__(self):
        self.value, self.time = {}, {}

    def add(self, row):
        for k, v in row.items():
            if k != "time_s" and abs(v) > abs(self.value.get(k, 0.0)):
                self.value[k], self.time[k] = float(v), float(row["time_s"])


class Recorder:
    """Writes the outputs of a run under ``out`` as it goes: ``history.csv``, ``fields/`` and
    ``vtk/``; keeps the peaks and the worst energy error."""

    def __init__(self, out: Path, cfg: CaseConfig, solver, target: Target, snapshots: bool = False):
        self.out, self.cfg, self.solver, self.target = Path(out), cfg, solver, target
        self.history = History(self.out / "history.csv", COLUMNS + [c for c in target.columns if c not in COLUMNS])
        self.vtk, self.vtk_interval = None, cfg.time.vtk_interval
        if self.vtk_interval > 0:
            self.vtk = (VTKSeries(self.out / "vtk", "particles"), VTKSeries(self.out / "vtk", "target"))
        elif snapshots:  # the report's frames of a run without VTU output: 2 per rendered frame
            self.vtk_interval = cfg.time.end / (2 * cfg.report.frames)
            self.vtk = (VTKSeries(self.out / "snapshots", "particles"), VTKSeries(self.out / "snapshots", "target"))
        self.e0 = solver.state.kinetic_energy()
        self.flight = frame(target, cfg.projectile.angle_deg)[0]
        self.peaks = Peaks()
        self.energy_error = 0.0                              # worst |error| over the rows
        self.next_row, self.next_vtk = 0.0, 0.0
        self.next_field = {name: 0.0 for name in cfg.target.fields}

    def record(self, s: CouplingState) -> None:
        """One history row now."""
        row = self._row(s)
        self.energy_error = max(self.energy_error, abs(row["energy_error"]))
        self.peaks.add(row)
        self.history.add(row)
        self.next_row += self.cfg.time.output_interval

    def after_step(self, s: CouplingState) -> None:
        """The outputs due at the end of a step: a history row (after checking the target is
        still finite), field snapshots, VTU frames."""
        t = self.solver.state.t
        if t >= self.next_row - 1e-15:
            self.target.check(t)
            self.record(s)
        for name, spec in self.cfg.target.fields.items():
            if t >= self.next_field[name] - 1e-15:
                k = int(round(self.next_field[name] / spec["interval"]))
                write_field(self.out / "fields" / f"{name}_{k:05d}.csv", t, *self.target.field(spec))
                self.next_field[name] += spec["interval"]
        if self.vtk is not None and t >= self.next_vtk - 1e-15:
            self._frame(*self.vtk)
            self.next_vtk += self.vtk_interval

    def last_state(self) -> None:
        """The state where a run stopped early: ``last_state_00000.vtu`` (particles, non-finite
        values as 0) and ``last_state_target_00000.vtu``."""
        self._frame(VTKSeries(self.out, "last_state"), VTKSeries(self.out, "last_state_target"), finite=True)

    def close(self, s: CouplingState, completed: bool) -> None:
        """A last row at the end time of a completed run (when the schedule did not fall on it)."""
        if completed and self.history.rows[-1][0] < self.solver.state.t:
            self.record(s)
        self.history.close()

    def _frame(self, particles: VTKSeries, target: VTKSeries, finite=False):
        st = self.solver.state
        clean = np.nan_to_num if finite else (lambda a: a)
        particles.write(st.t, clean(st.x), particle_fields(st))
        points, cells, data = self.target.vtk()
        target.write(st.t, points, {k: clean(v) for k, v in data.items()}, cells)

    def _row(self, s):
        st, target, flight = self.solver.state, self.target, self.flight
        n_hat = target.normal
        ke, ie = st.kinetic_energy(), st.internal_energy()
        et = target.energies()
        e_contact = -(st.external_work + target.received_work())
        err = (ke + ie + et["kinetic_J"] + et["internal_J"] + et["dissipated_J"] + e_contact - self.e0) / self.e0
        mom_bird, mom_target = st.momentum(), target.momentum()
        mom = mom_bird + mom_target
        row = dict(time_s=st.t, contact_force_N=-float(s.force @ n_hat), impulse_Ns=-float(s.impulse @ n_hat),
                   kinetic_energy_J=ke, internal_energy_J=ie, target_kinetic_energy_J=et["kinetic_J"],
                   target_internal_energy_J=et["internal_J"], contact_energy_J=e_contact,
                   energy_error=err, momentum_x_Ns=float(mom[0]), momentum_y_Ns=float(mom[1]),
                   momentum_z_Ns=float(mom[2]), bird_momentum_Ns=float(mom_bird @ flight),
                   target_momentum_Ns=float(mom_target @ flight),
                   contact_particles=int((s.contact.face >= 0).sum()), dt_s=s.dt)
        row.update(bird_readings(self.solver, target, flight))
        row.update(target.readings(s.contact, st, self.solver.h))
        return row
