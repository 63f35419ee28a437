"""Identification: parameter recovery on virtual-bench campaigns (noise + load-cell offset),
real data, bad input, table fits, and the fit CLI with card and report."""

import numpy as np
import pytest

from dampfit import models
from dampfit.bench import presets, virtual
from dampfit.bench.condition import condition_records
from dampfit.bench.ingest import ingest
from dampfit.bench.plan import Plan
from dampfit.bench.record import RawRecord
from dampfit.fitting.identify import FitError, identify
from dampfit.fitting.table import fit_table, read_table

TRUTH = {"k_s": 8e6, "c1_rebound": 280e3, "v_knee_rebound": 0.035, "c2_rebound": 22e3,
         "c1_compression": 240e3, "v_knee_compression": 0.03, "c2_compression": 18e3}


def campaign(model, truth, plan=None, seed=3, offset=150.0):
    plan = plan or presets.preset("yaw-damper-full")
    r = virtual.run_plan(plan, model, truth, virtual.DAQ(seed=seed),
                         virtual.BenchTerms(offset=offset))
    rec = RawRecord("virtual", r.t, {"displacement": r.x, "force": r.force,
                                     "temperature": r.temperature})
    return condition_records([rec]), r


def subset(names):
    full = presets.preset("yaw-damper-full")
    return Plan("subset", tuple(t for t in full.tests if t.name in names), pause=2.0)


def check_recovery(res, truth, rel=0.03):
    for k, v in truth.items():
        got, se = res.values[k], res.stderr[k]
        assert got == pytest.approx(v, rel=rel), k
        assert se is not None and abs(got - v) <= 3 * se, (k, got, v, se)


def test_maxwell_recovery():
    camp, _ = campaign("maxwell", TRUTH)
    res = identify(camp, "maxwell", progress=False)
    assert res.converged
    check_recovery(res, TRUTH)
    offs = np.array(list(res.offsets.values()))
    assert np.allclose(offs, 150.0, atol=5.0)
    assert res.metrics["nrmse"] < 0.03 and res.metrics["r2"] > 0.999
    assert not [w for w in res.warnings if "correlated" in w]


@pytest.mark.slow
def test_ifsd_threshold_recovery():
    truth = {**TRUTH, "t_open": 0.45, "force_ratio": 0.4}
    plan = subset(["small-60mms", "small-100mms", "large-10mms", "large-30mms",
                   "speed30-0.5hz", "speed30-1hz", "speed30-2hz", "speed30-3hz",
                   "fast-1mm-10hz"])
    camp, _ = campaign("ifsd", truth, plan)
    res = identify(camp, "ifsd", progress=False)
    assert res.values["t_open"] == pytest.approx(0.45, rel=0.10)
    assert res.values["force_ratio"] == pytest.approx(0.4, rel=0.05)
    assert res.values["k_s"] == pytest.approx(8e6, rel=0.03)


@pytest.mark.slow
def test_pdyd_position_recovery():
    truth = {**TRUTH, "x_h": 0.042, "force_ratio": 0.45}
    plan = subset(["small-30mms", "small-100mms", "large-30mms", "stroke-50mm",
                   "stroke-35mm", "speed30-6hz", "fast-1mm-10hz"])
    camp, _ = campaign("pdyd", truth, plan)
    res = identify(camp, "pdyd", progress=False)
    assert abs(res.values["x_h"] - 0.042) < 1e-3
    assert res.values["force_ratio"] == pytest.approx(0.45, rel=0.05)


def test_equivalent_recovery():
    truth = {"k": 25e6, "k_c": 4e6, "c": 110e3}
    plan = subset(["small-10mms", "small-30mms", "small-60mms", "small-100mms", "speed30-1hz",
                   "speed30-3hz", "speed30-6hz", "fast-1mm-10hz", "fast-0.5mm-20hz"])
    camp, _ = campaign("equivalent", truth, plan)
    res = identify(camp, "equivalent", progress=False)
    for k, v in truth.items():
        assert res.values[k] == pytest.approx(v, rel=0.02), k


