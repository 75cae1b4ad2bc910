"""ISA 1976 and airspeed conversions against the published standard-atmosphere tables."""

import numpy as np
import pytest

from lft_builders import airspeed as spd
from lft_builders import atmosphere as atm

# U.S. Standard Atmosphere 1976 (NOAA/NASA/USAF), geometric altitude tables:
# z [m]: (T [K], p [Pa], rho [kg/m^3], a [m/s])
TABLE_1976 = {
    0.0: (288.150, 1.01325e5, 1.2250, 340.294),
    1000.0: (281.651, 8.9876e4, 1.1117, 336.435),
    5000.0: (255.676, 5.4048e4, 7.3643e-1, 320.545),
    10000.0: (223.252, 2.6500e4, 4.1351e-1, 299.532),
    11000.0: (216.774, 2.2700e4, 3.6480e-1, 295.154),
    15000.0: (216.650, 1.2111e4, 1.9476e-1, 295.069),
    20000.0: (216.650, 5.5293e3, 8.8910e-2, 295.069),
    30000.0: (226.509, 1.1970e3, 1.8410e-2, 301.709),
}


@pytest.mark.parametrize("z", sorted(TABLE_1976))
def test_isa_table(z):
    T, p, rho, a = TABLE_1976[z]
    s = atm.isa(z)
    assert s.temperature_k == pytest.approx(T, abs=2e-3)
    assert s.pressure_pa == pytest.approx(p, rel=1e-4)  # tables give 5 significant figures
    assert s.density_kgm3 == pytest.approx(rho, rel=5e-5)
    assert s.speed_of_sound_mps == pytest.approx(a, abs=2e-3)


def test_geopotential_tropopause_and_flight_level():
    # tropopause at geopotential 11 km: 216.65 K, 22632.06 Pa; FL350 (35000 ft pressure altitude): 238.42 hPa
    s = atm.isa(11000.0, geopotential=True)
    assert s.temperature_k == pytest.approx(216.65, abs=1e-9)
    assert s.pressure_pa == pytest.approx(22632.06, rel=2e-6)
    s = atm.isa(35000 * atm.FOOT_M, geopotential=True)
    assert s.pressure_pa == pytest.approx(23842.0, rel=2e-4)
    assert atm.geopotential_altitude_m(11019.1) == pytest.approx(11000.0, abs=0.1)


def test_vectorised_and_helpers():
    z = np.array([0.0, 5000.0, 20000.0])
    s = atm.isa(z)
    assert s.density_kgm3.shape == (3,)
    np.testing.assert_allclose(atm.density_kgm3(z), s.density_kgm3)
    np.testing.assert_allclose(atm.speed_of_sound_mps(z), s.speed_of_sound_mps)
    assert atm.isa(5000.0).to_dict()["temperature_k"] == pytest.approx(255.676, abs=2e-3)
    assert s.density_ratio[0] == pytest.approx(1.0, rel=1e-6) and s.pressure_ratio[0] == 1.0


def test_units_and_constants():
    assert spd.mps_to_knots(1852 / 3600) == pytest.approx(1.0)
    assert spd.knots_to_mps(100.0) == pytest.approx(51.4444444, rel=1e-8)
    assert atm.RHO0_KGM3 == pytest.approx(1.225, rel=1e-6)
    assert atm.A0_MPS == pytest.approx(340.294, abs=1e-3)
    assert spd.dynamic_pressure_pa(1.225, 100.0) == pytest.approx(6125.0)
    # q = gamma p M^2 / 2 == rho V^2 / 2
    z, M = 8000.0, 0.7
    V = spd.mach_to_tas(M, z)
    assert spd.dynamic_pressure_from_mach_pa(M, z) == pytest.approx(
        spd.dynamic_pressure_pa(atm.density_kgm3(z), V), rel=1e-10)


def test_eas_tas_mach():
    z = 10000.0
    rho = TABLE_1976[z][2]
    V = 200.0
    assert spd.tas_to_eas(V, z) == pytest.approx(V * np.sqrt(rho / 1.225), rel=1e-4)
    assert spd.eas_to_tas(spd.tas_to_eas(V, z), z) == pytest.approx(V)
    assert spd.tas_to_mach(V, z) == pytest.approx(V / 299.532, rel=1e-5)
    # EAS from Mach: a0 M sqrt(p/p0) is the same as TAS sqrt(rho/rho0)
    assert spd.mach_to_eas(0.8, z) == pytest.approx(spd.tas_to_eas(spd.mach_to_tas(0.8, z), z), rel=1e-12)
    assert spd.eas_to_mach(spd.mach_to_eas(0.8, z), z) == pytest.approx(0.8)
    assert spd.keas_to_mach(spd.mach_to_keas(0.6, z), z) == pytest.approx(0.6)
    assert spd.ktas_to_mach(spd.mach_to_ktas(0.6, z), z) == pytest.approx(0.6)


