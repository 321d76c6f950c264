"""A plate bolted between two frames: out of plane held, in plane Coulomb friction, bolt bearing.

[Zhou2019]'s sheet is clamped between two steel frames by twelve bolts through 10 mm holes; a
built-in edge (every border node fixed) cannot draw in, which the study names as its own
model's error. ``BoltedClamp`` is the clamp as built (the frames themselves are rigid):

- **out of plane**: the border faces under the frames are held normal to the plate
  (``Fixed(group, "z")``, set by the caller);
- **friction** on each clamped face (front and back frame): every node i of the face carries a
  normal force N_i = p A_i, p = n_bolts F_b / A_face the bolts' clamping pressure over the face
  (A_i its tributary area), and an in-plane friction force, regularised Coulomb with an elastic
  stick (return mapping, as penalty friction in explicit codes: Wriggers, "Computational
  Contact Mechanics", 2006, sec. 5.2; Abaqus's default elastic slip of 0.5 % of the element
  length):

      f_trial = f_n + k_t (u_t,n+1 - u_t,n),   f = f_trial min(1, mu N_i / |f_trial|),
      k_t = mu N_i / (0.005 h),

  so a face starts to slip when the in-plane force reaches mu sum N_i = mu n_bolts F_b;
- **bolt bearing**: the bolt shank, a rigid cylinder of radius r_h - c (c the radial hole
  clearance) on the hole's axis, pushes a hole-wall node i back once it has moved inside it,
  f_i = k_b (r_h - c - d_i) along the outward radius (d_i the node's in-plane distance from the
  axis), k_b = E_b A_i / r_h (the shank's bearing stiffness over the node's wall area A_i).

The bolt preload comes from the tightening torque, F_b = T / (K d) (Shigley's Mechanical
Engineering Design, sec. 8-8, nut factor K = 0.2 for unlubricated steel). Energy: the clamp's
internal work is integrated with the trapezoidal rule on its own forces (the stepper's rule),
``energy()`` is that work, ``dissipation()`` the friction work mu N |d u_slip|; stored =
stick springs + bearing springs. Units: SI.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from meshes.validation import number

from .conditions import tributary_area

ELASTIC_SLIP = 0.005            # stick length / element length (Abaqus's default)


@dataclass(frozen=True)
class ClampSpec:
    """The clamp's inputs: ``friction_coefficient`` mu [-], ``bolt_torque`` T [N m],
    ``nut_factor`` K [-], ``bolt_diameter`` d [m], ``hole_clearance`` c [m] (radial),
    ``bolt_modulus`` E_b [Pa]."""
    friction_coefficient: float
    bolt_torque: float
    bolt_diameter: float
    hole_clearance: float
    nut_factor: float = 0.2
    bolt_modulus: float = 210e9

    def __post_init__(self):
        n = "target.clamp"
        number(f"{n}.friction_coefficient", self.friction_coefficient, "-", "a positive friction coefficient",
               lambda v: v > 0)
        number(f"{n}.bolt_torque", self.bolt_torque, "N m", "a positive tightening torque (the preload "
               "T / (K d))", lambda v: v > 0)
        number(f"{n}.bolt_diameter", self.bolt_diameter, "m", "a positive bolt diameter", lambda v: v > 0)
        number(f"{n}.nut_factor", self.nut_factor, "-", "a positive nut factor (0.2 dry steel)", lambda v: v > 0)
        number(f"{n}.hole_clearance", self.hole_clearance, "m", "a radial clearance >= 0", lambda v: v >= 0)
        number(f"{n}.bolt_modulus", self.bolt_modulus, "Pa", "a positive Young's modulus of the bolt",
               lambda v: v > 0)

    @property
    def preload(self) -> float:
        """Bolt preload F_b = T / (K d) [N]."""
        return self.bolt_torque / (self.nut_factor * self.bolt_diameter)


@njit(cache=True)
def friction_forces(u, nodes, capacity, k_t, f_old, u_old, f_int):
    """Regularised Coulomb friction in x, y at ``nodes`` (return mapping, module docstring):
    updates f_old (n, 2) and u_old (n, 2) in place, adds f into f_int; returns the step's work
    (trapezoidal) and friction dissipation [J]."""
    work, slip_work = 0.0, 0.0
    for i in range(nodes.shape[0]):
        a = 3 * nodes[i]
        du0, du1 = u[a] - u_old[i, 0], u[a + 1] - u_old[i, 1]
        t0, t1 = f_old[i, 0] + k_t[i] * du0, f_old[i, 1] + k_t[i] * du1
        mag = math.sqrt(t0 * t0 + t1 * t1)
        scale = 1.0 if mag <= capacity[i] else capacity[i] / mag
        f0, f1 = t0 * scale, t1 * scale
        work += 0.5 * ((f_old[i, 0] + f0) * du0 + (f_old[i, 1] + f1) * du1)
        slip_work += capacity[i] * (mag - capacity[i]) / k_t[i] if scale < 1.0 else 0.0
        f_old[i, 0], f_old[i, 1] = f0, f1
        u_old[i, 0], u_old[i, 1] = u[a], u[a + 1]
        f_int[a] += f0
        f_int[a + 1] += f1
    return work, slip_work


@njit(cache=True)
def bearing_forces(X, u, nodes, centre, radius, k_b, f_old, u_old, f_int):
    """Rigid shank of ``radius`` about each node's hole ``centre`` (n, 2) in x, y, the node at
    X + u (flat reference positions and displacements): the push k_b (radius - d) along the
    outward radius where the node is inside it; adds into f_int, updates f_old (n, 2), u_old
    (n, 2); returns the step's work (trapezoidal) [J]."""
    work = 0.0
    for i in range(nodes.shape[0]):
        a = 3 * nodes[i]
        r0, r1 = X[a] + u[a] - centre[i, 0], X[a + 1] + u[a + 1] - centre[i, 1]
        d = math.sqrt(r0 * r0 + r1 * r1)
        f0, f1 = 0.0, 0.0
        if d < radius[i] and d > 0.0:
            push = k_b[i] * (radius[i] - d) / d
            f0, f1 = -push * r0, -push * r1        # internal force: opposite to the push
        du0, du1 = u[a] - u_old[i, 0], u[a + 1] - u_old[i, 1]
        work += 0.5 * ((f_old[i, 0] + f0) * du0 + (f_old[i, 1] + f1) * du1)
        f_old[i, 0], f_old[i, 1] = f0, f1
        u_old[i, 0], u_old[i, 1] = u[a], u[a + 1]
        f_int[a] += f0
        f_int[a + 1] += f1
    return work


