"""Coupled erosion at coarse resolution: a small, fast bird punctures a polycarbonate plate (the
Cwiklak2024 case on a 160 mm plate with a low failure strain, so that it is quick): the first
failed element leaves the structure and the contact surface, the summary says punctured, and the
energy balance (with the erosion losses in the structure's dissipated energy) still closes."""
import numpy as np
import pandas as pd
import pytest

from coupling.config import load_case
from coupling.run import run_case

from helpers import COARSE_PC_PLATE

SETS = COARSE_PC_PLATE + ["time.end=6e-5"]


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("pc")
    cfg, raw = load_case("cwiklak2024_pc_plate_50ms", SETS)
    return out, run_case(cfg, raw, out, progress=False)


@pytest.fixture(scope="module")
def run(folder):
    return folder[1]


def test_punctured_with_eroded_mass(run):
    assert run["punctured"] is True
    assert run["eroded_elements"] >= 1 and run["eroded_mass_kg"] > 0
    assert 0 < run["first_erosion_s"] < 6e-5


def test_energy_balance_with_erosion(run):
    assert run["energy_error"] < 0.03
    assert run["contact_force_balance_N"] <= 1e-9 * run["peak_force_N"]


def test_eroded_energy_column(folder):
    """eroded_energy_J: 0 until the first erosion, then never falling, positive, and at the end
    the summary's eroded_energy_J (kinetic + internal energy of the removed elements)."""
    out, summary = folder
    h = pd.read_csv(out / "history.csv")
    e, t = h["eroded_energy_J"].to_numpy(), h["time_s"].to_numpy()
    assert np.all(e[t < summary["first_erosion_s"]] == 0) and np.all(np.diff(e) >= 0)
    assert e[-1] > 0 and e[-1] == pytest.approx(summary["eroded_energy_J"], rel=1e-8)   # csv: 9 digits
