"""Flat targets: bolted aluminium plate [Zhou2019, Delsart2017], gasketed laminated glass
[Zhou2019], polycarbonate plate [Cwiklak2024], rigid plate on load cells [Cwiklak2022,
Delsart2017]. Gmsh OCC geometry, quadrilateral surface mesh extruded one element per layer.

Frame: the plate lies in x-y, centred on the origin, back face at z = 0, impact face at
z = total thickness (the projectile comes from +z, travelling along -z). Values marked
*assumed* in the reference are parameters here.

Physical groups (those that apply): volumes per layer (``plate``, ``glass_front``, ``tpu``,
``glass_back``, ``gasket_front``, ``gasket_back``); surfaces ``impact_face``, ``back_face``,
``clamped_front``, ``clamped_back``, ``clamped`` (both), ``edges`` (outer rim), ``bolt_holes`` and
``bolt_hole_<i>`` (hole walls), ``load_cell_<i>`` (support patches); gauge points.
"""
from __future__ import annotations

import math

import numpy as np

from .target import TargetMesh, gmsh_session, gmsh_to_target
from .validation import fail, length as _length, require


def perimeter_holes(length: float, width: float, inset: float, per_side: int | None = None,
                    pitch: float | None = None) -> list[tuple[float, float]]:
    """Hole centres on the rectangle ``inset`` in from the plate edge [m], either
    ``per_side`` evenly spaced holes on each side (corners excluded, [Zhou2019] assumed
    layout: 3 per side) or about every ``pitch`` metres with corners ([Delsart2017])."""
    a, b = length / 2 - inset, width / 2 - inset
    if per_side is not None:
        s = [(-1 + 2 * (i + 1) / (per_side + 1)) for i in range(per_side)]
        return ([(a * t, -b) for t in s] + [(a, b * t) for t in s] +
                [(-a * t, b) for t in s] + [(-a, -b * t) for t in s])
    nx, ny = max(1, round(2 * a / pitch)), max(1, round(2 * b / pitch))
    pts = [(-a + 2 * a * i / nx, -b) for i in range(nx)] + [(a, -b + 2 * b * j / ny)
                                                           for j in range(ny)]
    return pts + [(-x, -y) for x, y in pts]


