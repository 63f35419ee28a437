"""Units in column headers, as bench exports of several labs write them (models.units)."""
import numpy as np
import pytest

from dampfit.models import units as U


@pytest.mark.parametrize("header, name, unit, si_of_one", [
    ("time_s", "time", "s", 1.0), ("t [ms]", "t", "ms", 1e-3), ("Zeit in ms", "Zeit", "ms", 1e-3),
    ("t [µs]", "t", "µs", 1e-6), ("t (us)", "t", "us", 1e-6),
    ("displacement_mm", "displacement", "mm", 1e-3), ("Weg [mm]", "Weg", "mm", 1e-3),
    ("Position (in)", "Position", "in", 0.0254), ("x / m", "x", "m", 1.0),
    ("force [kN]", "force", "kn", 1e3), ("Kraft in daN", "Kraft", "dan", 10.0),
    ("Load (lbf)", "Load", "lbf", 4.4482216152605), ("force [kip]", "force", "kip", 4448.2216152605),
    ("Kraft [kp]", "Kraft", "kp", 9.80665), ("F [kgf]", "F", "kgf", 9.80665),
    ("v [cm/s]", "v", "cm/s", 1e-2), ("Speed [in/s]", "Speed", "in/s", 0.0254),
    ("velocity_mms", "velocity", "mm/s", 1e-3),
])
def test_headers_and_their_units(header, name, unit, si_of_one):
    n, u = U.parse_header(header)
    assert (n, u) == (name, unit)
    assert U.to_si(np.array([1.0]), u)[0] == pytest.approx(si_of_one)


def test_temperatures_and_channels():
    assert U.to_si(np.array([20.0]), U.parse_header("Temperatur [°C]")[1])[0] == pytest.approx(
        293.15)
    assert U.to_si(np.array([68.0]), "degf")[0] == pytest.approx(293.15)
    assert U.channel_of("Geschwindigkeit") == "velocity"
    assert U.channel_of("Load cell force") == "force"
    assert U.channel_of("Actuator displacement") == "displacement"
    assert U.is_raw("Displacement", "v") and not U.is_raw("Displacement", "mm")
