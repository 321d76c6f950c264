"""`birdstrike modal` / `birdstrike mesh`: the JSON table, the two-mass bar limit of the
tube's first longitudinal mode, classification, model updating (coarse), mesh writing."""
import argparse
import json
import math

import pytest
from scipy.optimize import brentq

import meshes
from coupling import structure_cli
from structure.materials.linear_elastic import MATERIALS

COARSE = ["--set", "n_circ=8", "--set", "axial_size=0.2", "--set", "plate_radial=2",
          "--modes", "80"]


def run(argv):
    p = argparse.ArgumentParser(prog="birdstrike")
    sub = p.add_subparsers(required=True)
    structure_cli.register(sub)
    a = p.parse_args(argv)
    return a.func(a)


def test_modal_json_table_and_two_mass_bar_limit(capsys):
    assert run(["modal", "--json"] + COARSE) == 0
    out = json.loads(capsys.readouterr().out)
    assert list(out) == ["modes"]
    rows = out["modes"]
    assert [r["n"] for r in rows] == [1, 2, 3, 4, 5, 6]
    assert [r["measured_hz"] for r in rows] == [164, 470, 838, 1220, 1620, 2020]
    for r in rows:
        assert set(r) == {"n", "frequency_hz", "kind", "measured_hz", "error"}
        assert r["kind"] == "longitudinal"
        assert r["error"] == pytest.approx(r["frequency_hz"] / r["measured_hz"] - 1, abs=1e-4)
    # first mode: bar of mass m_t between two rigid masses M, cot(theta) = (2 M / m_t) theta,
    # f = theta c / (pi L); masses of the (polygonal) mesh
    m = meshes.tube(n_circ=8, axial_size=0.2, plate_radial=2)
    vol = m.hex_volumes()
    mt = 2500.0 * vol[m.region("tube")].sum()
    M = 7850.0 * vol[m.region("end_plate_impact")].sum()
    th = brentq(lambda t: 1 / math.tan(t) - 2 * M / mt * t, 1e-3, math.pi / 2)
    f1 = th * MATERIALS["al6060_t66"].bar_speed() / (math.pi * 6.0)
    assert rows[0]["frequency_hz"] == pytest.approx(f1, rel=0.03)
    # the higher modes approach those of a bar clamped by the heavy plates, (n - 1) c / 2L
    c2l = MATERIALS["al6060_t66"].bar_speed() / 12.0
    assert rows[5]["frequency_hz"] == pytest.approx(5 * c2l, rel=0.05)


def test_modal_other_target_and_vtu(tmp_path, capsys):
    assert run(["modal", "rigid_plate", "--set", "size=0.15", "--modes", "12", "--vtu",
                str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "6 rigid-body" in out
    assert (tmp_path / "rigid_plate_modes.vtu").exists()


def test_modal_update_reaches_three_percent(capsys):
    assert run(["modal", "--update", "--json"] + COARSE) == 0
    out = json.loads(capsys.readouterr().out)
    assert all(abs(r["error"]) < 0.03 for r in out["updated"]["modes"])
    p = out["updated"]["parameters"]
    assert 0.6 * 70.6e9 <= p["tube_E_Pa"] <= 1.1 * 70.6e9


def test_mesh_command_writes_msh(tmp_path, capsys):
    f = tmp_path / "plate.msh"
    assert run(["mesh", "bolted_plate", "--out", str(f), "--set", "size=0.03"]) == 0
    m = meshes.read_msh(f)
    assert "impact_face" in m.surfaces and "bolt_hole_12" in m.surfaces
    with pytest.raises(ValueError, match="--set 'size': expected key=value"):
        run(["mesh", "tube", "--out", str(f), "--set", "size"])


@pytest.mark.slow
def test_modal_update_default_resolution(capsys):
    assert run(["modal", "--update", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert all(abs(r["error"]) < 0.03 for r in out["updated"]["modes"])


def test_model_updating_predicts_a_mode_it_was_not_fitted_on():
    """Fitted on the measured modes 1-5 only, the updated tube predicts the measured sixth
    mode (2020 Hz, [Pernas2020]) within 3 % (the band of the fitted ones)."""
    from coupling.validation_rows import modal_frequencies
    f = modal_frequencies({"n_circ": 8, "axial_size": 0.2, "plate_radial": 2})
    assert f["updated_hz"][5] == pytest.approx(f["measured_hz"][5], rel=0.03)
    assert f["nominal_hz"][5] != pytest.approx(f["measured_hz"][5], rel=0.03)   # updating did it