def _flat_target(name, length, width, layers, size, holes=(), hole_diameter=0.01,
                 free_span=None, gasket=0.0, supports=(), support_diameter=0.04,
                 disc=False, gauges=None, info=None) -> TargetMesh:
    for k, v in (("length", length), ("width", width), ("size", size), *layers):
        _length(f"{name}.{k}", v)
    require(f"{name}.size", size <= max(length, width), size, "m",
            f"an element size in m below the plate's {max(length, width)} m (mm given?)")
    for lname, t in layers:
        if t >= max(length, width):
            raise ValueError(f"{name}.{lname} = {t} m: a layer thicker than the plate is long "
                             f"({max(length, width)} m), expected a thickness in m (mm given?)")
    require(f"{name}.free_span", free_span is None or (free_span[0] < length and free_span[1] < width),
            free_span, "m", "smaller than the plate")
    r_h = hole_diameter / 2
    for x, y in holes:
        if abs(x) + r_h >= length / 2 or abs(y) + r_h >= width / 2:
            raise ValueError(f"{name}.holes: hole at ({x}, {y}) m cuts the plate edge, "
                             "expected holes inside the plate")
    total = sum(t for _, t in layers)
    eps = 1e-5  # OCC bounding boxes carry a tolerance margin
    with gmsh_session(name) as gmsh:
        occ = gmsh.model.occ
        base = (occ.addDisk(0, 0, 0, length / 2, length / 2) if disc
                else occ.addRectangle(-length / 2, -width / 2, 0, length, width))
        if holes:
            disks = [(2, occ.addDisk(x, y, 0, r_h, r_h)) for x, y in holes]
            base = occ.cut([(2, base)], disks)[0][0][1]
        tools = []
        if free_span is not None:
            tools.append((2, occ.addRectangle(-free_span[0] / 2, -free_span[1] / 2, 0,
                                              free_span[0], free_span[1])))
        for x, y in supports:
            tools.append((2, occ.addDisk(x, y, 0, support_diameter / 2, support_diameter / 2)))
        faces = ([e for e in occ.fragment([(2, base)], tools)[0] if e[0] == 2] if tools
                 else [(2, base)])
        occ.synchronize()

        def in_span(tag):
            if free_span is None:
                return True
            x0, y0, _, x1, y1, _ = gmsh.model.getBoundingBox(2, tag)
            return (x0 > -free_span[0] / 2 - eps and x1 < free_span[0] / 2 + eps and
                    y0 > -free_span[1] / 2 - eps and y1 < free_span[1] / 2 + eps)

        border0 = [t for _, t in faces if not in_span(t)]
        vols, cur = {}, faces
        for lname, t in layers:
            e = occ.extrude(cur, 0, 0, t, numElements=[1], recombine=True)
            vols[lname] = [x[1] for x in e if x[0] == 3]
            cur = [e[i - 1] for i, x in enumerate(e) if x[0] == 3]
        top = [t for _, t in cur]
        if gasket > 0:
            occ.synchronize()
            top_border = [t for t in top if not in_span(t)]
            eg = occ.extrude([(2, t) for t in top_border], 0, 0, gasket, numElements=[1],
                             recombine=True)
            vols["gasket_front"] = [x[1] for x in eg if x[0] == 3]
            eb = occ.extrude([(2, t) for t in border0], 0, 0, -gasket, numElements=[1],
                             recombine=True)
            vols["gasket_back"] = [x[1] for x in eb if x[0] == 3]
        gtags = {}
        for gname, (x, y, z) in (gauges or {}).items():
            gtags[gname] = occ.addPoint(x, y, z)
        occ.synchronize()
        fld = gmsh.model.mesh.field
        fc = fld.add("MathEval")
        fld.setString(fc, "F", repr(size))
        fields = [fc]
        for centres, rr in ((holes, r_h), (supports, support_diameter / 2)):
            if not len(centres):
                continue
            curves = set()
            for x, y in centres:
                curves |= {t for _, t in gmsh.model.getEntitiesInBoundingBox(
                    x - rr - eps, y - rr - eps, -eps, x + rr + eps, y + rr + eps, eps, 1)}
            fd = fld.add("Distance")
            fld.setNumbers(fd, "CurvesList", sorted(curves))
            fth = fld.add("Threshold")
            fld.setNumber(fth, "InField", fd)
            fld.setNumber(fth, "SizeMin", min(size, math.pi * rr / 4))
            fld.setNumber(fth, "SizeMax", size)
            fld.setNumber(fth, "DistMin", rr)
            fld.setNumber(fth, "DistMax", rr + 2 * size)
            fields.append(fth)
        fm = fld.add("Min")
        fld.setNumbers(fm, "FieldsList", fields)
        fld.setAsBackgroundMesh(fm)
        for opt in ("MeshSizeExtendFromBoundary", "MeshSizeFromPoints", "MeshSizeFromCurvature"):
            gmsh.option.setNumber(f"Mesh.{opt}", 0)
        gmsh.option.setNumber("Mesh.RecombineAll", 1)
        gmsh.option.setNumber("Mesh.Algorithm", 8)
        gmsh.option.setNumber("Mesh.RecombinationAlgorithm", 1)
        add = gmsh.model.addPhysicalGroup
        for lname, v in vols.items():
            add(3, v, name=lname)

        def at_z(z):
            return [t for _, t in gmsh.model.getEntitiesInBoundingBox(
                -1e3, -1e3, z - eps, 1e3, 1e3, z + eps, 2)]

        top_all, bot_all = at_z(total), at_z(0.0)
        add(2, [t for t in top_all if in_span(t)], name="impact_face")
        add(2, [t for t in bot_all if in_span(t)], name="back_face")
        if free_span is not None:
            zf, zb = (total + gasket, -gasket) if gasket > 0 else (total, 0.0)
            cf = [t for t in at_z(zf) if not in_span(t)]
            cb = [t for t in at_z(zb) if not in_span(t)]
            add(2, cf, name="clamped_front")
            add(2, cb, name="clamped_back")
            add(2, cf + cb, name="clamped")
        zlo, zhi = -gasket - eps, total + gasket + eps
        rim = []
        for _, t in gmsh.model.getEntitiesInBoundingBox(-1e3, -1e3, zlo, 1e3, 1e3, zhi, 2):
            x0, y0, z0, x1, y1, z1 = gmsh.model.getBoundingBox(2, t)
            if z1 - z0 < eps:
                continue
            if disc:
                if max(abs(x0), abs(x1), abs(y0), abs(y1)) > length / 2 - eps:
                    rim.append(t)
            elif (abs(x1 - x0) < eps and abs(abs(x0) - length / 2) < eps or
                  abs(y1 - y0) < eps and abs(abs(y0) - width / 2) < eps):
                rim.append(t)
        add(2, rim, name="edges")
        all_holes = []
        for i, (x, y) in enumerate(holes, 1):
            s = [t for _, t in gmsh.model.getEntitiesInBoundingBox(
                x - r_h - eps, y - r_h - eps, -eps, x + r_h + eps, y + r_h + eps,
                total + eps, 2)]
            s = [t for t in s if np.ptp(gmsh.model.getBoundingBox(2, t)[2::3]) > eps]
            add(2, s, name=f"bolt_hole_{i}")
            all_holes += s
        if holes:
            add(2, all_holes, name="bolt_holes")
        for i, (x, y) in enumerate(supports, 1):
            r = support_diameter / 2
            s = [t for _, t in gmsh.model.getEntitiesInBoundingBox(
                x - r - eps, y - r - eps, -eps, x + r + eps, y + r + eps, eps, 2)]
            add(2, s, name=f"load_cell_{i}")
        for gname, tag in gtags.items():
            add(0, [tag], name=gname)
        # quad surface mesh: try algorithms until no triangle is left (they would extrude to
        # prisms); (8, 1) = frontal-Delaunay for quads + blossom, then alternatives
        for alg, rec in ((8, 1), (6, 1), (5, 1), (8, 2), (6, 3)):
            gmsh.model.mesh.clear()
            gmsh.option.setNumber("Mesh.Algorithm", alg)
            gmsh.option.setNumber("Mesh.RecombinationAlgorithm", rec)
            gmsh.model.mesh.generate(2)
            if 2 not in gmsh.model.mesh.getElementTypes(2):
                break
        else:
            raise ValueError(f"{name}.size = {size} m: no all-quadrilateral surface mesh found, "
                             "expected a smaller size")
        gmsh.model.mesh.generate(3)
        inf = dict(builder=name, length=length, width=width, layers=layers, size=size,
                   holes=list(holes), hole_diameter=hole_diameter, free_span=free_span,
                   gasket=gasket, element="hex2", axis=(0.0, 0.0, 1.0),
                   impact_point=(0.0, 0.0, total))
        inf.update(info or {})
        return gmsh_to_target(gmsh, name, inf)


