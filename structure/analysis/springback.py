"""Springback: a relaxation phase after the impact that gives the residual (permanent)
deflection, and the residual deflection along two lines through the point of maximum deflection.

Two ways to damp the free vibration out, both keep calling the same explicit step (so the
material kernels unload elastically and keep their plastic history):

- ``kinetic`` (default): dynamic relaxation with kinetic-energy damping (Cundall 1976; Underwood
  1983, "Dynamic relaxation", in Belytschko & Hughes (eds.) Computational Methods for Transient
  Analysis, ch. 5): whenever the total kinetic energy passes a peak, all velocities are set to
  zero. No parameter; converges to the static state under the held load f_ext.
- ``mass``: mass-proportional damping f_d = -alpha M v added to the external force ([Delsart2017]:
  a 40 ms relaxation run with damping after the 20 ms impact run). alpha [1/s] = 2 xi omega_1
  damps the fundamental at ratio xi; alpha dt < 2 is required.

Energy account: the kinetic energy the kinetic damping removes is registered with the structure
(``Structure.add_energy_loss``), so kinetic_J + internal_J + dissipated_J = external_work_J
still holds after a relaxation; the mass damping force is an external force (its work is in
external_work_J, negative).

Convergence: kinetic energy below ``tol`` x the largest kinetic energy seen in the phase (the
start of the relaxation included), and the displacement change over one check interval below
``tol`` x check_every x the displacement scale (the largest |u| seen in the phase). The work
of the damping is the energy removed (returned).

``deflection_lines``: the out-of-plane displacement w = u . n of the nodes of a face, linearly
interpolated (Delaunay, scipy) along two in-plane lines through the node of largest |w|:
the first along the in-plane axis closest to global x (or y if n is along x), the second
perpendicular to it. Units: SI.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import LinearNDInterpolator


@dataclass
class RelaxResult:
    u: np.ndarray               # residual displacement (n_nodes, 3) [m]
    steps: int
    converged: bool
    time: float                 # relaxation time simulated [s]
    damping_work: float         # energy removed by the damping [J]
    ke_peak: float              # largest kinetic energy during the phase [J]


@dataclass
class SpringbackResult:
    relax: RelaxResult
    w: np.ndarray               # residual out-of-plane displacement of the face nodes [m]
    nodes: np.ndarray           # face node indices
    point: np.ndarray           # reference position of the node of largest |w| [m]
    lines: tuple                # ((s1, w1), (s2, w2)) [m]


def _kinetic(structure) -> float:
    return structure.kinetic_energy()


def relax(structure, method: str = "kinetic", alpha: float | None = None, dt: float | None = None,
          f_ext=None, tol: float = 1e-6, max_steps: int = 200_000, check_every: int = 50,
          after_step=None) -> RelaxResult:
    """Run the relaxation phase in place on ``structure`` (held external force ``f_ext``
    (n_nodes, 3) [N], default none) and return the residual state. ``after_step(structure)``
    is called after every step (e.g. ``Erosion.update``)."""
    if method not in ("kinetic", "mass"):
        raise ValueError(f"springback.method = '{method}': expected 'kinetic' or 'mass'")
    dt = structure.stable_dt() if dt is None else dt
    if method == "mass" and (alpha is None or not (math.isfinite(alpha) and 0 < alpha * dt < 2)):
        raise ValueError(f"springback.alpha = {alpha} 1/s: expected a positive mass-damping "
                         f"coefficient with alpha dt < 2 (dt = {dt:.3g} s)")
    fe = np.zeros((structure.n_nodes, 3)) if f_ext is None else np.asarray(f_ext, float)
    m3 = structure.mass.reshape(-1, 3)
    ke_prev = ke_max = _kinetic(structure)
    u_check = structure.u.copy()
    u_scale = float(np.abs(u_check).max())
    damp_work = 0.0
    removed = [0.0]                    # kinetic energy zeroed by the kinetic damping [J]
    if method == "kinetic":
        structure.add_energy_loss(lambda: removed[0])
    converged = False
    t0 = structure.time
    k = 0
    for k in range(1, max_steps + 1):
        if method == "mass":
            fd = -alpha * m3 * structure.v
            structure.step(dt, fe + fd)
            damp_work += alpha * dt * 2.0 * _kinetic(structure)
        else:
            structure.step(dt, fe)
        if after_step is not None:
            after_step(structure)
        ke = _kinetic(structure)
        ke_max = max(ke_max, ke)
        if method == "kinetic" and ke < ke_prev:
            damp_work += ke
            removed[0] += ke
            structure.set_state(v=np.zeros_like(structure.v))
            ke = 0.0
        ke_prev = ke
        if k % check_every == 0:
            u_scale = max(u_scale, float(np.abs(structure.u).max()), 1e-300)
            du = float(np.abs(structure.u - u_check).max())
            u_check = structure.u.copy()
            if ke_prev <= tol * max(ke_max, 1e-300) and du <= tol * u_scale * check_every:
                converged = True
                break
    return RelaxResult(structure.u.copy(), k, converged, structure.time - t0, damp_work, ke_max)


def _in_plane_axes(normal):
    n = np.asarray(normal, float)
    n = n / np.linalg.norm(n)
    ref = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = ref - (ref @ n) * n
    e1 /= np.linalg.norm(e1)
    return n, e1, np.cross(n, e1)


def deflection_lines(structure, face: str, direction=(0.0, 0.0, 1.0), u=None, n_points=101):
    """Out-of-plane displacement along two lines through the point of largest |w| of face
    ``face``: returns ((s1, w1), (s2, w2), point, w, nodes), s [m] measured from that point."""
    n, e1, e2 = _in_plane_axes(direction)
    nodes = structure.surface_nodes(face)
    u = structure.u if u is None else np.asarray(u, float).reshape(-1, 3)
    X = structure.X[nodes]
    w = u[nodes] @ n
    i = int(np.argmax(np.abs(w)))
    p = X[i]
    xy = np.column_stack([(X - p) @ e1, (X - p) @ e2])
    interp = LinearNDInterpolator(xy, w)
    lines = []
    for k in range(2):
        c = xy[:, k]
        s = np.linspace(c.min(), c.max(), n_points)
        pts = np.zeros((n_points, 2))
        pts[:, k] = s
        wl = interp(pts)
        ok = np.isfinite(wl)
        lines.append((s[ok], wl[ok]))
    return lines[0], lines[1], p, w, nodes


def residual_deflection_lines(structure, face: str, direction=(0.0, 0.0, 1.0), u=None,
                              n_points=101):
    """The two lines of ``deflection_lines`` only: ((s1, w1), (s2, w2)) [m]."""
    l1, l2, *_ = deflection_lines(structure, face, direction, u, n_points)
    return l1, l2


def springback(structure, face: str, direction=(0.0, 0.0, 1.0), **relax_kw) -> SpringbackResult:
    """Relax (``relax``) and read the residual deflection of ``face`` along two lines."""
    r = relax(structure, **relax_kw)
    l1, l2, p, w, nodes = deflection_lines(structure, face, direction, r.u)
    return SpringbackResult(r, w, nodes, p, (l1, l2))


def face_load(structure, face: str, pressure: float, direction=(0.0, 0.0, -1.0)) -> np.ndarray:
    """Nodal forces (n_nodes, 3) [N] of a uniform pressure [Pa] on face ``face`` of the
    reference configuration, acting along ``direction`` (a dead load). Weights: Hex1 quads 1/4
    per corner; Hex2 sub-quads [corner, edge, centre, edge] = [1, 2, 4, 2] / 9 of the sub-quad
    area, the consistent (Simpson x Simpson) loads of the 9-node face on an affine face."""
    from ..boundary.conditions import quad_geometry
    q = structure.surface(face)
    area, _ = quad_geometry(structure.X, q)
    wts = np.full(4, 0.25) if structure.element == "hex1" else np.array([1, 2, 4, 2]) / 9.0
    f = np.zeros(structure.n_nodes)
    np.add.at(f, q.ravel(), (area[:, None] * wts[None, :]).ravel())
    d = np.asarray(direction, float)
    return pressure * f[:, None] * (d / np.linalg.norm(d))[None, :]
