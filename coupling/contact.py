"""Penalty contact of SPH particles against a target surface of triangles (node-to-surface).

A particle i at x_i meets triangle T (nodes a, b, c, outward unit normal n) at its closest point
q = la a + lb b + lc c (Ericson 2005, Real-Time Collision Detection, 5.1.5). With the signed gap
g = (x_i - q) . n and the contact thickness d0 (about half a particle spacing), the contact is active
for -depth < g < d0 and pushes along the face normal

    f_i = max(k_i (d0 - g) - c_i (v_i - v_q) . n, 0) n,   k_i = kappa m_i / dt_ref^2,
    c_i = 2 zeta sqrt(k_i m_i),

the penalty stiffness scaled to the particle mass and the step (as LS-DYNA's soft constraint), so
that the contact oscillator stays well inside the stability limit (omega dt = sqrt(kappa)), with a
normal viscous damper of ``zeta`` of critical (LS-DYNA's VDC) that takes out the spurious rebound
of the penalty spring and never pulls (the normal force is clipped at zero). Each
particle takes its force from the nearest admissible face only, so a flat surface split into many
faces acts as one plane. The reaction goes to the face nodes with the barycentric weights,
-la f_i, -lb f_i, -lc f_i: the forces on particles and on nodes are equal and opposite to rounding.
Frictionless: no tangential force. Quads are split into two triangles by ``triangulate``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass
class ContactResult:
    """Forces on particles (n, 3) and nodes (n_nodes, 3) [N]; per particle the face hit (-1: none)
    and, where a face is hit, the barycentric weights of the contact point and the gap [m] (not
    set for the other particles)."""
    particle_force: np.ndarray
    node_force: np.ndarray
    face: np.ndarray
    weights: np.ndarray
    gap: np.ndarray


def triangulate(faces):
    """Triangles (n, 3) from triangles or quads (n, 4); returns (tris, index of the parent face)."""
    faces = np.asarray(faces, dtype=np.int64)
    if faces.shape[1] == 3:
        return faces, np.arange(len(faces))
    if faces.shape[1] != 4:
        raise ValueError(f"target.faces: expected triangles or quads, got {faces.shape[1]} nodes per face")
    tris = np.concatenate([faces[:, [0, 1, 2]], faces[:, [0, 2, 3]]])
    parent = np.concatenate([np.arange(len(faces))] * 2)
    return tris, parent


@njit(cache=True, inline="always")
def _closest_on_triangle(p0, p1, p2, a0, a1, a2, b0, b1, b2, c0, c1, c2):
    """Closest point on triangle abc to p, as barycentric weights (Ericson 2005), on scalars."""
    ab0, ab1, ab2 = b0 - a0, b1 - a1, b2 - a2
    ac0, ac1, ac2 = c0 - a0, c1 - a1, c2 - a2
    ap0, ap1, ap2 = p0 - a0, p1 - a1, p2 - a2
    d1 = ab0 * ap0 + ab1 * ap1 + ab2 * ap2
    d2 = ac0 * ap0 + ac1 * ap1 + ac2 * ap2
    if d1 <= 0.0 and d2 <= 0.0:
        return 1.0, 0.0, 0.0
    bp0, bp1, bp2 = p0 - b0, p1 - b1, p2 - b2
    d3 = ab0 * bp0 + ab1 * bp1 + ab2 * bp2
    d4 = ac0 * bp0 + ac1 * bp1 + ac2 * bp2
    if d3 >= 0.0 and d4 <= d3:
        return 0.0, 1.0, 0.0
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)
        return 1.0 - v, v, 0.0
    cp0, cp1, cp2 = p0 - c0, p1 - c1, p2 - c2
    d5 = ab0 * cp0 + ab1 * cp1 + ab2 * cp2
    d6 = ac0 * cp0 + ac1 * cp1 + ac2 * cp2
    if d6 >= 0.0 and d5 <= d6:
        return 0.0, 0.0, 1.0
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        w = d2 / (d2 - d6)
        return 1.0 - w, 0.0, w
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return 0.0, 1.0 - w, w
    denom = 1.0 / (va + vb + vc)
    v = vb * denom
    w = vc * denom
    return 1.0 - v - w, v, w


@njit(cache=True)
def _face_grid(nodes, tris, lo, cs, shape, pad):
    """CSR map cell -> triangles whose padded bounding box meets the cell."""
    nt = tris.shape[0]
    nx, ny, nz = shape[0], shape[1], shape[2]
    rng = np.empty((nt, 6), np.int64)
    counts = np.zeros(nx * ny * nz + 1, np.int64)
    for t in range(nt):
        for d in range(3):
            mn = min(nodes[tris[t, 0], d], nodes[tris[t, 1], d], nodes[tris[t, 2], d]) - pad
            mx = max(nodes[tris[t, 0], d], nodes[tris[t, 1], d], nodes[tris[t, 2], d]) + pad
            rng[t, d] = max(int(math.floor((mn - lo[d]) / cs)), 0)
            rng[t, 3 + d] = min(int(math.floor((mx - lo[d]) / cs)), shape[d] - 1)
        for k in range(rng[t, 2], rng[t, 5] + 1):
            for j in range(rng[t, 1], rng[t, 4] + 1):
                for i in range(rng[t, 0], rng[t, 3] + 1):
                    counts[i + nx * (j + ny * k) + 1] += 1
    for c in range(nx * ny * nz):
        counts[c + 1] += counts[c]
    fill = counts[:-1].copy()
    items = np.empty(counts[-1], np.int64)
    for t in range(nt):
        for k in range(rng[t, 2], rng[t, 5] + 1):
            for j in range(rng[t, 1], rng[t, 4] + 1):
                for i in range(rng[t, 0], rng[t, 3] + 1):
                    c = i + nx * (j + ny * k)
                    items[fill[c]] = t
                    fill[c] += 1
    return counts, items


@njit(cache=True)
def _particle_contact(px, pv, stiff, mass, zeta, nodes, nv, tris, normals, centres, radii, lo, cs, shape,
                      start, items, d0, depth, force, face, weights, gap):
    nx, ny, nz = shape[0], shape[1], shape[2]
    ics = 1.0 / cs
    for i in range(px.shape[0]):
        face[i] = -1
        force[i, 0] = 0.0
        force[i, 1] = 0.0
        force[i, 2] = 0.0
        p0, p1, p2 = px[i, 0], px[i, 1], px[i, 2]
        fz = (p2 - lo[2]) * ics                 # one axis first: most particles end here
        if not (0.0 <= fz < nz):
            continue
        fx = (p0 - lo[0]) * ics
        fy = (p1 - lo[1]) * ics
        if not (0.0 <= fx < nx and 0.0 <= fy < ny):
            continue
        ix, iy, iz = min(int(fx), nx - 1), min(int(fy), ny - 1), min(int(fz), nz - 1)
        c = ix + nx * (iy + ny * iz)
        best = 1e300
        for k in range(start[c], start[c + 1]):
            t = items[k]
            na, nb, nc = tris[t, 0], tris[t, 1], tris[t, 2]
            # the gap to the closest point equals the gap to the face plane: reject on it first,
            # then on the distance to the face's bounding sphere
            g = ((p0 - nodes[na, 0]) * normals[t, 0] + (p1 - nodes[na, 1]) * normals[t, 1]
                 + (p2 - nodes[na, 2]) * normals[t, 2])
            if g >= d0 or g <= -depth:
                continue
            dc = math.sqrt((p0 - centres[t, 0]) ** 2 + (p1 - centres[t, 1]) ** 2 + (p2 - centres[t, 2]) ** 2)
            if dc - radii[t] > 0.0 and (dc - radii[t]) ** 2 >= best:
                continue
            la, lb, lc = _closest_on_triangle(p0, p1, p2, nodes[na, 0], nodes[na, 1], nodes[na, 2],
                                              nodes[nb, 0], nodes[nb, 1], nodes[nb, 2],
                                              nodes[nc, 0], nodes[nc, 1], nodes[nc, 2])
            e0 = p0 - (la * nodes[na, 0] + lb * nodes[nb, 0] + lc * nodes[nc, 0])
            e1 = p1 - (la * nodes[na, 1] + lb * nodes[nb, 1] + lc * nodes[nc, 1])
            e2 = p2 - (la * nodes[na, 2] + lb * nodes[nb, 2] + lc * nodes[nc, 2])
            dist2 = e0 * e0 + e1 * e1 + e2 * e2
            if dist2 < best:
                best = dist2
                face[i] = t
                weights[i, 0] = la
                weights[i, 1] = lb
                weights[i, 2] = lc
                gap[i] = g
        if face[i] >= 0:
            t = face[i]
            vn = 0.0
            for d in range(3):
                vq = (weights[i, 0] * nv[tris[t, 0], d] + weights[i, 1] * nv[tris[t, 1], d]
                      + weights[i, 2] * nv[tris[t, 2], d])
                vn += (pv[i, d] - vq) * normals[t, d]
            damp = 2.0 * zeta * math.sqrt(stiff[i] * mass[i])
            fn = max(stiff[i] * (d0 - gap[i]) - damp * vn, 0.0)
            force[i, 0] = fn * normals[t, 0]
            force[i, 1] = fn * normals[t, 1]
            force[i, 2] = fn * normals[t, 2]


@njit(cache=True)
def _scatter(force, face, weights, tris, node_force):
    for i in range(force.shape[0]):
        t = face[i]
        if t < 0:
            continue
        for k in range(3):
            nd = tris[t, k]
            for d in range(3):
                node_force[nd, d] -= weights[i, k] * force[i, d]


@njit(cache=True)
def _face_geometry(nodes, tris, normals, area, centres, radii):
    """Unit normals (right-hand rule), areas, centroids and bounding radii of the triangles; returns
    the number of degenerate (zero-area) ones. One pass, no temporaries."""
    bad = 0
    for t in range(tris.shape[0]):
        a, b, c = tris[t, 0], tris[t, 1], tris[t, 2]
        e1 = nodes[b] - nodes[a]
        e2 = nodes[c] - nodes[a]
        n0 = e1[1] * e2[2] - e1[2] * e2[1]
        n1 = e1[2] * e2[0] - e1[0] * e2[2]
        n2 = e1[0] * e2[1] - e1[1] * e2[0]
        a2 = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
        if a2 <= 0.0:
            bad += 1
            a2 = 1.0
        normals[t, 0], normals[t, 1], normals[t, 2] = n0 / a2, n1 / a2, n2 / a2
        area[t] = 0.5 * a2
        r = 0.0
        for d in range(3):
            centres[t, d] = (nodes[a, d] + nodes[b, d] + nodes[c, d]) / 3.0
        for k in range(3):
            q = tris[t, k]
            r = max(r, math.sqrt((nodes[q, 0] - centres[t, 0]) ** 2 + (nodes[q, 1] - centres[t, 1]) ** 2
                                 + (nodes[q, 2] - centres[t, 2]) ** 2))
        radii[t] = r
    return bad


@njit(cache=True)
def _max_move(nodes, ref):
    m = 0.0
    for i in range(nodes.shape[0]):
        for d in range(3):
            m = max(m, abs(nodes[i, d] - ref[i, d]))
    return m


def _check_faces(bad):
    if bad:
        raise ValueError(f"target.faces: {bad} degenerate triangles (zero area)")


class ContactSurface:
    """A triangle surface prepared for contact queries: face normals and a cell grid of the faces,
    padded by a skin so that it is rebuilt only when a node has moved farther than the skin.

    ``nodes`` (n_nodes, 3) [m], ``tris`` (n_tri, 3) outward by the right-hand rule, ``d0`` contact
    thickness [m], ``depth`` how far behind a face a particle is still pushed out [m] (default 4 d0).
    """

    def __init__(self, nodes, tris, d0, depth=None, skin=None):
        self.tris = np.ascontiguousarray(tris, dtype=np.int64)
        self.d0 = float(d0)
        self.depth = 2.0 * d0 if depth is None else float(depth)
        self.skin = d0 if skin is None else float(skin)
        self.update(nodes, regrid=True)
        self._at_rest = np.zeros_like(self.nodes)    # node velocities of a surface at rest

    def _grid(self):
        self._built_at = self.nodes.copy()
        pad = self.d0 + self.depth + self.skin
        self.cs = max(pad, float(np.sqrt(np.median(self.area) * 2.0)))
        self.lo = self.nodes.min(axis=0) - pad
        hi = self.nodes.max(axis=0) + pad
        self.shape = np.maximum(np.ceil((hi - self.lo) / self.cs).astype(np.int64), 1)
        self.start, self.items = _face_grid(self.nodes, self.tris, self.lo, self.cs, self.shape, pad)

    def update(self, nodes, regrid=False):
        """Move the surface to new node positions (normals renewed, grid rebuilt past the skin)."""
        self.nodes = np.ascontiguousarray(nodes, dtype=float)
        nt = len(self.tris)
        if not hasattr(self, "normals"):
            self.normals, self.area = np.empty((nt, 3)), np.empty(nt)
            self.centres, self.radii = np.empty((nt, 3)), np.empty(nt)
        _check_faces(_face_geometry(self.nodes, self.tris, self.normals, self.area, self.centres, self.radii))
        if regrid or _max_move(self.nodes, self._built_at) > self.skin:
            self._grid()

    def penalty(self, px, pv, mass, stiffness, zeta=0.0, node_v=None):
        """Contact of particles at ``px`` (n, 3) moving at ``pv`` with masses ``mass`` [kg], penalty
        stiffnesses ``stiffness`` (n,) [N/m] and damping ratio ``zeta``; ``node_v`` the surface node
        velocities (default at rest)."""
        if node_v is None:
            node_v = self._at_rest
        n = len(px)
        force = np.empty((n, 3))
        face = np.empty(n, np.int64)
        weights = np.empty((n, 3))
        gap = np.empty(n)
        _particle_contact(px, pv, stiffness, mass, float(zeta), self.nodes, node_v, self.tris, self.normals,
                          self.centres, self.radii, self.lo, self.cs,
                          self.shape, self.start, self.items, self.d0, self.depth, force, face,
                          weights, gap)
        node_force = np.zeros_like(self.nodes)
        _scatter(force, face, weights, self.tris, node_force)
        return ContactResult(force, node_force, face, weights, gap)