def bolted_plate(length: float = 0.230, width: float = 0.230, thickness: float = 1.0e-3,
                 free_span: tuple[float, float] | None = (0.150, 0.150),
                 holes: list[tuple[float, float]] | str | None = "zhou2019",
                 hole_diameter: float = 0.010, size: float = 0.010,
                 preset: str = "zhou2019",
                 bolts: list[tuple[float, float]] | str | None = None) -> TargetMesh:
    """2024-T3 plate bolted at its border. ``preset='zhou2019'``: 230 x 230 x 1 mm, twelve
    10 mm holes (*assumed* 3 per side on a line 20 mm in), 150 x 150 mm free span between
    15 mm frames. ``preset='delsart2017'``: 920 x 620 mm, bolts every 60 mm (*assumed* on a
    line 20 mm in) as springs on bolt patches (no holes: ``bolts='delsart2017'``), free span
    *assumed* 40 mm in from the edge, 30 mm elements. ``holes`` is the hole pattern: a list of
    (x, y) centres [m], 'zhou2019', 'delsart2017' or None. ``bolts``: bolt centres (a list,
    'delsart2017' or None) whose patch, the back-face quad nearest each centre, becomes the
    surface group ``bolt_<i>`` (and ``bolts``, all of them) for a spring (``boundary.Spring``)."""
    if preset == "delsart2017":
        length, width = (0.920, 0.620) if (length, width) == (0.230, 0.230) else (length,
                                                                                   width)
        if holes == "zhou2019":
            holes = None
            bolts = "delsart2017" if bolts is None else bolts
        if free_span == (0.150, 0.150):
            free_span = (length - 0.08, width - 0.08)
        hole_diameter = 0.006 if hole_diameter == 0.010 else hole_diameter
        size = 0.03 if size == 0.010 else size
    elif preset != "zhou2019":
        fail("bolted_plate.preset", preset, "", "'zhou2019' or 'delsart2017'")
    if holes == "zhou2019":
        holes = perimeter_holes(length, width, 0.020, per_side=3)
    elif holes == "delsart2017":
        holes = perimeter_holes(length, width, 0.020, pitch=0.060)
    if bolts == "delsart2017":
        bolts = perimeter_holes(length, width, 0.020, pitch=0.060)
    ref = "[Delsart2017]" if preset == "delsart2017" else "[Zhou2019]"
    m = _flat_target("bolted_plate", length, width, [("plate", thickness)], size,
                     holes or (), hole_diameter, free_span,
                     gauges={"centre_back": (0.0, 0.0, 0.0)},
                     info=dict(reference=ref, material={"plate": "al2024_t3"},
                               bolts=[tuple(b) for b in bolts or ()]))
    if bolts:
        add_bolt_patches(m, bolts)
    return m


