"""Seed 003's own method for the onset of hunting (vehicle.nonlinear.onset_speed): constant
speeds upwards, each run started afresh from a lateral disturbance.  On a linear system it
must find the Hopf point, which the eigenvalues give independently; with saturated creep it
lies between the fold of the decreasing-speed continuation and the Hopf point."""
import numpy as np

from dampfit import vehicle as rail
from dampfit.vehicle.nonlinear import Continuation


def test_on_a_linear_system_the_onset_is_the_eigenvalues_hopf_point():
    coach = rail.load_vehicle("coach-003")
    hopf = rail.stability(coach, None, np.arange(20.0, 160.0, 0.25)).critical_speed
    on = rail.onset_speed(coach, None, 120.0, friction=None, y0=1e-3)
    assert abs(on.speed / hopf - 1.0) < 0.01
    # below it every run regained centred running, above it none did
    assert all(r[2] for r in on.runs if r[0] < on.speed - 0.2)
    assert not any(r[2] for r in on.runs if r[0] >= on.speed)


def test_with_saturated_creep_the_onset_lies_between_the_fold_and_the_hopf_point():
    coach = rail.load_vehicle("coach-003")
    hopf = rail.stability(coach, None, np.arange(20.0, 160.0, 0.25)).critical_speed
    fold = rail.bifurcation(coach, None, 75.0, 40.0, 5.0).critical_speed
    opts = Continuation(y0=5e-3)
    on = rail.onset_speed(coach, None, 120.0, options=opts)
    assert fold - opts.tol <= on.speed <= hopf + opts.tol
    # a smaller disturbance cannot start hunting at a lower speed
    small = rail.onset_speed(coach, None, 120.0, options=opts, y0=1e-3)
    assert small.speed >= on.speed - opts.tol


def test_the_vehicle_study_names_the_three_speeds_by_their_methods():
    from dampfit.vehicle.study import CardInput, StudyOptions, run_study

    coach = rail.load_vehicle("coach-003")
    s = run_study(coach, [CardInput("none", "none")],
                  StudyOptions(np.arange(20.0, 121.0, 1.0), nonlinear_speeds=(75.0, 40.0, 5.0)))
    cs = s.to_dict()["cards"][0]["critical_speeds"]
    assert set(cs) == {"hopf_m_per_s", "fold_m_per_s", "onset_m_per_s", "methods"}
    assert cs["fold_m_per_s"] <= cs["onset_m_per_s"] + 0.1 <= cs["hopf_m_per_s"] + 0.2
    assert "seed 003" in cs["methods"]["onset"] and "lower bound" in cs["methods"]["fold"]
    assert "critical speeds: Hopf point" in s.report()


def test_the_dampers_peak_stroke_velocity_is_what_a_dashpot_feels():
    """The look-ahead's stroke velocity (central differences of the strokes) against the
    force a linear rigid dashpot (F = c v) reports through its own kernel over the same
    second: max |F| / c."""
    from dampfit.vehicle.nonlinear import Forcing, VehicleSimulation

    coach = rail.load_vehicle("coach-003")
    c = 1e5
    dash = rail.yaw_damper("dashpot+linear", {"c": c}, "dashpot")
    sim = VehicleSimulation(coach, dash, None)
    sim.start(5e-3)
    sim.run(70.0, 6.0)              # onto the limit cycle (coach-003 hunts at 70 m/s)
    v = sim.peak_stroke_velocity(70.0)
    run = sim.run_forced(70.0, Forcing.straight(1000, sim.par[5]))
    assert v > 1e-3
    assert abs(np.max(np.abs(run.damper_force)) / c / v - 1.0) < 0.02


def test_the_bifurcation_records_the_stroke_velocity_on_each_cycle():
    coach = rail.load_vehicle("coach-003")
    dash = rail.yaw_damper("dashpot+linear", {"c": 5e4}, "dashpot")
    bf = rail.bifurcation(coach, dash, 90.0, 60.0, 10.0)
    persisting = [p[0] for p in bf.limit_cycle if p[1] > 0]
    assert [s for s, _ in bf.stroke_velocity] == persisting
    assert all(v > 0 for _, v in bf.stroke_velocity)
