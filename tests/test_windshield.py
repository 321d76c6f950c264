"""The [Cwiklak2024] windshield (meshes/windshield.py), a user's CAD panel (meshes/step_import.py)
and a short coarse coupled run of the windshield case: named groups, thickness, curvature,
positive Jacobians, STEP round trips (a surface and a solid written with gmsh OCC), and the
case's sensor columns (load_sensor_force_N, the three markers, punctured)."""
import math

import numpy as np
import pandas as pd
import pytest

import meshes
from coupling import cli
from coupling.config import load_case
from coupling.run import run_case
from meshes.step_import import step_panel
from meshes.windshield import WindshieldConfig, windshield

pytestmark = pytest.mark.usefixtures("one_thread")

GROUPS = {"impact_face", "back_face", "frame_front", "frame_back", "clamped", "edges",
          "sensor_1", "sensor_2", "sensor_3", "sensor_4"}
GAUGES = {"centre_back", "quarter_height_back", "quarter_span_back"}
SIGNS = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1],
                  [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]], float)   # Gmsh/VTK hex corners


def corner_jacobians(mesh):
    """det J of the trilinear map at the 8 corners of every hexahedron, (n_elements, 8)."""
    P = mesh.points[mesh.hexes]                                   # (nel, 8, 3)
    out = np.empty((len(P), 8))
    for c, xi in enumerate(SIGNS):
        dN = np.stack([SIGNS[:, k] * np.prod([1 + SIGNS[:, j] * xi[j] for j in range(3) if j != k], axis=0)
                       for k in range(3)], axis=1) / 8                          # (8, 3)
        out[:, c] = np.linalg.det(np.einsum("eai,ak->eik", P, dN))
    return out


def groups_of(m):
    return set(m.surfaces), set(m.gauges), set(m.regions)


@pytest.fixture(scope="module")
def ws():
    return windshield(size=0.05)


def test_windshield_groups_and_jacobians(ws):
    surf, gauges, regions = groups_of(ws)
    assert GROUPS <= surf and GAUGES <= gauges and regions == {"panel"}
    assert (corner_jacobians(ws) > 0).all()
    assert ws.info["element"] == "hex2" and ws.info["impact_point"] == (0.0, 0.0, 4e-3)
    # the four sensors cover the clamped frame (front and back) and nothing else
    key = lambda q: {tuple(sorted(f)) for f in q}
    sides = set().union(*(key(ws.surface(f"sensor_{k}")) for k in range(1, 5)))
    assert sides == key(ws.surface("clamped"))
    assert sum(len(ws.surface(f"sensor_{k}")) for k in range(1, 5)) == len(ws.surface("clamped"))


def test_windshield_thickness_and_curvature(ws):
    cfg = WindshieldConfig(size=0.05)
    n = len(ws.points) // 2
    outer, inner = ws.points[:n], ws.points[n:]
    assert np.allclose(outer[:, :2], inner[:, :2])             # columns along z (mass scaling)
    x, y = outer[:, 0], outer[:, 1]
    assert np.allclose(outer[:, 2], cfg.surface_z(x, y))
    gx = x / np.sqrt(cfg.radius_span ** 2 - x ** 2)
    gy = y / np.sqrt(cfg.radius_height ** 2 - y ** 2)
    normal = np.column_stack([-gx, -gy, np.ones_like(x)])
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    t = np.einsum("ij,ij->i", outer - inner, normal)            # thickness normal to the surface
    assert np.allclose(t, 4e-3, rtol=1e-2)
    for axis, chord, r in ((0, 0.8, 1.2), (1, 0.6, 2.0)):
        other = 1 - axis
        on_line = np.abs(outer[:, other]) < 1e-12
        edge = on_line & (np.abs(np.abs(outer[:, axis]) - chord / 2) < 1e-12)
        sag = 4e-3 - outer[edge, 2]
        assert len(sag) == 2 and np.allclose(sag, r - math.sqrt(r * r - chord ** 2 / 4), rtol=1e-9)
        assert np.allclose(sag, chord ** 2 / (8 * r), rtol=0.04)   # the small-sagitta formula
    # the gauges lie on the inner surface, the volume is the curved area times the thickness
    assert ws.gauge("centre_back") == pytest.approx([0.0, 0.0, 0.0])
    assert ws.gauge("quarter_span_back")[2] == pytest.approx(cfg.inner_z(0.2, 0.0))
    assert ws.hex_volumes().sum() == pytest.approx(0.8 * 0.6 * 4e-3, rel=0.03)


