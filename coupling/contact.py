"""Penalty contact of SPH particles against a target surface of element faces (node-to-surface).

Gap. The faces are split into triangles to find, for a particle i at x_i, the triangle whose closest
point (Ericson 2005, Real-Time Collision Detection, 5.1.5) is nearest; that point's face coordinates
(xi, eta) give the face's own point x_f = sum_a N_a(xi, eta) x_a (the same point on a flat face).
The gap is g = (x_i - x_f) . n with the triangle's normal n where the point lies inside it; on an
edge or vertex g = +-|e| along the true separation e = x_i - x_f, signed by the angle-weighted
pseudo-normal there (Baerentzen & Aanaes 2005, IEEE TVCG 11(3) 243) and positive on a free rim (an
edge of one face: the impact face's free edge, an eroded hole's rim). So a flat surface of many
faces stays one plane (either face of an edge gives the same point, gap and direction), and a
particle beside a rim face, behind its extended plane, is pushed only within d0 of the rim, away
from it. With the contact thickness d0 (about half a particle spacing) the contact is active for
-depth < g < d0 and pushes along u (n inside a triangle, +-e/|e| on an edge or vertex):

    f_i = max(k_i (d0 - g) - c_i (v_i - v_f) . u, 0) u,   k_i = kappa m_i / dt_ref^2,
    c_i = 2 zeta sqrt(k_i m_i),

the penalty stiffness scaled to the particle mass and the step (as LS-DYNA's soft constraint), so
that the contact oscillator stays well inside the stability limit (omega dt = sqrt(kappa)), with a
normal viscous damper of ``zeta`` of critical (LS-DYNA's VDC) that takes out the spurious rebound
of the penalty spring and never pulls (the normal force is clipped at zero). Frictionless.

Loads. The reaction goes to the face's nodes with its shape functions at the contact point,
f_a = -N_a f_i (9-node Lagrange on a Hex2 face, bilinear on a Hex1 face or wall segment, linear on
a bare triangle): the consistent nodal forces of segment-based penalty contact (Hallquist, LS-DYNA
Theory Manual, "Sliding interfaces"); a uniform pressure gives int N_a p dA (Hex2: corner 1/36,
mid-edge 4/36, centre 16/36; bilinear 1/4 each). As dg/dx_a = -N_a u (xi, eta, n held), they are
the gradient of the spring's energy k (d0 - g)^2 / 2 (conservative, symmetric); the damper takes the
point's velocity v_f = sum_a N_a v_a, so the contact's work on both sides is f_i . (v_i - v_f);
and sum_a N_a = 1 keeps particle and node forces equal and opposite to rounding. The faces come as
``face_triangles.FaceTriangles``; (xi, eta) blend the triangle vertices' by the barycentric weights.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .face_triangles import triangulate

@dataclass
class ContactResult:
    """Forces on particles (n, 3) and nodes (n_nodes, 3) [N]; per particle the triangle hit (-1:
    none) and, where one is hit, the barycentric weights of the contact point on it, the signed
    gap [m] and the face's shape functions there (n, nodes per face) (not set elsewhere)."""
    particle_force: np.ndarray
    node_force: np.ndarray
    face: np.ndarray
    weights: np.ndarray
    gap: np.ndarray
    shape: np.ndarray


def _edges(tris, n_nodes):
    """Edge ids (n, 3) of the triangles' edges a-b, b-c, c-a, whether each edge is a free rim (one
    triangle only) and whether each node lies on one."""
    ends = np.sort(np.stack([tris, np.roll(tris, -1, axis=1)], axis=-1).reshape(-1, 2), axis=1)
    uniq, ids, count = np.unique(ends, axis=0, return_inverse=True, return_counts=True)
    vrim = np.zeros(n_nodes, np.bool_)
    vrim[uniq[count == 1].ravel()] = True
    return ids.reshape(-1, 3).astype(np.int64), count == 1, vrim