def test_single_frequency_warns_not_identifiable():
    plan = subset(["small-30mms"])
    camp, _ = campaign("maxwell", TRUTH, plan)
    res = identify(camp, "maxwell", progress=False)
    assert any("not identifiable" in w for w in res.warnings)


def test_bad_model_and_empty_data():
    camp, _ = campaign("maxwell", TRUTH, subset(["small-30mms", "small-100mms"]))
    with pytest.raises(models.ModelError, match="unknown model"):
        identify(camp, "maxwel")
    with pytest.raises(FitError, match="offset"):
        identify(camp, "maxwell+offset")
    from dampfit.bench.campaign import Campaign
    with pytest.raises(FitError, match="no test"):
        identify(Campaign([]), "maxwell")


def test_valve_model_on_data_without_valve_says_so():
    camp, _ = campaign("maxwell", TRUTH, subset(["small-30mms", "small-100mms", "large-30mms",
                                                 "speed30-1hz", "speed30-3hz"]))
    res = identify(camp, "pdyd", progress=False)
    # a by-pass that the data do not show: it ends outside the strokes or on a bound
    assert any(("x_h" in w) for w in res.warnings) or res.values["force_ratio"] > 0.95


def test_real_data_maxwell_fits_every_file(real_data):
    for f in sorted((real_data / "fsae-dyno").glob("*.csv")):
        camp = ingest([f])
        res = identify(camp, "maxwell", progress=False)
        assert res.converged
        # NRMSE = RMSE / RMS of the measured force; about the mean (nrmse_std) the slow runs,
        # whose residual is the gas spring a Maxwell model lacks, stay near 11-13 %
        assert res.metrics["nrmse"] < 0.10, (f.name, res.metrics["nrmse"])
        assert res.metrics["nrmse_std"] < 0.15


def test_characteristic_table_symmetric_vs_asymmetric():
    ch = read_table(__import__("dampfit.datasets", fromlist=["x"]).path("crh380b_table1.csv"))
    assert len(ch.velocity) == 6 and np.all(ch.compression < 0)
    sym = fit_table(ch, "bilinear", symmetric=True)
    asym = fit_table(ch, "bilinear", symmetric=False)
    # the paper's symmetric model leaves 9.52 %; a symmetric law cannot go much below half the
    # rebound/compression asymmetry of the 50 mm/s point (8896 vs 8125 N)
    assert sym["max_abs_error_pct"] > 4.5
    assert asym["max_abs_error_pct"] < 0.75 * sym["max_abs_error_pct"]
    assert len(asym["points"]) == 12 and {"error_pct", "force_n"} <= set(asym["points"][0])


def test_conf_interval_on_request():
    camp, _ = campaign("maxwell", TRUTH, subset(["small-30mms", "small-100mms", "large-30mms",
                                                 "speed30-1hz", "speed30-6hz"]))
    res = identify(camp, "maxwell", progress=False)
    ci = res.conf_interval(sigmas=(1,))
    for k in ("k_s", "c1_rebound"):
        lo, hi = ci[k]["1sigma"]
        assert lo < res.values[k] < hi


def test_unidentified_parameters_are_named():
    """A knee above every test's dashpot speed: the slope above it sees no data, and the
    warning names the parameters of the null direction (not just 'some parameters')."""
    tr = {**TRUTH, "v_knee_rebound": 0.3, "v_knee_compression": 0.3}
    camp, _ = campaign("maxwell", tr, subset(["small-10mms", "small-30mms", "small-100mms",
                                              "large-30mms", "speed30-1hz", "speed30-3hz"]))
    res = identify(camp, "maxwell", progress=False)
    sing = [w for w in res.warnings if "singular Jacobian" in w]
    assert sing and "c2_rebound" in sing[0] and "k_s" not in sing[0]
    # the data it does see are still met
    assert res.metrics["nrmse"] < 0.01
    # the card carries what the fit said of itself, and where its F-v table is extrapolated
    card = res.card([])
    assert sing[0] in card.provenance["fit"]["warnings"]
    _lo, hi = card.fv_table["fitted_range_m_per_s"]
    assert hi == pytest.approx(0.1, rel=0.05) and "extrapolated" in card.fv_table["note"]


