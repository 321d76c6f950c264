"""A deformable target: the explicit finite-element structure of ``structure/`` seen by the contact.

The impact face (a surface group of the mesh) goes to the contact as its element faces (Hex2: 9
nodes, Hex1: 4; ``contact_faces``) split into triangles; each step the contact reads their current
positions x = X + u and velocities, and the nodal contact forces (each face's shape functions at
the contact point) go to the structure's ``step`` as external forces, equal and opposite to those
on the particles.
Sensors (history columns, SI units in their names) read the structure: strain gauges (normal
strain along a direction at a point or named gauge), displacement probes (displacement along a
direction), reaction sums over support groups (load cells, bolts) and the largest in-plane
(shear) displacement of the bolt patches.
"""
from __future__ import annotations

import fnmatch

import numpy as np

from projectile.solver import Divergence

from .face_triangles import triangulate


def contact_faces(quads, element):
    """The element faces the contact loads: Hex1 the quads themselves; Hex2 the 9-node faces
    (corners, mid-edges from corner 0 -> 1 on, centre; ``face_triangles.triangulate``'s order) rebuilt
    from their 4 sub-quads (corner, next mid-edge, centre, previous mid-edge, each outward, as
    ``Structure.surface`` and ``Erosion.exposed_faces`` give them), grouped by their centre node."""
    quads = np.asarray(quads, dtype=np.int64)
    if element == "hex1" or not len(quads):
        return quads
    order = np.argsort(quads[:, 2], kind="stable")
    groups = quads[order].reshape(-1, 4, 4)                        # the 4 sub-quads of each face
    if not (groups[:, :, 2] == groups[:, :1, 2]).all():
        raise ValueError("target.impact_face: Hex2 faces expected as 4 sub-quads around a centre node")
    faces = np.empty((len(groups), 9), np.int64)
    faces[:, 8] = groups[:, 0, 2]
    sub = groups[:, 0]
    for a in range(4):                    # the next corner's sub-quad: the one whose previous mid-edge
        faces[:, a], faces[:, 4 + a] = sub[:, 0], sub[:, 1]        # is this one's next mid-edge
        nxt = np.argmax(groups[:, :, 3] == sub[:, 1:2], axis=1)
        sub = groups[np.arange(len(groups)), nxt]
    return faces


# the largest |grad u| of a small-strain region (``target.small_strain``) the run accepts without a
# warning: the strain it neglects, (grad u)^T grad u / 2, is then at most a tenth of |grad u|
SMALL_STRAIN_LIMIT = 0.2


