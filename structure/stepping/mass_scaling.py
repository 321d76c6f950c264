"""Selective mass scaling of thin solid plates (Olovsson, Simonsson & Unosson 2005, "Selective mass
scaling for explicit finite element analyses", Int. J. Numer. Meth. Engng 63:1436-1445).

A plate of solid elements one or a few elements thick has a stable step set by its thickness
(dt ~ h / c), far below the step its in-plane size and bending would need. The through-thickness
modes (thickness stretch, transverse shear, rotary inertia) are what limit it. Selective mass
scaling adds mass that acts only on the relative motion of the nodes of each through-thickness
column C (nodes sharing their in-plane position), not on its translation:

    M_s = M + beta (M_C - m_C m_C^T / m_tot)    per column and component,

M_C = diag(m_i) the lumped masses of the column's free nodes, m_tot their sum. The added term is
symmetric, positive semi-definite and annihilates a rigid translation of the column, so:
- the total momentum sum M_s v = sum m v and the column's translational inertia are unchanged
  (bending and membrane waves, whose wavelength spans many thicknesses, keep their speed);
- the relative (through-thickness) modes get (1 + beta) times their mass: their frequencies fall
  by sqrt(1 + beta), and so does the step they limit;
- M_s^-1 is closed-form (Sherman-Morrison): the acceleration of a node is the blend
  a_i = (f_i / m_i + beta sum_C f / m_tot) / (1 + beta) of its own and its column's;
- the kinetic energy is 1/2 v.M_s v = 1/2 sum_C [(1 + beta) sum m v^2 - beta (sum m v)^2 / m_tot].

The price is the rotary inertia of the plate, also scaled by (1 + beta): it enters the bending
frequency of a wave of number k only through k^2 h^2 (1 + beta) / 12 (Mindlin), negligible for
plate modes whose wavelength is long against sqrt(1 + beta) h. ``tests/test_structure_mass_scaling``
checks the clamped plate's fundamental and an impact response against the unscaled plate.

Every node is in exactly one column (a node alone is a column of one, unscaled). Columns are
the nodes whose positions agree after projection on the plane normal to ``axis`` (to ``tol``).
Fixed or frozen DOFs (free = 0) take no part in their column's blend. Units: SI.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


def columns(X, axis=(0.0, 0.0, 1.0), tol: float | None = None, radial: bool = False,
            nodes=None):
    """(start, nodes): CSR lists of the node columns through the thickness. Flat (default):
    the nodes sharing their position in the plane normal to ``axis``; ``radial``: the nodes
    sharing angle and axial position about the line through the origin along ``axis`` (a
    tube's wall). Only ``nodes`` (default all) are grouped; the others are columns of one."""
    X = np.asarray(X, float)
    a = np.asarray(axis, float)
    if a.shape != (3,) or not np.linalg.norm(a) > 0:
        raise ValueError(f"mass_scaling.axis = {axis}: expected a non-zero vector [x, y, z]")
    a = a / np.linalg.norm(a)
    span = float(np.ptp(X, axis=0).max()) or 1.0
    tol = 1e-7 * span if tol is None else tol
    z = X @ a
    p = X - np.outer(z, a)                          # in-plane (radial) position
    if radial:
        e1 = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        theta = np.arctan2(p @ np.cross(a, e1), p @ e1)
        key = np.column_stack([np.round(theta * span / tol), np.round(z / tol)])
    else:
        key = np.round(p / tol)
    key = np.column_stack([key.astype(np.int64), np.zeros(len(X), np.int64)])
    if nodes is not None:
        alone = np.ones(len(X), dtype=bool)
        alone[np.asarray(nodes, dtype=np.int64)] = False
        key[alone, -1] = 1 + np.arange(int(alone.sum()))   # distinct: columns of one
    _, inv = np.unique(key, axis=0, return_inverse=True)
    inv = inv.ravel()
    order = np.argsort(inv, kind="stable")
    counts = np.bincount(inv)
    start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    return start, order.astype(np.int64)


@njit(cache=True, inline="always")
def _column_moments(x, start, nodes, mass, free, c, k):
    """Over the free DOFs of component k in column c: (sum m, sum m x, sum m x^2)."""
    mt = 0.0
    p = 0.0
    q = 0.0
    for j in range(start[c], start[c + 1]):
        i = 3 * nodes[j] + k
        if free[i] > 0.0:
            m = mass[nodes[j]]
            mt += m
            p += m * x[i]
            q += m * x[i] * x[i]
    return mt, p, q


@njit(cache=True)
def blend(acc, start, nodes, mass, free, beta, multi):
    """acc (flat 3n, = f / m on free DOFs) <- M_s^-1 f, column by column, in place, over the
    columns ``multi`` of two nodes or more (a column of one keeps f / m); the three components
    of a column in one pass over its nodes (0.25 against 0.42 ms a call on the published tube
    for a pass per component)."""
    g = 1.0 / (1.0 + beta)
    for c in multi:
        m0 = m1 = m2 = 0.0
        s0 = s1 = s2 = 0.0
        for j in range(start[c], start[c + 1]):
            i = 3 * nodes[j]
            m = mass[nodes[j]]
            if free[i] > 0.0:
                m0 += m
                s0 += m * acc[i]
            if free[i + 1] > 0.0:
                m1 += m
                s1 += m * acc[i + 1]
            if free[i + 2] > 0.0:
                m2 += m
                s2 += m * acc[i + 2]
        b0 = beta * s0 / m0 if m0 > 0.0 else 0.0
        b1 = beta * s1 / m1 if m1 > 0.0 else 0.0
        b2 = beta * s2 / m2 if m2 > 0.0 else 0.0
        for j in range(start[c], start[c + 1]):
            i = 3 * nodes[j]
            if free[i] > 0.0:
                acc[i] = (acc[i] + b0) * g
            if free[i + 1] > 0.0:
                acc[i + 1] = (acc[i + 1] + b1) * g
            if free[i + 2] > 0.0:
                acc[i + 2] = (acc[i + 2] + b2) * g


@njit(cache=True)
def kinetic_energy(v, start, nodes, mass, free, beta):
    """1/2 v.M_s v [J] (free DOFs; fixed ones do not move)."""
    ke = 0.0
    for c in range(start.shape[0] - 1):
        for k in range(3):
            mt, p, q = _column_moments(v, start, nodes, mass, free, c, k)
            if mt > 0.0:
                ke += 0.5 * ((1.0 + beta) * q - beta * p * p / mt)
    return ke


@njit(cache=True)
def inverse_sqrt(y, start, nodes, mass, free, beta, out):
    """out = B^-1/2 y with M_s = D^1/2 B D^1/2 per column (D the lumped masses):
    B = (1 + beta) I - beta q q^T, q_i = sqrt(m_i / m_tot), so
    B^-1/2 = (I - q q^T) / sqrt(1 + beta) + q q^T. Fixed DOFs give 0."""
    g = 1.0 / math.sqrt(1.0 + beta)
    for i in range(y.shape[0]):
        out[i] = y[i] * free[i]
    for c in range(start.shape[0] - 1):
        for k in range(3):
            mt = _column_moments(y, start, nodes, mass, free, c, k)[0]
            if mt <= 0.0:
                continue
            qy = 0.0
            for j in range(start[c], start[c + 1]):
                i = 3 * nodes[j] + k
                if free[i] > 0.0:
                    qy += math.sqrt(mass[nodes[j]] / mt) * y[i]
            for j in range(start[c], start[c + 1]):
                i = 3 * nodes[j] + k
                if free[i] > 0.0:
                    qi = math.sqrt(mass[nodes[j]] / mt)
                    out[i] = g * (y[i] - qi * qy) + qi * qy


class SelectiveMassScaling:
    """Selective mass scaling with ratio ``beta`` (>= 0, the added relative mass; the
    through-thickness frequencies fall by sqrt(1 + beta)) over the node columns of ``X``
    through the thickness direction ``axis``, for the global displacement ``components``
    (subset of 'xyz'; 'z' alone scales only the thickness stretch of a plate in x-y and keeps
    its rotary inertia, for a smaller gain in step); ``radial`` columns through a tube's wall
    about ``axis``; ``nodes``: only these are grouped (e.g. one region's)."""

    def __init__(self, X, beta: float, axis=(0.0, 0.0, 1.0), tol: float | None = None,
                 components: str = "xyz", radial: bool = False, nodes=None):
        if not components or set(components) - set("xyz"):
            raise ValueError(f"mass_scaling.components = '{components}': expected letters of "
                             "'xyz'")
        self.components = components
        self._mask = np.array([c in components for c in "xyz"], dtype=float)
        if not (isinstance(beta, (int, float)) and math.isfinite(beta) and beta >= 0):
            raise ValueError(f"mass_scaling.beta = {beta} (dimensionless): expected a finite "
                             "value >= 0 (the added relative mass of the through-thickness "
                             "modes)")
        self.beta = float(beta)
        self.start, self.nodes = columns(X, axis, tol, radial, nodes)
        sizes = np.diff(self.start)
        self.multi = np.flatnonzero(sizes > 1).astype(np.int64)   # the columns a blend changes
        self.n_columns = len(self.multi)
        self.column_of = np.empty(len(self.nodes), dtype=np.int64)
        self.column_of[self.nodes] = np.repeat(np.arange(len(sizes)), sizes)

    def _scaled(self, free):
        """The free DOFs of the scaled components (the others keep their lumped mass)."""
        if self.components == "xyz":
            return free
        return free * np.tile(self._mask, len(free) // 3)

    def blend(self, acc, node_mass, free):
        blend(acc, self.start, self.nodes, node_mass, self._scaled(free), self.beta, self.multi)

    def kinetic_energy(self, v, node_mass, free) -> float:
        fs = self._scaled(free)
        ke = float(kinetic_energy(v, self.start, self.nodes, node_mass, fs, self.beta))
        if fs is not free:
            ke += 0.5 * float(np.repeat(node_mass, 3) @ ((free - fs) * v * v))
        return ke

    def inverse_sqrt(self, y, node_mass, free) -> np.ndarray:
        fs = self._scaled(free)
        out = np.empty_like(y)
        inverse_sqrt(y, self.start, self.nodes, node_mass, fs, self.beta, out)
        return out if fs is free else out + y * (free - fs)

    def matrix(self, node_mass, free):
        """M_s as a sparse (3n, 3n) CSR matrix (for eigen-analysis and checks; the stepping
        never forms it)."""
        import scipy.sparse as sp
        scaled = self._scaled(np.asarray(free, float))
        rows, cols, vals = [], [], []
        for c in range(len(self.start) - 1):
            nd = self.nodes[self.start[c]:self.start[c + 1]]
            for k in range(3):
                d = 3 * nd + k
                d = d[scaled[d] > 0]
                if len(d) < 2:
                    continue
                m = node_mass[d // 3]
                a = self.beta * (np.diag(m) - np.outer(m, m) / m.sum())
                rows.append(np.repeat(d, len(d)))
                cols.append(np.tile(d, len(d)))
                vals.append(a.ravel())
        n3 = 3 * len(node_mass)
        cat = (lambda x: np.concatenate(x) if x else np.zeros(0))
        add = sp.csr_matrix((cat(vals), (cat(rows).astype(np.int64), cat(cols).astype(np.int64))),
                            shape=(n3, n3))
        return (sp.diags(np.repeat(node_mass, 3)) + add).tocsr()

    def clamp_columns(self, free) -> np.ndarray:
        """A clamp holds the whole thickness: a component fixed at any node of a column is
        fixed at all of its nodes (else the free mid-thickness nodes of a clamped column keep
        the thickness-limited step). Returns the new free mask (flat 3n)."""
        f = np.asarray(free, float).reshape(-1, 3)
        fixed_any = np.zeros((self.start.shape[0] - 1, 3), dtype=bool)
        np.logical_or.at(fixed_any, self.column_of, f == 0.0)
        return np.where(fixed_any[self.column_of], 0.0, f).ravel()