def test_a_knee_between_equal_slopes_is_said_whatever_the_path():
    """A linear law (c1 = c2 on both sides) leaves its knees unidentified: any knee fits as
    well, and the Jacobian need not be singular at the point the fit stopped.  The warning is
    given from the fitted slopes, not from the fit's path; a real knee gives none."""
    from dampfit.fitting.identify import identifiability_warnings, prepare

    camp, _ = campaign("maxwell", TRUTH, subset(["small-30mms", "speed30-1hz", "speed30-3hz"]))
    tests = prepare(camp, 100)
    model = models.get_model("maxwell")
    lin = {**TRUTH, "c2_rebound": TRUTH["c1_rebound"] * 1.005, "v_knee_rebound": 0.024}
    w = identifiability_warnings(model, lin, tests)
    said = [x for x in w if "v_knee_rebound (24 mm/s) is not identified" in x]
    assert said and said[0].kind == "fit.not_identified" and "linear on the rebound" in said[0]
    assert not any("v_knee_compression" in x for x in w)
    # the slopes 5 % apart but within two standard errors of their difference: still said
    near = {**TRUTH, "c2_rebound": TRUTH["c1_rebound"] * 0.95, "v_knee_rebound": 0.024}
    assert not any("v_knee_rebound" in x for x in identifiability_warnings(model, near, tests))
    se = {"c1_rebound": 8e3, "c2_rebound": 6e3}
    assert any("v_knee_rebound" in x for x in identifiability_warnings(model, near, tests, se))
    # a real knee (280 against 22 kN s/m) inside the tests: nothing said
    real = {**TRUTH, "v_knee_rebound": 0.024}
    assert not any("linear on" in x for x in identifiability_warnings(model, real, tests))


def test_a_linear_damper_fitted_with_a_knee_says_the_knee_is_not_identified():
    """End to end: a damper whose law is linear (c1 = c2), fitted with the bilinear Maxwell
    model, gets a 'not identified' warning naming the knee, however its fit ended."""
    tr = {**TRUTH, "c2_rebound": TRUTH["c1_rebound"], "c2_compression": TRUTH["c1_compression"]}
    camp, _ = campaign("maxwell", tr, subset(["small-10mms", "small-30mms", "large-30mms",
                                              "speed30-1hz", "speed30-3hz"]))
    res = identify(camp, "maxwell", progress=False)
    knees = [w for w in res.warnings if "v_knee_" in w and w.kind == "fit.not_identified"]
    assert knees, res.warnings
    assert res.metrics["nrmse"] < 0.01


def test_knee_beyond_fastest_test_is_said():
    from dampfit.fitting.identify import identifiability_warnings, prepare

    camp, _ = campaign("maxwell", TRUTH, subset(["small-30mms", "speed30-1hz", "speed30-3hz"]))
    tests = prepare(camp, 100)
    vals = {**TRUTH, "v_knee_rebound": 0.5}
    w = identifiability_warnings(models.get_model("maxwell"), vals, tests)
    assert any("v_knee_rebound = 500 mm/s is beyond" in x and "c2_rebound" in x for x in w)
    assert not any("v_knee_compression" in x for x in w)


def test_tables_of_other_labs(tmp_path):
    """A German lab sheet (semicolons, decimal commas, in/s and lbf, Zug/Druck, compression
    printed positive) and a signed single-column characteristic read as the same points."""
    de = tmp_path / "kennlinie.csv"
    de.write_text("Geschwindigkeit [in/s];Zugkraft [lbf];Druckkraft [lbf]\n"
                  "0,4;450,5;470,2\n1,2;1350,0;1410,7\n2,4;2100,3;2200,9\n")
    ch = read_table(de)
    assert ch.velocity == pytest.approx([0.01016, 0.03048, 0.06096])
    assert ch.rebound[0] == pytest.approx(450.5 * 4.4482216, rel=1e-6)
    assert ch.compression[2] == pytest.approx(-2200.9 * 4.4482216, rel=1e-6)
    signed = tmp_path / "signed.csv"
    signed.write_text("v [mm/s],F [kN]\n-60.96,-9.79\n-10.16,-2.09\n10.16,2.00\n60.96,9.34\n")
    ch2 = read_table(signed)
    assert ch2.velocity == pytest.approx([0.01016, 0.06096])
    assert ch2.rebound == pytest.approx([2000.0, 9340.0])
    assert ch2.compression == pytest.approx([-2090.0, -9790.0])
    bad = tmp_path / "bad.csv"
    bad.write_text("velocity_mms,rebound_n\n10,1000\n20,abc\n")
    with pytest.raises(FitError, match=r"'rebound_n', row 2: 'abc' is not a number"):
        read_table(bad)
    uneven = tmp_path / "uneven.csv"
    uneven.write_text("v [mm/s],F [N]\n-10,-100\n20,200\n")
    with pytest.raises(FitError, match="same speeds in both directions"):
        read_table(uneven)


