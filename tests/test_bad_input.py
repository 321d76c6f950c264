"""The catalogue of bad inputs: each gives a one-line error that names the field, its unit and what
was expected, before any stepping (``test_one_line_errors``, ``test_structure_target_errors``,
``test_mesh_command_errors``; the output folder, checkpoint and thread errors are in
test_run_outputs.py and test_checkpoint.py); a diverging run stops with a message and writes its
last state and the history so far."""
import json

import numpy as np
import pytest

from coupling import cli
from coupling.config import load_case
from coupling.run import run_case
from projectile.solver import Divergence, SPHSolver

CASE = "pernas2020_rigid_150ms"


def error_of(capsys, *argv):
    rc = cli.main(["run", *argv, "--quiet"])
    err = capsys.readouterr().err.strip()
    return rc, err


@pytest.mark.parametrize("sets,expect", [
    (["projectile.mass=-1"], "projectile.mass = -1.0 kg: expected a positive value"),
    (["projectile.mass=0"], "projectile.mass = 0.0 kg"),
    (["projectile.velocity=0"], "projectile.velocity = 0 m/s: expected a positive impact speed"),
    (["projectile.velocity=-150"], "projectile.velocity = -150 m/s"),
    (["projectile.spacing=-0.002"], "projectile.spacing = -0.002 m: expected a positive spacing"),
    (["projectile.spacing=0"], "projectile.spacing = 0.0 m: expected a positive spacing"),
    (["projectile.colour=1"], "projectile.colour: unknown key"),
    (["projectile.eos.rho0=1100"], "projectile.eos.rho0 = 1100 kg/m^3: the bird starts at 1010 kg/m^3"),
    (["time.end=abc"], "time.end = 'abc' s: expected a number"),
    # booleans and non-finite numbers where a number is expected
    (["projectile.velocity=true"], "projectile.velocity = True m/s: expected a number, not a boolean"),
    (["projectile.angle_deg=true"], "projectile.angle_deg = True deg: expected a number"),
    (["projectile.velocity=inf"], "projectile.velocity = inf: expected a finite number"),
    (["projectile.density=nan"], "projectile.density = nan: expected a finite number"),
    (["time.output_interval=inf"], "time.output_interval = inf: expected a finite number"),
    (["contact.damping=nan"], "contact.damping = nan: expected a finite number"),
    (["projectile.count=1e9"], "projectile.count = 1e+09: expected a whole number"),
    # a section replaced by a value
    (["projectile=5"], "--set projectile = 5: projectile is a section, expected a value for one of its keys"),
    (["projectile.eos=linear"], "--set projectile.eos = 'linear': projectile.eos is a section"),
    (["time=5"], "--set time = 5: time is a section"),
    # a bird too small to be a bird, or too large for the memory
    (["projectile.count=50"], "projectile.count = 50: expected at least 100 particles"),
    (["projectile.spacing=0.03"], "gives only"),
    (["projectile.count=100000000"], "projectile.count = 1e+08: needs about 200.3 GB"),
    # mass, dimensions and density that disagree, with no fit to say which to adjust
    (["projectile.mass=0.5"], "projectile.mass = 0.5 kg: +40% off the mass of the given diameter, length and density"),
    # a speed above the bird-strike range (km/h?)
    (["projectile.velocity=500"], "projectile.velocity = 500 m/s: expected a positive impact speed in m/s up to 400"),
    # the bird's footprint leaves the wall although its centre is on it
    (["projectile.aim=[0.19, 0.0]"], "projectile.aim = [0.19, 0.0] m: the bird's footprint (diameter 0.0565 m) leaves"),
    # rigid wall parts larger than the wall
    (["target.segment=2"], "target.segment = 2.0 m: expected a segment no larger than the wall"),
    (["target.sensor_radius=0.3"], "target.sensor_radius = 0.3 m: expected a sensor inside the wall"),
    (["projectile.standoff=0.0001"], "projectile.standoff = 0.0001 m: particles would start inside the target"),
    (["time.dt=1e-3"], "time.dt = 0.001 s: above the stable step"),
    (["projectile.eos.kind=ideal_gas"], "projectile.eos.kind = 'ideal_gas': expected one of"),
    (["contact.penalty=2"], "contact.penalty = 2.0 (dimensionless): expected a value in (0, 0.5]"),
    # incompatible units
    (["projectile.mass=357"], "projectile.mass = 357.0 kg: with diameter 0.0565 m and length 0.16 m it implies"),
    (["projectile.diameter=56.5"], "projectile.mass = 0.357 kg: with diameter 56.5 m"),
    (["projectile.density=1.01"], "projectile.density = 1.01 kg/m^3: expected a bird-substitute density"),
    (["projectile.velocity=540000"], "projectile.velocity = 540000 m/s: expected a positive impact speed in m/s"),
    (["time.end=4"], "time.end = 4.0 s: expected an end time in s up to 1"),
    # aimed away from the target: the trajectory misses the 0.5 m wall
    (["projectile.aim=[0.4, 0.0]"], "projectile.aim = [0.4, 0.0] m: the trajectory misses the target's impact face"),
])
def test_one_line_errors(capsys, tmp_path, sets, expect):
    args = [CASE, "--out", str(tmp_path)]
    for s in sets:
        args += ["--set", s]
    rc, err = error_of(capsys, *args)
    assert rc == 2
    assert err.startswith("error: ") and "\n" not in err
    assert expect in err


