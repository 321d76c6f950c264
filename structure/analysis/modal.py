"""Free (or supported) vibration modes of the structure and their classification.

    K phi = omega^2 M phi,  M the row-sum lumped mass (diagonal), solved by scipy ``eigsh`` in
    shift-invert mode about a slightly negative shift (sigma = -(2 pi 1 Hz)^2), which handles
    the six zero (rigid-body) modes of a free-free structure.

Classification by kinetic-energy fractions of the mode shape (mass-weighted): along the
structure's axis, nodes are binned into slices; the slice-mean axial displacement carries the
longitudinal energy, the slice-mean transverse displacement the flexural (beam) energy, the
slice rotation about the axis the torsional energy. The largest fraction above 1/2 names the
mode; otherwise it is a ``plate`` mode when most energy sits in the end-plate regions the mesh
names (``mesh.info["end_plate_regions"]``), else ``shell``.
Flat structures (thickness below a tenth of the span) get ``plate`` (out-of-plane) or
``in-plane``. Modes under 1 Hz (or under 1e-4 of the highest computed) are ``rigid-body``.

Measured longitudinal frequencies of the [Pernas2020] tube (impact hammer), Hz.
"""
from __future__ import annotations

import contextlib
import ctypes

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import eigsh

PERNAS2020_MEASURED_HZ = (164, 470, 838, 1220, 1620, 2020)


@contextlib.contextmanager
def single_thread_blas():
    """Best effort: run OpenBLAS single-threaded inside (ARPACK's level-2 BLAS gains nothing
    from threads and slows down 2-3x when the cores are shared). No-op where not found."""
    setters = []
    try:
        libs = {ln.split()[-1] for ln in open("/proc/self/maps") if "openblas" in ln.lower()}
    except OSError:
        libs = set()
    for path in libs:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for set_name, get_name in (("scipy_openblas_set_num_threads64_",
                                    "scipy_openblas_get_num_threads64_"),
                                   ("scipy_openblas_set_num_threads",
                                    "scipy_openblas_get_num_threads"),
                                   ("openblas_set_num_threads", "openblas_get_num_threads")):
            if hasattr(lib, set_name) and hasattr(lib, get_name):
                setters.append((getattr(lib, set_name), int(getattr(lib, get_name)())))
                break
    for fn, _ in setters:
        fn(1)
    try:
        yield
    finally:
        for fn, n in setters:
            fn(n)


def eigenmodes(K, mass, n_modes: int, free=None):
    """(frequencies [Hz] (k,), shapes (n_dof, k), M-normalised) of K, diag(mass)."""
    n = K.shape[0]
    idx = np.arange(n) if free is None else np.where(free > 0)[0]
    Kf = K[idx][:, idx].tocsc()
    Mf = sp.diags(mass[idx]).tocsc()
    k = min(n_modes, len(idx) - 2)
    sigma = -(2 * np.pi * 1.0) ** 2
    v0 = np.random.default_rng(0).random(len(idx))  # a fixed start: the same basis of repeated modes every run
    with single_thread_blas():
        lam, vec = eigsh(Kf, k=k, M=Mf, sigma=sigma, which="LM", v0=v0)
    order = np.argsort(lam)
    lam, vec = lam[order], vec[:, order]
    shapes = np.zeros((n, k))
    shapes[idx] = vec
    return np.sqrt(np.abs(lam)) * np.sign(lam) / (2 * np.pi), shapes