@njit(cache=True, inline="always")
def _closest_on_triangle(p, a, b, c):
    """Closest point on triangle abc to p, as barycentric weights (Ericson 2005); each point a
    tuple of its three coordinates."""
    p0, p1, p2 = p
    a0, a1, a2 = a
    b0, b1, b2 = b
    c0, c1, c2 = c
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
def _shape(nn, uv, w, out):
    """Shape functions of a face with nn nodes at the point of barycentric weights w on a triangle
    whose vertices have face coordinates uv (3, 2): linear (3), bilinear (4), Lagrange (9)."""
    xi = w[0] * uv[0, 0] + w[1] * uv[1, 0] + w[2] * uv[2, 0]
    eta = w[0] * uv[0, 1] + w[1] * uv[1, 1] + w[2] * uv[2, 1]
    if nn == 3:
        out[0], out[1], out[2] = 1.0 - xi - eta, xi, eta
    elif nn == 4:
        out[0], out[1] = 0.25 * (1 - xi) * (1 - eta), 0.25 * (1 + xi) * (1 - eta)
        out[2], out[3] = 0.25 * (1 + xi) * (1 + eta), 0.25 * (1 - xi) * (1 + eta)
    else:                                     # products of the 1-D quadratics at -1, 0, 1
        xm, x0, xp = 0.5 * xi * (xi - 1.0), 1.0 - xi * xi, 0.5 * xi * (xi + 1.0)
        ym, y0, yp = 0.5 * eta * (eta - 1.0), 1.0 - eta * eta, 0.5 * eta * (eta + 1.0)
        out[0], out[1], out[2], out[3] = xm * ym, xp * ym, xp * yp, xm * yp
        out[4], out[5], out[6], out[7], out[8] = x0 * ym, xp * y0, x0 * yp, xm * y0, x0 * y0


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


@njit(cache=True, inline="always")
def _nearest(p, nodes, geo, cells, c, g_lo, g_hi, i, hit):
    """The triangle nearest to p (a tuple of 3) among those of cell c (``cells`` = the grid's CSR
    start and items) with a plane gap in (g_lo, g_hi) (its index, or -1); ``geo`` = the triangles,
    their normals and records (``_face_geometry``: normal, first vertex, centre, bounding radius);
    ``hit`` = (weights, gap): the barycentric weights of
    the closest point go to weights[i], its plane gap to gap[i]."""
    p0, p1, p2 = p
    tris, normals, rec = geo
    start, items = cells
    weights, gap = hit
    best, bt = max(g_lo * g_lo, g_hi * g_hi), -1
    for k in range(start[c], start[c + 1]):
        t = items[k]
        # the plane gap bounds the distance from below: reject on it, then on the bounding sphere
        # (both from the triangle's record, one row: the tests read nothing else)
        g = (p0 - rec[t, 3]) * rec[t, 0] + (p1 - rec[t, 4]) * rec[t, 1] + (p2 - rec[t, 5]) * rec[t, 2]
        if g >= g_hi or g <= g_lo:
            continue
        dc = math.sqrt((p0 - rec[t, 6]) ** 2 + (p1 - rec[t, 7]) ** 2 + (p2 - rec[t, 8]) ** 2)
        if dc - rec[t, 9] > 0.0 and (dc - rec[t, 9]) ** 2 >= best:
            continue
        na, nb, nc = tris[t, 0], tris[t, 1], tris[t, 2]
        la, lb, lc = _closest_on_triangle(p, (nodes[na, 0], nodes[na, 1], nodes[na, 2]),
                                          (nodes[nb, 0], nodes[nb, 1], nodes[nb, 2]),
                                          (nodes[nc, 0], nodes[nc, 1], nodes[nc, 2]))
        e0 = p0 - (la * nodes[na, 0] + lb * nodes[nb, 0] + lc * nodes[nc, 0])
        e1 = p1 - (la * nodes[na, 1] + lb * nodes[nb, 1] + lc * nodes[nc, 1])
        e2 = p2 - (la * nodes[na, 2] + lb * nodes[nb, 2] + lc * nodes[nc, 2])
        dist2 = e0 * e0 + e1 * e1 + e2 * e2
        if dist2 < best:
            best, bt = dist2, t
            weights[i, 0], weights[i, 1], weights[i, 2], gap[i] = la, lb, lc, g
    return bt