def test_unknown_case(capsys, tmp_path):
    rc, err = error_of(capsys, "no_such_case", "--out", str(tmp_path))
    assert rc == 2 and "case 'no_such_case': no such built-in case" in err and "\n" not in err


def test_cases_lists_every_builtin(capsys):
    assert cli.main(["cases"]) == 0
    out = capsys.readouterr().out
    for name in ("pernas2020_rigid_150ms", "cwiklak2022_rigid_116ms", "delsart2017_rigid_90ms",
                 "delsart2017_rigid_47ms"):
        assert name in out


def test_divergence_stops_and_writes_state(tmp_path, monkeypatch, capsys):
    """A NaN appearing mid-run (here injected into the velocity at step 20) stops the run with a
    message; the history so far, the summary and the last particle state are written."""
    drift = SPHSolver.drift

    def poisoned(self, dt):
        drift(self, dt)
        if self.state.step == 20:
            self.state.v[5, 0] = np.nan

    monkeypatch.setattr(SPHSolver, "drift", poisoned)
    cfg, raw = load_case(CASE, ["projectile.count=500", "time.output_interval=1e-6"])
    with pytest.raises(Divergence, match="SPH diverged at t = .* step 20: non-finite values"):
        run_case(cfg, raw, tmp_path, progress=False)
    rows = (tmp_path / "history.csv").read_text().splitlines()
    assert len(rows) > 5
    assert (tmp_path / "last_state_00000.vtu").is_file()
    assert (tmp_path / "last_state_target_00000.vtu").is_file()
    assert '"status": "diverged"' in (tmp_path / "summary.json").read_text()


def test_particle_lost_to_infinity_stops_the_solver():
    from projectile.eos import Polynomial
    from projectile.solver import Numerics
    from projectile.state import ParticleState
    from projectile.strength import Fluid
    g = (np.arange(4) + 0.5) * 0.004
    x = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T.copy()
    st = ParticleState(x=x, v=np.zeros_like(x), m=np.full(len(x), 6.4e-5), rho=np.full(len(x), 1000.0))
    s = SPHSolver(st, Polynomial.linear(1000.0, 2.25e9), Fluid(), Numerics(), 0.004, lost_radius=1.0)
    st.v[3] = [0.0, 0.0, 1e7]
    s.drift(1e-6)
    with pytest.raises(Divergence, match="beyond the lost-particle radius"):
        s.kick(1e-6)


