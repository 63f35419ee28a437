"""Curve transitions and S-curves by time integration of the whole vehicle
(vehicle/transient.py, `dampfit vehicle --transient`): held in the arc it settles on the
quasi-static equilibrium solved another way; an S-curve's two arcs mirror each other;
halving the step; the command."""
import json
import time

import numpy as np
import pytest

from dampfit import vehicle as V
from dampfit.vehicle.steady import CurveCase, steady_curving
from dampfit.vehicle.track import Piece, Route
from dampfit.vehicle.transient import run_route, transition_forces

from tests.helpers import run_cli


@pytest.fixture(scope="module")
def coach():
    return V.load_vehicle("coach-003")


EQUIVALENT = {"k": 25e6, "c": 110e3, "k_c": 4e6}


@pytest.mark.parametrize("card", [None, "equivalent"])
def test_the_arc_settles_on_the_quasi_static_equilibrium(coach, card):
    """R = 300 m, 100 mm, 20 m/s (both leading wheelsets flanging), with no yaw dampers and
    with the equivalent card's static stiffness: at the end of the arc the leading outer
    wheel's Y, the leading wheelset's Sum Y and the dampers' force are those of
    steady_curving (root finder, e_k kappa, m a_q) within 0.5 %."""
    damper = V.yaw_damper("equivalent", EQUIVALENT, "eq") if card else None
    tr = transition_forces(coach, damper, CurveCase(300.0, 0.10, 20.0, 40.0))
    st = steady_curving(coach, damper, CurveCase(300.0, 0.10, 20.0, transition=40.0))
    w = st.wheelsets[0]
    assert tr.steady_y11_n == pytest.approx(w["y_outer_n"], rel=5e-3)
    assert tr.steady_sum_y1_n == pytest.approx(w["sum_y_n"], rel=5e-3)
    assert tr.peak_y11_n >= 0.99 * abs(tr.steady_y11_n)
    if card:
        top = max(abs(d["force_n"]) for d in st.dampers)
        assert tr.steady_damper_force_n == pytest.approx(top, rel=5e-3)


def test_an_s_curve_mirrors_its_two_arcs(coach):
    """Right then left through a clothoid of twice the length: the second arc's outer wheel
    (the right one) carries the first arc's Y within 0.5 %."""
    tr = transition_forces(coach, None, CurveCase(600.0, 0.10, 25.0, 50.0, reverse=True))
    assert tr.steady_y11_reverse_n == pytest.approx(tr.steady_y11_n, rel=5e-3)


def test_straight_track_leaves_the_vehicle_at_rest(coach):
    run = run_route(coach, V.yaw_damper("maxwell", {"k_s": 30e6}), Route([Piece(50.0, 0, 0)]),
                    30.0)
    # each wheel pushes its rail outwards by Q tan(delta_0) (the contact angle at rest); the
    # wheelset's Sum Y is none
    Y = run.y_wheel_n
    assert np.max(np.abs(run.q)) < 1e-12 and np.max(np.abs(Y[:, 0::2] + Y[:, 1::2])) < 1e-6


def test_halving_the_step_does_not_move_the_peaks(coach):
    """R = 300 m entered through 20 m at 20 m/s with the 200 kN s/m damper behind 30 MN/m:
    halving the 1 ms step moves the peak Y11, Sum Y and damper force by under 0.5 %."""
    from dampfit.vehicle.transient import route_for

    d = V.yaw_damper("maxwell+linear", {"c": 200e3, "k_s": 30e6}, "lin")
    route = route_for(300.0, 0.10, 20.0, 20.0, arc=60.0)
    a, b = (run_route(coach, d, route, 20.0, dt=dt) for dt in (1e-3, 5e-4))
    for key in ("y_wheel_n", "damper_force_n"):
        pa, pb = np.max(np.abs(getattr(a, key))), np.max(np.abs(getattr(b, key)))
        assert pa == pytest.approx(pb, rel=5e-3), key


def test_cli_transient(tmp_path):
    out = tmp_path / "t.json"
    t0 = time.perf_counter()
    r = run_cli(["vehicle", "none", "maxwell+linear", "--param", "c=200e3", "--param",
                 "k_s=30e6", "--speeds", "40:120:4", "--transient", "R=300,h=100,V=20,L=40",
                 "--json", str(out), "--report", str(tmp_path / "rep")])
    assert r.returncode == 0, r.stderr
    assert time.perf_counter() - t0 < 30.0
    doc = json.loads(out.read_text())
    none, lin = doc["cards"]
    for c in (none, lin):
        (tr,) = c["transients"]
        assert {"peak_y11_n", "steady_y11_n", "peak_sum_y_n", "steady_sum_y1_n",
                "peak_damper_force_n", "steady_damper_force_n"} <= set(tr)
    # the yaw damper resists the bogie's turning on the way in: more guiding force
    assert lin["transients"][0]["peak_y11_n"] > none["transients"][0]["peak_y11_n"]
    assert lin["transients"][0]["peak_damper_force_n"] > 1e3
    assert "Y11 peak" in r.stdout and "history" not in none["transients"][0]
    assert (tmp_path / "rep" / "transient.png").stat().st_size > 10_000
    bad = run_cli(["vehicle", "none", "--transient", "R=300,h=100,V=20,S=2"])
    assert bad.returncode == 2 and "S=1" in bad.stderr


def test_active_yaw_dampers_in_the_time_integration(coach):
    """Commanded from the bogies' angles at each step, the actuators of 10 kN switch on in
    the 300 m curve, and the arc settles on the quasi-static equilibrium with them within
    0.5 %; a zero command is the passive vehicle."""
    from dampfit.vehicle.steady import ActiveYaw

    case = CurveCase(300.0, 0.15, 25.0, transition=40.0)
    tr = transition_forces(coach, None, CurveCase(300.0, 0.15, 25.0, 40.0), active=ActiveYaw(10e3))
    st = steady_curving(coach, None, case, active=ActiveYaw(10e3))
    assert tr.steady_y11_n == pytest.approx(st.wheelsets[0]["y_outer_n"], rel=5e-3)
    passive = transition_forces(coach, None, CurveCase(300.0, 0.15, 25.0, 40.0))
    zero = transition_forces(coach, None, CurveCase(300.0, 0.15, 25.0, 40.0), active=ActiveYaw(0.0))
    assert zero.peak_y11_n == passive.peak_y11_n
    assert tr.steady_y11_n < passive.steady_y11_n - 5e3