@njit(cache=True, inline="always")
def _signed_gap(e0, e1, e2, t, w, tris, normals, topo):
    """Signed gap and direction (3 values) of the separation e from the face point at the closest
    point of weights w on triangle t: along the face normal inside it, along +-e/|e| signed by the
    pseudo-normal on an edge or vertex (positive on a free rim)."""
    tedge, enormal, erim, vnormal, vrim = topo
    nz, zero = 0, -1
    for k in range(3):
        if w[k] == 0.0:
            nz, zero = nz + 1, k
    dist = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    n0, n1, n2 = normals[t, 0], normals[t, 1], normals[t, 2]
    if nz == 0 or dist == 0.0:
        return e0 * n0 + e1 * n1 + e2 * n2, n0, n1, n2
    if nz == 1:                                  # on edge (zero + 1) % 3, from vertex zero + 1
        eid = tedge[t, (zero + 1) % 3]
        rim, n0, n1, n2 = erim[eid], enormal[eid, 0], enormal[eid, 1], enormal[eid, 2]
    else:                                        # on the vertex of weight 1
        nd = tris[t, 0] if w[0] == 1.0 else (tris[t, 1] if w[1] == 1.0 else tris[t, 2])
        rim, n0, n1, n2 = vrim[nd], vnormal[nd, 0], vnormal[nd, 1], vnormal[nd, 2]
    s = 1.0 if rim or e0 * n0 + e1 * n1 + e2 * n2 >= 0.0 else -1.0
    return s * dist, s * e0 / dist, s * e1 / dist, s * e2 / dist


# the contact's constants (``_particle_contact``'s ``params``)
ZETA, D0, DEPTH = 0, 1, 2      # damping ratio, contact thickness [m], deepest gap pushed back [m]


@njit(cache=True)
def _particle_contact(particles, surface, geo, topo, fmap, grid, params, out):
    """Forces on the particles (positions, velocities, penalty stiffnesses, masses) and, by the
    face shape functions, their reactions on the surface's nodes (positions, velocities); the
    constants in ``params`` (ZETA, D0, DEPTH); ``out``: forces, faces, weights, gaps, shape
    functions, node forces."""
    px, pv, stiff, mass = particles
    nodes, nv = surface
    tris, normals, rec = geo
    tface, fnodes, tuv = fmap
    lo, cs, shape, start, items = grid
    zeta, d0, depth = params[ZETA], params[D0], params[DEPTH]
    force, face, weights, gap, shp, node_force = out
    nx, ny, nz = shape[0], shape[1], shape[2]
    ics = 1.0 / cs
    reach = max(d0, depth)
    for i in range(px.shape[0]):
        face[i] = -1
        force[i, 0] = force[i, 1] = force[i, 2] = 0.0
        p0, p1, p2 = px[i, 0], px[i, 1], px[i, 2]
        fz = (p2 - lo[2]) * ics                 # one axis first: most particles end here
        if not (0.0 <= fz < nz):
            continue
        fx = (p0 - lo[0]) * ics
        fy = (p1 - lo[1]) * ics
        if not (0.0 <= fx < nx and 0.0 <= fy < ny):
            continue
        c = min(int(fx), nx - 1) + nx * (min(int(fy), ny - 1) + ny * min(int(fz), nz - 1))
        # the faces that can push (-depth < g < d0) first; behind an edge or vertex deeper than d0,
        # also those in front (g >= d0) that may be nearer and so decide the side (rare)
        for g_hi in (d0, reach):
            t = _nearest((p0, p1, p2), nodes, geo, (start, items), c, -reach, g_hi, i, (weights, gap))
            if t < 0:
                break
            f = tface[t]                         # the face's own point there, sum N_a x_a
            _shape(fnodes.shape[1], tuv[t], weights[i], shp[i])
            e0, e1, e2 = p0, p1, p2
            for k in range(fnodes.shape[1]):
                nd, w = fnodes[f, k], shp[i, k]
                e0, e1, e2 = e0 - w * nodes[nd, 0], e1 - w * nodes[nd, 1], e2 - w * nodes[nd, 2]
            g, u0, u1, u2 = _signed_gap(e0, e1, e2, t, weights[i], tris, normals, topo)
            if g >= -d0 or (weights[i, 0] > 0.0 and weights[i, 1] > 0.0 and weights[i, 2] > 0.0):
                break
        if t < 0 or not (-depth < g < d0):
            continue
        vn = 0.0
        for d in range(3):
            vq = 0.0
            for k in range(fnodes.shape[1]):
                vq += shp[i, k] * nv[fnodes[f, k], d]
            vn += (pv[i, d] - vq) * (u0 if d == 0 else (u1 if d == 1 else u2))
        damp = 2.0 * zeta * math.sqrt(stiff[i] * mass[i])
        fn = max(stiff[i] * (d0 - g) - damp * vn, 0.0)
        face[i], gap[i] = t, g
        force[i, 0], force[i, 1], force[i, 2] = fn * u0, fn * u1, fn * u2
        for k in range(fnodes.shape[1]):
            for d in range(3):
                node_force[fnodes[f, k], d] -= shp[i, k] * force[i, d]


