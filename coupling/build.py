"""From a case to the two sides of the impact: the target (``build_target``) and the bird placed
on its trajectory just off the target (``build_bird``), in the frame of the impact angle and the
aim point. SI units."""
from __future__ import annotations

import math
import os
import sys
import time

import numpy as np

from projectile.particles import estimated_count, generate
from projectile.solver import SPHSolver, memory_estimate, warmup
from projectile.state import ParticleState

from .clamps import clamp_supports, frees_border
from .config import CaseConfig
from .contact import ContactSurface
from .fe_target import StructureTarget
from .rigid_wall import RigidWall
from .scheme import total_force
from .target import Target


def build_target(cfg: CaseConfig) -> Target:
    """The case's target: a rigid wall, or the FE structure of its mesh with materials, supports,
    bolts, ties, damping, mass scaling, erosion and sensors."""
    t = cfg.target
    if t.kind == "rigid_wall":
        return RigidWall(t.size, t.segment, t.sensor_radius)
    import meshes
    import structure
    from structure import (JOINT_STIFFNESS_RIGID, Erosion, Fixed, PlasticKinematic, Rayleigh, Spring,
                           default_materials, default_ties)

    from .materials import material

    mesh = meshes.load(t.mesh, **t.mesh_params)
    chosen = {r: material(r, spec) for r, spec in t.materials.items()}
    given = {r: m for r, m in chosen.items() if not isinstance(m, str)}   # nonlinear models
    for r in given:
        try:
            mesh.region(r)
        except ValueError as exc:
            raise ValueError(f"target.materials.{r}: {exc}") from None
    mats = default_materials(mesh, {r: m for r, m in chosen.items() if isinstance(m, str)}, skip=given) | given
    for name in ("thin_layers", "small_strain"):
        for r in getattr(t, name):
            if r not in mesh.regions:
                raise ValueError(f"target.{name}: region {r!r} is not in mesh '{t.mesh}', expected one of "
                                 f"{sorted(mesh.regions)}")
    for r in t.small_strain:
        if not isinstance(mats[r], structure.Prony):
            raise ValueError(f"target.small_strain: region {r!r} has material {type(mats[r]).__name__}, expected "
                             "a prony model (the small-strain path is the linear viscoelastic one)")
    fixed = [Fixed(f) if isinstance(f, str) else Fixed(f["group"], f.get("components", "xyz")) for f in t.fixed]
    held, clamp = clamp_supports(t.clamp, mesh)
    fixed += held
    for f in fixed:
        if f.group not in mesh.group_names():
            raise ValueError(f"target.fixed: group {f.group!r} is not in mesh '{t.mesh}', expected one of "
                             f"{sorted(mesh.group_names())}")
    bolts = sorted((g for g in mesh.surfaces if g.startswith("bolt_") and g[5:].isdigit()),
                   key=lambda g: int(g[5:])) if t.bolts else []
    if t.bolts and not bolts:
        raise ValueError(f"target.bolts: mesh '{t.mesh}' has no bolt_<i> groups, expected a mesh with bolt patches")
    springs = [Spring(g, t.bolts["k_normal"], t.bolts["k_shear"]) for g in bolts]
    s, nonlinear = structure.build(mesh, mats, fixed=fixed, springs=springs,
                                   ties=default_ties(mesh, t.joint_stiffness or JOINT_STIFFNESS_RIGID),
                                   damping=Rayleigh(t.rayleigh_alpha, t.rayleigh_beta),
                                   thin_layers=t.thin_layers, small_strain=t.small_strain)
    if clamp is not None:
        s.add_contributor(clamp(s))
    if t.mass_scaling > 0:
        s.scale_mass(t.mass_scaling, t.mass_scaling_axis, radial=t.mass_scaling_columns == "radial",
                     region=t.mass_scaling_region or None)
    if frees_border(t.clamp):
        s.scale_small_elements("clamped", t.mass_scaling_axis)
    failing = [r for r, c in nonlinear.items() if isinstance(c.material, PlasticKinematic)]
    if len(failing) > 1:
        raise ValueError(f"target.materials: erosion in one region at a time, got {failing}")
    erosion = Erosion(s, nonlinear[failing[0]], attach=True) if failing else None
    return StructureTarget(s, t.impact_face,
                           gauges={k: (v["at"], v["direction"]) for k, v in t.strain_gauges.items()},
                           probes={k: (v["at"], v["direction"]) for k, v in t.probes.items()},
                           reactions={k: (v["group"], v["direction"]) for k, v in t.reactions.items()},
                           gauge_forces={k: (v["gauge"], v["factor"]) for k, v in t.gauge_forces.items()},
                           erosion=erosion, bolts=bolts,
                           springback=((t.springback_face, t.springback_direction) if t.springback_face else None))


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


def on_face(target, points) -> np.ndarray:
    """Whether each point [m], projected along the target normal, falls on a triangle of the
    impact face (barycentric coordinates of the projection)."""
    n = target.normal
    tri = target.nodes[target.tris]                                   # (t, 3, 3)
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    d00, d01, d11 = (e1 * e1).sum(1), (e1 * e2).sum(1), (e2 * e2).sum(1)
    den = d00 * d11 - d01 * d01
    hit = np.zeros(len(points), bool)
    for k, p in enumerate(np.asarray(points, float)):
        r = p - tri[:, 0]
        rr = r - np.outer(r @ n, n)
        d20, d21 = (rr * e1).sum(1), (rr * e2).sum(1)
        v, w = (d11 * d20 - d01 * d21) / den, (d00 * d21 - d01 * d20) / den
        hit[k] = np.any((v >= -1e-9) & (w >= -1e-9) & (v + w <= 1 + 1e-9))
    return hit


