"""Modal model updating of the [Pernas2020] tube on its six measured longitudinal modes.

The operators are linear in the uncertain parameters, so they are assembled once:

    K(theta) = (E / E0) K_tube + K_plates + (k / k0) K_joint,
    M(theta) = M_tube + (rho_p / rho_p0) M_plates

theta = (k joint stiffness per area [Pa/m], E effective tube modulus [Pa], rho_p end-plate
density [kg/m^3], i.e. the end-plate mass). Least squares (scipy ``least_squares``, bounds,
log k) minimises the relative frequency errors r_n = f_n(theta) / f_n,measured - 1 of the first
six longitudinal modes, plus a small Tikhonov term lambda (E / E0 - 1, rho_p / rho_p0 - 1),
lambda = 0.01: the six frequencies leave a valley of near-equivalent (k, E, rho_p), and the term
picks its member closest to the nominal values. Each evaluation solves the eigenproblem projected on a reduced basis V
(Rayleigh-Ritz): the axially dominated full modes at the nominal point and at a soft joint, plus those
at each fitted point until the full model confirms the reduced frequencies (to 0.2 %); the
reported table comes from the full model.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.optimize import least_squares

from .modal import PERNAS2020_MEASURED_HZ, Classifier, eigenmodes

PARAMS = ("joint_stiffness_Pa_per_m", "tube_E_Pa", "plate_rho_kg_per_m3")


class TubeUpdater:
    PARAMS = PARAMS          # the names of the three updated parameters, in the fit's order

    def __init__(self, structure, measured=PERNAS2020_MEASURED_HZ, n_modes: int = 80,
                 regularization: float = 0.01):
        s = structure
        self.s, self.measured, self.n_modes = s, np.asarray(measured, float), n_modes
        self.E0 = s.materials["tube"].E
        self.rho0 = s.materials["end_plate_impact"].rho
        self.k0 = s.ties[0].stiffness
        self.K = [s.K_regions["tube"],
                  s.K_regions["end_plate_impact"] + s.K_regions["end_plate_far"],
                  sum(s.K_ties.values())]
        self.M = [np.repeat(s.mass_regions["tube"], 3),
                  np.repeat(s.mass_regions["end_plate_impact"] +
                            s.mass_regions["end_plate_far"], 3)]
        cl = Classifier(s)
        n = s.n_nodes
        ii = np.arange(n)
        rows = np.repeat(cl.bin, 3)
        cols = (3 * ii[:, None] + np.arange(3)).ravel()
        vals = (cl.m[:, None] * cl.a[None, :] / cl.Ms[cl.bin][:, None]).ravel()
        self.L = sp.csr_matrix((vals, (rows, cols)), shape=(cl.nb, 3 * n))
        self.Ms = cl.Ms
        self.cl = cl
        self.V = None
        self.reg = regularization
        self.bounds = {"joint_stiffness_Pa_per_m": (1e9, 1e15),
                       "tube_E_Pa": (0.6 * self.E0, 1.1 * self.E0),
                       "plate_rho_kg_per_m3": (0.8 * self.rho0, 1.6 * self.rho0)}

    def operators(self, k, E, rho_p):
        K = (E / self.E0) * self.K[0] + self.K[1] + (k / self.k0) * self.K[2]
        return K.tocsr(), self.M[0] + (rho_p / self.rho0) * self.M[1]

    def full(self, k, E, rho_p):
        """Full-model frequencies [Hz], shapes and longitudinal flags."""
        K, M = self.operators(k, E, rho_p)
        f, ph = eigenmodes(K, M, self.n_modes)
        lon = np.array([self.cl.kind(f[i], ph[:, i], abs(f).max()) == "longitudinal"
                        for i in range(len(f))])
        return f, ph, lon

    def add_basis(self, shapes, f=None):
        """Add the axially dominated full modes (longitudinal energy fraction > 0.2) to V."""
        el = self.Ms @ (self.L @ shapes) ** 2
        tot = ((self.M[0] + self.M[1])[:, None] * shapes ** 2).sum(axis=0)
        shapes = shapes[:, (el / tot > 0.2) & (np.abs(f) > 1.0 if f is not None else True)]
        V = shapes if self.V is None else np.hstack([self.V, shapes])
        Mn = self.M[0] + self.M[1]
        G = V.T @ (Mn[:, None] * V)
        w, U = np.linalg.eigh(G)
        keep = w > 1e-10 * w.max()
        self.V = V @ (U[:, keep] / np.sqrt(w[keep]))
        V = self.V
        self.Kr = [V.T @ (Ki @ V) for Ki in self.K]
        self.Mr = [V.T @ (Mi[:, None] * V) for Mi in self.M]
        self.Lr = self.L @ V
        self.Mr_nom = self.Mr[0] + self.Mr[1]

    def reduced(self, k, E, rho_p):
        Kr = (E / self.E0) * self.Kr[0] + self.Kr[1] + (k / self.k0) * self.Kr[2]
        Mr = self.Mr[0] + (rho_p / self.rho0) * self.Mr[1]
        lam, Q = sla.eigh(0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T))
        f = np.sqrt(np.abs(lam)) * np.sign(lam) / (2 * np.pi)
        el = self.Ms @ (self.Lr @ Q) ** 2
        tot = (Q * (self.Mr_nom @ Q)).sum(axis=0)
        lon = (el / tot > 0.5) & (np.abs(f) > 1.0)
        return f, lon

    def residuals(self, f, lon):
        fl = f[lon][: len(self.measured)]
        r = np.ones(len(self.measured))
        r[: len(fl)] = fl / self.measured[: len(fl)] - 1.0
        return r

    def fit(self, max_rounds: int = 4, log=print):
        x0 = (self.k0, self.E0, self.rho0)
        f, ph, lon = self.full(*x0)
        self.nominal = (f, lon)
        self.add_basis(ph, f)
        f2, ph2, _ = self.full(self.k0 * 1e-4, self.E0, self.rho0)
        self.add_basis(ph2, f2)
        lo = np.array([np.log10(self.bounds[PARAMS[0]][0]), self.bounds[PARAMS[1]][0] /
                       self.E0, self.bounds[PARAMS[2]][0] / self.rho0])
        hi = np.array([np.log10(self.bounds[PARAMS[0]][1]), self.bounds[PARAMS[1]][1] /
                       self.E0, self.bounds[PARAMS[2]][1] / self.rho0])

        def theta(z):
            return 10 ** z[0], z[1] * self.E0, z[2] * self.rho0

        z = np.array([np.log10(self.k0) - 3, 0.85, 1.1])
        for rnd in range(max_rounds):
            best = None
            for start in (z, np.array([8.0 + 0.5 * rnd, 0.85, 1.0]),
                          np.array([11.0, 0.8, 1.3])):
                res = least_squares(lambda q: np.concatenate([
                    self.residuals(*self.reduced(*theta(q))), self.reg * (q[1:] - 1.0)]),
                                    np.clip(start, lo + 1e-9, hi - 1e-9), bounds=(lo, hi),
                                    x_scale=[1.0, 0.1, 0.1], diff_step=1e-4)
                if best is None or res.cost < best.cost:
                    best = res
            z = best.x
            fr, lr = self.reduced(*theta(z))
            ff, phf, lf = self.full(*theta(z))
            a, b = self.residuals(fr, lr), self.residuals(ff, lf)
            gap = np.abs((a - b) / (1 + b)).max()
            log(f"  round {rnd + 1}: reduced basis {self.V.shape[1]} vectors, max |reduced - "
                f"full| = {100 * gap:.2f} %")
            if gap < 2e-3:
                break
            self.add_basis(phf, ff)
        self.theta = theta(z)
        self.profile = self.joint_profile(lo, hi, theta)
        self.full_result = (ff, lf)
        self.jac = best.jac
        return dict(zip(PARAMS, self.theta))

    def joint_profile(self, lo, hi, theta, decades=(9, 10, 11, 12, 13, 14, 15)):
        """Best fit of (E, rho_p) at fixed joint stiffnesses: [(k, E, rho_p, max |error|)]
        from the reduced model; shows how well the data constrain the joint."""
        out = []
        for d in decades:
            if not lo[0] <= d <= hi[0]:
                continue
            res = least_squares(lambda q: self.residuals(*self.reduced(*theta(
                np.r_[d, q]))), np.array([0.85, 1.2]), bounds=(lo[1:], hi[1:]),
                x_scale=[0.1, 0.1], diff_step=1e-4)
            k, E, rho = theta(np.r_[d, res.x])
            out.append((k, E, rho, float(np.abs(self.residuals(*self.reduced(k, E,
                                                                              rho))).max())))
        return out
