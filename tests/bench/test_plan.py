"""Planning: cycles, presets against the published tables, plan files, limits, drives."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dampfit.bench import drive as drv
from dampfit.bench import planfile, presets
from dampfit.bench.limits import RIGS, Rig, check_plan, model_peak_force
from dampfit.bench.plan import Cycle, Plan, PlanError, TestSpec
from dampfit.bench.presets import round_as_printed


@settings(max_examples=100, deadline=None)
@given(a=st.floats(1e-5, 0.2), f=st.floats(0.01, 50.0), pick=st.sampled_from(["af", "av", "fv"]))
def test_any_two_define_the_cycle(a, f, pick):
    v = 2 * math.pi * f * a
    kw = {"af": dict(amplitude=a, frequency=f), "av": dict(amplitude=a, velocity=v),
          "fv": dict(frequency=f, velocity=v)}[pick]
    c = Cycle.of(**kw)
    assert c.amplitude == pytest.approx(a, rel=1e-12)
    assert c.frequency == pytest.approx(f, rel=1e-12)
    assert c.velocity == pytest.approx(2 * math.pi * c.frequency * c.amplitude, rel=1e-12)


def test_cycle_errors():
    with pytest.raises(PlanError, match="exactly two"):
        Cycle.of(amplitude=1e-3)
    with pytest.raises(PlanError, match="exactly two"):
        Cycle.of(amplitude=1e-3, frequency=1.0, velocity=1.0)
    with pytest.raises(PlanError, match="positive"):
        Cycle.of(amplitude=-1e-3, frequency=1.0)
    with pytest.raises(PlanError, match="positive"):
        Cycle.of(amplitude=1e-3, frequency=0.0)


def test_ifsd_paper_preset_equals_figure_1():
    plan = presets.preset("ifsd-paper")
    assert len(plan.tests) == len(plan.printed) == 10
    for test, (group, v, f, a) in zip(plan.tests, plan.printed):
        assert test.group == group
        assert round_as_printed(test.velocity * 1e3, v) == float(v)
        assert round_as_printed(test.frequency, f) == float(f)
        assert round_as_printed(test.amplitude * 1e3, a) == float(a)
    # the paper's own numbers, typed in here a second time
    table = [(10, 0.637, 2.5), (30, 1.91, 2.5), (100, 6.37, 2.5), (10, 0.064, 25),
             (30, 0.191, 25), (100, 0.637, 25), (30, 0.5, 9.55), (30, 1, 4.78), (30, 2, 2.39),
             (30, 3, 1.59)]
    for test, (v, f, a) in zip(plan.tests, table):
        assert round(test.velocity * 1e3) == v
        assert test.frequency == pytest.approx(f) and test.amplitude * 1e3 == pytest.approx(a)


def test_pdyd_paper_preset_equals_table_1():
    plan = presets.preset("pdyd-paper")
    expect = [(50, 0.032, 10), (50, 0.096, 30), (50, 0.318, 100), (2.5, 0.637, 10),
              (2.5, 1.91, 30), (2.5, 6.37, 100)]
    for test, (a, f, v) in zip(plan.tests, expect):
        assert test.amplitude * 1e3 == pytest.approx(a)
        assert test.frequency == pytest.approx(f)
        assert round(test.velocity * 1e3) == v


def test_crh380b_ladder():
    plan = presets.preset("crh380b-4hz")
    assert [round(t.velocity * 1e3) for t in plan.tests] == [10, 20, 30, 40, 50, 60]
    assert all(t.frequency == 4.0 for t in plan.tests)


def test_full_campaign_exposes_every_effect():
    plan = presets.preset("yaw-damper-full")
    effects = {"series_stiffness", "blow_off", "asymmetry", "stiffness_asymmetry", "inertia",
               "friction", "gas_spring", "backlash", "fsd_bypass", "position_bypass",
               "thermal_fade", "channel_delay"}
    exposed = set().union(*(t.exposes for t in plan.tests))
    assert exposed == effects
    for t in plan.tests:
        assert t.velocity == pytest.approx(2 * math.pi * t.frequency * t.amplitude)
    # FSD discrimination: equal speed, half periods on both sides of a 0.26-0.79 s threshold
    sweep = [t for t in plan.tests if t.group == "constant-speed sweep"]
    assert {round(t.velocity * 1e3) for t in sweep} == {30}
    assert min(0.5 / t.frequency for t in sweep) < 0.26 < 0.79 < max(0.5 / t.frequency for t in sweep)
    # position by-pass: strokes above and below 40 mm
    amps = [t.amplitude for t in plan.tests if "position_bypass" in t.exposes]
    assert min(amps) < 0.04 < max(amps)


def test_plan_file_round_trip(tmp_path):
    for name in presets.PRESETS:
        plan = presets.preset(name)
        path = planfile.save_plan(plan, tmp_path / f"{name}.toml")
        back = planfile.load_plan(path)
        assert back.tests == plan.tests
        assert (back.name, back.pause, back.sample_rate) == (plan.name, plan.pause,
                                                             plan.sample_rate)
        assert planfile.dumps_plan(back) == path.read_text()
    with pytest.raises(FileExistsError):
        planfile.save_plan(plan, tmp_path / f"{name}.toml")


GOOD = """
[plan]
name = "p"
[[test]]
name = "a"
amplitude_mm = 2.5
velocity_mms = 10
"""


@pytest.mark.parametrize("edit, message", [
    (("velocity_mms = 10", "velocity_mms = 10\nspeed = 3"), "unknown key 'speed'"),
    (("amplitude_mm = 2.5", "amplitude_mm = -2.5"), "amplitude_mm must be positive"),
    (("velocity_mms = 10", "frequency_hz = 0"), "frequency_hz must be positive"),
    (("velocity_mms = 10", ""), "exactly two"),
    (("velocity_mms = 10", "velocity_mms = 'fast'"), "velocity_mms = 'fast': expected a number"),
    (("velocity_mms = 10", "velocity_mms = nan"), "velocity_mms = nan: expected a finite number"),
    (("name = \"p\"", "name = \"p\"\nrate = 3"), "unknown key 'rate' in [plan]"),
    (("[[test]]", "[[tests]]"), "unknown top-level key"),
    (("amplitude_mm = 2.5", "amplitude_mm = 2.5\ncycles = 1.5"), "whole number"),
    (("amplitude_mm = 2.5", "amplitude_mm = = 2.5"), "not valid TOML"),
])
def test_bad_plan_files_name_file_and_key(tmp_path, edit, message):
    path = tmp_path / "bad.toml"
    path.write_text(GOOD.replace(*edit))
    with pytest.raises(PlanError) as exc:
        planfile.load_plan(path)
    assert message in str(exc.value)
    assert str(path) in str(exc.value)


def test_limits_flag_exactly_the_violating_tests():
    plan = presets.preset("yaw-damper-full")
    rig = Rig(name="small", stroke_mm=40.0, velocity_mms=120.0, acceleration_ms2=5.0,
              frequency_hz=12.0, flow_lpm=30.0, piston_area_cm2=40.0, force_kn=9.0)
    checks = check_plan(plan, rig, model_peak_force("maxwell", None))
    bad = {(c.test, c.quantity) for c in checks if not c.ok}
    for t in plan.tests:
        a_peak = (2 * math.pi * t.frequency) ** 2 * t.amplitude
        expect = {
            "stroke_mm": t.amplitude * 1e3 > 40.0, "velocity_mms": t.velocity * 1e3 > 120.0,
            "acceleration_ms2": a_peak > 5.0, "frequency_hz": t.frequency > 12.0,
            "flow_lpm": 40e-4 * t.velocity * 60e3 > 30.0,
        }
        for q, over in expect.items():
            assert ((t.name, q) in bad) == over, (t.name, q)
    assert ("stroke-50mm", "stroke_mm") in bad
    over = [c for c in checks if not c.ok and c.quantity == "stroke_mm"]
    assert over[0].margin == pytest.approx(40.0 - 50.0)
    # force predicted from the model: the 150 mm/s run is the strongest
    fc = {c.test: c.value for c in checks if c.quantity == "force_kn"}
    assert max(fc, key=fc.get) in ("thermal-150mms", "large-100mms", "small-100mms")
    assert RIGS["mts-50kn"].force_kn == 50.0


def test_drive_amplitude_frequency_and_smooth_ramp():
    plan = presets.preset("ifsd-paper")
    d = drv.build_drive(plan)
    dt = d.t[1] - d.t[0]
    v = np.diff(d.x) / dt
    a = np.diff(v) / dt
    a_max = max(t.cycle.acceleration for t in plan.tests)
    # no step in velocity anywhere: the acceleration stays within the largest test's peak
    assert np.abs(a).max() < 1.2 * a_max
    for k, test in enumerate(plan.tests):
        ev = next(s for s in d.segments if s.test_index == k and s.phase == "evaluated")
        sel = (d.t >= ev.start) & (d.t < ev.end - 1e-9)
        xs = d.x[sel] - test.mean
        spec = np.fft.rfft(xs)
        freqs = np.fft.rfftfreq(len(xs), dt)
        peak = np.argmax(np.abs(spec))
        assert freqs[peak] == pytest.approx(test.frequency, rel=1e-2)
        assert 2 * np.abs(spec[peak]) / len(xs) == pytest.approx(test.amplitude, rel=1e-2)
        assert xs.max() == pytest.approx(test.amplitude, rel=1e-3)
    assert d.t[-1] == pytest.approx(plan.duration, abs=len(plan.tests) * dt)  # starts on samples


def test_drive_moves_between_mean_positions_smoothly():
    t1 = TestSpec("a", Cycle.of(amplitude=5e-3, frequency=1.0), mean=0.0)
    t2 = TestSpec("b", Cycle.of(amplitude=5e-3, frequency=1.0), mean=20e-3)
    d = drv.build_drive(Plan("m", (t1, t2), pause=2.0, sample_rate=1000.0))
    v = np.diff(d.x) * 1000.0
    assert np.abs(np.diff(v)).max() * 1000.0 < 0.3  # m/s^2: no jump
    assert d.x[d.test_slice(1)].mean() == pytest.approx(20e-3, abs=1e-3)


def test_drive_files(tmp_path):
    plan = presets.preset("crh380b-4hz")
    d = drv.build_drive(plan)
    drv.write_drive_csv(d, tmp_path / "d.csv")
    data = np.loadtxt(tmp_path / "d.csv", delimiter=",", skiprows=1)  # one names row
    np.testing.assert_allclose(data[:, 1], d.x * 1e3, atol=1e-6)
    drv.write_drive_profile(d, tmp_path / "d.txt")
    lines = (tmp_path / "d.txt").read_text().splitlines()
    assert lines[0] == "Time\tDisplacement" and lines[1] == "s\tmm"
    drv.write_segment_table(d, tmp_path / "s.csv")
    rows = (tmp_path / "s.csv").read_text().splitlines()
    assert rows[0].startswith("test,phase,start_s,end_s")
    assert len(rows) == 1 + 4 * len(plan.tests)
