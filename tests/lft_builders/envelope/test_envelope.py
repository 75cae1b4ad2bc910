"""Envelope geometry and the ISA conversions it uses (standard-atmosphere tables, -2419 m)."""

import numpy as np
import pytest

from lft_builders import airspeed
from lft_builders import atmosphere as atm
from lft_builders.envelope.envelope import FlightEnvelope


def _troposphere(z):
    """U.S. Standard Atmosphere 1976 troposphere written out independently: (T, p, rho)."""
    H = 6356766.0 * z / (6356766.0 + z)
    T = 288.15 - 0.0065 * H
    p = 101325.0 * (T / 288.15) ** (9.80665 / (287.05287 * 0.0065))
    return T, p, p / (287.05287 * T)


def test_below_sea_level_table_and_minus_2419():
    # 1976 table, geometric -2000 m: 301.154 K, 1.27783e5 Pa, 1.47816 kg/m^3
    s = atm.isa(-2000.0)
    assert s.temperature_k == pytest.approx(301.154, abs=2e-3)
    assert s.pressure_pa == pytest.approx(1.27783e5, rel=1e-4)
    assert s.density_kgm3 == pytest.approx(1.47816, rel=1e-4)
    T, p, rho = _troposphere(-2419.0)
    s = atm.isa(-2419.0)
    assert (s.temperature_k, s.pressure_pa, s.density_kgm3) == pytest.approx((T, p, rho), rel=1e-9)
    # DLR-F19 bottom of the enlarged envelope: 15 % EAS at constant Mach from sea level
    assert p / atm.P0_PA == pytest.approx(1.15**2, rel=2e-4)
    assert atm.pressure_altitude_m(1.3225 * atm.P0_PA) == pytest.approx(-2419.0, abs=3.0)


@pytest.mark.parametrize("z", [-4990.0, -2419.0, 0.0, 5000.0, 11000.0, 13716.0, 20000.0, 32000.0, 50000.0,
                               75000.0])
def test_pressure_altitude_inverts_isa(z):
    assert atm.pressure_altitude_m(atm.isa(z).pressure_pa) == pytest.approx(z, abs=1e-6 * max(1.0, abs(z)))
    H = float(atm.geopotential_altitude_m(z))
    assert atm.pressure_altitude_m(atm.isa(z).pressure_pa, geopotential=True) == pytest.approx(H, abs=1e-5)


def test_pressure_altitude_errors():
    with pytest.raises(ValueError, match="outside"):
        atm.pressure_altitude_m(3e5)
    with pytest.raises(ValueError, match="> 0"):
        atm.pressure_altitude_m(0.0)


def test_constant_eas_line_matches_analytic_relation():
    h = np.linspace(-2419.0, 13716.0, 9)
    eas = 150.0
    tas = airspeed.eas_to_tas(eas, h)
    T, p, rho = _troposphere(np.minimum(h, 10999.0))
    trop = h < 11000.0
    assert np.allclose(tas[trop], eas * np.sqrt(1.225 / rho[trop]), rtol=1e-6)
    # Mach on the line: EAS = a0 M sqrt(p / p0)
    assert np.allclose(airspeed.mach_to_eas(airspeed.eas_to_mach(eas, h), h), eas)


def test_enlargement_both_readings():
    env = FlightEnvelope(vd_eas_mps=160.0, md_mach=0.8, altitude_min_m=0.0, altitude_max_m=13716.0)
    h = np.array([0.0, 3000.0, 9000.0, 13716.0])
    lim = np.minimum(160.0, airspeed.mach_to_eas(0.8, h))
    assert np.allclose(env.required_eas_mps(h), 1.15 * lim)
    cm = env.enlarged_constant_mach()
    # constant Mach: same Mach, EAS x 1.15, static pressure x 1.3225
    b = env.boundary()
    assert np.allclose(cm["mach"], b["mach"])
    assert np.allclose(atm.isa(cm["altitude_m"]).pressure_pa, 1.3225 * atm.isa(b["altitude_m"]).pressure_pa)
    assert env.enlarged_altitude_min_m() == pytest.approx(-2420.5, abs=1.0)
    # below the design band only the constant-Mach reading applies: 1.15 V_D down to about -2420 m
    assert env.required_eas_mps(-2000.0) == pytest.approx(184.0)
    assert np.isnan(env.required_eas_mps(-3000.0))
    # the DLR-F19 corner: Mach 0.97 x 1.15 = 1.1155 at constant altitude
    f19 = FlightEnvelope(vd_eas_mps=400.0, md_mach=0.97, altitude_min_m=0.0, altitude_max_m=13716.0)
    ca = f19.enlarged_constant_altitude()
    assert ca["mach"][-1] == pytest.approx(1.15 * 0.97, rel=1e-9)


def test_polygon_equals_vd_md():
    env = FlightEnvelope(vd_eas_mps=160.0, md_mach=0.8, altitude_max_m=12000.0)
    b = env.boundary(301)
    poly = FlightEnvelope(polygon=np.c_[b["mach"], b["altitude_m"]], polygon_x="mach")
    h = np.linspace(0, 12000, 17)
    assert np.allclose(poly.required_eas_mps(h), env.required_eas_mps(h), rtol=1e-3)


def test_from_dict_errors_name_the_key():
    with pytest.raises(KeyError, match="vd_mps"):
        FlightEnvelope.from_dict({"vd_mps": 1.0}, where="f.toml [envelope]")
    with pytest.raises(ValueError, match=r"f.toml \[envelope\].*md_mach"):
        FlightEnvelope.from_dict({"vd_eas_mps": 100.0}, where="f.toml [envelope]")
    e = FlightEnvelope.from_dict({"vd_keas": 300.0, "md_mach": 0.8})
    assert e.vd_eas_mps == pytest.approx(300 * 1852 / 3600)


def test_mach_line_exit_of_the_enlarged_envelope():
    from lft_builders.envelope.clearance import mach_line_exit_eas_mps

    env = FlightEnvelope(vd_eas_mps=127.0, md_mach=0.64, altitude_max_m=12000.0)
    # a Mach line below M_D leaves through the constant-Mach reading at 1.15 V_D (or the bottom)
    assert mach_line_exit_eas_mps(env, 0.5) == pytest.approx(1.15 * 127.0, rel=1e-3)
    # the 1.15 M_D line runs along the enlarged boundary down to the V_D corner: exit at 1.15 V_D
    assert mach_line_exit_eas_mps(env, 1.15 * 0.64) == pytest.approx(1.15 * 127.0, rel=3e-3)
    # above 1.15 M_D the line never enters
    assert mach_line_exit_eas_mps(env, 0.8) is None