def test_a_test_of_another_damper_is_named():
    """One test recorded on another damper (60 % more damping) among a good campaign: the
    fit names it, and the others still fit well."""
    from dampfit.bench.campaign import Campaign

    names = ["small-30mms", "small-100mms", "large-30mms", "speed30-1hz", "speed30-3hz"]
    good, _ = campaign("maxwell", TRUTH, subset(names))
    other = {**TRUTH, "c1_rebound": 1.6 * TRUTH["c1_rebound"],
             "c1_compression": 1.6 * TRUTH["c1_compression"]}
    bad, _ = campaign("maxwell", other, subset(["large-100mms"]), seed=4)
    res = identify(Campaign(list(good.tests) + list(bad.tests)), "maxwell", progress=False)
    named = [w for w in res.warnings if "is met far worse than the other tests" in w]
    # the foreign test first; it drags the fit, so the other 100 mm/s test may be named too
    assert named and named[0].startswith(bad.tests[0].name + " is met")
    assert len(named) <= 2
    clean = identify(good, "maxwell", progress=False)
    assert not any("far worse" in w for w in clean.warnings)


def test_threads_follow_dampfit_threads(monkeypatch):
    """DAMPFIT_THREADS sets the threads a fit uses (a process running fits side by side sets
    1); anything but a positive whole number is a one-line user error; the forces do not
    depend on it."""
    from dampfit.fitting.identify import Fitter, default_threads, prepare

    monkeypatch.setenv("DAMPFIT_THREADS", "3")
    assert default_threads() == 3
    for bad in ("0", "two", "-1"):
        monkeypatch.setenv("DAMPFIT_THREADS", bad)
        with pytest.raises(FitError, match="DAMPFIT_THREADS"):
            default_threads()
    monkeypatch.delenv("DAMPFIT_THREADS")
    assert 1 <= default_threads() <= 2
    camp, _ = campaign("maxwell", TRUTH, subset(["small-30mms", "speed30-1hz", "speed30-3hz"]))
    tests = prepare(camp, 100)
    sims = []
    for n in (1, 2, 3):
        with Fitter("maxwell", tests, threads=n) as f:
            assert f.threads == n
            sims.append(f.simulate_all(TRUTH))
    for other in sims[1:]:
        assert all(np.array_equal(a, b) for a, b in zip(sims[0], other))


def test_parallel_jacobian_follows_scipys_own_path():
    """The Jacobian's columns on the threads (Fitter.jacobian) take scipy's own 2-point steps:
    a fit ends at the same parameters, bit for bit, with the same evaluation count, as
    lmfit's least_squares with scipy's Jacobian, whether the columns or the tests are dealt
    to the threads; a single record takes the columns; a fit out of evaluations ends as lmfit
    ends it, aborted at the point reached, not with an exception."""
    import lmfit

    from dampfit.fitting.identify import Fitter, prepare

    camp, _ = campaign("maxwell+friction", {**TRUTH, "f_c": 200.0},
                       subset(["small-30mms", "speed30-1hz", "speed30-3hz"]))
    start = {**TRUTH, "k_s": 0.7 * TRUTH["k_s"], "f_c": 120.0}
    tests = prepare(camp, 100)
    with Fitter("maxwell+friction", tests.subset([1]), threads=2) as f:
        assert f._test_share() == 0.5 and f._column_share(8) == 1.0
    for share in (0.0, 2.0):   # the columns on the threads, then the tests
        with Fitter("maxwell+friction", tests, threads=2) as f:
            f.h_max = 1e-3
            f._test_share = lambda share=share: share
            ours, _ = f._minimize(f.make_params(start), 1000)
            n_ours = f.nfev
            f.nfev = 0
            theirs = lmfit.Minimizer(f.residual, f.make_params(start)).minimize(
                method="least_squares", max_nfev=1000, x_scale="jac")
            assert theirs.nfev > 20
            assert {k: p.value for k, p in ours.params.items()} == {
                k: p.value for k, p in theirs.params.items()}
            assert ours.nfev == theirs.nfev and n_ours == f.nfev
            short, _ = f._minimize(f.make_params(start), 12)
            assert short.aborted and not short.success and short.nfev <= 12