@njit(cache=True)
def _face_geometry(nodes, tris, tedge, normals, area, rec, enormal, vnormal):
    """Unit normals (right-hand rule) and areas of the triangles, their records for the nearest
    search (rec[t] = normal, first vertex, centroid, bounding radius: 10 numbers in one row), and
    the pseudo-normals (Baerentzen & Aanaes 2005) of the edges (sum of their faces' normals) and
    vertices (angle-weighted), unnormalised: only their sign test is used. Returns the number of
    degenerate (zero-area) triangles. One pass over scalars (no array temporaries: an
    allocation per triangle cost more than its arithmetic)."""
    bad = 0
    enormal[:] = 0.0
    vnormal[:] = 0.0
    for t in range(tris.shape[0]):
        x0, y0, z0 = _node(nodes, tris[t, 0])
        x1, y1, z1 = _node(nodes, tris[t, 1])
        x2, y2, z2 = _node(nodes, tris[t, 2])
        n0, n1, n2 = _cross(x1 - x0, y1 - y0, z1 - z0, x2 - x0, y2 - y0, z2 - z0)
        a2 = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
        if a2 <= 0.0:
            bad += 1
            a2 = 1.0
        n0, n1, n2 = n0 / a2, n1 / a2, n2 / a2
        normals[t, 0], normals[t, 1], normals[t, 2] = n0, n1, n2
        area[t] = 0.5 * a2
        cx, cy, cz = (x0 + x1 + x2) / 3.0, (y0 + y1 + y2) / 3.0, (z0 + z1 + z2) / 3.0
        rec[t, 0], rec[t, 1], rec[t, 2], rec[t, 3], rec[t, 4], rec[t, 5] = n0, n1, n2, x0, y0, z0
        rec[t, 6], rec[t, 7], rec[t, 8] = cx, cy, cz
        rec[t, 9] = math.sqrt(max((x0 - cx) ** 2 + (y0 - cy) ** 2 + (z0 - cz) ** 2,
                                 (x1 - cx) ** 2 + (y1 - cy) ** 2 + (z1 - cz) ** 2,
                                 (x2 - cx) ** 2 + (y2 - cy) ** 2 + (z2 - cz) ** 2))
        # the corner angles, atan2(|u x v|, u.v) with |u x v| = a2 at every corner
        angles = (math.atan2(a2, (x1 - x0) * (x2 - x0) + (y1 - y0) * (y2 - y0) + (z1 - z0) * (z2 - z0)),
                  math.atan2(a2, (x2 - x1) * (x0 - x1) + (y2 - y1) * (y0 - y1) + (z2 - z1) * (z0 - z1)),
                  math.atan2(a2, (x0 - x2) * (x1 - x2) + (y0 - y2) * (y1 - y2) + (z0 - z2) * (z1 - z2)))
        for k in range(3):
            e, q, w = tedge[t, k], tris[t, k], angles[k]
            enormal[e, 0] += n0; enormal[e, 1] += n1; enormal[e, 2] += n2
            vnormal[q, 0] += w * n0; vnormal[q, 1] += w * n1; vnormal[q, 2] += w * n2
    return bad


@njit(cache=True, inline="always")
def _node(nodes, a):
    return nodes[a, 0], nodes[a, 1], nodes[a, 2]


