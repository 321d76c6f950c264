"""The impact driver: an SPH bird against a target surface, one contact exchange per step.

Each step: the bird drifts (``SPHSolver.drift``), the penalty contact is evaluated against the
target's current surface, the contact force completes the bird's step (``SPHSolver.kick``) and,
equal and opposite, loads the target nodes (``target.advance``; a rigid target ignores them and
reports their sum as its load-cell force). The step is the bird's stable step. A target whose own
stable step is not shorter moves in lockstep (``predict`` before the contact, ``correct`` after),
so that both sides receive the same impulse dt (f^n + f^{n+1}) / 2 every step; a stiffer target
(a thin plate) subcycles it with the contact force held, so the impulses differ within a step by
the half-step lag dt (f^{n+1} - f^n) / 2, which cancels over the impact. A target is any object with ``nodes``, ``velocities``,
``tris``, ``centre``, ``normal``, ``tangent``, ``size``, ``columns``, ``stable_dt()``,
``advance(dt, node_force)``, ``energies()``, ``received_work()``, ``momentum()``, ``vtk()``,
``check(t)`` and ``readings(contact, particles, h)`` (``rigid_wall.RigidWall``, ``fe_target.StructureTarget``).

Energy balance: E0 = KE_bird + IE_bird + KE_target + IE_target + D_target + E_contact, with
E_contact = -(W_bird + W_target) the work the contact forces did on both sides (stored in the
penalty springs and dissipated by the contact damper), W_target as the target's step accounts it.
The total momentum of bird and target is in the history too (conserved for a free-free target). The run writes history.csv, summary.json
and VTU/PVD series as it goes; a diverging run stops with a message and writes its last state.
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from projectile.particles import generate
from projectile.solver import Divergence, SPHSolver, warmup
from projectile.state import ParticleState

from . import theory
from .config import CaseConfig, inputs_hash
from .contact import ContactSurface
from .fe_target import StructureTarget
from .outputs import History, VTKSeries, particle_fields, write_field, write_json, write_lines
from .rigid_wall import RigidWall

VERSION = "0.1.0"
COLUMNS = ["time_s", "contact_force_N", "impulse_Ns", "kinetic_energy_J", "internal_energy_J",
           "target_kinetic_energy_J", "target_internal_energy_J", "contact_energy_J", "energy_error",
           "momentum_x_Ns", "momentum_y_Ns", "momentum_z_Ns", "contact_particles",
           "bird_momentum_Ns", "target_momentum_Ns", "back_end_velocity_m_s", "spread_diameter_m",
           "dt_s"]


def build_target(cfg: CaseConfig):
    t = cfg.target
    if t.kind == "rigid_wall":
        return RigidWall(t.size, t.segment, t.sensor_radius)
    import meshes
    from structure import large_deformation
    from structure.boundary import Fixed, Rayleigh, Spring
    from structure.erosion import Erosion
    from structure.polycarbonate import PlasticKinematic
    from structure.targets import JOINT_STIFFNESS_RIGID, default_materials, default_ties

    from .materials import material

    mesh = meshes.load(t.mesh, **t.mesh_params)
    chosen = {r: material(r, spec) for r, spec in t.materials.items()}
    linear = default_materials(mesh, {r: m for r, m in chosen.items() if isinstance(m, str)})
    mats = linear | {r: m for r, m in chosen.items() if not isinstance(m, str)}
    fixed = [Fixed(f) if isinstance(f, str) else Fixed(f["group"], f.get("components", "xyz")) for f in t.fixed]
    bolts = sorted((g for g in mesh.surfaces if g.startswith("bolt_") and g[5:].isdigit()),
                   key=lambda g: int(g[5:])) if t.bolts else []
    if t.bolts and not bolts:
        raise ValueError(f"target.bolts: mesh '{t.mesh}' has no bolt_<i> groups, expected a mesh with bolt patches")
    springs = [Spring(g, t.bolts["k_normal"], t.bolts["k_shear"]) for g in bolts]
    s, nonlinear = large_deformation.build(mesh, mats, fixed=fixed, springs=springs,
                                           ties=default_ties(mesh, t.joint_stiffness or JOINT_STIFFNESS_RIGID),
                                           damping=Rayleigh(t.rayleigh_alpha, t.rayleigh_beta))
    if t.mass_scaling > 0:
        s.scale_mass(t.mass_scaling, t.mass_scaling_axis, radial=t.mass_scaling_columns == "radial",
                     region=t.mass_scaling_region or None)
    failing = [r for r, c in nonlinear.items() if isinstance(c.material, PlasticKinematic)]
    if len(failing) > 1:
        raise ValueError(f"target.materials: erosion in one region at a time, got {failing}")
    erosion = Erosion(s, nonlinear[failing[0]], attach=True) if failing else None
    return StructureTarget(s, t.impact_face,
                           gauges={k: (v["at"], v["direction"]) for k, v in t.strain_gauges.items()},
                           probes={k: (v["at"], v["direction"]) for k, v in t.probes.items()},
                           reactions={k: (v["group"], v["direction"]) for k, v in t.reactions.items()},
                           gauge_forces={k: (v["gauge"], v["factor"]) for k, v in t.gauge_forces.items()},
                           erosion=erosion, bolts=bolts)


def frame(target, angle_deg):
    """Flight direction d for an impact at ``angle_deg`` to the target plane (90: along -normal)
    and the rotation taking the bird's local frame (flying -z) onto it."""
    a = math.radians(angle_deg)
    n, t1 = target.normal, target.tangent
    d = -math.sin(a) * n + math.cos(a) * t1
    b3 = -d
    b1 = np.cross(np.cross(n, t1), b3)
    b1 /= np.linalg.norm(b1)
    return d, np.column_stack([b1, np.cross(b3, b1), b3])


