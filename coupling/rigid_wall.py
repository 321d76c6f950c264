"""A rigid target: the plane z = 0 with outward normal +z, meshed as square segments.

Its nodes never move; the load-cell read-out is the sum of the normal nodal contact force
(positive in compression), as the load cells under the rigid plates of [Cwiklak2022] and
[Delsart2017] sum to the resultant. The pressure at the impact centre is read three ways
[Cwiklak2022]: the contact force over a sensor of radius ``sensor_radius`` divided by its area,
the contact force on the central segment over the segment area, and the mean pressure of the
particles over the sensor (within one kernel support of the wall).
"""
from __future__ import annotations

import math

import numpy as np

from .face_triangles import triangulate


class RigidWall:
    """Square wall of edge ``size`` [m] in segments of about ``segment`` [m], centred on the origin."""

    normal = np.array([0.0, 0.0, 1.0])
    tangent = np.array([1.0, 0.0, 0.0])
    centre = np.zeros(3)
    contact_mass = np.inf  # an immovable node
    moves = False
    columns = ["wall_force_N", "wall_force_x_N", "wall_force_y_N", "pressure_sensor_Pa",
               "pressure_segment_Pa", "pressure_particles_Pa"]

    def __init__(self, size: float, segment: float, sensor_radius: float):
        n = max(int(round(size / segment)), 1)
        g = np.linspace(-size / 2, size / 2, n + 1)
        xx, yy = np.meshgrid(g, g, indexing="ij")
        self.nodes = np.column_stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)])
        idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
        quads = np.column_stack([idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(),
                                 idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()])  # counter-clockwise: +z
        self.quads = quads
        self.tris, self.parent = triangulate(quads)
        self.size = size
        self.segment = size / n
        self.sensor_radius = sensor_radius
        self.velocities = np.zeros_like(self.nodes)
        centres = self.nodes[quads].mean(axis=1)
        self.central_segment = int(np.argmin(np.linalg.norm(centres[:, :2], axis=1)))

    def stable_dt(self):
        return math.inf

    def step_counts(self):
        """Nothing to step."""
        return {}

    def advance(self, dt, node_force):
        """A rigid target does not move."""

    def predict(self, dt):
        """A rigid target does not move."""

    def correct(self, dt, node_force):
        """A rigid target does not move."""

    def energies(self):
        return {"kinetic_J": 0.0, "internal_J": 0.0, "dissipated_J": 0.0}

    def received_work(self):
        return 0.0

    def momentum(self):
        return np.zeros(3)

    def vtk(self):
        """(points, cells, point data) of the wall for ParaView."""
        return self.nodes, [("quad", self.quads)], {}

    def check(self, t):
        """A rigid wall cannot diverge."""

    def refresh_surface(self, t):
        """The wall's surface never changes."""
        return False

    def field(self, spec):
        raise ValueError("target.fields: a rigid wall has no displacement field (expected kind = 'structure')")

    def relax(self):
        """A rigid wall has no relaxation phase."""
        return {}, None

    def figures(self):
        """No figures beyond the load cells' history."""
        return {}

    def readings(self, res, particles, h):
        """Sensor columns from a contact result and the particle state."""
        f = res.node_force.sum(axis=0)
        hit = res.face >= 0
        q = np.einsum("ik,ikd->id", res.weights[hit], self.nodes[self.tris[res.face[hit]]])
        fz = res.particle_force[hit, 2]
        in_sensor = np.hypot(q[:, 0], q[:, 1]) <= self.sensor_radius
        in_seg = self.parent[res.face[hit]] == self.central_segment
        x = particles.x
        near = (np.hypot(x[:, 0], x[:, 1]) <= self.sensor_radius) & (x[:, 2] < 2 * h)
        return dict(wall_force_N=-f[2], wall_force_x_N=f[0], wall_force_y_N=f[1],
                    pressure_sensor_Pa=fz[in_sensor].sum() / (math.pi * self.sensor_radius ** 2),
                    pressure_segment_Pa=fz[in_seg].sum() / self.segment ** 2,
                    pressure_particles_Pa=float(particles.p[near].mean()) if near.any() else 0.0)
