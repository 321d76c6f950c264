"""Mode shapes for viewing: VTU (ParaView) and offscreen PyVista PNG pictures.

The VTU holds the vertex mesh (linear hexahedra) with one point vector per mode
(``mode_<i>_<f>Hz``, mass-normalised); Hex2 mid-side nodes are not written.
"""
from __future__ import annotations

import os

import meshio
import numpy as np


def _vertex_field(structure, phi):
    nv = structure.mesh.n_nodes
    return phi.reshape(-1, 3)[:nv]


def write_vtu(structure, modes, shapes, pick, outdir) -> str:
    os.makedirs(outdir, exist_ok=True)
    m = structure.mesh
    data = {f"mode_{modes[i]['index']}_{modes[i]['frequency_hz']:.0f}Hz_{modes[i]['kind']}":
            _vertex_field(structure, shapes[:, i]) for i in pick}
    path = os.path.join(outdir, f"{m.name}_modes.vtu")
    meshio.write(path, meshio.Mesh(m.points, [("hexahedron", m.hexes)], point_data=data))
    return path


def write_png(structure, modes, shapes, pick, outdir, scale=0.08) -> list[str]:
    """One picture per mode: the warped mesh coloured by displacement magnitude."""
    import pyvista as pv
    os.makedirs(outdir, exist_ok=True)
    m = structure.mesh
    cells = np.hstack([np.full((m.n_elements, 1), 8), m.hexes]).ravel()
    grid = pv.UnstructuredGrid(cells, np.full(m.n_elements, pv.CellType.HEXAHEDRON), m.points)
    ext = np.ptp(m.points, axis=0)
    span = ext.max()
    axis = np.eye(3)[int(np.argmax(ext))]
    long = span > 5 * np.sort(ext)[1]
    out = []
    for i in pick:
        u = _vertex_field(structure, shapes[:, i])
        g = grid.copy()
        g.point_data["u"] = u @ axis if long else np.linalg.norm(u, axis=1)
        g.points = m.points + u * (scale * span / max(np.abs(u).max(), 1e-300))
        pl = pv.Plotter(off_screen=True, window_size=(1200, 500))
        pl.add_mesh(g, scalars="u", cmap="coolwarm" if long else "viridis",
                    show_scalar_bar=False)
        pl.add_text(f"mode {modes[i]['index']}: {modes[i]['frequency_hz']:.1f} Hz "
                    f"({modes[i]['kind']})", font_size=12)
        if long:     # slender: axis horizontal, coloured by the signed axial displacement
            k = int(np.argmax(np.abs(axis)))
            pl.view_vector(np.roll([0.0, 1.0, 0.0], k - 2) + 0.3 * np.roll([1.0, 0, 0], k - 2),
                           viewup=np.roll([1.0, 0.0, 0.0], k - 2))
            pl.camera.zoom(1.3)
        else:
            pl.view_isometric()
        path = os.path.join(outdir, f"{m.name}_mode_{modes[i]['index']}.png")
        pl.screenshot(path)
        pl.close()
        out.append(path)
    return out
