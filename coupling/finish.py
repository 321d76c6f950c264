"""The end of a run: the target's relaxation phase, its own figures, and ``summary.json``.

The summary puts the run's figures next to the rigid-target theory (``theory``): the impulse
against m u0 (sin of the impact angle for an oblique impact), the mid-pulse force against
rho0 A u0^2, the pulse duration against L/u0 and the Hugoniot pressures; then the peaks of every
history column, the run's status, timings and provenance (version, inputs hash, inputs).
"""
from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

import numpy as np

from . import theory
from .config import inputs_hash
from .outputs import write_json, write_lines

if TYPE_CHECKING:
    from .run import Run

VERSION = "0.1.0"


def finish(run: "Run", status: str, message: str, stepping_s: float, t_start: float) -> dict:
    """Relax the target after a completed run, write ``summary.json`` and return the summary;
    ``t_start`` is the run's start on ``time.perf_counter``."""
    relaxed = {}
    if status == "completed":
        relaxed, lines = run.target.relax()
        if lines is not None:
            write_lines(run.out / "residual_deflection.csv", lines)
    st, s = run.solver.state, run.state
    summary = summarise(run)
    summary.update(status=status, message=message, pair_evaluations=s.pair_evaluations,
                   target_steps=s.target_steps, compile_time_s=run.compile_s, stepping_time_s=stepping_s,
                   time_split_s=s.time_split_s, wall_time_s=time.perf_counter() - t_start,
                   particle_steps_per_s=st.n * st.step / stepping_s if stepping_s > 0 else float("nan"),
                   contact_thickness_m=run.d0, **relaxed)
    summary.update(run.target.figures())
    write_json(run.out / "summary.json", summary)
    return summary


def summarise(run: "Run") -> dict:
    """The summary dictionary: figures of the run next to the rigid-target theory."""
    cfg, st, s, info = run.cfg, run.solver.state, run.state, run.info
    p, g = cfg.projectile, cfg.projectile.geometry
    hist = run.recorder.history
    u0 = p.velocity
    m_total = float(st.m.sum())
    sin_a = math.sin(math.radians(p.angle_deg))
    t = hist.column("time_s")
    imp = hist.column("impulse_Ns")
    t_d = info["length_m"] / u0
    t0 = s.first_contact_s if s.first_contact_s is not None else 0.0
    # mid-pulse force: the mean over the middle fifth of the theoretical pulse, from the impulse
    # (the instantaneous particle-face force chatters at the particle scale)
    window = np.interp([t0 + 0.4 * t_d, t0 + 0.6 * t_d], t, imp)
    mid_force = float(window[1] - window[0]) / (0.2 * t_d) if t[-1] >= t0 + 0.6 * t_d else float("nan")
    done = np.nonzero(imp >= 0.99 * imp[-1])[0] if imp[-1] > 0 else []
    stag = theory.stagnation_force(g.density, info["diameter_m"], u0)
    normal_impulse = -float(s.impulse @ run.target.normal)
    return dict(
        case=cfg.name, study=cfg.study, particles=st.n, steps=st.step, time_end_s=st.t,
        velocity_m_s=u0, angle_deg=p.angle_deg, mass_kg=m_total, momentum_Ns=m_total * u0,
        impulse_Ns=normal_impulse, impulse_vector_Ns=s.impulse.tolist(),
        impulse_ratio=normal_impulse / (m_total * u0 * sin_a),
        peak_force_N=s.peak_force_N, peak_force_time_s=s.peak_force_time_s,
        mid_pulse_force_N=mid_force, stagnation_force_theory_N=stag, mid_pulse_force_ratio=mid_force / stag,
        first_contact_s=t0, duration_theory_s=t_d,
        duration_s=float(t[done[0]] - t0) if len(done) else float("nan"),
        hugoniot_pressure_theory_Pa=theory.hugoniot_pressure_water(g.density, u0),
        hugoniot_pressure_eos_Pa=theory.hugoniot_pressure_eos(p.eos, g.density, u0, p.numerics.tension_cutoff),
        stagnation_pressure_theory_Pa=0.5 * g.density * u0 ** 2,
        peaks=run.recorder.peaks.value, peak_times_s=run.recorder.peaks.time,
        lateral_momentum_ratio=float(np.hypot(*st.momentum()[:2]) / (m_total * u0)),
        contact_force_balance_N=s.force_balance_N, energy_error=run.recorder.energy_error,
        final_energy_error=float(hist.column("energy_error")[-1]),
        bird=info, smoothing_length_m=run.solver.h,
        sound_speed_m_s=run.solver.c0, version=VERSION, inputs_hash=inputs_hash(run.raw), inputs=run.raw)


def started(run: "Run") -> dict:
    """The summary a run writes before its first step: status "running" and what it runs."""
    return dict(case=run.cfg.name, study=run.cfg.study, status="running", message="", version=VERSION,
                inputs_hash=inputs_hash(run.raw), inputs=run.raw)
