"""A user's CAD panel: a STEP or IGES surface or solid, read through Gmsh's OpenCASCADE kernel
(``gmsh.model.occ.importShapes``), meshed with quadrilaterals and thickened into the
one-element-thick hexahedral panel of ``meshes.windshield.panel_mesh`` with the same groups
(``impact_face``, ``back_face``, ``frame_front``, ``frame_back``, ``clamped``,
``sensor_1``..``sensor_4``, ``edges``; gauges ``centre_back``, ``quarter_span_back``,
``quarter_height_back``), so the windshield case runs on it with ``target.mesh = "FILE.step"``.

Reading of the file (all *assumed* conventions, stated here because a CAD file says nothing
of them):

- a surface (or several, glued where they share edges) is the panel's **outer** face, the one
  the bird strikes; the panel is thickened inwards by ``thickness`` [m] (required);
- a solid is replaced by its largest face (the outer skin of a panel bulging towards the
  bird), thickened by ``thickness``, by default the solid's volume over that face's area;
- the thickness axis is the panel's thinnest direction (the smallest principal axis of its
  nodes), pointing to the side the panel bulges towards (its centre ahead of its rim); a flat
  panel takes its surface's own normal; ``flip=True`` strikes the other side. The panel must
  stay within 60 deg of the plane normal to that axis;
- the clamped border (``frame_*``) is the faces whose centroids lie within ``frame_width``
  [m] of the surface's free edges; its four sides (``sensor_<k>``: +e1, +e2, -e1, -e2 of the
  two in-plane principal axes, split along the diagonals) are the four load sensors;
- the impact point is the outer node nearest to the line through the panel's area centroid
  along the axis; the gauges are inner nodes (the centre, a quarter of the extent along e1
  and along e2). CAD files are usually in mm: ``units = "mm"`` scales the file by 1e-3.

Errors (one line, naming the file or field, its unit and what was expected): a missing,
empty or unreadable file, a file without a surface, a thickness <= 0 or not smaller than the
panel, a frame strip that leaves no free span or takes no face.
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .target import TargetMesh, gmsh_session
from .validation import fail, length
from .windshield import _boundary_edges, frame_sides, panel_mesh

CAD_SUFFIXES = (".step", ".stp", ".iges", ".igs")
UNITS = {"m": 1.0, "mm": 1e-3}


@dataclass(frozen=True)
class StepPanelConfig:
    """What ``step_panel`` was asked for: the file, ``thickness`` [m] (None: from a solid),
    ``frame_width`` [m], element ``size`` [m], ``flip`` the struck side, the file's ``units``."""
    path: str
    thickness: float | None = None
    frame_width: float = 0.030
    size: float = 0.025
    flip: bool = False
    units: str = "m"

    def __post_init__(self):
        p = self.path
        if not p.lower().endswith(CAD_SUFFIXES):
            raise ValueError(f"mesh file '{p}': unknown CAD suffix, expected a STEP (.step, .stp) or IGES "
                             "(.iges, .igs) file")
        if not os.path.isfile(p):
            raise ValueError(f"mesh file '{p}': not found, expected an existing STEP or IGES file")
        if os.path.getsize(p) == 0:
            raise ValueError(f"mesh file '{p}': empty (0 bytes), expected a STEP or IGES file with a surface "
                             "or solid")
        if self.units not in UNITS:
            fail(f"mesh file '{p}': units", self.units, "", f"one of {sorted(UNITS)}")
        for key in ("thickness", "frame_width", "size"):
            if key != "thickness" or self.thickness is not None:     # None: from a solid
                length(f"mesh file '{p}': {key}", getattr(self, key))


@contextlib.contextmanager
def _quiet_fds():
    """OpenCASCADE's reader prints its own messages on the process's stdout/stderr: hold them
    back (the one-line error says what went wrong)."""
    saved = [os.dup(1), os.dup(2)]
    with tempfile.TemporaryFile() as sink:
        try:
            os.dup2(sink.fileno(), 1)
            os.dup2(sink.fileno(), 2)
            yield
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)


def _import(gmsh, cfg: StepPanelConfig):
    """Import the file into the OCC model: (face tags to mesh, default thickness [m] or None)."""
    occ = gmsh.model.occ
    try:
        with _quiet_fds():
            occ.importShapes(cfg.path)
    except Exception as exc:                      # gmsh raises a plain Exception
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else "no reason given"
        raise ValueError(f"mesh file '{cfg.path}': unreadable by Gmsh's OpenCASCADE importer ({first}), "
                         "expected a STEP or IGES file with a surface or solid") from None
    if UNITS[cfg.units] != 1.0:
        occ.dilate(occ.getEntities(), 0, 0, 0, *(3 * [UNITS[cfg.units]]))
    occ.synchronize()
    vols = [t for _, t in gmsh.model.getEntities(3)]
    faces = [t for _, t in gmsh.model.getEntities(2)]
    if not faces:
        n1, n0 = len(gmsh.model.getEntities(1)), len(gmsh.model.getEntities(0))
        raise ValueError(f"mesh file '{cfg.path}': no surface or solid ({n1} curves, {n0} points), expected "
                         "a STEP or IGES file with a surface or solid to mesh")
    if vols:
        return _solid_skin(gmsh, vols, cfg)
    if len(faces) > 1:
        occ.removeAllDuplicates()                 # glue patches that share edges
        occ.synchronize()
        faces = [t for _, t in gmsh.model.getEntities(2)]
    return faces, None, None


