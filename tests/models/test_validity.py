"""A card's validity envelope (dampfit.models.validity): its range from the fitted tests, a
run's own conditions read off its stroke (a sine's amplitude, frequency and speed as the
closed form has them), the words a run outside it gets in simulate, the exports' header, the
FMU's validity_exceeded output, the vehicle's hunting notes, and the card schema's check."""
import json
import math
import shutil

import numpy as np
import pytest

from dampfit.models.card import Card, CardError, load_card
from dampfit.models.exporters import export
from dampfit.models.validity import envelope, outside, run_conditions

from tests.helpers import run_cli

ROWS = [{"amplitude_mm": 5.0, "frequency_hz": 0.5, "velocity_mms": 15.7},
        {"amplitude_mm": 20.0, "frequency_hz": 2.0, "velocity_mms": 251.3},
        {"amplitude_mm": 10.0, "frequency_hz": 1.0, "velocity_mms": 62.8}]
VALUES = {"k_s": 13.7e6, "c1_rebound": 280e3, "v_knee_rebound": 0.035, "c2_rebound": 22e3,
          "c1_compression": 240e3, "v_knee_compression": 0.03, "c2_compression": 18e3}


def card(tmp_path):
    c = Card.from_values("maxwell", VALUES, characterise=False,
                         validity=envelope(ROWS, [31.0, 48.5]))
    p = tmp_path / "c.json"
    c.save(p)
    return p


def test_the_envelope_is_the_tests_range():
    v = envelope(ROWS, [31.0, 48.5, 40.0])
    assert v["amplitude_mm"] == [5.0, 20.0] and v["frequency_hz"] == [0.5, 2.0]
    assert v["velocity_m_per_s"] == pytest.approx([0.0157, 0.2513])
    assert v["temperature_c"] == [31.0, 48.5] and v["tests"] == 3
    assert envelope([]) is None


def test_a_run_s_conditions_are_the_sine_s():
    t = np.arange(0.0, 8.0, 1e-3)
    A, f = 0.004, 1.5
    c = run_conditions(t, A * np.sin(2 * np.pi * f * t), 313.15)
    assert c["amplitude_mm"] == pytest.approx(4.0, rel=1e-4)
    assert c["frequency_hz"] == pytest.approx(f, rel=0.02)
    assert c["velocity_m_per_s"] == pytest.approx(2 * math.pi * f * A, rel=1e-3)
    assert c["temperature_c"] == pytest.approx([40.0, 40.0])


def test_outside_says_which_and_by_how_much():
    v = envelope(ROWS, [31.0, 48.5])
    assert outside(v, {"amplitude_mm": 10.0, "frequency_hz": 1.0}) == []
    assert outside(v, {"amplitude_mm": 5.1 * 0.96}) == []      # within the 5 % edge
    msgs = outside(v, {"amplitude_mm": 1.0, "frequency_hz": 8.0, "temperature_c": [20.0, 60.0]})
    text = " ".join(msgs)
    assert len(msgs) == 4 and text.count("outside the card's validity envelope") == 4
    assert "80 % below its lowest" in text and "300 % above its highest" in text
    assert "11.5 degC above" in text and "11 degC below" in text


def test_simulate_export_and_fmu_say_when_a_run_leaves_it(tmp_path):
    p = card(tmp_path)
    r = run_cli(["simulate", str(p), "--sine", "1,8", "--out", str(tmp_path / "s.csv")])
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("outside the card's validity envelope") == 2   # 1 mm and 8 Hz
    r = run_cli(["simulate", str(p), "--sine", "10,1", "--out", str(tmp_path / "s2.csv")])
    assert r.returncode == 0 and "validity envelope" not in r.stderr
    c = load_card(p)
    for fmt, name in (("dpr", "c.dpr"), ("modelica", "C.mo")):
        text = export(c, fmt, tmp_path / name).read_text()
        assert "validity envelope (the tests it was fitted to): amplitude 5-20 mm" in text


@pytest.mark.skipif(shutil.which("gcc") is None, reason="no gcc on this machine")
def test_the_fmu_flags_a_stroke_beyond_the_envelope(tmp_path):
    from tests.models.test_exporters import run_fmu_lowlevel

    c = load_card(card(tmp_path))
    fmu = export(c, "fmu", tmp_path / "c.fmu")
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    assert "validity_exceeded" in vr
    t = np.arange(0.0, 2.0, 2e-3)
    x = 0.03 * np.sin(2 * np.pi * 0.5 * t)          # to 30 mm: beyond the 20 mm fitted
    run_fmu_lowlevel(fmu, t, x)                      # runs as before
    ud = extract(str(fmu))
    f = FMU2Slave(guid=md.guid, unzipDirectory=ud,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="v")
    flags = []
    try:
        f.instantiate()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        for k in range(len(t) - 1):
            f.setReal([vr["x"]], [x[k]])
            f.setRealInputDerivatives([vr["x"]], [1], [(x[k + 1] - x[k]) / (t[k + 1] - t[k])])
            f.doStep(currentCommunicationPoint=t[k], communicationStepSize=t[k + 1] - t[k])
            flags.append(f.getReal([vr["validity_exceeded"]])[0])
        f.terminate()
    finally:
        f.freeInstance()
        shutil.rmtree(ud, ignore_errors=True)
    flags = np.array(flags)
    beyond = np.abs(x[1:]) > 0.021
    assert set(np.unique(flags)) == {0.0, 1.0}
    assert np.all(flags[beyond & (np.abs(x[1:]) > 0.0215)] == 1.0)
    assert np.all(flags[np.abs(x[1:]) < 0.0205] == 0.0)


def test_the_vehicle_notes_hunting_outside_the_card(tmp_path):
    r = run_cli(["vehicle", str(card(tmp_path)), "--speeds", "40:120:20", "--json", "-"])
    assert r.returncode == 0, r.stderr
    row = json.loads(r.stdout)["cards"][0]
    assert any("the hunting stroke" in m and "outside the card's validity envelope" in m
               for m in row["validity"]), row["validity"]


def test_a_card_with_a_bad_envelope_is_refused(tmp_path):
    p = card(tmp_path)
    doc = json.loads(p.read_text())
    doc["validity"]["frequency_hz"] = [2.0, 0.5]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    with pytest.raises(CardError, match=r"validity\.frequency_hz"):
        load_card(bad)
