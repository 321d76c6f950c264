"""Curved panels: the parametric rotorcraft windshield [Cwiklak2024] and the shared step that
turns a quadrilateral mesh of a curved surface into a one-element-thick hexahedral panel with
the named groups a target needs (also used by ``meshes.step_import`` for a user's CAD surface).

[Cwiklak2024] (Archives of Transport 70(2) 79-96) reports that a 1 kg gelatine bird at about
50 m/s punctured the polycarbonate windshield of an SW-4 helicopter, but gives no drawing of
it. ``windshield`` builds a doubly curved panel whose every dimension is *assumed*:

- ``span`` 0.80 m (chord across, x) and ``height`` 0.60 m (chord up, y), measured in projection
  on the x-y plane: *assumed*, the size of one front panel of a small (five-seat) helicopter's
  windshield, about the pilot's field of view;
- ``radius_span`` 1.2 m (the horizontal section, y = 0, a circle of this radius) and
  ``radius_height`` 2.0 m (the vertical section, x = 0): *assumed*; a windshield wraps more
  across than up, and these give centre sagittas of 67 and 23 mm (span^2 / (8 R)), a visibly
  but not strongly curved panel;
- ``thickness`` 4 mm: *assumed* equal to the study's tested polycarbonate plate;
- ``frame_width`` 40 mm: *assumed*, the border strip clamped in the frame (the groups
  ``frame_front``, ``frame_back``, ``clamped``);
- four load sensors carry the frame, one under each side: ``sensor_1`` (+x), ``sensor_2``
  (+y), ``sensor_3`` (-x), ``sensor_4`` (-y), the frame strip split at its corners along the
  diagonals; *assumed* (the study gives no mounting). The nodes on a split line belong to both
  neighbours (a few nodes at each corner, where a clamped edge carries little load), so the
  four reactions add up to the reaction over ``clamped``, the frame's total, only within a few
  per cent (within 2.3 % in the full case).

The outer (impact) surface is z = t + (sqrt(Rs^2 - x^2) - Rs) + (sqrt(Rh^2 - y^2) - Rh): its
apex, the impact point, is (0, 0, t) and the bird comes from +z. The mesh is a structured grid
in x-y (``size`` in the free span, the frame strip in whole elements), one element through the
thickness. Thickening: each inner node lies below its outer node along the axis z, by t / cos
of the surface's angle to the x-y plane, so the thickness normal to the surface is t (to
O(t^2 / R)) and the nodes of a through-thickness column share x and y, as selective mass
scaling along z (``target.mass_scaling_axis``) expects.

Groups: volume ``panel``; surfaces ``impact_face`` and ``back_face`` (the free span, outer and
inner), ``frame_front``, ``frame_back``, ``clamped`` (both), ``sensor_1``..``sensor_4``,
``edges`` (the rim); gauges ``centre_back`` (inner surface at the centre),
``quarter_height_back`` (0, height / 4) and ``quarter_span_back`` (span / 4, 0), on the inner
surface. SI units (m).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .target import TargetMesh, _reorient
from .validation import length, require

MAX_TILT_DEG = 60.0   # a panel's surface may turn at most this far from its mean plane


@dataclass(frozen=True)
class WindshieldConfig:
    """The parametric windshield's dimensions [m] (module docstring); validated on creation."""
    span: float = 0.80
    height: float = 0.60
    radius_span: float = 1.2
    radius_height: float = 2.0
    thickness: float = 4e-3
    frame_width: float = 0.040
    size: float = 0.025

    def __post_init__(self):
        n = "windshield"
        for key in ("span", "height", "radius_span", "radius_height", "thickness", "frame_width", "size"):
            length(f"{n}.{key}", getattr(self, key))
        smallest = min(self.span, self.height)
        if self.thickness >= smallest:
            raise ValueError(f"{n}.thickness = {self.thickness} m: a panel thicker than it is wide "
                             f"({smallest} m), expected a thickness in m (mm given?)")
        sin_max = math.sin(math.radians(MAX_TILT_DEG))
        for key, chord in (("radius_span", self.span), ("radius_height", self.height)):
            r_min = chord / 2 / sin_max
            if getattr(self, key) < r_min:
                raise ValueError(f"{n}.{key} = {getattr(self, key)} m: too small for the {chord} m chord, "
                                 f"expected a radius of at least {r_min:.4g} m (chord / sqrt(3): the edge at "
                                 f"most {MAX_TILT_DEG:g} deg from the centre's plane)")
        if 2 * self.frame_width >= smallest:
            raise ValueError(f"{n}.frame_width = {self.frame_width} m: leaves no free span, expected a "
                             f"frame strip narrower than half the panel ({smallest / 2} m)")
        require(f"{n}.size", self.size <= smallest / 2, self.size, "m",
                f"an element size in m up to half the panel's {smallest} m (mm given?)")

    def surface_z(self, x, y):
        """Height of the outer surface [m] at (x, y) [m]."""
        rs, rh = self.radius_span, self.radius_height
        return self.thickness + (np.sqrt(rs ** 2 - x ** 2) - rs) + (np.sqrt(rh ** 2 - y ** 2) - rh)

    def inner_z(self, x, y):
        """Height of the inner surface [m] below (x, y): the outer one less t / cos(tilt)."""
        rs, rh = self.radius_span, self.radius_height
        gx, gy = x / np.sqrt(rs ** 2 - x ** 2), y / np.sqrt(rh ** 2 - y ** 2)
        return self.surface_z(x, y) - self.thickness * np.sqrt(1 + gx ** 2 + gy ** 2)