def test_the_search_tolerance_ends_fits_sooner_at_the_same_answer(real_data):
    """The diagnosis's search fits end at SEARCH_FTOL (an iteration lowering the cost by less
    than 1e-6 of it), a fit of its own at scipy's 1e-8.  On the FSAE heat-gun record t2 the
    search tolerance saves 10-30 % of a fit's evaluations (those the fit spends on the last
    digits of its cost), its NRMSE the same to 1e-6 and every identified parameter within
    a twentieth of its standard error of the full fit's (the diagnosis's findings on this
    record were the same to five digits)."""
    from dampfit.fitting.identify import FTOL, SEARCH_FTOL, prepare

    assert FTOL == 1e-8 and SEARCH_FTOL == 1e-6
    camp = ingest([real_data / "fsae-dyno" / "t2_3_3_12_12_s5_n100_100psi_with_heat_gun.csv"])
    tests = prepare(camp, 100)
    n_full = n_quick = 0
    for model in ("maxwell", "maxwell+thermal_fade"):
        full = identify(tests, model, progress=False)
        quick = identify(tests, model, progress=False, ftol=SEARCH_FTOL)
        assert quick.nfev < full.nfev, (model, full.nfev, quick.nfev)
        n_full, n_quick = n_full + full.nfev, n_quick + quick.nfev
        assert quick.metrics["nrmse"] == pytest.approx(full.metrics["nrmse"], rel=1e-6)
        for k, v in full.values.items():
            se = full.stderr.get(k)
            if se:
                assert abs(quick.values[k] - v) < 0.05 * se, (model, k, quick.values[k], v, se)
    # at least the docstring's 10 % (2026-12-24, numpy 2.4.6: 531 and 472 evaluations, 11 %)
    assert n_quick < 0.9 * n_full, (n_full, n_quick)


@pytest.mark.slow
def test_the_knee_restart_finds_one_valley_whatever_the_last_digit(real_data):
    """docs/numerics.md: on the FSAE heat-gun record t2 a Maxwell fit from the data's starting
    values ends at 5.38 % or 5.10 % NRMSE as the force changes in its 15th digit.  With the
    diagnosis's second start (knees three times lower, kept when 1 % lower in cost) the fit is
    the same at every rounding tried, and never worse than the one start alone."""
    from dampfit.fitting.identify import SEARCH_FTOL, prepare

    path = real_data / "fsae-dyno" / "t2_3_3_12_12_s5_n100_100psi_with_heat_gun.csv"
    got = []
    for eps in (0.0, 1e-15, 3e-15):
        camp = ingest([path])
        for t in camp.tests:
            t.force[:] = t.force * (1.0 + eps)
        tests = prepare(camp, 100)
        one = identify(tests, "maxwell", progress=False, ftol=SEARCH_FTOL)
        two = identify(tests, "maxwell", progress=False, ftol=SEARCH_FTOL, knee_restart=True)
        assert two.metrics["cost"] <= one.metrics["cost"]
        got.append(two)
    for r in got[1:]:
        assert r.metrics["nrmse"] == pytest.approx(got[0].metrics["nrmse"], rel=1e-6)
        for k, v in got[0].values.items():
            se = got[0].stderr.get(k)
            if se:
                assert abs(r.values[k] - v) < 0.05 * se, k
    # the better of the two valleys (5.38 % is the other)
    assert got[0].metrics["nrmse"] < 0.0515