class Classifier:
    """Energy-fraction mode classifier for a Structure (see module docstring)."""

    def __init__(self, structure, axis=None, n_slices: int | None = None):
        X, m = structure.X, structure.node_mass
        self.m = m
        ext = X.max(axis=0) - X.min(axis=0)
        self.flat = ext.min() < 0.1 * np.sort(ext)[1]
        if axis is None:
            axis = structure.mesh.info.get("axis")
        if axis is None:
            axis = np.eye(3)[int(np.argmax(ext))]
        a = np.asarray(axis, float)
        self.a = a / np.linalg.norm(a)
        if self.flat:
            self.a = np.eye(3)[int(np.argmin(ext))]
        c = (m @ X) / m.sum()
        rel = X - c
        s = rel @ self.a
        self.r = rel - np.outer(s, self.a)                     # radial vector from the axis
        nb = n_slices or max(8, min(400, int(np.cbrt(len(X)) * 8)))
        edges = np.linspace(s.min() - 1e-12, s.max() + 1e-12, nb + 1)
        self.bin = np.clip(np.searchsorted(edges, s) - 1, 0, nb - 1)
        self.nb = nb
        self.Ms = np.bincount(self.bin, m, nb)
        self.Is = np.bincount(self.bin, m * (self.r ** 2).sum(1), nb)
        plates = [r for r in structure.mesh.info.get("end_plate_regions", []) if r in structure.mass_regions]
        self.plate_mass = (sum(structure.mass_regions[r] for r in plates) if plates and
                           not self.flat else None)

    def fractions(self, phi):
        """(longitudinal, flexural, torsional, plate-region) energy fractions of one mode."""
        u = phi.reshape(-1, 3)
        m = self.m
        tot = float(m @ (u * u).sum(1))
        ua = u @ self.a
        ut = u - np.outer(ua, self.a)
        mean_a = np.bincount(self.bin, m * ua, self.nb) / np.maximum(self.Ms, 1e-300)
        e_long = float(self.Ms @ mean_a ** 2)
        e_flex = 0.0
        for k in range(3):
            mk = np.bincount(self.bin, m * ut[:, k], self.nb) / np.maximum(self.Ms, 1e-300)
            e_flex += float(self.Ms @ mk ** 2)
        tw = (np.cross(self.r, u) @ self.a)
        th = np.bincount(self.bin, m * tw, self.nb) / np.maximum(self.Is, 1e-300)
        e_tors = float(self.Is @ th ** 2)
        e_plate = float(self.plate_mass @ (u * u).sum(1)) if self.plate_mass is not None else 0
        return e_long / tot, e_flex / tot, e_tors / tot, e_plate / tot

    def kind(self, f_hz, phi, f_ref):
        if abs(f_hz) < max(1.0, 1e-4 * f_ref):
            return "rigid-body"
        if self.flat:
            u = phi.reshape(-1, 3)
            out = float(self.m @ (u @ self.a) ** 2) / float(self.m @ (u * u).sum(1))
            return "plate" if out > 0.5 else "in-plane"
        fl, ff, ft, fp = self.fractions(phi)
        best = max((fl, "longitudinal"), (ff, "flexural"), (ft, "torsional"))
        if best[0] > 0.5:
            return best[1]
        return "plate" if fp > 0.5 else "shell"


def modal_analysis(structure, n_modes: int = 60, axis=None):
    """Modes of a structure: list of dicts (index, frequency_hz, kind) and the shapes."""
    f, shapes = eigenmodes(structure.K, structure.mass, n_modes,
                           None if structure.free.all() else structure.free)
    cl = Classifier(structure, axis)
    fref = float(np.abs(f).max())
    modes = [{"index": i + 1, "frequency_hz": float(f[i]),
              "kind": cl.kind(f[i], shapes[:, i], fref)} for i in range(len(f))]
    return modes, shapes


def longitudinal_table(modes, measured=PERNAS2020_MEASURED_HZ):
    """First len(measured) longitudinal modes against the measurement (error = f/f_m - 1)."""
    lon = [m for m in modes if m["kind"] == "longitudinal"]
    rows = []
    for n, fm in enumerate(measured, 1):
        f = lon[n - 1]["frequency_hz"] if n <= len(lon) else None   # not found: null
        rows.append({"n": n, "frequency_hz": None if f is None else round(f, 2),
                     "kind": "longitudinal", "measured_hz": fm,
                     "error": None if f is None else round(f / fm - 1.0, 4)})
    return rows


def format_table(rows, title="") -> str:
    out = [title] if title else []
    out.append(f"{'mode':>4} {'model (Hz)':>11} {'measured (Hz)':>14} {'error':>8}")
    for r in rows:
        if r["frequency_hz"] is None:
            out.append(f"{r['n']:>4} {'not found':>11} {r['measured_hz']:>14.0f}  (raise "
                       "--modes)")
            continue
        out.append(f"{r['n']:>4} {r['frequency_hz']:>11.1f} {r['measured_hz']:>14.0f} "
                   f"{100 * r['error']:>+7.1f}%")
    return "\n".join(out)
