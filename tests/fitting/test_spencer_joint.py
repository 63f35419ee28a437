"""Spencer's MR damper identified as the paper does (Spencer, Dyke, Sain and Carlson 1997):
alpha, c0 and c1 affine in the control input, every other parameter one value for all
inputs, fitted over every operating point at once (``spencer_input``, ``fit_joint``).  The
truth is made another way: a one-point Spencer model per current (the kernel without the
input, its parameters set per current), the fit runs the kernel with the input and its slopes.
The card keeps the input: its FMU and Modelica take a control input and follow it."""
import json

import numpy as np
import pytest

from dampfit import models
from dampfit.bench.plan import Plan
from dampfit.bench.presets import from_lists
from dampfit.bench.virtual import DAQ, run_control_plan
from dampfit.fitting.bycontrol import fit_joint
from dampfit.models.card import load_card
from dampfit.models.control import ControlLaw, ParamLaw
from dampfit.models.exporters import export

from tests.helpers import run_cli

TRUTH = ControlLaw("current", {"alpha_sp": ParamLaw("polynomial", [4e4, 6e4]),
                               "c0_sp": ParamLaw("polynomial", [1500.0, 2000.0]),
                               "c1_sp": ParamLaw("polynomial", [2e4, 1.5e4])})
BASE = {"k0_sp": 3e3, "a_sp": 300.0, "gamma_sp": 3.6e6, "beta_ratio_sp": 0.8, "n_sp": 2.0,
        "k1": 400.0}
CURRENTS = [0.0, 0.75, 1.5]


@pytest.fixture(scope="module")
def run():
    p = from_lists(amplitudes_mm=[5, 10], frequencies_hz=[1.5], name="mr")
    return run_control_plan(Plan(p.name, p.tests, pause=1.0, sample_rate=500.0), "spencer",
                            TRUTH, CURRENTS, params=BASE, daq=DAQ(force_noise=3.0, seed=5),
                            offsets=[100.0, 120.0, 90.0])


@pytest.fixture(scope="module")
def joint(run):
    return fit_joint(run.campaign)


@pytest.mark.slow
def test_the_joint_fit_recovers_the_affine_laws(joint):
    v = joint.result.values
    for a, b in (("c0_sp", "c0_b_sp"), ("c1_sp", "c1_b_sp")):
        c0, c1 = TRUTH.laws[a].coefficients
        assert v[a] == pytest.approx(c0, rel=0.08), a
        assert v[b] == pytest.approx(c1, rel=0.08), b

    # alpha trades with gamma through the scaling of z (what the loops fix is the yield force
    # alpha z_y, z_y = (A / (gamma (1 + beta / gamma)))^(1 / n)): that at every current
    def zy(p):
        return (p["a_sp"] / (p["gamma_sp"] * (1 + p["beta_ratio_sp"]))) ** (1 / p["n_sp"])

    for u in CURRENTS:
        true_fy = TRUTH.laws["alpha_sp"](u) * zy(BASE)
        got_fy = (v["alpha_sp"] + v["alpha_b_sp"] * u) * zy(v)
        assert got_fy == pytest.approx(true_fy, rel=0.05), u
    # one parameter set meets every operating point as well as each point's own fit
    for g in joint.groups:
        assert g["nrmse"] < 0.02 and g["nrmse"] < 1.05 * g["nrmse_per_point"] + 1e-3, g
    doc = joint.to_dict()
    assert doc["affine"]["c0_sp"]["unit"] == "N s/m per A"
    assert len(doc["groups"]) == len(CURRENTS)


@pytest.mark.slow
def test_cli_joint_fit_card_fmu_and_modelica_follow_the_input(run, tmp_path):
    from dampfit.bench.writers import write_campaign
    from tests.models.test_exporters import run_fmu_lowlevel

    folder = write_campaign(run.campaign, tmp_path / "mr")  # the current in the file names
    card, js = tmp_path / "sp.json", tmp_path / "fit.json"
    r = run_cli(["fit", str(folder), "--model", "spencer_input", "--card", str(card), "--json",
                 str(js), "--quiet"])
    assert r.returncode == 0, r.stderr
    assert "alpha_sp = " in r.stdout and "jointly" in r.stdout
    doc = json.loads(js.read_text())
    assert doc["model"] == "spencer_input" and len(doc["joint"]["groups"]) == 3
    c = load_card(card)
    assert c.provenance["control_input"] == {"quantity": "current", "unit": "A"}
    model, values = c.build()
    assert values["alpha_b_sp"] == pytest.approx(6e4, rel=0.1)
    # the FMU: a current stepped from 0.3 to 1.2 A during a stroke, against simulate
    fmu = export(c, "fmu", tmp_path / "sp.fmu")
    t = np.arange(0.0, 2.0, 2e-3)
    x = 0.008 * np.sin(2 * np.pi * 1.5 * t)
    u = np.interp(t, [0.0, 1.0, 1.01, 5.0], [0.3, 0.3, 1.2, 1.2])
    ref = models.simulate(model, values, t, x, control=u)
    got = run_fmu_lowlevel(fmu, t, x, start={"control_input": u[0]},
                           inputs={"control_input": u})
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    text = export(c, "modelica", tmp_path / "Sp.mo").read_text()
    assert 'RealInput u_cmd(unit = "A")' in text
