"""`dampfit fit` and `dampfit bench --card` (cli/fitting.py, cli/bench.py) in this process: the
JSON, the card and the report of a fit, `dampfit simulate` on that card, bad input."""
import json

import numpy as np
import pytest

from dampfit.bench import virtual, writers

from tests.fitting.test_identify import TRUTH, subset
from tests.helpers import run_cli


def test_fit_cli_json_card_report_and_simulate(tmp_path):
    camp_plan = subset(["small-30mms", "small-100mms", "large-30mms", "speed30-1hz",
                        "speed30-6hz", "fast-1mm-10hz"])
    r = virtual.run_plan(camp_plan, "maxwell", TRUTH, virtual.DAQ(seed=4),
                         virtual.BenchTerms(offset=100.0))
    folder = writers.write_campaign(r.campaign, tmp_path / "c", "de")
    p = run_cli(["fit", str(folder), "--model",
                 "maxwell", "--json", "-", "--card", str(tmp_path / "card.json"),
                 "--report", str(tmp_path / "rep")])
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert doc["model"] == "maxwell" and doc["converged"] is True
    for k in ("k_s", "c1_rebound", "v_knee_rebound", "c2_rebound", "c1_compression",
              "v_knee_compression", "c2_compression"):
        assert set(doc["params"][k]) >= {"value", "unit", "stderr"}
    assert doc["params"]["k_s"]["unit"] == "N/m"
    assert {"nrmse", "r2", "per_test"} <= set(doc["metrics"])
    assert {"file", "nrmse", "peak_force_error"} <= set(doc["metrics"]["per_test"][0])
    assert isinstance(doc["warnings"], list) and doc["elapsed_s"] > 0
    html = (tmp_path / "rep" / "report.html").read_text()
    assert html.count("data:image/png;base64") >= len(camp_plan.tests) + 2
    assert (tmp_path / "rep" / "residual_maps.png").exists()
    card = json.loads((tmp_path / "card.json").read_text())
    assert card["schema"] == "dampfit-card/1" and card["model"] == "maxwell"
    assert card["measurement"]["offset"]["value"] == pytest.approx(100.0, abs=5.0)
    assert all(len(d["sha256"]) == 64 for d in card["provenance"]["data"])
    # dampfit simulate on the card reproduces the fitted forces of a test
    test = r.campaign.tests[1]
    drive = tmp_path / "drive.csv"
    np.savetxt(drive, np.column_stack([test.t, test.x * 1e3]), delimiter=",",
               header="time_s,displacement_mm", comments="")
    out = tmp_path / "sim.csv"
    p = run_cli(["simulate", str(tmp_path / "card.json"),
                 "--drive", str(drive), "--out", str(out), "--with-measurement"])
    assert p.returncode == 0, p.stderr
    sim = np.loadtxt(out, delimiter=",", skiprows=1)[:, 2]
    ev = (test.t >= test.evaluated[0]) & (test.t <= test.evaluated[1])
    err = np.sqrt(np.mean((sim[ev] - test.force[ev]) ** 2)) / np.std(test.force[ev])
    assert err < 0.03


def test_fit_cli_bad_inputs(tmp_path):
    p = run_cli(["fit", str(tmp_path), "--model", "nosuch"])
    assert p.returncode == 2 and "unknown model" in p.stderr and "Traceback" not in p.stderr
    bad = tmp_path / "card.json"
    bad.write_text('{"schema": "dampfit-card/1", "model": "maxwell", "params": {"k_q": {"value": 1}}}')
    p = run_cli(["simulate", str(bad), "--sine", "1,1", "--out", str(tmp_path / "o.csv")])
    assert p.returncode == 2 and "k_q" in p.stderr and "Traceback" not in p.stderr


def test_bench_from_card(tmp_path):
    from dampfit.models.card import Card
    card = Card.from_values("ifsd", {**TRUTH, "t_open": 0.5}, characterise=False)
    card.save(tmp_path / "c.json")
    p = run_cli(["bench", "crh380b-4hz", "--card",
                 str(tmp_path / "c.json"), "--out", str(tmp_path / "camp")])
    assert p.returncode == 0, p.stderr
    man = json.loads((tmp_path / "camp" / "manifest.json").read_text())
    assert man["meta"]["truth"]["model"] == "ifsd"
    assert man["meta"]["truth"]["params"]["t_open"]["value"] == 0.5
