"""A virtual MR damper whose Bingham parameters follow the coil current (a known truth with
noise and a load-cell offset that drifts between runs): grouped by operating point, fitted per
group, each parameter against the current; the CLI (fit --by-control, the card's control
section, simulate --control)."""
import json

import numpy as np
import pytest

from dampfit.bench.campaign import Campaign
from dampfit.bench.plan import Plan
from dampfit.bench.presets import from_lists
from dampfit.bench.virtual import DAQ, run_control_plan
from dampfit.fitting.bycontrol import fit_by_control, fit_law, group_by_control
from dampfit.fitting.identify import FitError
from dampfit.models.card import load_card
from dampfit.models.control import ControlLaw, ParamLaw
from tests.helpers import run_cli

# f_c(I) saturating (the MR fluid's yield stress with the field), c0(I) rising linearly
TRUTH = ControlLaw("current", {"f_c": ParamLaw("polynomial", [80.0, 900.0, -150.0]),
                               "c0": ParamLaw("polynomial", [1500.0, 2500.0])})
CURRENTS = [0.0, 0.5, 1.0, 1.5, 2.0]
OFFSETS = [120.0, 135.0, 110.0, 150.0, 128.0]


def plan():
    p = from_lists(amplitudes_mm=[10, 20], frequencies_hz=[0.5, 1.0], name="mr-ladder")
    return Plan(p.name, p.tests, pause=1.0, sample_rate=500.0)


@pytest.fixture(scope="module")
def run():
    return run_control_plan(plan(), "bingham", TRUTH, CURRENTS,
                            daq=DAQ(force_noise=5.0, seed=3), offsets=OFFSETS,
                            control_noise=0.002)


def test_virtual_mr_damper_records_its_operating_points(run):
    camp = run.campaign
    assert len(camp) == 4 * len(CURRENTS)
    q, groups = group_by_control(camp)
    assert q == "current" and [round(u, 2) for u, _ in groups] == CURRENTS
    assert all(len(g) == 4 for _, g in groups)
    t = camp["20mm-1hz@1.5A"]
    assert t.control.value == pytest.approx(1.5, abs=1e-3) and t.control.spread > 0
    assert run.truth["control"]["params"]["f_c"]["coefficients"] == [80.0, 900.0, -150.0]
    # the force level follows the current: peak force rises with I at every test
    peaks = [max(np.abs(camp[f"20mm-1hz@{u:g}A"].force)) for u in CURRENTS]
    assert np.all(np.diff(peaks) > 0)


def test_fit_recovers_the_laws_of_the_current(run):
    cf = fit_by_control(run.campaign, "bingham", order=2)
    for g in cf.groups:
        tv = TRUTH.values_at(g.value)
        for k in ("f_c", "c0"):
            assert g.result.values[k] == pytest.approx(tv[k], rel=0.03), (g.value, k)
        # the drifting load-cell zero is taken by the per-test offsets, not by f_c
        k = CURRENTS.index(round(g.value, 2))
        assert np.mean(list(g.result.offsets.values())) == pytest.approx(OFFSETS[k], abs=3.0)
    fc = cf.law.laws["f_c"]
    for u in (0.25, 1.25, 1.75):  # between the operating points, from the law
        assert fc(u) == pytest.approx(TRUTH.laws["f_c"](u), rel=0.03)
        assert cf.law.laws["c0"](u) == pytest.approx(TRUTH.laws["c0"](u), rel=0.03)
    assert fc.stderr[2] is not None and fc.covariance is not None
    doc = cf.to_dict()
    assert doc["monotonic"] == {"c0": "rising", "f_c": "rising"}
    assert doc["control"]["range"] == pytest.approx([0.0, 2.0], abs=1e-3)
    text = cf.report()
    assert "f_c = (" in text and "rising with the current" in text


def test_polynomial_law_against_a_hand_calculation():
    u = [0.0, 1.0, 2.0, 3.0]
    y = [1.0, 3.1, 4.9, 7.2]
    s = [0.1, 0.1, 0.2, 0.2]
    law = fit_law(u, y, s, 1)
    # weighted normal equations written out: sums of w, w u, w u^2, w y, w u y
    w = 1 / np.square(s)
    S, Su, Suu = w.sum(), (w * u).sum(), (w * np.square(u)).sum()
    Sy, Suy = (w * y).sum(), (w * np.multiply(u, y)).sum()
    det = S * Suu - Su ** 2
    a0, a1 = (Suu * Sy - Su * Suy) / det, (S * Suy - Su * Sy) / det
    assert law.coefficients == pytest.approx([a0, a1], rel=1e-12)
    chi2 = float(np.sum(w * (np.array(y) - a0 - a1 * np.array(u)) ** 2))
    birge = max(1.0, chi2 / 2)
    assert law.stderr[1] == pytest.approx(np.sqrt(S / det * birge), rel=1e-12)


