"""A case file's material keys reach the material model (issue 13, item 7): the Johnson-Cook
reference strain rate and the adiabatic-heating option of the Zhou2019 plate, and the
polycarbonate's regularisation; a bad value is a one-line error naming the key."""
import numpy as np
import pytest

from coupling.build import build_target
from coupling.config import load_case
from structure.discretisation.large_deformation import LargeDeformation

COARSE = ["target.mesh_params.size=0.05"]


def plate_material(case, sets):
    cfg, _ = load_case(case, COARSE + sets)
    (c,) = [c for c in build_target(cfg).structure.contributors if isinstance(c, LargeDeformation)]
    return c


def test_zhou_plate_states_its_rate_and_heat_and_they_can_be_changed():
    m = plate_material("zhou2019_plate_gelatine_122ms", []).material
    assert (m.eps_dot0, m.taylor_quinney, m.T_room, m.T_melt, m.cp) == (1.0, 0.0, 293.15, 775.0, 875.0)
    m = plate_material("zhou2019_plate_gelatine_122ms", ["target.materials.plate.taylor_quinney=0.9",
                                                         "target.materials.plate.eps_dot0=1e-3"]).material
    assert m.taylor_quinney == 0.9 and m.eps_dot0 == 1e-3


def test_polycarbonate_regularisation_from_the_case_file():
    """The case's failure_size 25 mm and localisation_strain 0.010 on a 12.5 mm mesh: every point
    gets 0.010 + (0.025 - 0.010) x 25 / 12.5 = 0.040; with localisation_strain 0 it doubles."""
    from structure.materials.polycarbonate import FAILURE_STRAIN
    fine = ["target.mesh_params.size=0.0125"]
    for sets, expected in ((fine, 0.040), (fine + ["target.materials.plate.localisation_strain=0"], 0.05)):
        h = plate_material("cwiklak2024_pc_plate_50ms", sets).hist[:, FAILURE_STRAIN]
        assert np.allclose(h, expected, rtol=0.02)


@pytest.mark.parametrize("key, value, message", [
    ("taylor_quinney", "1.5", r"taylor_quinney = 1.5 -: expected a heat fraction in \[0, 1\]"),
    ("eps_dot0", "0", r"eps_dot0 = 0 1/s"),
])
def test_bad_rate_or_heat_is_one_line(key, value, message):
    with pytest.raises(ValueError, match=message) as err:
        plate_material("zhou2019_plate_gelatine_122ms", [f"target.materials.plate.{key}={value}"])
    assert "\n" not in str(err.value)
