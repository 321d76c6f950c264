"""Mass scaling of small plate elements to the step of the others.

Explicit codes add mass only where an element's own stable step is below a target (LS-DYNA's
*CONTROL_TIMESTEP with DT2MS < 0, Radioss's /DT/NODA; Hallquist, LS-DYNA Theory Manual, "Time
step control"), so that a few small elements do not set the step of the whole model. Here:
the in-plane stable step of a plate element (its through-thickness modes are selective mass
scaling's, ``mass_scaling.py``) grows with its in-plane size over the wave speed,

    dt_e ~ h_e / c,   h_e = sqrt(V_e / t_e),

V_e its volume and t_e its extent along the plate normal, and with the square root of its
mass (c ~ 1 / sqrt(rho)). Scaling the masses of an element's nodes by

    f_e = max((h_target / h_e)^2, 1)

lifts its step to that of an element of size h_target; a node shared by several elements
takes the largest of their factors. Momentum and energy stay consistent (the scaled masses
are the model's masses); the price is inertia that the scaled elements do not have, so it is
meant for small regions whose inertia hardly matters (a plate's border under its clamping
frames, where meshed bolt holes put elements a third of the free span's size). The mass added
is returned and reported. Units: SI.
"""
from __future__ import annotations

import numpy as np


def in_plane_size(X, corners, volumes, axis) -> np.ndarray:
    """h_e = sqrt(V_e / t_e) [m] of the elements with corner nodes ``corners`` (ne, 8) at ``X``,
    volumes ``volumes`` (ne,) [m^3] and t_e their corners' extent along ``axis``."""
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    z = X[corners] @ a                                   # (ne, 8)
    t = np.ptp(z, axis=1)
    return np.sqrt(np.abs(volumes) / np.where(t > 0, t, np.inf))


def node_factors(conn, h, h_target: float, n_nodes: int) -> np.ndarray:
    """The mass factor of each node (n_nodes,): the largest (h_target / h_e)^2, at least 1, of
    the elements ``conn`` (ne, nodes per element) it belongs to, h_e = ``h``."""
    f_e = np.maximum((h_target / h) ** 2, 1.0)
    f = np.ones(n_nodes)
    np.maximum.at(f, np.asarray(conn), np.repeat(f_e[:, None], np.shape(conn)[1], axis=1))
    return f