class BoltedClamp:
    """``ForceContributor`` of the clamp (module docstring) on the faces ``faces`` (surface
    groups, each pressed by the bolts' full preload) and the bolt holes ``holes`` (surface
    groups, one per bolt) of ``structure``, with ``spec`` (ClampSpec). The plate's normal is z."""

    def __init__(self, structure, faces, holes, spec: ClampSpec):
        s = self.structure = structure
        self.spec = spec
        h = np.cbrt(np.abs(s.mesh.hex_volumes()).mean())
        self.preload_total = len(holes) * spec.preload
        nodes, cap = [], []
        for g in faces:
            quads = s.surface(g)
            area = tributary_area(s.X, quads, s.n_nodes)
            own = np.unique(quads)
            nodes.append(own)
            cap.append(spec.friction_coefficient * self.preload_total * area[own] / area[own].sum())
        self.nodes = np.concatenate(nodes).astype(np.int64)
        self.capacity = np.concatenate(cap)
        self.k_t = self.capacity / (ELASTIC_SLIP * h)
        self.f_t, self.u_t = np.zeros((len(self.nodes), 2)), np.zeros((len(self.nodes), 2))
        self._set_up_bearing(holes, spec)
        self._X = np.ascontiguousarray(s.X, dtype=np.float64).ravel()    # flat, for the kernel
        self.work = self.slip_work = 0.0

    def _set_up_bearing(self, holes, spec):
        s = self.structure
        nodes, centre, radius, k = [], [], [], []
        for g in holes:
            quads = s.surface(g)
            own = np.unique(quads)
            c = s.X[own, :2].mean(axis=0)
            r_h = float(np.linalg.norm(s.X[own, :2] - c, axis=1).mean())
            if spec.hole_clearance >= r_h:
                raise ValueError(f"target.clamp.hole_clearance = {spec.hole_clearance} m: not below "
                                 f"the hole radius {r_h:.4g} m of {g}, expected a clearance the bolt fits")
            a_node = tributary_area(s.X, quads, s.n_nodes)
            nodes.append(own)
            centre.append(np.tile(c, (len(own), 1)))
            radius.append(np.full(len(own), r_h - spec.hole_clearance))
            k.append(spec.bolt_modulus * a_node[own] / r_h)
        self.hole_nodes = np.concatenate(nodes).astype(np.int64) if nodes else np.zeros(0, np.int64)
        self.centre = np.vstack(centre) if centre else np.zeros((0, 2))
        self.radius = np.concatenate(radius) if radius else np.zeros(0)
        self.k_b = np.concatenate(k) if k else np.zeros(0)
        self.f_b, self.u_b = np.zeros((len(self.hole_nodes), 2)), np.zeros((len(self.hole_nodes), 2))

    # -- ForceContributor ---------------------------------------------------------------
    def add_force(self, u, v, dt, f_int) -> None:
        w, slip = friction_forces(u, self.nodes, self.capacity, self.k_t, self.f_t, self.u_t, f_int)
        w += bearing_forces(self._X, u, self.hole_nodes, self.centre, self.radius, self.k_b,
                            self.f_b, self.u_b, f_int)
        self.work += w
        self.slip_work += slip

    def energy(self) -> float:
        """The clamp's internal work [J] (stick and bearing springs + friction)."""
        return self.work

    def dissipation(self) -> float:
        """Friction work [J]: mu N |slip| summed over the steps."""
        return self.slip_work

    def stable_dt(self) -> float:
        """2 / omega of the stiffest clamp spring on its node's mass [s]."""
        m = self.structure.node_mass
        w2 = max((self.k_t / m[self.nodes]).max(initial=0.0),
                 (self.k_b / m[self.hole_nodes]).max(initial=0.0))
        return 2.0 / math.sqrt(w2) if w2 > 0 else math.inf

    def friction_force(self) -> np.ndarray:
        """In-plane friction force (2,) [N] the clamp applies on the plate (sum over nodes)."""
        return -self.f_t.sum(axis=0)

    def bearing_force(self) -> np.ndarray:
        """In-plane force (2,) [N] the bolt shanks apply on the plate."""
        return -self.f_b.sum(axis=0)