class StructureTarget:
    """``structure``: a ``structure.Structure``; ``face``: its impact surface group;
    ``gauges``, ``probes``: {column: (point or gauge name, direction)}; ``reactions``:
    {column: (group, direction)}; ``gauge_forces``: {column: (gauge column, factor [N])}, a force
    read from a strain gauge as factor * strain."""

    moves = True

    def __init__(self, structure, face="impact_face", gauges=None, probes=None, reactions=None,
                 gauge_forces=None, erosion=None, bolts=(), springback=None):
        self.structure = s = structure
        try:
            quads = s.surface(face)
        except ValueError as exc:
            raise ValueError(f"target.impact_face = {face!r}: {exc}") from None
        self.face, self.erosion = face, erosion
        self.first_erosion_s = None
        self._springback = springback
        if springback is not None:
            try:
                s.surface(springback[0])
            except ValueError as exc:
                raise ValueError(f"target.springback_face = {springback[0]!r}: {exc}") from None
        # with erosion the contact may reach any node (faces a hole uncovers), so index them all
        self.global_nodes = np.arange(s.n_nodes) if erosion is not None else np.unique(quads)
        tris, self.parent = triangulate(contact_faces(np.searchsorted(self.global_nodes, quads), s.element))
        self.tris = tris
        self.version = 0
        X = s.X[self.global_nodes]
        cr = np.cross(X[tris[:, 1]] - X[tris[:, 0]], X[tris[:, 2]] - X[tris[:, 0]])
        area = 0.5 * np.linalg.norm(cr, axis=1)
        n = cr.sum(axis=0)
        self.normal = n / np.linalg.norm(n)
        impact = s.mesh.info.get("impact_point")
        self.centre = (np.asarray(impact, float) if impact is not None
                       else (X[tris].mean(axis=1) * area[:, None]).sum(axis=0) / area.sum())
        t = np.cross(self.normal, [0.0, 1.0, 0.0])
        if np.linalg.norm(t) < 1e-6:
            t = np.cross(self.normal, [1.0, 0.0, 0.0])
        self.tangent = t / np.linalg.norm(t)
        self.size = float(np.linalg.norm(s.X.max(axis=0) - s.X.min(axis=0)))
        masses = s.node_mass[self.global_nodes]
        self.contact_mass = float(masses[masses > 0].min())  # lightest face node [kg]
        self._gauges = {k: s.strain_operator(p, d) for k, (p, d) in (gauges or {}).items()}
        self._probes = {k: (s.interpolation_at(p)[:2], np.asarray(d, float) / np.linalg.norm(d))
                        for k, (p, d) in (probes or {}).items()}
        self._reactions = {k: (self._groups(g), np.asarray(d, float) / np.linalg.norm(d))
                           for k, (g, d) in (reactions or {}).items()}
        for groups, _ in self._reactions.values():
            for g in groups:
                s.reaction(g)                                   # a missing group fails here
        self._bolts = [s.surface_nodes(g) for g in bolts]
        self._gauge_forces = dict(gauge_forces or {})
        self._small_strain = {f"small_strain_gradient_{c.region}": c for c in s.contributors
                              if hasattr(c, "max_gradient")}
        self.small_strain_peaks = dict.fromkeys(self._small_strain, 0.0)
        self.columns = (list(self._gauges) + list(self._gauge_forces) + list(self._probes)
                        + list(self._reactions) + (["bolt_shear_elongation_max_m"] if self._bolts else [])
                        + (["eroded_energy_J"] if self.erosion is not None else []) + list(self._small_strain))
        self._f = np.zeros((s.n_nodes, 3))

    def _groups(self, names):
        """Group names, with shell-style patterns ('bolt_*') expanded over the mesh's groups."""
        out = []
        for pat in [names] if isinstance(names, str) else names:
            hit = sorted(fnmatch.filter(self.structure.mesh.group_names(), pat)) if any(
                c in pat for c in "*?[") else [pat]
            if not hit:
                raise ValueError(f"target.reactions: group pattern {pat!r} matches no group of the mesh")
            out += hit
        return out

    def refresh_surface(self, t):
        """After an erosion: the impact face without the eroded elements' faces, plus the faces
        of live elements the holes uncovered. Returns True when the surface changed; the first
        change is the first erosion's time ``t`` [s] in ``figures``."""
        if self.erosion is None or self.erosion.version == self.version:
            return False
        self.version = self.erosion.version
        if self.first_erosion_s is None:
            self.first_erosion_s = t
        quads = self.erosion.surface(self.face, include_exposed=True)
        self.tris, self.parent = (triangulate(contact_faces(quads, self.structure.element)) if len(quads)
                                  else (np.empty((0, 3), np.int64), []))
        return True

    @property
    def nodes(self):
        return self.structure.x[self.global_nodes]

    @property
    def velocities(self):
        return self.structure.v[self.global_nodes]

    def stable_dt(self):
        return self.structure.stable_dt()

    def step_counts(self) -> dict:
        """What one structure step works through (``step_plan.TARGET_NS``'s keys):
        ``Structure.step_counts``."""
        return self.structure.step_counts()

    def advance(self, dt, node_force):
        """One structure step under the nodal contact force held over it."""
        self._f[self.global_nodes] = node_force
        self.structure.step(dt, self._f)

    def predict(self, dt):
        """First half of a step in lockstep with the bird (``Structure.predict``)."""
        self.structure.predict(dt)

    def correct(self, dt, node_force):
        """Second half with the new contact force: the structure then receives dt (f_n + f_n+1)/2,
        the impulse the bird's leapfrog receives (``Structure.correct``)."""
        self._f[self.global_nodes] = node_force
        self.structure.correct(dt, self._f)

    def received_work(self):
        """Work of the contact (external) forces on the structure [J], as its step accounts it."""
        return self.structure.external_work()

    def energies(self):
        e = self.structure.energies()  # internal_J stored; dissipated_J damping, plastic, viscous, eroded
        return {"kinetic_J": e["kinetic_J"], "internal_J": e["internal_J"], "dissipated_J": e["dissipated_J"]}

    def momentum(self):
        s = self.structure
        return (s.mass.reshape(-1, 3) * s.v).sum(axis=0)

    def field(self, spec):
        """Reference coordinates (n, 3) [m] and displacement along ``direction`` [m] of the nodes of
        ``spec['group']`` whose x and y lie in the window of ``spec``."""
        s = self.structure
        nodes = s.surface_nodes(spec["group"])
        X = s.X[nodes]
        inside = ((X[:, 0] >= spec["x"][0]) & (X[:, 0] <= spec["x"][1])
                  & (X[:, 1] >= spec["y"][0]) & (X[:, 1] <= spec["y"][1]))
        d = np.asarray(spec["direction"], float)
        return X[inside], s.u[nodes[inside]] @ (d / np.linalg.norm(d))

    def relax(self, relax_beta=1000.0):
        """The relaxation phase after the impact (``structure.analysis.springback``, kinetic damping) when
        the target has a springback face: (summary figures, residual deflection lines), else
        ({}, None). A mass-scaled plate relaxes from rest with its through-thickness mass scaled
        by ``relax_beta`` (the static state it converges to does not depend on the mass, the
        step it allows does); the kinetic energy it had is booked as removed by the damping."""
        if self._springback is None:
            return {}, None
        from structure import springback
        s = self.structure
        if s.mass_scaling is not None and relax_beta > s.mass_scaling.beta:
            ke = s.kinetic_energy()
            s.set_state(v=np.zeros_like(s.v))
            s.add_energy_loss(lambda: ke)
            s.mass_scaling.beta = float(relax_beta)
            s.invalidate_stable_dt()
        sb = springback(s, *self._springback)
        i = int(np.argmax(np.abs(sb.w)))
        return dict(residual_deflection_max_m=float(sb.w[i]), residual_deflection_point_m=sb.point.tolist(),
                    springback_steps=sb.relax.steps, springback_converged=sb.relax.converged,
                    springback_time_s=sb.relax.time), sb.lines

    def figures(self):
        """The mass added by scaling small elements [kg] (when any was), and the erosion figures
        (when the target erodes): punctured, the first erosion's time [s], the number, mass [kg]
        and energy [J] (kinetic + internal) of the eroded elements."""
        added = self.structure.added_mass
        out = dict(added_mass_kg=added) if added > 0 else {}
        out |= self._small_strain_figures()
        e = self.erosion
        if e is None:
            return out
        return out | dict(punctured=bool(e.eroded), first_erosion_s=self.first_erosion_s,
                          eroded_elements=len(e.eroded), eroded_mass_kg=float(e.eroded_mass),
                          eroded_energy_J=float(e.removed_energy))

    def _small_strain_figures(self) -> dict:
        """The largest |grad u| each small-strain region reached (``linear_viscoelastic``), with a
        one-line warning for one above SMALL_STRAIN_LIMIT."""
        out = {}
        for k, g in self.small_strain_peaks.items():
            out[f"{k}_max"] = g
            if g > SMALL_STRAIN_LIMIT:
                print(f"warning: target.small_strain: {self._small_strain[k].region} reached |grad u| = "
                      f"{g:.3g}, above {SMALL_STRAIN_LIMIT} (the small-strain model neglects up to "
                      f"{g * g / 2:.2g} of strain there); run it large-deformation")
        return out

    def vtk(self):
        """(points, cells, point data) of the structure's mesh for ParaView: the hexahedra's corner
        nodes (the first nodes of the discretisation) with displacement and velocity."""
        s = self.structure
        nv = len(s.mesh.points)
        return (s.X[:nv], [("hexahedron", s.mesh.hexes)],
                {"displacement_m": s.u[:nv].copy(), "velocity_m_s": s.v[:nv].copy()})

    def check(self, t):
        """Stop a diverging structure (non-finite displacement or velocity)."""
        s = self.structure
        if not (np.isfinite(s.u).all() and np.isfinite(s.v).all()):
            raise Divergence(f"structure diverged at t = {t:.6g} s: non-finite displacement or velocity")

    def readings(self, res, particles, h):
        s = self.structure
        out = {k: float((w * s.u[nodes]).sum()) for k, (nodes, w) in self._gauges.items()}
        for k, (gauge, factor) in self._gauge_forces.items():
            out[k] = factor * out[gauge]
        for k, ((nodes, N), d) in self._probes.items():
            out[k] = float((N @ s.u[nodes]) @ d)
        for k, (groups, d) in self._reactions.items():
            out[k] = float(sum(s.reaction(g) for g in groups) @ d)
        if self._bolts:
            n = self.normal
            slip = [np.linalg.norm((lambda m: m - (m @ n) * n)(s.u[nodes].mean(axis=0))) for nodes in self._bolts]
            out["bolt_shear_elongation_max_m"] = float(max(slip))
        if self.erosion is not None:         # kinetic + internal energy the removed elements took
            out["eroded_energy_J"] = self.erosion.removed_energy
        for k, c in self._small_strain.items():   # the small-strain regions' |grad u| (their criterion)
            out[k] = c.max_gradient()
            self.small_strain_peaks[k] = max(self.small_strain_peaks[k], out[k])
        return out
