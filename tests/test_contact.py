"""Penalty contact on an arbitrary triangle surface: equal and opposite forces to round-off,
force along the true separation from the closest point (the face normal inside a face), nothing
beyond the contact thickness, nearest face only."""
import numpy as np

from coupling.contact import ContactSurface
from coupling.face_triangles import triangulate


def curved_surface(n=12):
    g = np.linspace(-0.05, 0.05, n + 1)
    xx, yy = np.meshgrid(g, g, indexing="ij")
    zz = 0.2 * (xx ** 2 + yy ** 2)  # a shallow dome, outward normal up
    nodes = np.column_stack([xx.ravel(), yy.ravel(), zz.ravel()])
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    quads = np.column_stack([idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()])
    return nodes, triangulate(quads)[0]


def test_forces_cancel_and_push_along_normals():
    rng = np.random.default_rng(7)
    nodes, tris = curved_surface()
    d0 = 1e-3
    surf = ContactSurface(nodes, tris, d0)
    px = np.column_stack([rng.uniform(-0.045, 0.045, 400), rng.uniform(-0.045, 0.045, 400), np.zeros(400)])
    px[:, 2] = 0.2 * (px[:, 0] ** 2 + px[:, 1] ** 2) + rng.uniform(-1.5 * d0, 2 * d0, 400)
    pv = rng.normal(0, 50, px.shape)
    m = np.full(400, 1e-4)
    res = surf.penalty(px, pv, m, np.full(400, 1e6), 0.2, node_v=rng.normal(0, 5, nodes.shape))
    hit = res.face >= 0
    assert 50 < hit.sum() < 400
    total = res.particle_force.sum(axis=0) + res.node_force.sum(axis=0)
    assert np.abs(total).max() <= 1e-12 * np.abs(res.particle_force).sum()
    # contact points: the faces' own points sum_a N_a x_a at the closest points
    q = np.einsum("ik,ikd->id", res.shape[hit], nodes[surf.fnodes[surf.tface[res.face[hit]]]])
    sep = px[hit] - q
    f = res.particle_force[hit]
    assert np.allclose(np.cross(f, sep), 0.0, atol=1e-9 * np.abs(f).max() * d0)  # frictionless
    # pushes out, never pulls: away from the surface outside it (gap > 0), back through it inside
    assert np.all(np.einsum("ij,ij->i", f, sep) * np.sign(res.gap[hit]) >= 0)
    assert np.allclose(np.linalg.norm(sep, axis=1), np.abs(res.gap[hit]), rtol=1e-9, atol=1e-15)
    assert np.all(res.gap[hit] < d0)
    assert not np.any(res.particle_force[~hit])