@pytest.mark.parametrize("sets,expect", [
    (["target.materials.plate.model='unobtainium'"], "target.materials.plate.model = 'unobtainium': expected one of"),
    (["target.materials.plate.preset='nope'"], "target.materials.plate.preset = 'nope': not a preset of johnson_cook"),
    (["target.impact_face='front'"], "target.impact_face = 'front': mesh group 'front': not a surface"),
    (["target.kind='lego'"], "target.kind = 'lego'"),
    (["target.mesh_params.size=10"], "bolted_plate.size = 10 m: expected an element size in m below the plate"),
    (["target.mass_scaling=-1"], "target.mass_scaling = -1.0 (dimensionless): expected a value >= 0"),
    (["target.bolts={k_normal=1e8}"], "target.bolts = {'k_normal': 100000000.0} N/m: expected a table with"),
    (["target.reactions.f_N={group='nut_*', direction=[0, 0, 1]}"], "target.reactions: group pattern 'nut_*' matches no group"),
    (["projectile.aim=[0.0, 0.2]"], "projectile.aim = [0.0, 0.2] m: the trajectory misses"),
    (["target.fixed=['nope']"], "target.fixed: group 'nope' is not in mesh 'bolted_plate'"),
    (["target.springback_face='nope'"], "target.springback_face = 'nope': mesh group 'nope'"),
    (["target.probes.centre_displacement_m.direction=[0, 0, 0]"],
     "target.probes.centre_displacement_m.direction = [0, 0, 0]: expected a direction [x, y, z] of non-zero length"),
    (["target.mesh_params.length=230"], "bolted_plate.length = 230 m: expected a length in m up to 20 (mm given?)"),
    (["target.mesh_params.size=inf"], "target.mesh_params.size = inf: expected a finite number"),
    (["target.materials.nope={model='johnson_cook', preset='aluminium_2024_t3'}"],
     "target.materials.nope: mesh group 'nope': not a volume"),
    (["target.thin_layers=['tpu']"], "target.thin_layers: region 'tpu' is not in mesh 'bolted_plate', expected one of ['plate']"),
    (["target.thin_layers='plate'"], "target.thin_layers = 'plate': expected a list of region names"),
    (["target.small_strain=['tpu']"], "target.small_strain: region 'tpu' is not in mesh 'bolted_plate', expected one of ['plate']"),
    (["target.small_strain=['plate']"], "target.small_strain: region 'plate' has material JohnsonCook, expected a prony model"),
    (["target.clamp.kind='glued'"], "target.clamp.kind = 'glued': expected 'built_in' or 'pinned_holes' or 'friction'"),
    (["target.clamp.friction_coefficient=-0.3"], "target.clamp.friction_coefficient = -0.3 -: expected a positive"),
    (["target.clamp.bolt_torque=0"], "target.clamp.bolt_torque = 0 N m: expected a positive tightening torque"),
    (["target.clamp.hole_clearance=-0.001"], "target.clamp.hole_clearance = -0.001 m: expected a radial clearance >= 0"),
])
def test_structure_target_errors(capsys, tmp_path, sets, expect):
    args = ["zhou2019_plate_gelatine_122ms", "--out", str(tmp_path)]
    for s in sets:
        args += ["--set", s]
    rc, err = error_of(capsys, *args)
    assert rc == 2 and err.startswith("error: ") and "\n" not in err
    assert expect in err


@pytest.mark.parametrize("argv,expect", [
    (["mesh", "bolted_plate", "--out", "{tmp}"], "--out {tmp}: is a folder, expected a mesh file name"),
    (["mesh", "bolted_plate", "--out", "{tmp}/plate.abc"], "unknown mesh format '.abc', expected .msh"),
    (["mesh", "tube", "--out", "{tmp}/t.msh", "--set", "length=6000"],
     "tube.length = 6000.0 m: expected a length in m up to 20 (mm given?)"),
    (["mesh", "laminate", "--out", "{tmp}/l.msh", "--set", "glass_front=2.2"],
     "laminate.glass_front = 2.2 m: a layer thicker than the plate is long"),
    # the parametric windshield [Cwiklak2024]
    (["mesh", "windshield", "--out", "{tmp}/w.msh", "--set", "span=0"],
     "windshield.span = 0.0 m: expected a positive length in m"),
    (["mesh", "windshield", "--out", "{tmp}/w.msh", "--set", "radius_height=-2"],
     "windshield.radius_height = -2.0 m: expected a positive length in m"),
    (["mesh", "windshield", "--out", "{tmp}/w.msh", "--set", "span=800"],
     "windshield.span = 800.0 m: expected a length in m up to 20 (mm given?)"),
    (["mesh", "windshield", "--out", "{tmp}/w.msh", "--set", "radius_span=0.3"],
     "windshield.radius_span = 0.3 m: too small for the 0.8 m chord, expected a radius of at least 0.4619 m"),
    (["mesh", "windshield", "--out", "{tmp}/w.msh", "--set", "thickness=0"],
     "windshield.thickness = 0.0 m: expected a positive length in m"),
    (["mesh", "windshield", "--out", "{tmp}/w.msh", "--thickness", "4"],
     "windshield.thickness = 4.0 m: a panel thicker than it is wide (0.6 m), expected a thickness in m (mm given?)"),
    (["mesh", "windshield", "--out", "{tmp}/w.msh", "--set", "frame_width=0.35"],
     "windshield.frame_width = 0.35 m: leaves no free span"),
])
def test_mesh_command_errors(capsys, tmp_path, argv, expect):
    rc = cli.main([a.replace("{tmp}", str(tmp_path)) for a in argv])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.startswith("error: ") and "\n" not in err
    assert expect.replace("{tmp}", str(tmp_path)) in err


