"""The control input of a device (MR damper coil current, command voltage): recognised from
the header, named with --column current=..., stated by the file name or --control; one
operating point per test (the channel's mean over the evaluated window, with its spread)."""

import numpy as np
import pytest

from dampfit.bench.campaign import control_from_name, parse_control
from dampfit.bench.condition import ConditionOptions
from dampfit.bench.ingest import IngestOptions, ingest
from dampfit.bench.readers.csvtext import Options as TextOptions

from tests.helpers import run_cli


def write(path, header, current=None, seconds=6.0, fs=500.0):
    t = np.arange(0, seconds, 1 / fs)
    x = 10 * np.sin(2 * np.pi * t) * np.minimum(t, 1.0)  # mm, a ramp-in then steady
    v = np.gradient(x, t)
    F = 300 * np.tanh(v / 5) + 2 * v + 50
    cols = [t, x, F] + ([current(t)] if current is not None else [])
    with open(path, "w") as fh:
        fh.write(header + "\n")
        for r in zip(*cols):
            fh.write(",".join(f"{q:.7g}" for q in r) + "\n")
    return path


BASE = "time [s],displacement [mm],force [N]"


@pytest.mark.parametrize("name,quantity,scale", [
    ("current [A]", "current", 1.0), ("I [A]", "current", 1.0), ("Strom", "current", 1.0),
    ("voltage [V]", "voltage", 1.0), ("command [V]", "voltage", 1.0),
    ("coil current [mA]", "current", 1e-3)])
def test_control_channel_from_the_header(tmp_path, name, quantity, scale):
    rng = np.random.default_rng(1)
    p = write(tmp_path / "run.csv", f"{BASE},{name}",
              lambda t: 0.8 / scale + 0.01 / scale * rng.standard_normal(len(t)))
    test = ingest([p]).tests[0]
    op = test.control
    assert op.quantity == quantity
    assert op.value == pytest.approx(0.8, rel=2e-3)
    assert op.spread == pytest.approx(0.01, rel=0.1)  # the noise of the channel
    assert op.source.startswith("channel")
    assert "control" in test.channels and len(test.channels["control"]) == len(test.t)
    assert any("operating point 0.8" in c for c in test.conditioning)
    # the operating point survives windows and the fitter's decimation
    from dampfit.bench.condition import resample_for_fit
    assert test.steady().control == op and resample_for_fit(test, 50).control == op


def test_column_flag_names_an_unknown_column(tmp_path):
    p = write(tmp_path / "run.csv", f"{BASE},Coil_I", lambda t: 0.4 + 0 * t)
    assert ingest([p]).tests[0].control is None  # not a name we know
    opts = IngestOptions(text=TextOptions(columns={"current": "Coil_I"}))
    op = ingest([p], opts).tests[0].control
    assert (op.value, op.quantity) == (pytest.approx(0.4), "current")


def test_a_column_that_is_not_a_control_input_is_left_alone(tmp_path):
    # an actuator command in mm, and a bare "command" column without a unit
    p = write(tmp_path / "run.csv", f"{BASE},command [mm]", lambda t: 0 * t)
    assert ingest([p]).tests[0].control is None
    p = write(tmp_path / "run2.csv", f"{BASE},command", lambda t: 0 * t)
    assert ingest([p]).tests[0].control is None


def test_a_varying_control_input_is_said(tmp_path):
    p = write(tmp_path / "run.csv", f"{BASE},current [A]", lambda t: 0.2 + 0.1 * t)
    test = ingest([p]).tests[0]
    assert any("not one operating point" in q for q in test.quality)


def test_operating_point_from_the_file_name_or_the_flag(tmp_path):
    p = write(tmp_path / "mr_0.87V_ensaio1.1_pp24.4mm_f0.840Hz.csv", BASE)
    op = ingest([p]).tests[0].control
    assert (op.value, op.quantity, op.spread) == (0.87, "voltage", 0.0)
    assert op.source == "file name (0.87V)"
    notes = ingest([p]).tests[0].conditioning
    assert any("from the file name ('0.87V'); no control channel" in n for n in notes)
    opts = IngestOptions(condition=ConditionOptions(control="500mA"))
    test = ingest([p], opts).tests[0]
    assert (test.control.value, test.control.quantity) == (0.5, "current")
    assert any("the file name says 0.87V" in n for n in test.conditioning)
    # no channel, no name, no flag: no operating point (files as before)
    assert ingest([write(tmp_path / "plain.csv", BASE)]).tests[0].control is None


def test_names_and_values():
    assert control_from_name("x/run_0.5A_3.csv")[:2] == (0.5, "current")
    assert control_from_name("mr_3.21V_ensaio.A.10_pp5.4mm_f1.220Hz.csv")[:2] == (3.21, "voltage")
    assert control_from_name("test_12mm_1Hz.csv") is None
    assert control_from_name("odd_1A_2V.csv") is None  # two different statements: none
    assert parse_control("0,87 V") == (0.87, "voltage")
    with pytest.raises(ValueError, match="with its unit"):  # models.ModelError is one
        parse_control("0.87")


def test_cli_refuses_a_bad_control_flag(tmp_path):
    p = write(tmp_path / "run.csv", BASE)
    r = run_cli(["ingest", str(p), "--control", "0.87"])
    assert r.returncode == 2
    assert "--control 0.87:" in r.stderr and "expected a current or a voltage" in r.stderr
    assert "Traceback" not in r.stderr


def test_conditioned_campaign_keeps_the_control_channel(tmp_path):
    from dampfit.bench.ingest import write_conditioned

    rng = np.random.default_rng(4)
    p = write(tmp_path / "run.csv", f"{BASE},voltage [V]",
              lambda t: 1.98 + 0.01 * rng.standard_normal(len(t)))
    camp = ingest([p])
    out = write_conditioned(camp, tmp_path / "cond")
    back = ingest([out]).tests[0]
    assert back.control.quantity == "voltage"
    # (the conditioned test is cut again: its evaluated window moves by a cycle or so)
    assert back.control.value == pytest.approx(camp.tests[0].control.value, rel=1e-4)
    r = run_cli(["ingest", str(p)])
    assert r.returncode == 0 and "at 1.98 V" in r.stdout