def aim_point(target, aim):
    """The point the bird is aimed at [m]: the target's impact point moved by ``aim`` = (a, b) in
    its plane; a one-line error when it is off the impact face (the bird would miss)."""
    n, t1 = target.normal, target.tangent
    p = target.centre + aim[0] * t1 + aim[1] * np.cross(n, t1)
    if (aim[0] or aim[1]) and not on_face(target, p[None])[0]:
        raise ValueError(f"projectile.aim = {list(aim)} m: the trajectory misses the target's impact "
                         "face, expected an aim point on it (offsets from its impact point)")
    return p


def check_footprint(target, x, direction, aim, diameter):
    """A one-line error when the bird's footprint (its particles ``x`` carried along the flight
    ``direction`` onto the target plane; the corners of their convex hull) leaves the impact face."""
    from scipy.spatial import ConvexHull
    n, t1 = target.normal, target.tangent
    s = -((x - target.centre) @ n) / (direction @ n)
    y = x + s[:, None] * direction
    plane = np.column_stack([(y - target.centre) @ t1, (y - target.centre) @ np.cross(n, t1)])
    corners = y[ConvexHull(plane).vertices]
    if not on_face(target, corners).all():
        raise ValueError(f"projectile.aim = {list(aim)} m: the bird's footprint (diameter {diameter:.3g} m) "
                         "leaves the target's impact face, expected a trajectory whose whole footprint lies on it")


def place_bird(points, target, angle_deg, clearance, aim=(0.0, 0.0)):
    """Rotate local bird points (nose at the origin, flying -z) onto the trajectory through the
    aim point, and move them back along it until the nearest particle is ``clearance`` off the
    target plane."""
    d, rot = frame(target, angle_deg)
    p = aim_point(target, aim)
    x = points @ rot.T + p
    gap = (x - p) @ target.normal
    return x - (clearance - gap.min()) / math.sin(math.radians(angle_deg)) * d


def build_bird(cfg: CaseConfig, target: Target):
    """The bird's SPH solver placed on its trajectory, the particle generator's figures and the
    contact thickness d0 [m]."""
    p = cfg.projectile
    check_memory(p.geometry)
    pts, info = generate(p.geometry)
    dx = info["spacing_m"]
    d0 = cfg.contact.thickness * dx
    clearance = p.standoff if p.standoff > 0 else d0 + 0.25 * dx
    if clearance <= d0:
        raise ValueError(f"projectile.standoff = {p.standoff} m: particles would start inside the target "
                         f"(expected more than the contact thickness {d0:.4g} m)")
    x = place_bird(pts, target, p.angle_deg, clearance, p.aim)
    direction = frame(target, p.angle_deg)[0]
    check_footprint(target, x, direction, p.aim, info["diameter_m"])
    n = len(x)
    v = np.tile(p.velocity * direction, (n, 1))
    state = ParticleState(x=x, v=v, m=np.full(n, info["particle_mass_kg"]),
                          rho=np.full(n, p.geometry.density))
    lost = 50.0 * max(info["length_m"], target.size) + p.velocity * cfg.time.end * 4
    solver = SPHSolver(state, p.eos, p.strength, p.numerics, dx, lost_radius=lost)
    solver.rear = pts[:, 2] > pts[:, 2].max() - 0.5 * dx  # the back-end layer, by particle id
    return solver, info, d0


def warm_kernels(cfg: CaseConfig) -> float:
    """Compile (or load from numba's cache) the bird's and the contact's kernels for ``cfg``;
    returns the seconds spent (the summary's compile time)."""
    p = cfg.projectile
    return warmup(p.eos, p.strength, p.numerics) + warm_contact()


def warm_contact():
    """Compile (or load from cache) the contact kernels; returns the seconds spent."""
    t0 = time.perf_counter()
    nodes = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    px = np.array([[0.2, 0.2, 0.01]])
    ContactSurface(nodes, np.array([[0, 1, 2]]), 0.05).penalty(px, np.zeros_like(px), np.ones(1),
                                                               np.ones(1), 0.1)
    total_force(px)
    return time.perf_counter() - t0


def available_memory() -> float:
    """Memory this machine can still give [bytes] (Linux: MemAvailable)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    return float(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))


def check_memory(geometry) -> None:
    """A one-line error before any particle is made when the bird would not fit in memory."""
    n = estimated_count(geometry)
    need, have = memory_estimate(n), available_memory()
    if need > have:
        raise ValueError(f"projectile.count = {n:.4g}: needs about {need / 1e9:.1f} GB for the particles and "
                         f"their neighbour lists, this machine has {have / 1e9:.1f} GB available; expected "
                         "fewer particles (or a larger spacing)")


def report_fit(geometry, info) -> None:
    """One line on stderr: how far ``projectile.fit`` moved the given dimension to carry the mass."""
    if not geometry.fit:
        return
    if geometry.fit == "density":
        print(f"projectile.fit = 'density': {geometry.density:.4g} kg/m^3 carries {geometry.mass:.4g} kg in "
              f"D {geometry.diameter:.4g} m x L {geometry.length:.4g} m (the EOS starts at this density)",
              file=sys.stderr)
        return
    key, given, made = (("length", geometry.length, info["length_m"]) if geometry.fit == "length"
                        else ("diameter", geometry.diameter, info["diameter_m"]))
    print(f"projectile.fit = {geometry.fit!r}: {key} {given:.4g} m -> {made:.4g} m ({made / given - 1:+.1%}) to "
          f"carry {geometry.mass:.4g} kg at {geometry.density:.4g} kg/m^3", file=sys.stderr)