def aim_point(target, aim):
    """The point the bird is aimed at [m]: the target's impact point moved by ``aim`` = (a, b) in
    its plane; a one-line error when it is off the impact face (the bird would miss)."""
    n, t1 = target.normal, target.tangent
    p = target.centre + aim[0] * t1 + aim[1] * np.cross(n, t1)
    if aim[0] or aim[1]:
        tri = target.nodes[target.tris]                      # (n, 3, 3)
        e1, e2, r = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0], p - tri[:, 0]
        # barycentric coordinates of p projected along n onto each triangle
        d00, d01, d11 = (e1 * e1).sum(1), (e1 * e2).sum(1), (e2 * e2).sum(1)
        rr = r - np.outer(r @ n, n)
        d20, d21 = (rr * e1).sum(1), (rr * e2).sum(1)
        den = d00 * d11 - d01 * d01
        v, w = (d11 * d20 - d01 * d21) / den, (d00 * d21 - d01 * d20) / den
        if not np.any((v >= -1e-9) & (w >= -1e-9) & (v + w <= 1 + 1e-9)):
            raise ValueError(f"projectile.aim = {list(aim)} m: the trajectory misses the target's impact "
                             "face, expected an aim point on it (offsets from its impact point)")
    return p


def place_bird(points, target, angle_deg, clearance, aim=(0.0, 0.0)):
    """Rotate local bird points (nose at the origin, flying -z) onto the trajectory through the
    aim point, and move them back along it until the nearest particle is ``clearance`` off the
    target plane."""
    d, rot = frame(target, angle_deg)
    p = aim_point(target, aim)
    x = points @ rot.T + p
    gap = (x - p) @ target.normal
    return x - (clearance - gap.min()) / math.sin(math.radians(angle_deg)) * d


def build_bird(cfg: CaseConfig, target):
    p = cfg.projectile
    pts, info = generate(p.geometry)
    dx = info["spacing_m"]
    d0 = cfg.contact.thickness * dx
    clearance = p.standoff if p.standoff > 0 else d0 + 0.25 * dx
    if clearance <= d0:
        raise ValueError(f"projectile.standoff = {p.standoff} m: particles would start inside the target "
                         f"(expected more than the contact thickness {d0:.4g} m)")
    x = place_bird(pts, target, p.angle_deg, clearance, p.aim)
    n = len(x)
    v = np.tile(p.velocity * frame(target, p.angle_deg)[0], (n, 1))
    state = ParticleState(x=x, v=v, m=np.full(n, info["particle_mass_kg"]),
                          rho=np.full(n, p.geometry.density))
    lost = 50.0 * max(info["length_m"], target.size) + p.velocity * cfg.time.end * 4
    solver = SPHSolver(state, p.eos, p.strength, p.numerics, dx, lost_radius=lost)
    solver.rear = pts[:, 2] > pts[:, 2].max() - 0.5 * dx  # the back-end layer, by particle id
    return solver, info, d0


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