def add_bolt_patches(mesh: TargetMesh, centres) -> None:
    """Surface groups ``bolt_<i>`` (1-based): the back-face (z = 0) quad whose centroid is
    nearest each bolt centre (x, y) [m]; ``bolts``: all of them."""
    z = mesh.points[:, 2]
    faces = np.vstack([mesh.surface(g) for g in ("back_face", "clamped_back")
                       if g in mesh.surfaces])
    faces = faces[np.all(np.abs(z[faces]) < 1e-9, axis=1)]
    cen = mesh.points[faces].mean(axis=1)[:, :2]
    chosen = []
    for i, (x, y) in enumerate(centres, 1):
        k = int(np.argmin(np.hypot(cen[:, 0] - x, cen[:, 1] - y)))
        mesh.surfaces[f"bolt_{i}"] = faces[k:k + 1]
        chosen.append(k)
    mesh.surfaces["bolts"] = faces[sorted(set(chosen))]


def laminate(length: float = 0.230, width: float = 0.230, glass_front: float = 2.2e-3,
             tpu: float = 3.2e-3, glass_back: float = 4.0e-3, gasket: float = 4.1e-3,
             free_span: tuple[float, float] = (0.150, 0.150), size: float = 0.010,
             gauge_offset: float = 0.030) -> TargetMesh:
    """Gasketed laminated glass [Zhou2019]: glass 2.2 (impact side) / TPU 3.2 / glass 4.0 mm,
    4.1 mm rubber gaskets on both faces of the clamped border (*assumed* 230 x 230 mm with a
    150 x 150 mm free span); each layer its own region, one Hex2 layer each. The gaskets
    share nodes with the glass (tied; the paper's frictionless gasket contact is not modelled).
    Gauges: ``centre_back`` and ``gauge_back`` (back glass, ``gauge_offset`` off centre along y,
    the vertical direction)."""
    return _flat_target("laminate", length, width, [("glass_back", glass_back), ("tpu", tpu),
                                                    ("glass_front", glass_front)],
                        size, free_span=free_span, gasket=gasket,
                        gauges={"centre_back": (0.0, 0.0, 0.0),
                                "gauge_back": (0.0, gauge_offset, 0.0)},
                        info=dict(reference="[Zhou2019]", material={
                            "glass_front": "glass", "tpu": "tpu", "glass_back": "glass",
                            "gasket_front": "rubber_gasket", "gasket_back": "rubber_gasket"}))