@njit(cache=True, inline="always")
def _cross(u0, u1, u2, v0, v1, v2):
    return u1 * v2 - u2 * v1, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0


class ContactSurface:
    """A triangle surface prepared for contact queries: face normals, pseudo-normals and a cell
    grid of the faces, padded by a skin so that it is rebuilt only when a node has moved farther
    than the skin.

    ``nodes`` (n_nodes, 3) [m], ``tris`` (n_tri, 3) outward by the right-hand rule (plain
    triangles, or ``FaceTriangles`` that carry the element faces the loads go to), ``d0`` contact
    thickness [m], ``depth`` how far behind a face a particle is still pushed out [m] (default 2 d0).
    """

    def __init__(self, nodes, tris, d0, depth=None, skin=None):
        t = tris if getattr(tris, "faces", None) is not None else triangulate(tris)[0]   # bare: linear
        self.tface, self.fnodes = np.ascontiguousarray(t.face_of), np.ascontiguousarray(t.faces)
        self.tuv = np.ascontiguousarray(t.uv, float)
        self.tris = np.ascontiguousarray(tris, dtype=np.int64)
        self.d0 = float(d0)
        self.depth = 2.0 * d0 if depth is None else float(depth)
        self.skin = d0 if skin is None else float(skin)
        nt, n_nodes = len(self.tris), len(nodes)
        self.tedge, self.erim, self.vrim = _edges(self.tris, n_nodes)
        self.enormal, self.vnormal = np.empty((len(self.erim), 3)), np.empty((n_nodes, 3))
        self.normals, self.area = np.empty((nt, 3)), np.empty(nt)
        self.records = np.empty((nt, 10))      # normal, first vertex, centre, radius (_face_geometry)
        self.update(nodes, regrid=True)
        self._at_rest = np.zeros_like(self.nodes)    # node velocities of a surface at rest

    def _grid(self):
        self._built_at = self.nodes.copy()
        pad = max(self.d0, self.depth) + self.skin
        self.cs = max(pad, float(np.sqrt(np.median(self.area) * 2.0)))
        self.lo = self.nodes.min(axis=0) - pad
        hi = self.nodes.max(axis=0) + pad
        self.shape = np.maximum(np.ceil((hi - self.lo) / self.cs).astype(np.int64), 1)
        self.start, self.items = _face_grid(self.nodes, self.tris, self.lo, self.cs, self.shape, pad)

    def update(self, nodes, regrid=False):
        """Move the surface to new node positions (normals renewed, grid rebuilt past the skin)."""
        self.nodes = np.ascontiguousarray(nodes, dtype=float)
        bad = _face_geometry(self.nodes, self.tris, self.tedge, self.normals, self.area, self.records,
                             self.enormal, self.vnormal)
        if bad:
            raise ValueError(f"target.faces: {bad} degenerate triangles (zero area)")
        if regrid or np.abs(self.nodes - self._built_at).max(initial=0.0) > self.skin:
            self._grid()

    def penalty(self, px, pv, mass, stiffness, zeta=0.0, node_v=None):
        """Contact of particles at ``px`` (n, 3) moving at ``pv`` with masses ``mass`` [kg], penalty
        stiffnesses ``stiffness`` (n,) [N/m] and damping ratio ``zeta``; ``node_v`` the surface node
        velocities (default at rest)."""
        if node_v is None:
            node_v = self._at_rest
        n = len(px)
        force, face = np.empty((n, 3)), np.empty(n, np.int64)
        weights, gap, shp = np.empty((n, 3)), np.empty(n), np.empty((n, self.fnodes.shape[1]))
        node_force = np.zeros_like(self.nodes)
        geo = (self.tris, self.normals, self.records)
        topo = (self.tedge, self.enormal, self.erim, self.vnormal, self.vrim)
        grid = (self.lo, self.cs, self.shape, self.start, self.items)
        params = np.array([float(zeta), self.d0, self.depth])
        _particle_contact((px, pv, stiffness, mass), (self.nodes, node_v), geo, topo,
                          (self.tface, self.fnodes, self.tuv), grid, params,
                          (force, face, weights, gap, shp, node_force))
        return ContactResult(force, node_force, face, weights, gap, shp)
