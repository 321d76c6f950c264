"""Boundary conditions and connections of the structure: fixed node sets, ties between regions
(a penalty spring layer), springs to ground (bolts, load cells), Rayleigh damping.

Tie (spring layer): each slave node s, with tributary area A_s on the slave surface, is joined
to its projection on the master surface (bilinear interpolation N_a of the master face) by

    f_s = A_s [k_n n n^T + k_t (I - n n^T)] (u_s - sum_a N_a u_a),

k_n, k_t [Pa/m] the normal and shear stiffness per unit area, n the master face normal.
A large k is a tied (glued) joint; a finite one models the joint compliance [Pernas2020].

Bolt / support spring [Delsart2017]: the nodes of a group are joined to ground by springs
of total normal stiffness k_n and shear stiffness k_t [N/m] shared equally among the nodes,
normal along ``normal``; the load they carry is the bolt (or load-cell) force.

Rayleigh damping: C = alpha M + beta K (alpha [1/s], beta [s]); modal damping ratio
xi = alpha / (2 omega) + beta omega / 2.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from meshes.validation import number, require


@dataclass(frozen=True)
class Fixed:
    """Zero displacement of the nodes of group ``group`` in ``components`` (subset of 'xyz')."""
    group: str
    components: str = "xyz"

    def __post_init__(self):
        require("fixed.components", self.components and not set(self.components) - set("xyz"),
                self.components, "", "letters of 'xyz'")


@dataclass(frozen=True)
class Tie:
    """Spring layer joining surface ``slave`` to surface ``master`` (k [Pa/m] per area)."""
    slave: str
    master: str
    stiffness: float               # normal stiffness per unit area [Pa/m]
    shear_stiffness: float | None = None   # [Pa/m], default: equal to ``stiffness``

    def __post_init__(self):
        number("tie.stiffness", self.stiffness, "Pa/m", "a positive stiffness", lambda v: v > 0)
        if self.shear_stiffness is not None:
            number("tie.shear_stiffness", self.shear_stiffness, "Pa/m", "a positive stiffness", lambda v: v > 0)


@dataclass(frozen=True)
class Spring:
    """Springs to ground on group ``group``: total normal/shear stiffness [N/m] (a bolt)."""
    group: str
    k_normal: float
    k_shear: float
    normal: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def __post_init__(self):
        number("spring.k_normal", self.k_normal, "N/m", "a positive stiffness", lambda v: v > 0)
        number("spring.k_shear", self.k_shear, "N/m", "a stiffness >= 0", lambda v: v >= 0)
        require("spring.normal", np.linalg.norm(self.normal) > 0, self.normal, "", "a non-zero vector")



@dataclass(frozen=True)
class Rayleigh:
    """Rayleigh damping C = alpha M + beta K."""
    alpha: float = 0.0   # [1/s]
    beta: float = 0.0    # [s]

    def __post_init__(self):
        number("damping.alpha", self.alpha, "1/s", "a value >= 0", lambda v: v >= 0)
        number("damping.beta", self.beta, "s", "a value >= 0", lambda v: v >= 0)


def quad_geometry(X, quads):
    """Area [m^2] and unit normal ((p2 - p0) x (p3 - p1)) of each planar-ish quad."""
    p = X[quads]
    n = 0.5 * np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
    area = np.linalg.norm(n, axis=1)
    return area, n / np.maximum(area, 1e-300)[:, None]


def tributary_area(X, quads, n_nodes):
    area, _ = quad_geometry(X, quads)
    out = np.zeros(n_nodes)
    np.add.at(out, quads.ravel(), np.repeat(area / 4.0, 4))
    return out


def _project(X, nodes, quads):
    """Closest point of each node on the quads: (face index, shape weights (n, 4))."""
    cen = X[quads].mean(axis=1)
    k = min(8, len(quads))
    _, cand = cKDTree(cen).query(X[nodes], k=k)
    cand = cand.reshape(len(nodes), k)
    best_d = np.full(len(nodes), np.inf)
    best_f = np.zeros(len(nodes), dtype=np.int64)
    best_w = np.zeros((len(nodes), 4))
    for j in range(k):
        f = cand[:, j]
        P = X[quads[f]]                     # (n, 4, 3)
        xi = np.zeros((len(nodes), 2))
        for _ in range(6):
            s, t = xi[:, 0], xi[:, 1]
            N = 0.25 * np.stack([(1 - s) * (1 - t), (1 + s) * (1 - t), (1 + s) * (1 + t),
                                 (1 - s) * (1 + t)], 1)
            dNs = 0.25 * np.stack([-(1 - t), (1 - t), (1 + t), -(1 + t)], 1)
            dNt = 0.25 * np.stack([-(1 - s), -(1 + s), (1 + s), (1 - s)], 1)
            x = np.einsum("na,nak->nk", N, P)
            r = X[nodes] - x
            a1 = np.einsum("na,nak->nk", dNs, P)
            a2 = np.einsum("na,nak->nk", dNt, P)
            A = np.stack([np.stack([(a1 * a1).sum(1), (a1 * a2).sum(1)], 1),
                          np.stack([(a1 * a2).sum(1), (a2 * a2).sum(1)], 1)], 1)
            b = np.stack([(a1 * r).sum(1), (a2 * r).sum(1)], 1)
            xi = np.clip(xi + np.linalg.solve(A, b[..., None])[..., 0], -1, 1)
        s, t = xi[:, 0], xi[:, 1]
        N = 0.25 * np.stack([(1 - s) * (1 - t), (1 + s) * (1 - t), (1 + s) * (1 + t),
                             (1 - s) * (1 + t)], 1)
        d = np.linalg.norm(X[nodes] - np.einsum("na,nak->nk", N, P), axis=1)
        better = d < best_d
        best_d[better], best_f[better], best_w[better] = d[better], f[better], N[better]
    return best_f, best_w, best_d


def _directional(k_n, k_t, normals):
    """(n, 3, 3) stiffness blocks k_n n n^T + k_t (I - n n^T)."""
    nn = np.einsum("ni,nj->nij", normals, normals)
    return k_n[:, None, None] * nn + k_t[:, None, None] * (np.eye(3) - nn)


def _gdg(rows_nodes, cols, weights, D, n_nodes):
    """K = G^T D G for gaps g_s = sum_c w_sc u_{cols_sc}; returns (K, G, D) sparse."""
    ns, nc = cols.shape
    r = np.repeat(np.arange(ns), nc)
    G1 = sp.csr_matrix((weights.ravel(), (r, cols.ravel())), shape=(ns, n_nodes))
    G = sp.kron(G1, sp.eye(3), format="csr")
    Dm = sp.block_diag(list(D), format="csr") if ns else sp.csr_matrix((0, 0))
    return (G.T @ Dm @ G).tocsr(), G, Dm


def tie_matrix(X, slave_nodes, slave_area, master_quads, tie: Tie, max_gap: float):
    """Stiffness of a tie and its (G, D) to read the transmitted force."""
    f, w, d = _project(X, slave_nodes, master_quads)
    if d.max() > max_gap:
        i = int(np.argmax(d))
        raise ValueError(f"tie '{tie.slave}' -> '{tie.master}': slave node {slave_nodes[i]} is "
                         f"{d[i]:.3g} m from the master surface, expected a gap below "
                         f"{max_gap:.3g} m")
    _, nrm = quad_geometry(X, master_quads[f])
    kt = tie.stiffness if tie.shear_stiffness is None else tie.shear_stiffness
    A = slave_area[slave_nodes]
    D = _directional(tie.stiffness * A, kt * A, nrm)
    cols = np.column_stack([slave_nodes, master_quads[f]])
    weights = np.column_stack([np.ones(len(slave_nodes)), -w])
    return _gdg(slave_nodes, cols, weights, D, len(X))


def spring_matrix(X, nodes, spring: Spring):
    n = np.asarray(spring.normal, float)
    n = np.tile(n / np.linalg.norm(n), (len(nodes), 1))
    kn = np.full(len(nodes), spring.k_normal / len(nodes))
    kt = np.full(len(nodes), spring.k_shear / len(nodes))
    return _gdg(nodes, nodes[:, None], np.ones((len(nodes), 1)), _directional(kn, kt, n),
                len(X))