def _breaks(chord: float, frame: float, size: float) -> np.ndarray:
    """Grid lines across a chord [m]: the frame strips in whole elements of about ``size``, the
    free span in an even number of them (a grid line through the centre)."""
    nf = max(1, math.ceil(frame / size - 1e-9))
    ni = max(2, 2 * math.ceil((chord - 2 * frame) / size / 2 - 1e-9))
    a, b = chord / 2, chord / 2 - frame
    return np.concatenate([np.linspace(-a, -b, nf + 1), np.linspace(-b, b, ni + 1)[1:],
                           np.linspace(b, a, nf + 1)[1:]])


def frame_sides(centroids: np.ndarray, centre, e1, e2, half1: float, half2: float) -> np.ndarray:
    """Sensor index 1..4 of each frame face (centroids (n, 3) [m]): the side of the panel it lies
    on, +e1, +e2, -e1, -e2, split along the diagonals of the half-extents ``half1``, ``half2``."""
    d = centroids - np.asarray(centre, float)
    u, v = d @ np.asarray(e1, float) / half1, d @ np.asarray(e2, float) / half2
    return np.where(np.abs(u) >= np.abs(v), np.where(u >= 0, 1, 3), np.where(v >= 0, 2, 4))


def _boundary_edges(quads: np.ndarray) -> np.ndarray:
    """(n, 2) node pairs of the edges used by one quad only (the rim), in quad order."""
    e = np.stack([quads, np.roll(quads, -1, axis=1)], axis=2).reshape(-1, 2)
    key = np.sort(e, axis=1)
    _, inv, count = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return e[count[inv.ravel()] == 1]


def thicken(points, quads, axis, thickness: float, name: str):
    """Inner nodes of an outer surface mesh (points (n, 3), quads (m, 4)) moved against the unit
    ``axis`` by t / cos(angle of the local normal to the axis): (all points (2n, 3), hexahedra
    (m, 8), the inner quads). A surface turning more than MAX_TILT_DEG from the axis is refused."""
    P, Q = np.asarray(points, float), np.asarray(quads, np.int64)
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    c = P[Q]
    nq = np.cross(c[:, 2] - c[:, 0], c[:, 3] - c[:, 1])
    nq *= np.sign(nq @ a)[:, None]                       # each face's normal towards the bird
    nn = np.zeros_like(P)
    np.add.at(nn, Q.ravel(), np.repeat(nq, 4, axis=0))
    nn /= np.linalg.norm(nn, axis=1)[:, None]
    cos = nn @ a
    if cos.min() < math.cos(math.radians(MAX_TILT_DEG)):
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, float(cos.min())))))
        raise ValueError(f"{name}: the surface turns {tilt:.0f} deg from its mean normal {np.round(a, 3).tolist()}, "
                         f"expected a panel within {MAX_TILT_DEG:g} deg of its mean plane (one thickness axis)")
    inner = P - a * (thickness / cos)[:, None]
    n = len(P)
    allp = np.vstack([P, inner])
    hexes = _reorient(allp, np.hstack([Q + n, Q]))
    return allp, hexes, Q + n