def test_fit_says_how_far_the_dimension_moved(capsys, tmp_path):
    """With ``fit`` a mismatch is allowed, and one line on stderr says what the fit did."""
    rc, err = error_of(capsys, "zhou2019_plate_gelatine_122ms", "--out", str(tmp_path), "--set", "time.max_steps=1",
                       "--set", "projectile.count=300", "--set", "target.mesh_params.size=0.05",
                       "--set", "target.springback_face=''", "--set", "projectile.fit='length'")
    assert rc == 0
    made = json.loads((tmp_path / "summary.json").read_text())["bird"]["length_m"]
    line = f"projectile.fit = 'length': length 0.05 m -> {made:.4g} m ({made / 0.05 - 1:+.1%}) to carry 0.0262 kg"
    assert line in err and made > 0.05 * 1.05            # 968 kg/m^3 against the weighed 26.2 g


def test_high_velocity_escape(capsys, tmp_path):
    rc, _ = error_of(capsys, CASE, "--out", str(tmp_path), "--set", "projectile.velocity=500", "--set",
                     "projectile.allow_high_velocity=true", "--set", "projectile.count=300", "--set", "time.max_steps=2")
    assert rc == 0


def _cad_file(tmp, kind):
    """A CAD file of the given kind in ``tmp``: missing, empty, garbage, a curve only, a surface."""
    import gmsh
    path = tmp / f"{kind}.step"
    if kind == "empty":
        path.write_bytes(b"")
    elif kind == "garbage":
        path.write_text("not a STEP file\n")
    elif kind in ("curve", "surface"):
        gmsh.initialize(interruptible=False)
        try:
            gmsh.option.setNumber("General.Terminal", 0)
            occ = gmsh.model.occ
            if kind == "curve":
                occ.addLine(occ.addPoint(0, 0, 0), occ.addPoint(1, 0, 0))
            else:
                occ.addRectangle(-0.2, -0.15, 0, 0.4, 0.3)
            occ.synchronize()
            gmsh.write(str(path))
        finally:
            gmsh.finalize()
    return path


@pytest.mark.parametrize("kind,extra,expect", [
    ("missing", ["--thickness", "0.004"], "mesh file '{f}': not found, expected an existing STEP or IGES file"),
    ("empty", ["--thickness", "0.004"], "mesh file '{f}': empty (0 bytes), expected a STEP or IGES file"),
    ("garbage", ["--thickness", "0.004"], "mesh file '{f}': unreadable by Gmsh's OpenCASCADE importer"),
    ("curve", ["--thickness", "0.004"], "mesh file '{f}': no surface or solid (1 curves, 2 points), expected"),
    ("surface", [], "mesh file '{f}': thickness not given: a surface has no thickness, expected --thickness T"),
    ("surface", ["--thickness", "0"], "mesh file '{f}': thickness = 0.0 m: expected a positive length in m"),
    ("surface", ["--thickness", "-0.004"], "mesh file '{f}': thickness = -0.004 m: expected a positive length"),
    ("surface", ["--thickness", "4"], "mesh file '{f}': thickness = 4.0 m: not smaller than the panel"),
    ("surface", ["--thickness", "0.004", "--set", "frame_width=0.5"],
     "mesh file '{f}': frame_width = 0.5 m: leaves no free span"),
    ("surface", ["--thickness", "0.004", "--set", "colour=red"], "step_panel.colour: unknown parameter"),
])
def test_cad_mesh_errors(capsys, tmp_path, kind, extra, expect):
    """``birdstrike mesh FILE.step --thickness T``: a bad file or value is one line."""
    f = _cad_file(tmp_path, kind)
    rc = cli.main(["mesh", str(f), "--out", str(tmp_path / "p.msh"), *extra])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.startswith("error: ") and "\n" not in err
    assert expect.replace("{f}", str(f)) in err


@pytest.mark.parametrize("sets,expect", [
    (["target.mesh_params.radius_span=0.1"], "windshield.radius_span = 0.1 m: too small for the 0.8 m chord"),
    (["target.mesh_params.thickness=-0.004"], "windshield.thickness = -0.004 m: expected a positive length in m"),
    (["target.mesh='nowhere/panel.step'"], "mesh file 'nowhere/panel.step': not found"),
    (["target.reactions.load_sensor_force_N.group='sensor_9'"],
     "mesh group 'sensor_9': not a volume physical group of mesh 'windshield'"),
])
def test_windshield_case_errors(capsys, tmp_path, sets, expect):
    args = ["cwiklak2024_windshield_50ms", "--out", str(tmp_path)]
    for s in sets:
        args += ["--set", s]
    rc, err = error_of(capsys, *args)
    assert rc == 2 and err.startswith("error: ") and "\n" not in err
    assert expect in err
