"""The Delsart2017 bolted plate, coarse (issue 5 sec. 3 and 4): a 45 deg oblique impact with the
frictionless contact gives the plate an impulse along its normal and leaves the bird its
tangential momentum; in a normal impact the contact impulse equals the impulse the bolts and the
frame support take plus the momentum the plate still carries. A half-size plate (460 x 310 mm,
50 mm elements, bolts every 60 mm as shear springs), 300 particles, no relaxation."""
import numpy as np
import pytest

from coupling.config import load_case
from coupling.run import run_case

COARSE = ["projectile.count=300", "target.mesh_params.length=0.46",
          "target.mesh_params.width=0.31", "target.mesh_params.size=0.05",
          "target.springback_face=''", "time.end=1e-3", "time.output_interval=2e-6"]


def run(tmp_path, angle):
    cfg, raw = load_case("delsart2017_plate_90ms_45deg", COARSE + [f"projectile.angle_deg={angle}"])
    out = tmp_path / f"a{angle}"
    s = run_case(cfg, raw, out, progress=False)
    return s, np.genfromtxt(out / "history.csv", delimiter=",", names=True)


def test_oblique_impact_frictionless_impulse_along_the_normal(tmp_path):
    s, h = run(tmp_path, 45)
    imp = np.array(s["impulse_vector_Ns"])
    n = np.array([0.0, 0.0, 1.0])                       # the impact face's outward normal
    tangential = np.linalg.norm(imp - (imp @ n) * n)
    p_t0 = s["mass_kg"] * 90.0 * np.cos(np.radians(45))
    print(f"impulse {imp} N s, tangential / normal {tangential / abs(imp @ n):.2%}; total "
          f"x momentum {h['momentum_x_Ns'][0]:.4f} -> {h['momentum_x_Ns'][-1]:.4f} N s")
    assert imp @ n < 0 and abs(imp @ n) > 0.1 * s["momentum_Ns"]     # pushed away from the bird
    assert tangential < 0.03 * abs(imp @ n)     # frictionless: only the dent tilts the faces
    # the bird slides on: no tangential force reaches the plate, x momentum stays m u0 cos 45
    assert h["momentum_x_Ns"][-1] == pytest.approx(-p_t0, rel=5e-3)
    assert s["contact_force_balance_N"] < 1e-9 * s["peak_force_N"]
    assert s["energy_error"] < 0.03


def test_normal_impact_contact_impulse_reaches_bolts_and_frame(tmp_path):
    s, h = run(tmp_path, 90)
    support = np.trapezoid(h["load_sensor_force_N"], h["time_s"])
    carried = h["target_momentum_Ns"][-1]
    print(f"contact impulse {h['impulse_Ns'][-1]:.3f} N s = supports {support:.3f} + plate "
          f"{carried:.3f}; largest bolt slip {h['bolt_shear_elongation_max_m'].max() * 1e3:.3f} mm")
    assert support + carried == pytest.approx(h["impulse_Ns"][-1], rel=0.02)
    assert h["bolt_shear_elongation_max_m"].max() > 0
    assert s["lateral_momentum_ratio"] < 1e-2