def test_tests_without_an_operating_point_are_refused(run):
    t = run.campaign.tests[0]
    bare = Campaign([t.window(t.t[0], t.t[-1])])
    bare.tests[0].control = None
    with pytest.raises(FitError, match="no control input"):
        fit_by_control(bare)


@pytest.mark.slow
def test_cli_fit_by_control_card_and_simulate(run, tmp_path):
    from dampfit.bench.writers import write_campaign

    folder = write_campaign(run.campaign, tmp_path / "mr")  # the current in the file names
    card, js, png = tmp_path / "mr.json", tmp_path / "fit.json", tmp_path / "law.png"
    r = run_cli(["fit", str(folder), "--model", "bingham", "--by-control", "--control-law",
                 "polynomial-2", "--card", str(card), "--json", str(js), "--plot", str(png),
                 "--quiet"])
    assert r.returncode == 0, r.stderr
    assert "per operating point: 5 current level(s)" in r.stdout
    doc = json.loads(js.read_text())
    assert [round(g["input"], 3) for g in doc["groups"]] == CURRENTS
    assert png.stat().st_size > 10_000
    c = load_card(card)
    assert c.control["input"] == "current" and set(c.control["params"]) == {"f_c", "c0"}
    _, at12 = c.build(control="1.2A")
    assert at12["f_c"] == pytest.approx(TRUTH.laws["f_c"](1.2), rel=0.03)
    out = tmp_path / "sim.csv"
    r = run_cli(["simulate", str(card), "--control", "2.5A", "--sine", "10,1", "--out", str(out)])
    assert r.returncode == 0, r.stderr
    assert "outside the currents the card was identified over" in r.stderr
    r = run_cli(["simulate", str(card), "--control", "0.8V", "--sine", "10,1", "--out",
                 str(tmp_path / "s2.csv")])
    assert r.returncode == 2 and "the card's input is a current" in r.stderr


def test_bouc_wen_device_recovers_yield_force_and_damping():
    # the pre-yield stiffness and the dashpot follow the current; the loop shape does not
    law = ControlLaw("current", {"k_bw": ParamLaw("polynomial", [2e5, 1.2e6]),
                                 "c0": ParamLaw("polynomial", [800.0, 1500.0])})
    base = {"alpha_bw": 0.02, "beta_bw": 1500.0, "gamma_ratio_bw": 1 / 3}
    p = from_lists(amplitudes_mm=[5, 15], frequencies_hz=[0.5, 1.0], name="mr-bw")
    run = run_control_plan(Plan(p.name, p.tests, pause=1.0, sample_rate=500.0), "bouc_wen", law,
                           [0.0, 1.0, 2.0], params=base, daq=DAQ(force_noise=5.0, seed=2),
                           offsets=[100.0, 120.0, 90.0])
    cf = fit_by_control(run.campaign, "bouc_wen", order=1)

    def fy(v):  # yield force (1 - alpha) k z_y, z_y = 1 / (beta (1 + gamma / beta))
        return (1 - v["alpha_bw"]) * v["k_bw"] / (v["beta_bw"] * (1 + v["gamma_ratio_bw"]))

    for g in cf.groups:
        tv = law.values_at(g.value, base)
        assert fy(g.result.values) == pytest.approx(fy(tv), rel=0.01)
        assert g.result.values["c0"] == pytest.approx(tv["c0"], rel=0.01)
        assert g.nrmse < 0.02
    assert cf.law.laws["k_bw"].coefficients == pytest.approx([2e5, 1.2e6], rel=0.03)
    assert cf.to_dict()["monotonic"]["k_bw"] == "rising"


