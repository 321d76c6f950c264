"""The mesh object every target builder returns, and `.msh` reading and writing.

A :class:`TargetMesh` is a linear hexahedral mesh (8-node, Gmsh/VTK node order) with named
regions taken from Gmsh physical groups:

- volume groups  -> ``regions``  (element indices; disjoint, each element in exactly one),
- surface groups -> ``surfaces`` (quadrilateral faces, (n_faces, 4) vertex indices),
- point groups   -> ``gauges``   (coordinates [m]; gauges need not be mesh nodes).

A user's own ``.msh`` (Gmsh 2.2 or 4.1, hexahedra, quads and points in physical groups) is read
by :func:`read_msh` into the same object, so it is accepted wherever a built-in target is.
Curved or higher-order geometry is not used: the structure upgrades elements itself (Hex2 on
the linear geometry) where thin plates need it.
"""
from __future__ import annotations

import contextlib
import os
from dataclasses import dataclass, field
from pathlib import Path

import meshio
import numpy as np


# local faces of an 8-node hexahedron in Gmsh/VTK order, each ordered so that its normal
# (p2 - p0) x (p3 - p1) points out of a positively oriented element
HEX_FACES = np.array([[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4],
                      [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]])


@dataclass
class TargetMesh:
    """Hexahedral mesh with named regions [m]. See the module docstring."""
    name: str
    points: np.ndarray                      # (n_nodes, 3) float64 [m]
    hexes: np.ndarray                       # (n_elements, 8) int64, Gmsh/VTK order
    regions: dict[str, np.ndarray]          # volume group -> element indices
    surfaces: dict[str, np.ndarray] = field(default_factory=dict)  # group -> (n, 4) nodes
    gauges: dict[str, np.ndarray] = field(default_factory=dict)    # group -> (3,) [m]
    info: dict = field(default_factory=dict)  # builder parameters, suggested element, notes

    @property
    def n_nodes(self) -> int:
        return len(self.points)

    @property
    def n_elements(self) -> int:
        return len(self.hexes)

    def group_names(self) -> list[str]:
        return sorted(set(self.regions) | set(self.surfaces) | set(self.gauges))

    def _missing(self, name: str, kind: str) -> ValueError:
        return ValueError(f"mesh group '{name}': not a {kind} physical group of mesh "
                          f"'{self.name}', expected one of {self.group_names()}")

    def region(self, name: str) -> np.ndarray:
        """Element indices of a volume physical group."""
        if name not in self.regions:
            raise self._missing(name, "volume")
        return self.regions[name]

    def surface(self, name: str) -> np.ndarray:
        """(n_faces, 4) vertex indices of a surface physical group."""
        if name not in self.surfaces:
            raise self._missing(name, "surface")
        return self.surfaces[name]

    def gauge(self, name: str) -> np.ndarray:
        if name not in self.gauges:
            raise self._missing(name, "point (gauge)")
        return self.gauges[name]

    def element_region(self) -> np.ndarray:
        """Region index (into ``list(self.regions)``) of every element."""
        out = np.full(self.n_elements, -1, dtype=np.int64)
        for i, idx in enumerate(self.regions.values()):
            out[idx] = i
        return out

    def hex_volumes(self) -> np.ndarray:
        """Signed volume of every element from its two-tetrahedra-per-face estimate [m^3]."""
        p = self.points[self.hexes]                          # (nel, 8, 3)
        c = p.mean(axis=1)
        vol = np.zeros(len(p))
        for f in HEX_FACES:
            fc = p[:, f].mean(axis=1)
            for a in range(4):
                pa, pb = p[:, f[a]], p[:, f[(a + 1) % 4]]
                vol += np.einsum("ij,ij->i", np.cross(pa - c, pb - c), fc - c) / 6.0
        return vol

    def summary(self) -> str:
        lines = [f"mesh '{self.name}': {self.n_nodes} nodes, {self.n_elements} hexahedra"]
        for k, v in self.regions.items():
            lines.append(f"  volume  {k}: {len(v)} elements")
        for k, v in self.surfaces.items():
            lines.append(f"  surface {k}: {len(v)} faces")
        for k, v in self.gauges.items():
            lines.append(f"  point   {k}: ({v[0]:.4g}, {v[1]:.4g}, {v[2]:.4g}) m")
        return "\n".join(lines)


