"""Coupled erosion at coarse resolution: a small, fast bird punctures a polycarbonate plate (the
Cwiklak2024 case on a 160 mm plate with a low failure strain, so that it is quick): the first
failed element leaves the structure and the contact surface, the summary says punctured, and the
energy balance (with the erosion losses in the structure's dissipated energy) still closes."""
import pytest

from coupling.config import load_case
from coupling.run import run_case

from helpers import COARSE_PC_PLATE

SETS = COARSE_PC_PLATE + ["time.end=6e-5"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    cfg, raw = load_case("cwiklak2024_pc_plate_50ms", SETS)
    return run_case(cfg, raw, tmp_path_factory.mktemp("pc"), progress=False)


def test_punctured_with_eroded_mass(run):
    assert run["punctured"] is True
    assert run["eroded_elements"] >= 1 and run["eroded_mass_kg"] > 0
    assert 0 < run["first_erosion_s"] < 6e-5


def test_energy_balance_with_erosion(run):
    assert run["energy_error"] < 0.03
    assert run["contact_force_balance_N"] <= 1e-9 * run["peak_force_N"]