def _solid_skin(gmsh, vols, cfg: StepPanelConfig):
    """The struck skin of a solid panel: of its two largest faces, the one ahead on the side
    the panel bulges towards (the other with ``flip``); (its tag, volume / its area [m],
    outward direction: from the other skin's centroid to its own)."""
    occ = gmsh.model.occ
    bound = sorted({t for _, t in gmsh.model.getBoundary([(3, v) for v in vols], oriented=False)})
    area = {t: occ.getMass(2, t) for t in bound}
    if len(bound) < 2:
        raise ValueError(f"mesh file '{cfg.path}': a solid with one face, expected a panel solid with two skins")
    a, b = sorted(bound, key=area.get)[-2:][::-1]
    ca, cb = (np.array(occ.getCenterOfMass(2, t)) for t in (a, b))
    curves = [t for _, t in gmsh.model.getBoundary([(2, a)], oriented=False)]
    length = np.array([occ.getMass(1, c) for c in curves])
    rim = (np.array([occ.getCenterOfMass(1, c) for c in curves]) * length[:, None]).sum(axis=0) / length.sum()
    d = ca - cb                                   # across the thickness, from b to a
    bulge = (ca - rim) @ d
    if abs(bulge) < 1e-3 * (d @ d):               # a flat slab: the skin on the upper side
        bulge = d[np.argmax(np.abs(d))]
    outer, inner = (a, b) if bulge >= 0 else (b, a)
    if cfg.flip:
        outer, inner = inner, outer
    co, ci = (np.array(occ.getCenterOfMass(2, t)) for t in (outer, inner))
    volume = sum(occ.getMass(3, v) for v in vols)
    return [outer], volume / area[outer], co - ci


def _quad_mesh(gmsh, faces, size: float, path: str):
    """All-quadrilateral surface mesh of ``faces``: (points (n, 3), quads (m, 4)) [m]."""
    for opt, v in (("MeshSizeMin", 0.5 * size), ("MeshSizeMax", size), ("MeshSizeFromCurvature", 0),
                   ("MeshSizeFromPoints", 0), ("RecombineAll", 1)):
        gmsh.option.setNumber(f"Mesh.{opt}", v)
    for alg, rec, sub in ((8, 1, 0), (6, 1, 0), (5, 1, 0), (8, 2, 0), (6, 1, 1)):
        gmsh.model.mesh.clear()
        gmsh.option.setNumber("Mesh.Algorithm", alg)
        gmsh.option.setNumber("Mesh.RecombinationAlgorithm", rec)
        gmsh.option.setNumber("Mesh.SubdivisionAlgorithm", sub)
        try:
            gmsh.model.mesh.generate(2)
        except Exception:                         # an algorithm refusing this surface: the next
            continue
        conn = [gmsh.model.mesh.getElements(2, f) for f in faces]
        if all(set(int(t) for t in types) <= {3} for types, _, _ in conn):
            break
    else:
        raise ValueError(f"mesh file '{path}': size = {size} m: no all-quadrilateral surface mesh found, "
                         "expected a smaller size")
    tags, xyz, _ = gmsh.model.mesh.getNodes()
    quads = np.concatenate([en.astype(np.int64).reshape(-1, 4) for _, _, e in conn for en in e])
    used, inv = np.unique(quads, return_inverse=True)
    index = np.full(int(tags.max()) + 1, -1, np.int64)
    index[tags.astype(np.int64)] = np.arange(len(tags))
    return xyz.reshape(-1, 3)[index[used]], inv.reshape(-1, 4)