def panel_mesh(name: str, points, quads, frame, sides, axis, thickness: float, gauges, info,
               where: str = "") -> TargetMesh:
    """The hexahedral panel of an outer surface mesh with its groups (module docstring):
    ``frame`` (m,) bool marks the clamped border's faces, ``sides`` (m,) their sensor 1..4,
    ``gauges`` {name: (3,) point [m]}, ``info`` the builder's figures (``frame_width`` [m]);
    ``where`` starts the error lines (default: the mesh name)."""
    where = where or name
    allp, hexes, inner = thicken(points, quads, axis, thickness, where)
    Q = np.asarray(quads, np.int64)
    frame = np.asarray(frame, bool)
    if frame.all() or not frame.any():
        raise ValueError(f"{where}: frame_width = {info.get('frame_width')} m: leaves "
                         f"{'no free span' if frame.all() else 'no frame face'}, expected a frame strip "
                         "of at least half an element and less than half the panel")
    n = len(points)
    rim = _boundary_edges(Q)
    surfaces = {"impact_face": Q[~frame], "back_face": inner[~frame], "frame_front": Q[frame],
                "frame_back": inner[frame], "clamped": np.vstack([Q[frame], inner[frame]])}
    for k in range(1, 5):
        pick = frame & (np.asarray(sides) == k)
        if not pick.any():
            raise ValueError(f"{where}: no frame face on side {k} (sensor_{k}), expected a frame all round "
                             "the panel")
        surfaces[f"sensor_{k}"] = np.vstack([Q[pick], inner[pick]])
    surfaces["edges"] = np.column_stack([rim[:, 0], rim[:, 1], rim[:, 1] + n, rim[:, 0] + n])
    mesh = TargetMesh(name, allp, hexes, {"panel": np.arange(len(hexes))}, surfaces,
                      {k: np.asarray(v, float) for k, v in gauges.items()})
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    mesh.info.update(dict(element="hex2", axis=tuple(a.tolist()), thickness=thickness,
                          material={"panel": "polycarbonate"}, reference="[Cwiklak2024]"))
    mesh.info.update(info)
    return mesh


def windshield(span: float = 0.80, height: float = 0.60, radius_span: float = 1.2,
               radius_height: float = 2.0, thickness: float = 4e-3, frame_width: float = 0.040,
               size: float = 0.025) -> TargetMesh:
    """The *assumed* SW-4 windshield panel of [Cwiklak2024] (module docstring): doubly curved,
    ``span`` x ``height`` in projection, section radii ``radius_span`` (across) and
    ``radius_height`` (up), ``thickness`` one Hex2 element, a ``frame_width`` clamped border on
    four side sensors; element ``size`` [m]. All lengths in m."""
    cfg = WindshieldConfig(span, height, radius_span, radius_height, thickness, frame_width, size)
    xs = _breaks(span, frame_width, size)
    ys = _breaks(height, frame_width, size)
    X, Y = np.meshgrid(xs, ys, indexing="xy")
    pts = np.column_stack([X.ravel(), Y.ravel(), cfg.surface_z(X, Y).ravel()])
    nx = len(xs)
    j, i = np.meshgrid(np.arange(len(ys) - 1), np.arange(nx - 1), indexing="ij")
    k = (j * nx + i).ravel()
    quads = np.column_stack([k, k + 1, k + nx + 1, k + nx])
    cen = pts[quads].mean(axis=1)
    tol = 1e-9 * span
    frame = ((np.abs(cen[:, 0]) > span / 2 - frame_width + tol)
             | (np.abs(cen[:, 1]) > height / 2 - frame_width + tol))
    sides = frame_sides(cen, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), span / 2, height / 2)
    gauges = {"centre_back": (0.0, 0.0, float(cfg.inner_z(0.0, 0.0))),
              "quarter_height_back": (0.0, height / 4, float(cfg.inner_z(0.0, height / 4))),
              "quarter_span_back": (span / 4, 0.0, float(cfg.inner_z(span / 4, 0.0)))}
    sag = [r - math.sqrt(r * r - c * c / 4) for r, c in ((radius_span, span), (radius_height, height))]
    info = dict(builder="windshield", span=span, height=height, radius_span=radius_span,
                radius_height=radius_height, frame_width=frame_width, size=size,
                impact_point=(0.0, 0.0, thickness), sagitta_span_m=sag[0], sagitta_height_m=sag[1],
                note="doubly curved panel, one Hex2 element through the thickness; dimensions assumed")
    return panel_mesh("windshield", pts, quads, frame, sides, (0.0, 0.0, 1.0), thickness, gauges, info)