def _reorient(points: np.ndarray, hexes: np.ndarray) -> np.ndarray:
    """Mirror (swap bottom/top faces of) the negatively oriented hexahedra."""
    tmp = TargetMesh("tmp", points, hexes, {})
    neg = tmp.hex_volumes() < 0
    hexes = hexes.copy()
    hexes[neg] = hexes[neg][:, [4, 5, 6, 7, 0, 1, 2, 3]]
    return hexes


def from_gmsh_model(gmsh, name: str, fix_orientation: bool = False) -> TargetMesh:
    """TargetMesh of the current gmsh model's physical groups (any .msh version; an element
    may belong to several surface groups)."""
    tags, coords, _ = gmsh.model.mesh.getNodes()
    coords = coords.reshape(-1, 3)
    index = np.full(int(tags.max()) + 1 if len(tags) else 1, -1, dtype=np.int64)
    index[tags.astype(np.int64)] = np.arange(len(tags))
    kinds = {3: ({5: 8}, "linear hexahedra"), 2: ({3: 4}, "quadrilaterals"),
             0: ({15: 1}, "points")}
    blocks = {3: [], 2: [], 0: []}
    for dim, ptag in gmsh.model.getPhysicalGroups():
        if dim == 1:
            continue
        gname = gmsh.model.getPhysicalName(dim, ptag) or f"group_{dim}_{ptag}"
        ok, what = kinds[dim]
        conn = []
        for ent in gmsh.model.getEntitiesForPhysicalGroup(dim, ptag):
            etypes, _, enodes = gmsh.model.mesh.getElements(dim, ent)
            for et, en in zip(etypes, enodes):
                if int(et) not in ok:
                    ename = gmsh.model.mesh.getElementProperties(et)[0]
                    raise ValueError(f"mesh group '{gname}': element type '{ename}', expected "
                                     f"{what} (linear hexahedral mesh)")
                conn.append(index[en.astype(np.int64)].reshape(-1, ok[int(et)]))
        if conn:
            blocks[dim].append((gname, np.concatenate(conn)))
    if not blocks[3]:
        raise ValueError(f"mesh '{name}': no hexahedra in a volume physical group, expected "
                         "a 3-D hexahedral mesh with named volume groups")
    allhex = np.concatenate([b for _, b in blocks[3]])
    used = np.unique(allhex)
    remap = np.full(len(coords), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    pts = np.ascontiguousarray(coords[used], dtype=np.float64)
    hexes, regions, start = [], {}, 0
    for gname, b in blocks[3]:
        hexes.append(remap[b])
        regions[gname] = np.arange(start, start + len(b))
        start += len(b)
    hexes = np.concatenate(hexes)
    if len(np.unique(np.sort(hexes, axis=1), axis=0)) < len(hexes):
        raise ValueError(f"mesh '{name}': an element belongs to two volume groups, expected "
                         "disjoint volume regions")
    if fix_orientation:
        hexes = _reorient(pts, hexes)
    surfaces = {}
    for gname, b in blocks[2]:
        q = remap[b]
        if (q < 0).any():
            raise ValueError(f"mesh group '{gname}': surface faces use nodes of no hexahedron,"
                             " expected faces of the volume mesh")
        surfaces[gname] = q
    gauges = {gname: np.asarray(coords[b[0, 0]], dtype=np.float64) for gname, b in blocks[0]}
    return TargetMesh(name, pts, hexes, regions, surfaces, gauges)


def read_msh(path: str | os.PathLike, name: str | None = None,
             fix_orientation: bool = False) -> TargetMesh:
    """Read a Gmsh ``.msh`` (2.2 or 4.x) with named physical groups (module docstring)."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise ValueError(f"mesh file '{path}': not found, expected an existing .msh file")
    name = name or os.path.splitext(os.path.basename(path))[0]
    with gmsh_session(name) as gmsh:
        try:
            gmsh.open(path)
        except Exception as e:
            raise ValueError(f"mesh file '{path}': unreadable by gmsh ({e}), expected a .msh "
                             "file") from None
        return from_gmsh_model(gmsh, name, fix_orientation)


def to_meshio(mesh: TargetMesh) -> meshio.Mesh:
    """meshio mesh with Gmsh physical-group data (regions, surfaces, gauges as vertices)."""
    pts = np.vstack([mesh.points] + [g[None] for g in mesh.gauges.values()])
    cells, phys, field_data, tag = [], [], {}, 1
    for gname, idx in mesh.regions.items():
        cells.append(("hexahedron", mesh.hexes[idx]))
        phys.append(np.full(len(idx), tag)); field_data[gname] = np.array([tag, 3]); tag += 1
    for gname, q in mesh.surfaces.items():
        cells.append(("quad", q))
        phys.append(np.full(len(q), tag)); field_data[gname] = np.array([tag, 2]); tag += 1
    for i, gname in enumerate(mesh.gauges):
        cells.append(("vertex", np.array([[mesh.n_nodes + i]])))
        phys.append(np.array([tag])); field_data[gname] = np.array([tag, 0]); tag += 1
    return meshio.Mesh(pts, cells, cell_data={"gmsh:physical": phys, "gmsh:geometrical": phys},
                       field_data=field_data)


def check_mesh_path(path) -> None:
    """A one-line error unless ``path`` can take a mesh file: a folder, an unknown suffix or an
    unwritable place is refused; a missing parent folder is created."""
    path = os.fspath(path)
    suffix = "".join(Path(path).suffixes[-2:]) if path.endswith(".gz") else Path(path).suffix
    if os.path.isdir(path):
        raise ValueError(f"--out {path}: is a folder, expected a mesh file name (.msh keeps the groups)")
    if suffix not in meshio.extension_to_filetypes:
        raise ValueError(f"--out {path}: unknown mesh format {suffix or '(no suffix)'!r}, expected .msh "
                         "(keeps the physical groups) or a meshio format such as .vtu, .vtk, .xdmf")
    parent = Path(path).parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"--out {path}: cannot create the folder {parent} ({exc.strerror})") from None
    if not os.access(parent, os.W_OK):
        raise ValueError(f"--out {path}: folder {parent} not writable, expected a writable place")


def write_msh(mesh: TargetMesh, path: str | os.PathLike) -> None:
    """Write a TargetMesh as Gmsh ``.msh`` (format 2.2, ASCII) or any meshio format by suffix.

    Physical groups survive only in ``.msh``; other formats (``.vtu`` ...) carry the region
    index as cell data for viewing. A missing parent folder is created; a folder, an unknown
    suffix or an unwritable place is a one-line error.
    """
    path = os.fspath(path)
    check_mesh_path(path)
    if path.endswith(".msh"):
        meshio.write(path, to_meshio(mesh), file_format="gmsh22", binary=False)
    else:
        reg = mesh.element_region()
        meshio.write(path, meshio.Mesh(mesh.points, [("hexahedron", mesh.hexes)],
                                       cell_data={"region": [reg]}))


@contextlib.contextmanager
def gmsh_session(name: str):
    """Headless gmsh model; yields the gmsh module, finalizes on exit."""
    import gmsh
    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.Verbosity", 1)
        gmsh.model.add(name)
        yield gmsh
    finally:
        gmsh.finalize()


def gmsh_to_target(gmsh, name: str, info: dict) -> TargetMesh:
    """TargetMesh of the model just meshed by a builder (orientation made positive)."""
    mesh = from_gmsh_model(gmsh, name, fix_orientation=True)
    mesh.info.update(info)
    return mesh


def merge(meshes: list[TargetMesh], name: str) -> TargetMesh:
    """Concatenate meshes (no node merging: coincident nodes stay distinct, to be tied)."""
    pts, hexes, regions, surfaces, gauges = [], [], {}, {}, {}
    n0 = e0 = 0
    for m in meshes:
        pts.append(m.points)
        hexes.append(m.hexes + n0)
        for k, v in m.regions.items():
            if k in regions:
                raise ValueError(f"mesh group '{k}': defined twice while merging, expected "
                                 "distinct region names")
            regions[k] = v + e0
        for k, v in m.surfaces.items():
            surfaces[k] = np.concatenate([surfaces[k], v + n0]) if k in surfaces else v + n0
        gauges.update(m.gauges)
        n0 += m.n_nodes
        e0 += m.n_elements
    return TargetMesh(name, np.vstack(pts), np.vstack(hexes), regions, surfaces, gauges)


def mirrored_z(mesh: TargetMesh, z0: float) -> TargetMesh:
    """Copy mirrored through the plane z = z0/2 (z -> z0 - z), orientation restored."""
    p = mesh.points.copy()
    p[:, 2] = z0 - p[:, 2]
    surfaces = {k: v[:, ::-1].copy() for k, v in mesh.surfaces.items()}
    return TargetMesh(mesh.name, p, _reorient(p, mesh.hexes), dict(mesh.regions), surfaces,
                      {k: np.array([g[0], g[1], z0 - g[2]]) for k, g in mesh.gauges.items()},
                      dict(mesh.info))