@pytest.mark.slow
def test_cli_bench_runs_a_control_card_at_its_operating_points(tmp_path):
    from dampfit.models.card import Card

    card = Card.from_values("bingham", TRUTH.values_at(1.0), control=TRUTH, characterise=False)
    path = card.save(tmp_path / "truth.json")
    out = tmp_path / "camp"
    small = ["--amplitude", "10", "--frequency", "0.5,1"]
    r = run_cli(["bench", *small, "--card", str(path), "--control", "0,1,2A", "--out", str(out)])
    assert r.returncode == 0, r.stderr
    assert "at 3 operating points (0, 1, 2 A)" in r.stdout
    from dampfit.bench.ingest import ingest

    camp = ingest([out])
    assert sorted({round(t.control.value, 3) for t in camp.tests}) == [0.0, 1.0, 2.0]
    assert all(t.control.source.startswith("file name") for t in camp.tests)
    bad = run_cli(["bench", *small, "--card", str(path), "--control", "0,1,2V", "--out",
                   str(tmp_path / "x")])
    assert bad.returncode == 2 and "the card's input is a current" in bad.stderr


@pytest.mark.slow
def test_diagnosis_groups_the_tests_by_the_current(run, tmp_path):
    """A campaign at five coil currents is diagnosed at one operating point (the search needs
    one device), and the final model is then fitted at every current: the JSON's 'control'
    holds each parameter against the current, the text says where the search ran."""
    from dampfit.fitting.diagnosis import diagnose

    d = diagnose(run.campaign, base="bingham", progress=False)
    doc = d.to_dict()
    ref = doc["control_reference"]
    assert ref["operating_points"] == len(CURRENTS) and ref["tests"] == 4
    rows = doc["control"]["groups"]
    assert [round(r["input"], 2) for r in rows] == CURRENTS
    fc = [r["params"]["f_c"]["value"] for r in rows]
    assert np.all(np.diff(fc) > 0)
    for r in rows:
        assert r["params"]["f_c"]["value"] == pytest.approx(
            TRUTH.values_at(r["input"])["f_c"], rel=0.05)
    assert "control input: the search ran at" in d.report(doc)
    json.dumps(doc)  # the document is JSON as it stands
    from dampfit.fitting.report import write_diagnosis_report

    page = write_diagnosis_report(d, doc, tmp_path / "rep")
    assert (tmp_path / "rep" / "control.png").stat().st_size > 1000
    assert "Control input" in page.read_text()


@pytest.mark.slow
def test_spencer_device_recovers_its_yield_and_post_yield_damping():
    """Spencer's MR damper with alpha, c0 and c1 affine in the current (as in the paper):
    fitted per current it meets the loops to the noise where Bouc-Wen cannot (its roll-off
    after the reversals), its yield force and post-yield damping (the quasi-static law,
    c1 (c0 v + alpha z_y) / (c0 + c1)) within 2 and 5 %."""
    law = ControlLaw("current", {"alpha_sp": ParamLaw("polynomial", [2e4, 6e4]),
                                 "c0_sp": ParamLaw("polynomial", [1500.0, 2000.0]),
                                 "c1_sp": ParamLaw("polynomial", [1e5, 3e4])})
    base = {"k0_sp": 3e3, "a_sp": 300.0, "gamma_sp": 3.6e6, "beta_ratio_sp": 1.0,
            "n_sp": 2.0, "k1": 500.0}
    p = from_lists(amplitudes_mm=[5, 15], frequencies_hz=[0.5, 1.0], name="mr-spencer")
    run = run_control_plan(Plan(p.name, p.tests, pause=1.0, sample_rate=500.0), "spencer", law,
                           [0.0, 1.0], params=base, daq=DAQ(force_noise=3.0, seed=4),
                           offsets=[100.0, 120.0])
    sp = fit_by_control(run.campaign, "spencer", order=1)
    bw = fit_by_control(run.campaign, "bouc_wen", order=1)

    def fy(v):
        zy = (v["a_sp"] / (v["gamma_sp"] * (1 + v["beta_ratio_sp"]))) ** (1 / v["n_sp"])
        return v["c1_sp"] * v["alpha_sp"] * zy / (v["c0_sp"] + v["c1_sp"])

    def c_post(v):
        return v["c1_sp"] * v["c0_sp"] / (v["c0_sp"] + v["c1_sp"])

    for g, gb in zip(sp.groups, bw.groups):
        tv = law.values_at(g.value, base)
        assert fy(g.result.values) == pytest.approx(fy(tv), rel=0.02)
        assert c_post(g.result.values) == pytest.approx(c_post(tv), rel=0.05)
        assert g.nrmse < 0.03 and g.nrmse < 0.5 * gb.nrmse, (g.value, g.nrmse, gb.nrmse)
