"""Equations of state: P(rho0) = 0, the sound speed their parameters imply, the derivative used for
the sound speed, and the shock Hugoniot of the Us-Up forms."""
import math

import pytest

from projectile.eos import Murnaghan, MieGruneisen, MieGruneisenUsUp, Polynomial, pressure_sound

CASES = [  # (EOS, sound speed at rho0 implied by the parameters)
    (Polynomial.linear(1000.0, 2.25e9), math.sqrt(2.25e9 / 1000.0)),
    (Polynomial.cubic_from_usup(950.0, 1483.0, 2.0), 1483.0),
    (Murnaghan(1000.0, 128e6, 7.98), math.sqrt(128e6 * 7.98 / 1000.0)),
    (Murnaghan(1000.0, 1000.0 * 1500.0 ** 2 / 7, 7.0), 1500.0),      # Tait, integral gamma
    (MieGruneisenUsUp(968.0, 1480.0, 0.0, 0.0), 1480.0),
    (MieGruneisenUsUp(1090.0, 1869.0, 0.5072, 0.0), 1869.0),
    (MieGruneisen(950.0, 1438.0, S1=1.92, gamma0=0.1), 1438.0),
]


@pytest.mark.parametrize("eos,c0", CASES)
def test_zero_pressure_and_sound_speed_at_reference(eos, c0):
    p, c = pressure_sound(eos.eos_id, eos.params(), eos.rho0, 0.0)
    assert abs(p) < 1e-6
    assert c == pytest.approx(c0, rel=1e-12)


@pytest.mark.parametrize("eos,c0", CASES)
@pytest.mark.parametrize("mu", [-0.02, 0.05, 0.3])
def test_sound_speed_is_isentropic_derivative(eos, c0, mu):
    """c^2 = dP/drho|_e + P/rho^2 dP/de, checked by finite differences of P itself."""
    rho, e = eos.rho0 * (1 + mu), 2e3
    prm = eos.params()
    p, c = pressure_sound(eos.eos_id, prm, rho, e)
    dr, de = 1e-6 * rho, 1e-3
    dpdr = (pressure_sound(eos.eos_id, prm, rho + dr, e)[0] - pressure_sound(eos.eos_id, prm, rho - dr, e)[0]) / (2 * dr)
    dpde = (pressure_sound(eos.eos_id, prm, rho, e + de)[0] - pressure_sound(eos.eos_id, prm, rho, e - de)[0]) / (2 * de)
    assert c**2 == pytest.approx(dpdr + p / rho**2 * dpde, rel=1e-5)


@pytest.mark.parametrize("gamma", [7.0, 7.98, 1.0])
def test_murnaghan_equals_its_closed_form(gamma):
    """P = k0 ((rho/rho0)^gamma - 1), whether gamma is integral (repeated squaring) or not."""
    eos = Murnaghan(1000.0, 3.2e8, gamma)
    for mu in (-0.3, -0.01, 0.0, 0.02, 0.4):
        rho = 1000.0 * (1 + mu)
        p, c = pressure_sound(eos.eos_id, eos.params(), rho, 0.0)
        assert p == pytest.approx(3.2e8 * ((1 + mu) ** gamma - 1.0), rel=1e-13, abs=1e-6)
        assert c == pytest.approx(math.sqrt(3.2e8 * gamma * (1 + mu) ** gamma / rho), rel=1e-13)


@pytest.mark.parametrize("s", [0.0, 0.5072, 1.5])
def test_usup_mie_gruneisen_lies_on_its_hugoniot(s):
    """With Gamma0 = 0 the Abaqus form is exactly the Hugoniot P = rho0 Us up, Us = c0 + s up."""
    eos = MieGruneisenUsUp(1090.0, 1869.0, s, 0.0)
    for up in (50.0, 150.0, 300.0):
        us = eos.c0 + s * up
        rho = eos.rho0 * us / (us - up)  # mass jump
        p, _ = pressure_sound(eos.eos_id, eos.params(), rho, 0.5 * up * up)
        assert p == pytest.approx(eos.rho0 * us * up, rel=1e-10)


def test_cubic_polynomial_matches_usup_hugoniot_at_low_speed():
    """The cubic from Us = c0 + k Up agrees with the Hugoniot to third order in mu."""
    eos = Polynomial.cubic_from_usup(1000.0, 1483.0, 2.0)
    for up, tol in ((10.0, 1e-4), (50.0, 3e-3)):
        us = 1483.0 + 2.0 * up
        rho = 1000.0 * us / (us - up)
        p, _ = pressure_sound(eos.eos_id, eos.params(), rho, 0.0)
        assert p == pytest.approx(1000.0 * us * up, rel=tol)


def test_polynomial_has_no_quadratic_terms_in_tension():
    eos = Polynomial(1000.0, C1=2e9, C2=4e9, C3=5e9)
    p, _ = pressure_sound(eos.eos_id, eos.params(), 990.0, 0.0)
    assert p == pytest.approx(2e9 * -0.01)


@pytest.mark.parametrize("make,field", [
    (lambda: Polynomial.linear(-1.0, 2e9), "projectile.eos.rho0"),
    (lambda: Polynomial.linear(1000.0, 0.0), "projectile.eos.C1"),
    (lambda: Murnaghan(1000.0, -1.0, 7.0), "projectile.eos.k0"),
    (lambda: MieGruneisenUsUp(1000.0, 0.0), "projectile.eos.c0"),
    (lambda: MieGruneisen(1000.0, float("nan")), "projectile.eos.C"),
])
def test_bad_eos_constants_name_the_field(make, field):
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        make()
