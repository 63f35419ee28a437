"""The vehicle's active yaw dampers and the damper model's actuator are one rule
(models.actuator.command_law, stroke_free), and ``--active-yaw CARD.json`` takes an active
damper's card: seed 004's conditions give the same guiding forces as the number form."""
import json

import numpy as np
import pytest

from dampfit.models.actuator import LAW_SWITCHED, ActuatorLaw, command_law
from dampfit.models.card import Card
from dampfit.vehicle import load_vehicle
from dampfit.vehicle.nonlinear import _active
from dampfit.vehicle.steady import ActiveYaw, CurveCase, steady_curving
from tests.helpers import run_cli

PASSIVE = {"k_s": 8e6, "c1_rebound": 280e3, "v_knee_rebound": 0.035, "c2_rebound": 22e3,
           "c1_compression": 240e3, "v_knee_compression": 0.03, "c2_compression": 18e3}


def card(f_max=10e3, stroke=0.05, **law):
    law = law or {"kind": "switched", "signal": "curvature", "dead_band": 1 / 600}
    return Card.from_values("active_yaw", {**PASSIVE, "f_max": f_max, "tau_act": 0.05,
                                           "stroke_limit": stroke},
                            characterise=False, actuator_law=ActuatorLaw(**law))


def test_the_vehicles_moment_is_the_models_law():
    veh = load_vehicle("loco-004")
    a = ActiveYaw(12e3, radius_on=600.0, stroke_limit=0.05)
    act = a.params(veh)
    for bf, br in ((0.01, -0.01), (0.003, -0.003), (-0.02, 0.02), (0.045, -0.02)):
        x = np.zeros(28)
        x[3], x[5] = bf, br
        T = np.zeros(2)
        _active(x, np.zeros((1, 2)), 0, act, T)
        half = 0.5 * (bf - br)
        free = max(abs(bf), abs(br)) * veh.dy <= 0.05
        want = 2 * veh.dy * command_law(LAW_SWITCHED, 0.0, veh.lc / 600.0, 12e3, half) * free
        assert T[0] == pytest.approx(want) and a.moment(veh, bf, br) == pytest.approx(want)
    # a proportional card: gain per unit curvature -> per radian of the half angle
    p = ActiveYaw.from_card(card(kind="proportional", signal="curvature", dead_band=1 / 1000,
                                 gain=3e6), veh)
    half = veh.lc / 300.0
    assert p.moment(veh, half, -half) == pytest.approx(
        2 * veh.dy * min(3e6 * (1 / 300 - 1 / 1000), 10e3))


def test_seed_004_card_gives_the_number_forms_forces():
    loco = load_vehicle("loco-004")
    R = 300.0
    case = CurveCase(R, 0.15, ((1.1 + 9.80665 * 0.15 / 1.5) * R) ** 0.5)
    num = steady_curving(loco, None, case, mu=0.3, active=ActiveYaw(10e3))
    # the same switch-on expressed as a yaw angle of the bogies, l / 600 rad
    for c in (card(), card(kind="switched", signal="yaw_angle", dead_band=loco.lc / 600)):
        a = ActiveYaw.from_card(c, loco)
        assert a.radius_on == pytest.approx(600.0, rel=1e-12)
        got = steady_curving(loco, None, case, mu=0.3, active=a)
        for w0, w1 in zip(num.wheelsets, got.wheelsets):
            assert w1["y_outer_n"] == pytest.approx(w0["y_outer_n"], rel=1e-9, abs=1e-6)
    assert num.wheelsets[0]["y_outer_n"] < 60e3


def test_cli_takes_a_card(tmp_path):
    cp = tmp_path / "add.json"
    card().save(cp)
    out = tmp_path / "a.json"
    r = run_cli(["vehicle", "none", "--speeds", "40:80:4", "--curve", "R=300,h=150,V=25",
                 "--active-yaw", cp, "--json", out])
    assert r.returncode == 0, r.stderr
    cv = json.loads(out.read_text())["cards"][0]["curves"][0]
    r2 = run_cli(["vehicle", "none", "--speeds", "40:80:4", "--curve", "R=300,h=150,V=25",
                  "--active-yaw", "10", "--json", tmp_path / "b.json"])
    cv2 = json.loads((tmp_path / "b.json").read_text())["cards"][0]["curves"][0]
    assert r2.returncode == 0
    assert cv["active"]["card"] == str(cp) and cv["active"]["force_n"] == 10e3
    assert cv["active"]["wheelsets"][0]["y_outer_n"] == pytest.approx(
        cv2["active"]["wheelsets"][0]["y_outer_n"], rel=1e-9)
    # the active card as the vehicle's yaw damper: its passive damper, said
    r3 = run_cli(["vehicle", cp, "--speeds", "40:80:4", "--json", tmp_path / "c.json"])
    assert r3.returncode == 0, r3.stderr
    row = json.loads((tmp_path / "c.json").read_text())["cards"][0]
    assert any("actuator is not commanded" in n for n in row["valves"])
    passive = tmp_path / "p.json"
    Card.from_values("maxwell", PASSIVE, characterise=False).save(passive)
    nolaw = tmp_path / "n.json"
    Card.from_values("active_yaw", PASSIVE, characterise=False).save(nolaw)
    for bad, msg in ((passive, "has no actuator"), (nolaw, "no actuator_law"),
                     (tmp_path / "none.json", "no such card file"), ("ten", "expected an")):
        b = run_cli(["vehicle", "none", "--curve", "R=300,h=150,V=25", "--active-yaw", bad])
        assert b.returncode == 2 and msg in b.stderr, b.stderr
        assert len(b.stderr.strip().splitlines()) == 1


def test_the_card_lag_in_the_time_integration():
    """The card's tau_act lags the actuators' moment in the time integration: the arc settles
    on the same quasi-static equilibrium, a lag of 0.1 ms is the number form's instant
    switch, and a lag of 0.5 s (turned on in the clothoid) leaves more Y behind it."""
    from dampfit.vehicle.track import CurveCase
    from dampfit.vehicle.transient import transition_forces

    coach = load_vehicle("coach-003")
    run = dict(radius=300.0, cant=0.15, transition=40.0, speed=25.0)

    def tr(active):
        return transition_forces(coach, None, CurveCase(run["radius"], run["cant"], run["speed"],
                                                         run["transition"]), active=active)

    num = tr(ActiveYaw(10e3))
    fast = tr(ActiveYaw(10e3, tau=1e-4))
    slow = tr(ActiveYaw(10e3, tau=0.5))
    assert fast.steady_y11_n == pytest.approx(num.steady_y11_n, rel=1e-3)
    assert fast.peak_y11_n == pytest.approx(num.peak_y11_n, rel=2e-3)
    assert slow.steady_y11_n == pytest.approx(num.steady_y11_n, rel=5e-3)
    assert slow.peak_y11_n > num.peak_y11_n + 200.0
    assert ActiveYaw.from_card(card(), coach).tau == 0.05
