"""Hopkinson tube with two steel end plates [Pernas2020], Gmsh hexahedral mesh.

Geometry (defaults from the reference, SI units): an aluminium tube of length 6 m, outer
diameter 80 mm, wall 2 mm along +z from z = 0 to z = L; two steel end plates, diameter 200 mm,
thickness 25 mm, the impact plate at -t_p <= z <= 0 and the far plate at L <= z <= L + t_p.
The projectile strikes the impact plate on axis at z = -t_p, travelling along +z.

The tube and the plates are meshed separately with coincident nodes on the joint faces (the
plate face carries the tube's wall ring), so the structure can tie them with a spring layer
whose stiffness is a parameter (the joint compliance the paper leaves uncertain).

Physical groups: volumes ``tube``, ``end_plate_impact``, ``end_plate_far``; surfaces
``impact_face`` (outer face of the impact plate), ``tube_end_impact`` / ``tube_end_far`` (tube
end rings), ``plate_joint_impact`` / ``plate_joint_far`` (plate faces touching the tube),
``tube_outer``; point ``gauge_1`` on the tube surface ``gauge_distance`` from the impact point.
"""
from __future__ import annotations

import math

from .target import TargetMesh, gmsh_session, gmsh_to_target, merge, mirrored_z
from .validation import length as _length, require


def tube(length: float = 6.0, outer_diameter: float = 0.080, wall: float = 0.002,
         plate_diameter: float = 0.200, plate_thickness: float = 0.025,
         end_plates: bool = True, n_circ: int = 16, axial_size: float = 0.05,
         n_wall: int = 1, plate_layers: int = 2, plate_radial: int = 3,
         gauge_distance: float = 0.35) -> TargetMesh:
    """Mesh of the [Pernas2020] tube (and end plates); resolution set by ``n_circ`` (elements
    around, multiple of 4), ``axial_size`` [m], ``n_wall`` (elements through the wall),
    ``plate_layers`` (through the plate thickness) and ``plate_radial`` (tube wall to plate rim).
    """
    for k, v in (("length", length), ("outer_diameter", outer_diameter), ("wall", wall),
                 ("axial_size", axial_size), ("gauge_distance", gauge_distance),
                 *((("plate_thickness", plate_thickness), ("plate_diameter", plate_diameter))
                   if end_plates else ())):
        _length(f"tube.{k}", v)
    require("tube.plate_diameter", not end_plates or plate_diameter > outer_diameter, plate_diameter,
            "m", f"more than the tube outer diameter {outer_diameter} m")
    require("tube.wall", wall < outer_diameter / 2, wall, "m", "less than the outer radius")
    require("tube.n_circ", n_circ >= 8 and n_circ % 4 == 0, n_circ, "", "a multiple of 4, at least 8")
    ro, ri = outer_diameter / 2, outer_diameter / 2 - wall
    n_ax = max(1, int(round(length / axial_size)))
    nq = n_circ // 4
    info = dict(builder="tube", length=length, outer_diameter=outer_diameter, wall=wall,
                plate_diameter=plate_diameter, plate_thickness=plate_thickness,
                end_plates=end_plates, n_circ=n_circ, axial_size=axial_size,
                element="hex1", axis=(0.0, 0.0, 1.0), impact_point=(0.0, 0.0,
                -plate_thickness if end_plates else 0.0),
                reference="[Pernas2020]",
                # the model the rig is built of, explicit (structure.targets reads these):
                # AW6060-T66 tube, steel end plates tied to the tube end rings
                material={"tube": "al6060_t66", **({"end_plate_impact": "steel", "end_plate_far": "steel"}
                                                   if end_plates else {})},
                ties=[["tube_end_impact", "plate_joint_impact"], ["tube_end_far", "plate_joint_far"]]
                if end_plates else [],
                end_plate_regions=["end_plate_impact", "end_plate_far"] if end_plates else [])
    with gmsh_session("tube") as gmsh:
        geo = gmsh.model.geo

        def rings(z, radii):
            """Points at 4 angles on each radius, centre point; returns (centre, pts)."""
            c = geo.addPoint(0, 0, z)
            pts = [[geo.addPoint(r * math.cos(a * math.pi / 2), r * math.sin(a * math.pi / 2),
                                 z) for a in range(4)] for r in radii]
            return c, pts

        def arcs(c, ring, n):
            out = []
            for a in range(4):
                t = geo.addCircleArc(ring[a], c, ring[(a + 1) % 4])
                geo.mesh.setTransfiniteCurve(t, n + 1)
                out.append(t)
            return out

        def sector_surfaces(c, pts, radii_div):
            """Transfinite quarter sectors between successive radii."""
            surfs = []
            arc = [arcs(c, ring, nq) for ring in pts]
            for k in range(len(pts) - 1):
                rad = []
                for a in range(4):
                    t = geo.addLine(pts[k][a], pts[k + 1][a])
                    geo.mesh.setTransfiniteCurve(t, radii_div[k] + 1)
                    rad.append(t)
                for a in range(4):
                    loop = geo.addCurveLoop([arc[k][a], rad[(a + 1) % 4], -arc[k + 1][a],
                                             -rad[a]])
                    s = geo.addPlaneSurface([loop])
                    geo.mesh.setTransfiniteSurface(s)
                    geo.mesh.setRecombine(2, s)
                    surfs.append(s)
            return surfs, arc

        # tube cross-section at z = 0, extruded to z = L
        c0, p0 = rings(0.0, [ri, ro])
        tube_base, _ = sector_surfaces(c0, p0, [n_wall])
        ext = geo.extrude([(2, s) for s in tube_base], 0, 0, length, numElements=[n_ax],
                          recombine=True)
        tube_vols = [e[1] for e in ext if e[0] == 3]
        tube_top = [ext[i - 1][1] for i, e in enumerate(ext) if e[0] == 3]
        # lateral surfaces: each extruded sector gives [top, vol, s1, s2, s3, s4]
        tube_outer = [ext[6 * k + 4][1] for k in range(4)]

        geo.synchronize()
        gmsh.option.setNumber("Mesh.RecombineAll", 1)
        gmsh.option.setNumber("Mesh.Algorithm", 8)
        gmsh.option.setNumber("Mesh.RecombinationAlgorithm", 1)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 2 * math.pi * ri / n_circ * 1.2)
        add = gmsh.model.addPhysicalGroup
        add(3, tube_vols, name="tube")
        add(2, tube_base, name="tube_end_impact")
        add(2, tube_top, name="tube_end_far")
        add(2, tube_outer, name="tube_outer")
        add(2, tube_base, name="impact_face")
        z0 = -plate_thickness if end_plates else 0.0
        g = gmsh.model.geo.addPoint(ro, 0.0, z0 + gauge_distance)
        gmsh.model.geo.synchronize()
        add(0, [g], name="gauge_1")
        gmsh.model.mesh.generate(3)
        mesh = gmsh_to_target(gmsh, "tube", info)
    if not end_plates:
        return mesh
    del mesh.surfaces["impact_face"]
    plate = _end_plate(ri, ro, plate_diameter / 2, plate_thickness, n_circ, n_wall,
                       plate_layers, plate_radial)
    far = mirrored_z(plate, length)
    for p, tag in ((plate, "impact"), (far, "far")):
        p.regions = {f"end_plate_{tag}": p.regions["plate"]}
        p.surfaces = {f"plate_joint_{tag}": p.surfaces["joint"], **(
            {"impact_face": p.surfaces["outer"]} if tag == "impact" else {})}
    out = merge([mesh, plate, far], "tube")
    out.gauges = mesh.gauges
    out.info = mesh.info
    return out