def warm_contact():
    """Compile (or load from cache) the contact kernels; returns the seconds spent."""
    t0 = time.perf_counter()
    nodes = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    px = np.array([[0.2, 0.2, 0.01]])
    ContactSurface(nodes, np.array([[0, 1, 2]]), 0.05).penalty(px, np.zeros_like(px), np.ones(1),
                                                               np.ones(1), 0.1)
    return time.perf_counter() - t0


class Peaks:
    """Largest absolute value of every history column and the time it occurred."""

    def __init__(self):
        self.value, self.time = {}, {}

    def add(self, row):
        for k, v in row.items():
            if k != "time_s" and abs(v) > abs(self.value.get(k, 0.0)):
                self.value[k], self.time[k] = float(v), float(row["time_s"])


def run_case(cfg: CaseConfig, raw: dict, out: Path, progress=True):
    """Run a case; write its outputs under ``out``; return the summary dictionary."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    p = cfg.projectile
    compile_s = warmup(p.eos, p.strength, p.numerics) + warm_contact()
    target = build_target(cfg)
    solver, info, d0 = build_bird(cfg, target)
    st = solver.state
    dt_stable = solver.stable_dt()
    if cfg.time.dt > dt_stable:
        raise ValueError(f"time.dt = {cfg.time.dt:.4g} s: above the stable step {dt_stable:.4g} s "
                         "(expected a step at or below it, or 0 for automatic)")
    dt_ref = cfg.time.dt or dt_stable
    surface = ContactSurface(target.nodes, target.tris, d0)
    first_erosion = None

    def contact():
        # penalty from the lighter of the particle and the surface's lightest node, so that the
        # contact spring stays stable on thin, light structures too
        nonlocal surface, first_erosion
        if getattr(target, "refresh_surface", lambda: False)():  # eroded: new faces, new grid
            first_erosion = st.t if first_erosion is None else first_erosion
            surface = ContactSurface(target.nodes, target.tris, d0)
        elif target.moves:
            surface.update(target.nodes)
        k = cfg.contact.penalty / dt_ref ** 2 * np.minimum(st.m, target.contact_mass)
        return surface.penalty(st.x, st.v, st.m, k, cfg.contact.damping, target.velocities)

    res = contact()
    if np.any(res.face >= 0):
        raise ValueError("projectile.standoff: particles start inside the target's contact zone")

    columns = COLUMNS + [c for c in target.columns if c not in COLUMNS]
    hist = History(out / "history.csv", columns)
    vtk = ((VTKSeries(out / "vtk", "particles"), VTKSeries(out / "vtk", "target"))
           if cfg.time.vtk_interval > 0 else None)
    e0 = st.kinetic_energy()
    n_hat = target.normal
    flight = frame(target, p.angle_deg)[0]
    impulse = np.zeros(3)
    f_prev = np.zeros(3)  # force on the target
    peaks, worst = Peaks(), dict(energy=0.0, balance=0.0, force=0.0, force_t=0.0)
    first_contact = None
    next_out, next_vtk = 0.0, 0.0
    next_field = {name: 0.0 for name in cfg.target.fields}
    status, message = "completed", ""
    dt = dt_ref

    def record():
        nonlocal next_out
        ke, ie = st.kinetic_energy(), st.internal_energy()
        et = target.energies()
        e_contact = -(st.external_work + target.received_work())
        err = (ke + ie + et["kinetic_J"] + et["internal_J"] + et["dissipated_J"] + e_contact - e0) / e0
        worst["energy"] = max(worst["energy"], abs(err))
        mom_bird, mom_target = st.momentum(), target.momentum()
        mom = mom_bird + mom_target
        row = dict(time_s=st.t, contact_force_N=-float(f_prev @ n_hat), impulse_Ns=-float(impulse @ n_hat),
                   kinetic_energy_J=ke, internal_energy_J=ie, target_kinetic_energy_J=et["kinetic_J"],
                   target_internal_energy_J=et["internal_J"], contact_energy_J=e_contact,
                   energy_error=err, momentum_x_Ns=float(mom[0]), momentum_y_Ns=float(mom[1]),
                   momentum_z_Ns=float(mom[2]), bird_momentum_Ns=float(mom_bird @ flight),
                   target_momentum_Ns=float(mom_target @ flight), contact_particles=int((res.face >= 0).sum()),
                   dt_s=dt)
        row.update(bird_readings(solver, target, flight))
        row.update(target.readings(res, st, solver.h))
        peaks.add(row)
        hist.add(row)
        next_out += cfg.time.output_interval

    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=cfg.time.end, unit="s", unit_scale=True, desc=cfg.name, leave=False)
    record()
    t_loop = time.perf_counter()
    pair_evals = 0
    substeps = 0
    split = dict(sph_s=0.0, contact_s=0.0, structure_s=0.0)  # stepping time by side
    try:
        while st.t < cfg.time.end * (1 - 1e-12) and (cfg.time.max_steps == 0 or st.step < cfg.time.max_steps):
            dt = cfg.time.dt or min(solver.stable_dt(), dt_ref)
            dt = min(dt, cfg.time.end - st.t)
            n_sub = max(1, math.ceil(dt / target.stable_dt() * (1 - 1e-12)))  # the stiffer side subcycles
            c0 = time.perf_counter()
            solver.drift(dt)
            c1 = time.perf_counter()
            if n_sub == 1:
                target.predict(dt)  # both sides at t + dt before the contact: impulses match exactly
            c2 = time.perf_counter()
            res = contact()
            c3 = time.perf_counter()
            solver.kick(dt, res.particle_force)
            c4 = time.perf_counter()
            if n_sub == 1:
                target.correct(dt, res.node_force)
                substeps += 1
            else:  # equal substeps, re-planned when the structure's step changes (erosion)
                left = dt
                while left > 1e-12 * dt:
                    h = left / max(1, math.ceil(left / target.stable_dt() * (1 - 1e-12)))
                    target.advance(h, res.node_force)
                    left -= h
                    substeps += 1
            c5 = time.perf_counter()
            split["sph_s"] += (c1 - c0) + (c4 - c3)
            split["contact_s"] += c3 - c2
            split["structure_s"] += (c2 - c1) + (c5 - c4)
            pair_evals += solver.pairs
            f_wall = res.node_force.sum(axis=0)
            worst["balance"] = max(worst["balance"], float(np.abs(res.particle_force.sum(axis=0) + f_wall).max()))
            impulse += 0.5 * dt * (f_prev + f_wall)
            f_prev = f_wall
            fn = -float(f_wall @ n_hat)
            if first_contact is None and fn > 0:
                first_contact = st.t
            if fn > worst["force"]:
                worst["force"], worst["force_t"] = fn, st.t
            if st.t >= next_out - 1e-15:
                target.check(st.t)
                record()
            for name, spec in cfg.target.fields.items():
                if st.t >= next_field[name] - 1e-15:
                    k = int(round(next_field[name] / spec["interval"]))
                    write_field(out / "fields" / f"{name}_{k:05d}.csv", st.t, *target.field(spec))
                    next_field[name] += spec["interval"]
            if vtk is not None and st.t >= next_vtk - 1e-15:
                vtk[0].write(st.t, st.x, particle_fields(st))
                points, cells, data = target.vtk()
                vtk[1].write(st.t, points, data, cells)
                next_vtk += cfg.time.vtk_interval
            if bar is not None:
                bar.update(dt)
    except Divergence as exc:
        status, message = "diverged", str(exc)
        VTKSeries(out, "last_state").write(st.t, np.nan_to_num(st.x), particle_fields(st))
        points, cells, data = target.vtk()
        VTKSeries(out, "last_state_target").write(st.t, points, {k: np.nan_to_num(v) for k, v in data.items()}, cells)
    finally:
        if bar is not None:
            bar.close()
    if status == "completed" and hist.rows[-1][0] < st.t:
        record()
    hist.close()
    stepping_s = time.perf_counter() - t_loop
    relaxed = {}
    if status == "completed" and cfg.target.kind == "structure" and cfg.target.springback_face:
        sb = target.springback(cfg.target.springback_face, cfg.target.springback_direction)
        write_lines(out / "residual_deflection.csv", sb.lines)
        i = int(np.argmax(np.abs(sb.w)))
        relaxed = dict(residual_deflection_max_m=float(sb.w[i]), residual_deflection_point_m=sb.point.tolist(),
                       springback_steps=sb.relax.steps, springback_converged=sb.relax.converged,
                       springback_time_s=sb.relax.time)
    summary = summarise(cfg, raw, hist, peaks, info, st, solver, impulse, n_hat, first_contact, worst)
    summary.update(status=status, message=message, pair_evaluations=pair_evals, target_steps=substeps,
                   compile_time_s=compile_s, stepping_time_s=stepping_s, time_split_s=split,
                   wall_time_s=time.perf_counter() - t_start,
                   particle_steps_per_s=st.n * st.step / stepping_s if stepping_s > 0 else float("nan"),
                   contact_thickness_m=d0, **relaxed)
    if getattr(target, "erosion", None) is not None:
        e = target.erosion
        summary.update(punctured=bool(e.eroded), first_erosion_s=first_erosion, eroded_elements=len(e.eroded),
                       eroded_mass_kg=float(e.eroded_mass))
    write_json(out / "summary.json", summary)
    if status != "completed":
        raise Divergence(f"{message}; last state and history written to {out}")
    return summary


def summarise(cfg, raw, hist, peaks, info, st, solver, impulse, n_hat, first_contact, worst):
    """The summary dictionary: figures of the run next to the rigid-target theory."""
    p, g = cfg.projectile, cfg.projectile.geometry
    u0 = p.velocity
    m_total = float(st.m.sum())
    sin_a = math.sin(math.radians(p.angle_deg))
    t = hist.column("time_s")
    imp = hist.column("impulse_Ns")
    t_d = info["length_m"] / u0
    t0 = first_contact if first_contact is not None else 0.0
    # mid-pulse force: the mean over the middle fifth of the theoretical pulse, from the impulse
    # (the instantaneous particle-face force chatters at the particle scale)
    window = np.interp([t0 + 0.4 * t_d, t0 + 0.6 * t_d], t, imp)
    mid_force = float(window[1] - window[0]) / (0.2 * t_d) if t[-1] >= t0 + 0.6 * t_d else float("nan")
    done = np.nonzero(imp >= 0.99 * imp[-1])[0] if imp[-1] > 0 else []
    stag = theory.stagnation_force(g.density, info["diameter_m"], u0)
    eos = p.eos
    normal_impulse = -float(impulse @ n_hat)
    return dict(
        case=cfg.name, study=cfg.study, particles=st.n, steps=st.step, time_end_s=st.t,
        velocity_m_s=u0, angle_deg=p.angle_deg, mass_kg=m_total, momentum_Ns=m_total * u0,
        impulse_Ns=normal_impulse, impulse_vector_Ns=impulse.tolist(),
        impulse_ratio=normal_impulse / (m_total * u0 * sin_a),
        peak_force_N=worst["force"], peak_force_time_s=worst["force_t"],
        mid_pulse_force_N=mid_force, stagnation_force_theory_N=stag, mid_pulse_force_ratio=mid_force / stag,
        first_contact_s=t0, duration_theory_s=t_d,
        duration_s=float(t[done[0]] - t0) if len(done) else float("nan"),
        hugoniot_pressure_theory_Pa=theory.hugoniot_pressure_water(g.density, u0),
        hugoniot_pressure_eos_Pa=theory.hugoniot_pressure_eos(eos, g.density, u0, p.numerics.tension_cutoff),
        stagnation_pressure_theory_Pa=0.5 * g.density * u0 ** 2,
        peaks=peaks.value, peak_times_s=peaks.time,
        lateral_momentum_ratio=float(np.hypot(*st.momentum()[:2]) / (m_total * u0)),
        contact_force_balance_N=worst["balance"], energy_error=worst["energy"],
        final_energy_error=float(hist.column("energy_error")[-1]),
        bird=info, smoothing_length_m=solver.h,
        sound_speed_m_s=solver.c0, version=VERSION, inputs_hash=inputs_hash(raw), inputs=raw)