def _frame_of_axes(points, quads, flip: bool, outward=None):
    """``outward``: the known struck side (a solid's), else the bulge rule (module docstring).
    (area centroid, e1, e2, axis, half-extents along e1 and e2, area-weighted face centroids)."""
    c = points[quads]
    cen = c.mean(axis=1)
    nq = np.cross(c[:, 2] - c[:, 0], c[:, 3] - c[:, 1])
    area = 0.5 * np.linalg.norm(nq, axis=1)
    centre = (cen * area[:, None]).sum(axis=0) / area.sum()
    d = cen - centre
    _, vec = np.linalg.eigh((d * area[:, None]).T @ d)    # ascending: axis, e2, e1
    vec[np.abs(vec) < 1e-6] = 0.0                         # a panel square to the frame: exact axes
    vec /= np.linalg.norm(vec, axis=0)
    axis, e2, e1 = vec[:, 0], vec[:, 1], vec[:, 2]
    rim = np.unique(_boundary_edges(quads))
    bulge = (centre - points[rim].mean(axis=0)) @ axis
    ext = float(np.ptp(points, axis=0).max())
    if outward is not None:
        axis = axis * (np.sign(np.asarray(outward) @ axis) or 1.0)
    else:
        sign = np.sign(bulge) if abs(bulge) > 1e-6 * ext else np.sign(nq.sum(axis=0) @ axis) or 1.0
        axis = -sign * axis if flip else sign * axis
    for e in (e1, e2):
        e *= np.sign(e[np.argmax(np.abs(e))])
    e2 = np.cross(axis, e1)                               # right-handed (e1, e2, axis)
    half = [0.5 * float(np.ptp(points @ e)) for e in (e1, e2)]
    return centre, e1, e2, axis, half, cen


def _nearest_on_line(points, base, axis) -> int:
    r = points - base
    return int(np.argmin(np.linalg.norm(r - np.outer(r @ axis, axis), axis=1)))


def step_panel(path, thickness: float | None = None, frame_width: float = 0.030, size: float = 0.025,
               flip: bool = False, units: str = "m") -> TargetMesh:
    """The panel of a STEP/IGES surface or solid (module docstring): one Hex2 element through
    ``thickness`` [m], the clamped border ``frame_width`` [m] wide, elements of about ``size``
    [m]; ``flip`` strikes the other side; ``units`` of the file ('m' or 'mm')."""
    cfg = StepPanelConfig(os.fspath(path), thickness, frame_width, size, flip, units)
    name = os.path.splitext(os.path.basename(cfg.path))[0]
    with gmsh_session(name) as gmsh:
        faces, t_solid, outward = _import(gmsh, cfg)
        points, quads = _quad_mesh(gmsh, faces, size, cfg.path)
    t = cfg.thickness if cfg.thickness is not None else t_solid
    if t is None:
        raise ValueError(f"mesh file '{cfg.path}': thickness not given: a surface has no thickness, expected "
                         "--thickness T, the panel's thickness in m")
    centre, e1, e2, axis, half, cen = _frame_of_axes(points, quads, flip, outward)
    if t >= 2 * min(half):
        raise ValueError(f"mesh file '{cfg.path}': thickness = {t} m: not smaller than the panel "
                         f"({2 * min(half):.4g} m across), expected a thickness in m (mm given?)")
    rim = _boundary_edges(quads)
    s = np.linspace(0.0, 1.0, 5)[:, None, None]
    samples = ((1 - s) * points[rim[:, 0]] + s * points[rim[:, 1]]).reshape(-1, 3)
    frame = cKDTree(samples).query(cen)[0] < frame_width
    sides = frame_sides(cen, centre, e1, e2, half[0], half[1])
    k0 = _nearest_on_line(points, centre, axis)
    picks = {"centre_back": k0}
    for gname, e, h in (("quarter_span_back", e1, half[0]), ("quarter_height_back", e2, half[1])):
        picks[gname] = _nearest_on_line(points, centre + 0.5 * h * e, axis)
    info = dict(builder="step_panel", file=cfg.path, frame_width=frame_width, size=size, flip=flip,
                units=units, impact_point=tuple(points[k0].tolist()),
                in_plane_axes=(tuple(e1.tolist()), tuple(e2.tolist())),
                note="CAD surface thickened inwards, one Hex2 element through the thickness")
    mesh = panel_mesh(name, points, quads, frame, sides, axis, t, {}, info, where=f"mesh file '{cfg.path}'")
    n = len(points)                                        # inner node of outer node k: n + k
    mesh.gauges = {g: mesh.points[n + k].copy() for g, k in picks.items()}
    return mesh


def load_cad(path, **params) -> TargetMesh:
    """``step_panel`` with parameters given as strings too (``--set key=value``, case files)."""
    kinds = {"thickness": float, "frame_width": float, "size": float, "flip": bool, "units": str}
    kw = {}
    for k, v in params.items():
        if k not in kinds:
            raise ValueError(f"step_panel.{k}: unknown parameter, expected one of {list(kinds)}")
        if isinstance(v, str) and kinds[k] is bool:
            if v.lower() not in ("1", "true", "yes", "0", "false", "no"):
                raise ValueError(f"step_panel.{k} = '{v}': expected true or false")
            v = v.lower() in ("1", "true", "yes")
        elif isinstance(v, str) and kinds[k] is float:
            try:
                v = float(v)
            except ValueError:
                raise ValueError(f"step_panel.{k} = '{v}' m: expected a number (a length in m)") from None
        kw[k] = v
    return step_panel(path, **kw)
