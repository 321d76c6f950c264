"""Shared test material: small meshes built directly as TargetMesh objects (a structured box,
a quarter of a clamped disc) and the coarse eroding polycarbonate plate used by the coupled
erosion, checkpoint and threshold tests."""
import numpy as np
from scipy.spatial import cKDTree

from meshes.target import HEX_FACES, TargetMesh
from structure.boundary import Fixed

FIXED = [Fixed("clamped"), Fixed("sym_x", "x"), Fixed("sym_y", "y")]   # the quarter disc's supports

# [Cwiklak2024] case on a 160 mm plate with a low failure strain and a small, fast bird: it
# punctures within 60 microseconds (time.end is left to the test)
COARSE_PC_PLATE = ["projectile.count=300", "projectile.mass=0.04", "projectile.diameter=0.03",
                   "projectile.length=0.06", "projectile.velocity=250", "target.mesh_params.length=0.16",
                   "target.mesh_params.width=0.16", "target.mesh_params.screws_per_side=3",
                   "target.mesh_params.size=0.02", "target.materials.plate.failure_strain=0.01",
                   "target.materials.plate.localisation_strain=0"]   # below the low failure strain


def box_mesh(nx, ny, nz, lx, ly, lz):
    """Structured box [0, lx] x [0, ly] x [0, lz], Gmsh hex order, faces x0 x1 y0 y1 z0 z1."""
    xs, ys, zs = (np.linspace(0, ln, n + 1) for n, ln in ((nx, lx), (ny, ly), (nz, lz)))
    P = np.array([(x, y, z) for z in zs for y in ys for x in xs])
    idx = lambda i, j, k: (k * (ny + 1) + j) * (nx + 1) + i
    H = np.array([[idx(i, j, k), idx(i + 1, j, k), idx(i + 1, j + 1, k), idx(i, j + 1, k),
                   idx(i, j, k + 1), idx(i + 1, j, k + 1), idx(i + 1, j + 1, k + 1),
                   idx(i, j + 1, k + 1)]
                  for k in range(nz) for j in range(ny) for i in range(nx)])
    faces = H[:, HEX_FACES].reshape(-1, 4)
    surf = {}
    for nm, ax, val in (("x0", 0, 0), ("x1", 0, lx), ("y0", 1, 0), ("y1", 1, ly),
                        ("z0", 2, 0), ("z1", 2, lz)):
        surf[nm] = faces[np.all(np.abs(P[faces][:, :, ax] - val) < 1e-9 * lx, axis=1)]
    return TargetMesh("box", P, H, {"solid": np.arange(len(H))}, surf)


def quarter_disc(R, h, n=3, core=0.55):
    """Quarter disc x, y >= 0, r <= R, z in [0, h]: O-grid of three n x n blocks, 1 layer."""
    s, t = core * R, np.linspace(0, 1, n + 1)
    blocks = [np.array([[(s * a, s * b) for a in t] for b in t])]
    for inner, th in (((lambda a: (s, s * a)), lambda a: a * np.pi / 4),
                      ((lambda a: (s * (1 - a), s)), lambda a: np.pi / 4 + a * np.pi / 4)):
        blocks.append(np.array([[(1 - b) * np.array(inner(a))
                                 + b * R * np.array([np.cos(th(a)), np.sin(th(a))])
                                 for a in t] for b in t]))
    pts, quads = [], []
    for blk in blocks:
        off = len(pts)
        pts.extend(blk.reshape(-1, 2))
        quads += [[off + j * (n + 1) + i, off + j * (n + 1) + i + 1,
                   off + (j + 1) * (n + 1) + i + 1, off + (j + 1) * (n + 1) + i]
                  for j in range(n) for i in range(n)]
    pts = np.array(pts)
    rep = np.arange(len(pts))
    for a, b in sorted(cKDTree(pts).query_pairs(1e-9 * R)):
        rep[max(a, b)] = min(rep[a], rep[b])
    uniq, inv = np.unique(rep, return_inverse=True)
    p2, q = pts[uniq], inv[np.array(quads)]
    c = p2[q]
    d1, d2 = c[:, 2] - c[:, 0], c[:, 3] - c[:, 1]
    neg = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0] < 0
    q[neg] = q[neg][:, ::-1]
    P = np.vstack([np.column_stack([p2, np.full(len(p2), z)]) for z in (0.0, h)])
    Hx = np.hstack([q, q + len(p2)])
    faces = Hx[:, HEX_FACES].reshape(-1, 4)
    F = P[faces]
    tol = 1e-9 * R
    def on(cond):
        return faces[np.all(cond, axis=1)]
    surf = {"clamped": on(np.abs(np.hypot(F[..., 0], F[..., 1]) - R) < 1e-6 * R),
            "sym_x": on(np.abs(F[..., 0]) < tol), "sym_y": on(np.abs(F[..., 1]) < tol),
            "impact_face": on(np.abs(F[..., 2] - h) < tol),
            "back_face": on(np.abs(F[..., 2]) < tol)}
    return TargetMesh("quarter_disc", P, Hx, {"plate": np.arange(len(Hx))}, surf)


def signal_at_step(monkeypatch, step, sig):
    """Make the run send itself ``sig`` at the end of step ``step`` (after its outputs are due)."""
    import signal

    from coupling.recorder import Recorder
    after_step = Recorder.after_step

    def send(self, s):
        after_step(self, s)
        if self.solver.state.step == step:
            signal.raise_signal(sig)

    monkeypatch.setattr(Recorder, "after_step", send)
    return after_step
