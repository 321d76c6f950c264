"""The Python driver API (``coupling.api``): cases with overrides, a run and its result (history
as a DataFrame, summary, plots), finished runs read back, meshes and the modal table; and the
example driver scripts, run as a user runs them (examples are tests)."""
import matplotlib
import numpy as np
import pytest

from coupling import api
from coupling.examples import custom_mesh, velocity_study

matplotlib.use("Agg")
pytestmark = pytest.mark.usefixtures("one_thread")

TINY = {"projectile.count": 300, "time.end": 2e-4}
TUBE = {"projectile.count": 300, "time.end": 3e-4, "target.mesh_params.length": 1.0,
        "target.mesh_params.axial_size": 0.05}


@pytest.fixture(scope="module")
def rigid(tmp_path_factory):
    case = api.load_case("pernas2020_rigid_150ms", **TINY)
    return case, api.run(case, out=tmp_path_factory.mktemp("api") / "rigid", progress=False)


def test_case_overrides_are_the_command_lines(rigid):
    case, _ = rigid
    assert case.config.projectile.geometry.count == 300 and case.config.time.end == 2e-4
    faster = case.with_(**{"projectile.velocity": 120.0})
    assert faster.config.projectile.velocity == 120.0 and case.config.projectile.velocity == 150.0
    assert set(api.cases()) >= {"pernas2020_rigid_150ms", "pernas2020_tube_120ms", "cwiklak2024_pc_plate_50ms"}


@pytest.mark.parametrize("values,message", [
    ({"projectile.colour": "red"}, "projectile.colour: unknown key"),
    ({"projectile.velocity": "fast"}, "projectile.velocity = 'fast' m/s: expected a positive impact speed"),
    ({"projectile.velocity": -5.0}, "projectile.velocity = -5.0 m/s: expected a positive impact speed"),
    ({"projectile": 5}, "projectile is a section"),
])
def test_bad_values_are_one_line_value_errors(values, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")) as exc:
        api.load_case("pernas2020_rigid_150ms", **values)
    assert "\n" not in str(exc.value)


def test_result_history_summary_and_plot(rigid):
    case, result = rigid
    h = result.history
    assert list(h.columns[:2]) == ["time_s", "contact_force_N"] and len(h) > 10
    assert result.status == "completed"
    assert result.summary["impulse_Ns"] == pytest.approx(h["impulse_Ns"].iloc[-1], rel=1e-6)
    ax = result.plot("wall_force_N")
    assert ax.get_xlabel() == "time [ms]" and ax.get_ylabel() == "wall force [N]"
    x, y = ax.lines[0].get_data()
    assert np.allclose(x, h["time_s"] * 1e3) and np.allclose(y, h["wall_force_N"])
    with pytest.raises(ValueError, match="column 'nope': not in this run's history"):
        result.plot("nope")


def test_load_result_reads_a_finished_run(rigid, tmp_path):
    _, result = rigid
    again = api.load_result(result.folder)
    assert again.summary == result.summary and again.history.equals(result.history)
    with pytest.raises(ValueError, match="not a run folder, expected summary.json and history.csv"):
        api.load_result(tmp_path)
    with pytest.raises(ValueError, match="expected a Case from api.load_case"):
        api.run("pernas2020_rigid_150ms", out=tmp_path)


def test_axis_labels_from_column_units():
    assert api.axis_label("contact_force_N") == "contact force [N]"
    assert api.axis_label("back_end_velocity_m_s") == "back end velocity [m/s]"
    assert api.axis_label("impulse_Ns") == "impulse [N s]"
    assert api.axis_label("strain_gauge_350mm") == "strain gauge 350mm [-]"


def test_mesh_and_modal_table(tmp_path):
    m = api.mesh("rigid_plate", out=tmp_path / "p.msh", size=0.15)
    assert (tmp_path / "p.msh").is_file() and m.n_elements > 0
    table = api.modal("tube", n_circ=8, axial_size=0.2, plate_radial=2)
    rows = [r for r in table["modes"] if r["measured_hz"] is not None]
    assert len(rows) == 6 and all(r["frequency_hz"] > 0 for r in rows)
    assert [r["measured_hz"] for r in rows] == sorted(r["measured_hz"] for r in rows)


def test_velocity_study_example(tmp_path):
    """The peak strain at the gauge grows with the impact velocity (the contact force does)."""
    sets = [f"--set={k}={v}" for k, v in TUBE.items()]
    table = velocity_study.main(["--velocities", "100,200", "--out", str(tmp_path), *sets])
    low, high = table.peak_strain
    assert high > 1.5 * low > 0
    assert (tmp_path / "peak_strain.png").is_file() and (tmp_path / "peak_strain.csv").is_file()


def test_custom_mesh_example(tmp_path, capsys):
    result = custom_mesh.main(["--size", "0.05", "--out", str(tmp_path), "--set", "projectile.count=300",
                               "--set", "time.end=1e-4", "--set", "target.springback_face=''"])
    assert result.status == "completed" and result.summary["inputs"]["target"]["mesh"].endswith("plate.msh")
    assert result.summary["peaks"]["centre_displacement_m"] > 0
    assert "wrote" in capsys.readouterr().out