def test_cas_compressible():
    # sea level: CAS = EAS = TAS at any subsonic speed
    for M in (0.2, 0.6, 0.9):
        V = spd.mach_to_tas(M, 0.0)
        assert spd.tas_to_cas(V, 0.0) == pytest.approx(V, rel=1e-12)
        assert spd.tas_to_eas(V, 0.0) == pytest.approx(V, rel=1e-6)
    # FL350, M 0.80: independent hand evaluation of the pitot relations
    z = 35000 * atm.FOOT_M
    p = 101325.0 * (1 - 0.0065 * z / 288.15) ** 5.255877
    qc = p * ((1 + 0.2 * 0.64) ** 3.5 - 1)
    cas = 340.294 * np.sqrt(5 * ((qc / 101325.0 + 1) ** (2 / 7) - 1))
    assert spd.mach_to_cas(0.8, z, geopotential=True) == pytest.approx(cas, rel=1e-5)
    assert spd.mach_to_kcas(0.8, z, geopotential=True) == pytest.approx(272.0, abs=1.0)
    # at altitude CAS > EAS (compressibility correction), and low speeds CAS ~ EAS
    assert spd.mach_to_cas(0.8, z) > spd.mach_to_eas(0.8, z)
    assert spd.mach_to_cas(0.05, z) == pytest.approx(spd.mach_to_eas(0.05, z), rel=1e-3)
    # round trips
    for f, g, v in [(spd.cas_to_tas, spd.tas_to_cas, 150.0), (spd.cas_to_eas, spd.eas_to_cas, 150.0),
                    (spd.cas_to_mach, spd.mach_to_cas, 150.0)]:
        assert g(f(v, 9000.0), 9000.0) == pytest.approx(v, rel=1e-10)
    assert spd.kcas_to_mach(spd.mach_to_kcas(0.7, 5000.0), 5000.0) == pytest.approx(0.7)
    assert spd.impact_pressure_pa(0.5, 0.0) == pytest.approx(101325.0 * (1.05**3.5 - 1))


def test_bad_input():
    with pytest.raises(ValueError, match="outside the ISA 1976"):
        atm.isa(90000.0)
    with pytest.raises(ValueError, match="outside the ISA 1976"):
        atm.isa(-6000.0)
    with pytest.raises(ValueError, match="NaN"):
        atm.isa(np.nan)
    with pytest.raises(TypeError, match="altitude_m"):
        atm.isa("high")
    with pytest.raises(ValueError, match="density"):
        spd.dynamic_pressure_pa(-1.0, 100.0)
    with pytest.raises(ValueError, match="tas_mps"):
        spd.tas_to_eas(-5.0, 0.0)
    with pytest.raises(ValueError, match="subsonic"):
        spd.mach_to_cas(1.2, 10000.0)
    with pytest.raises(ValueError, match="subsonic"):
        spd.cas_to_mach(400.0, 0.0)
    with pytest.raises(ValueError, match="subsonic"):
        spd.cas_to_mach(300.0, 15000.0)  # M > 1 at altitude


def test_flight_condition_constructors_agree():
    # q from Mach by the independent relation q = gamma p M^2 / 2 (rho a^2 = gamma p)
    s = atm.isa(6000.0)
    fc = atm.FlightCondition.from_mach(6000.0, 0.7)
    assert fc.q_pa == pytest.approx(0.5 * 1.4 * s.pressure_pa * 0.49, rel=1e-12)
    assert fc.mach == pytest.approx(0.7, rel=1e-15)
    fe = atm.FlightCondition.from_eas(6000.0, fc.eas_mps)
    assert fe.speed_mps == pytest.approx(fc.speed_mps, rel=1e-12)
    ft = atm.FlightCondition.from_speed(6000.0, fc.speed_mps)
    assert ft.keas == pytest.approx(spd.mach_to_keas(0.7, 6000.0), rel=1e-12)
    fd = atm.FlightCondition.from_density(1.0, 100.0)
    assert fd.q_pa == 5000.0 and fd.mach is None and fd.to_dict()["altitude_m"] is None
    assert atm.KNOT_MPS == 1852.0 / 3600.0
    with pytest.raises(ValueError, match="mach"):
        atm.FlightCondition.from_mach(0.0, -0.1)
    with pytest.raises(ValueError, match="density"):
        atm.FlightCondition.from_density(0.0, 10.0)