def polycarbonate_plate(length: float = 0.500, width: float = 0.500, thickness: float = 4e-3,
                        screws_per_side: int = 10, inset: float = 0.020,
                        hole_diameter: float = 0.006, size: float = 0.0125,
                        holes: bool = True) -> TargetMesh:
    """Polycarbonate plate [Cwiklak2024]: 500 x 500 x 4 mm held by 40 screws (10 per side);
    screw line ``inset`` from the edge and hole diameter are *assumed*. ``holes=False``: no
    holes (no refinement around them); each screw is the patch ``bolt_<i>`` under it
    (``add_bolt_patches``) to fix or spring."""
    want_holes = holes
    a = length / 2 - inset
    s = np.linspace(-a, a, screws_per_side)
    holes = ([(x, -a) for x in s[:-1]] + [(a, y) for y in s[:-1]] +
             [(-x, a) for x in s[:-1]] + [(-a, -y) for y in s[:-1]])
    holes = holes if screws_per_side > 1 else []
    # 4 (n - 1) holes on the square of side 2a: 10 per side counts the corners twice -> 36;
    # the reference's 40 are 10 per side with corners not shared
    if screws_per_side > 1 and len(holes) != 4 * screws_per_side:
        step = 2 * a / screws_per_side
        s = -a + step * (np.arange(screws_per_side) + 0.5)
        holes = ([(x, -a) for x in s] + [(a, y) for y in s] + [(x, a) for x in s] +
                 [(-a, y) for y in s])
    screws, holes = (holes, []) if not want_holes else (holes, holes)
    m = _flat_target("polycarbonate_plate", length, width, [("plate", thickness)], size,
                     holes, hole_diameter, None,
                     gauges={"centre_back": (0.0, 0.0, 0.0)},
                     info=dict(reference="[Cwiklak2024]", material={"plate": "polycarbonate"},
                               bolts=[] if want_holes else [tuple(b) for b in screws]))
    if not want_holes and screws:
        add_bolt_patches(m, screws)
    return m


def rigid_plate(shape: str = "square", length: float = 0.5, thickness: float = 0.1,
                n_cells: int | None = None, cell_radius: float | None = None,
                cell_diameter: float = 0.04, size: float = 0.05) -> TargetMesh:
    """Steel plate on load cells. ``shape='square'`` [Cwiklak2022]: 0.5 x 0.5 x 0.1 m on
    4 cells; ``shape='disc'`` [Delsart2017]: 30 mm disc (diameter ``length``, *assumed*
    0.3 m) on 3 cells at 120 deg. Cell patches (``load_cell_<i>``, *assumed* diameter 40 mm)
    sit on the back face at ``cell_radius`` from the centre; support them with springs or
    fix them and read their reaction sums."""
    if shape == "disc":
        n_cells = n_cells or 3
        length = 0.3 if length == 0.5 else length
        thickness = 0.03 if thickness == 0.1 else thickness
    elif shape == "square":
        n_cells = n_cells or 4
    else:
        fail("rigid_plate.shape", shape, "", "'square' or 'disc'")
    r = cell_radius if cell_radius is not None else length * (0.35 * 2 ** 0.5 if shape ==
                                                               "square" else 0.3)
    a0 = math.pi / 4 if shape == "square" else math.pi / 2
    cells = [(r * math.cos(a0 + 2 * math.pi * i / n_cells), r * math.sin(a0 + 2 * math.pi *
              i / n_cells)) for i in range(n_cells)]
    return _flat_target("rigid_plate", length, length, [("plate", thickness)], size,
                        supports=cells, support_diameter=cell_diameter, disc=shape == "disc",
                        gauges={"centre_front": (0.0, 0.0, thickness)},
                        info=dict(reference="[Delsart2017]" if shape == "disc" else
                                  "[Cwiklak2022]", material={"plate": "steel"},
                                  element="hex2", thickness=thickness,
                                  note="one Hex2 layer through the thickness"))