def _end_plate(ri, ro, rp, thickness, n_circ, n_wall, layers, radial) -> TargetMesh:
    """Steel disc at -thickness <= z <= 0 whose z = 0 face carries the tube wall ring."""
    nq = n_circ // 4
    with gmsh_session("end_plate") as gmsh:
        geo = gmsh.model.geo
        c = geo.addPoint(0, 0, 0)
        pts = [[geo.addPoint(r * math.cos(a * math.pi / 2), r * math.sin(a * math.pi / 2), 0)
                for a in range(4)] for r in (ri, ro, rp)]
        arc = []
        for ring in pts:
            arc.append([geo.addCircleArc(ring[a], c, ring[(a + 1) % 4]) for a in range(4)])
            for t in arc[-1]:
                geo.mesh.setTransfiniteCurve(t, nq + 1)
        face = []
        for k, ndiv in enumerate((n_wall, radial)):
            rad = [geo.addLine(pts[k][a], pts[k + 1][a]) for a in range(4)]
            for t in rad:
                geo.mesh.setTransfiniteCurve(t, ndiv + 1)
            for a in range(4):
                s = geo.addPlaneSurface([geo.addCurveLoop(
                    [arc[k][a], rad[(a + 1) % 4], -arc[k + 1][a], -rad[a]])])
                geo.mesh.setTransfiniteSurface(s)
                geo.mesh.setRecombine(2, s)
                face.append(s)
        core = geo.addPlaneSurface([geo.addCurveLoop(arc[0])])
        geo.mesh.setRecombine(2, core)
        face.append(core)
        e = geo.extrude([(2, s) for s in face], 0, 0, -thickness, numElements=[layers],
                        recombine=True)
        geo.synchronize()
        gmsh.option.setNumber("Mesh.RecombineAll", 1)
        gmsh.option.setNumber("Mesh.Algorithm", 8)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 2 * math.pi * ri / n_circ * 1.2)
        add = gmsh.model.addPhysicalGroup
        add(3, [x[1] for x in e if x[0] == 3], name="plate")
        add(2, face, name="joint")
        add(2, [e[i - 1][1] for i, x in enumerate(e) if x[0] == 3], name="outer")
        gmsh.model.mesh.generate(3)
        return gmsh_to_target(gmsh, "end_plate", {})