def write_cap(path, solid=False, r=1.2):
    """A spherical cap about 0.4 x 0.3 m (radius r) with gmsh OCC: a B-spline surface, or the
    solid between two spheres 5 mm apart cut by a box, written as STEP."""
    import gmsh
    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        occ = gmsh.model.occ
        if solid:
            shell = occ.cut([(3, occ.addSphere(0, 0, -r, r))], [(3, occ.addSphere(0, 0, -r, r - 5e-3))])[0]
            occ.intersect(shell, [(3, occ.addBox(-0.2, -0.15, -0.5, 0.4, 0.3, 1.0))])
        else:
            pts = [occ.addPoint(x, y, math.sqrt(r * r - x * x - y * y) - r)
                   for y in np.linspace(-0.15, 0.15, 5) for x in np.linspace(-0.2, 0.2, 5)]
            occ.addBSplineSurface(pts, 5)
        occ.synchronize()
        gmsh.write(str(path))
    finally:
        gmsh.finalize()


def check_panel(m, t, rtol=0.01):
    surf, gauges, regions = groups_of(m)
    assert GROUPS <= surf and GAUGES <= gauges and regions == {"panel"}
    assert (corner_jacobians(m) > 0).all()
    n = len(m.points) // 2
    outer = m.points[:n]
    normal = outer - [0.0, 0.0, -1.2]                       # the cap's sphere (radius 1.2 m)
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    assert np.allclose(np.einsum("ij,ij->i", outer - m.points[n:], normal), t, rtol=rtol)
    assert np.allclose(m.info["axis"], [0, 0, 1], atol=1e-3)
    assert m.info["impact_point"][2] == pytest.approx(m.points[:n, 2].max(), abs=2e-3)


def test_step_surface_round_trip(tmp_path, capsys):
    f = tmp_path / "cap.step"
    write_cap(f)
    m = step_panel(f, thickness=4e-3, size=0.03)
    check_panel(m, 4e-3, rtol=0.02)                 # the B-spline through sphere points: not a sphere
    assert m.hex_volumes().sum() == pytest.approx(0.4 * 0.3 * 4e-3, rel=0.03)
    out = tmp_path / "cap.msh"
    assert cli.main(["mesh", str(f), "--thickness", "0.004", "--out", str(out), "--set", "size=0.03"]) == 0
    assert "thickness axis" in capsys.readouterr().out
    back = meshes.read_msh(out)
    assert GROUPS <= set(back.surfaces) and back.n_elements == m.n_elements


def test_step_solid_takes_its_outer_skin(tmp_path):
    f = tmp_path / "dome.step"
    write_cap(f, solid=True)
    m = step_panel(f, size=0.03)                   # thickness from the solid: volume / skin area
    assert m.info["thickness"] == pytest.approx(5e-3, rel=0.01)
    check_panel(m, m.info["thickness"])
    assert m.info["impact_point"][2] == pytest.approx(0.0, abs=1e-4)   # the outer sphere's apex
    flipped = step_panel(f, size=0.03, flip=True)
    assert flipped.info["axis"][2] < -0.999 and flipped.info["impact_point"][2] == pytest.approx(-5e-3, abs=1e-4)


SHORT = ["projectile.count=300", "target.mesh_params.size=0.05", "time.end=3e-4", "time.output_interval=2e-5"]


def test_coupled_windshield_short_run(tmp_path):
    cfg, raw = load_case("cwiklak2024_windshield_50ms", SHORT)
    s = run_case(cfg, raw, tmp_path, progress=False)
    assert s["status"] == "completed" and "punctured" in s and "first_erosion_s" in s
    h = pd.read_csv(tmp_path / "history.csv")
    sensors = [f"load_sensor_{k}_N" for k in range(1, 5)]
    for col in ["load_sensor_force_N", "centre_displacement_m", "displacement_quarter_height_m",
                "displacement_quarter_span_m"] + sensors:
        assert col in h.columns and np.isfinite(h[col]).all()
    assert h["centre_displacement_m"].max() > 1e-3            # pushed away from the bird
    assert h["centre_displacement_m"].max() > 10 * h["displacement_quarter_span_m"].abs().max()
    total = h["load_sensor_force_N"]
    assert total.abs().max() > 10.0
    big = total.abs() > 0.2 * total.abs().max()
    # the four sides add up to the frame's total (the corner split lines count twice)
    assert np.allclose(h.loc[big, sensors].sum(axis=1), total[big], rtol=0.05)
    assert s["energy_error"] < 0.03


def test_case_on_a_step_panel(tmp_path):
    f = tmp_path / "cap.step"
    write_cap(f)
    sets = SHORT + [f"target.mesh='{f}'", "target.mesh_params={thickness=0.004, size=0.03}", "time.max_steps=3"]
    cfg, raw = load_case("cwiklak2024_windshield_50ms", sets)
    s = run_case(cfg, raw, tmp_path / "run", progress=False)
    assert s["status"] == "completed" and s["steps"] == 3
