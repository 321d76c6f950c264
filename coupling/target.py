"""What the coupling loop asks of a target: the ``Target`` protocol (SI units).

A target is the other side of the partitioned scheme: a surface of triangles the bird's particles
meet, the stable step of whatever moves under it, and the read-outs a gas-gun rig reports. Two
implement it: ``rigid_wall.RigidWall`` (immovable, load cells and pressure sensors) and
``fe_target.StructureTarget`` (the explicit finite-element structure of ``structure/``). The loop
(``scheme``, ``recorder``, ``finish``) calls nothing else, so a new kind of target is a class with
these members and no change to the loop.
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Target(Protocol):
    """The surface and the stepping of one target, seen from the contact and the loop.

    Geometry: ``normal`` (outward unit normal of the impact face), ``tangent`` (first in-plane
    axis, for aiming and oblique impact), ``centre`` (impact point [m]), ``size`` (extent [m]),
    ``contact_mass`` (lightest face node [kg]; inf for an immovable node), ``moves`` (whether the
    surface nodes move), ``columns`` (the history columns of ``readings``). ``nodes``,
    ``velocities`` (n, 3) and ``tris`` (n_tris, 3, indices into ``nodes``) are the current
    contact surface."""

    normal: np.ndarray
    tangent: np.ndarray
    centre: np.ndarray
    size: float
    contact_mass: float
    moves: bool
    columns: list

    @property
    def nodes(self) -> np.ndarray: ...

    @property
    def velocities(self) -> np.ndarray: ...

    @property
    def tris(self) -> np.ndarray: ...

    def stable_dt(self) -> float:
        """The target's own stable step [s] (inf: it does not constrain the step)."""

    def step_counts(self) -> dict:
        """What one of its steps works through, for the step plan's cost estimate
        (``step_plan.target_cost``); {} for a target that does not step."""

    def predict(self, dt: float) -> None:
        """First half of a step in lockstep with the bird: positions at t + dt."""

    def correct(self, dt: float, node_force: np.ndarray) -> None:
        """Second half of a lockstep step under the new nodal contact force [N]."""

    def advance(self, dt: float, node_force: np.ndarray) -> None:
        """One whole (sub)step under the nodal contact force held over it [N]."""

    def refresh_surface(self, t: float) -> bool:
        """Renew the contact surface after a change of topology (erosion) seen at time ``t`` [s];
        True when it changed."""

    def energies(self) -> dict:
        """{kinetic_J, internal_J, dissipated_J} of the target."""

    def received_work(self) -> float:
        """Work the contact forces did on the target [J], as its step accounts it."""

    def momentum(self) -> np.ndarray:
        """Total momentum of the target [N s]."""

    def readings(self, contact, particles, h: float) -> dict:
        """The sensor columns at the current time, from the contact result and the particles."""

    def check(self, t: float) -> None:
        """Raise ``projectile.solver.Divergence`` when the target's state is no longer finite."""

    def vtk(self) -> tuple:
        """(points, cells, point data) for a VTU frame."""

    def field(self, spec: dict) -> tuple:
        """(reference coordinates, displacement) of a field window (see ``TargetConfig.fields``)."""

    def relax(self):
        """The relaxation after the impact: (summary figures, residual deflection lines), or
        ({}, None) for a target that has none."""

    def figures(self) -> dict:
        """Target-specific summary figures at the end of a run (erosion: punctured ...)."""
