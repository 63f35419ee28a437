"""Virtual bench: records read back with third-party readers (pandas, python-can, cantools)
to the simulated signals within quantisation."""
import json

import numpy as np
import pandas as pd
import pytest

from dampfit import models
from dampfit.bench import writers, presets, virtual


@pytest.fixture
def run(virtual_run):
    """The noise-free ifsd run of conftest.py (made once for the session)."""
    return virtual_run


def test_truth_and_physics(run):
    truth = run.truth
    assert truth["model"] == "ifsd"
    assert truth["params"]["t_open"] == {"value": 0.4, "unit": "s"}
    assert truth["bench_terms"]["offset"] == 150.0
    # recorded force = damper + bench terms; the damper alone matches a plain simulation
    d = run.drive
    plain = models.simulate("ifsd", {"t_open": 0.4}, d.t, d.x)
    acc = np.gradient(np.gradient(d.x, d.t, edge_order=2), d.t, edge_order=2)
    assert np.allclose(run.force_true, plain + 10.0 * acc + 150.0, atol=1e-6)
    # heated by the dissipated energy
    assert run.temperature_true[-1] > run.temperature_true[0]
    cam = run.campaign
    assert cam.names() == ["slow", "fast"]
    fast = cam["fast"]
    assert fast.x.mean() == pytest.approx(5e-3, abs=2e-4)
    assert fast.nominal.frequency == 6.37
    a, b = fast.evaluated
    assert b - a == pytest.approx(3 / 6.37)


def test_noise_and_quantisation():
    plan = presets.preset("crh380b-4hz")
    r = virtual.run_plan(plan, "maxwell", None, virtual.DAQ(force_noise=5.0, seed=3))
    err = r.force - r.force_true
    assert np.std(err) == pytest.approx(5.0, rel=0.05)
    assert np.allclose(r.force / 0.5, np.round(r.force / 0.5))
    r2 = virtual.run_plan(plan, "maxwell", None, virtual.DAQ(force_noise=5.0, seed=3))
    assert np.array_equal(r.force, r2.force)


@pytest.mark.parametrize("dialect", list(writers.DIALECTS))
def test_csv_dialects_read_back(tmp_path, run, dialect):
    folder = writers.write_campaign(run.campaign, tmp_path / "c", dialect,
                                   continuous=(run.t, run.x, run.force, run.temperature))
    man = json.loads((folder / "manifest.json").read_text())
    assert man["dialect"] == dialect and len(man["tests"]) == 2
    assert man["meta"]["truth"]["model"] == "ifsd"
    d = writers.DIALECTS[dialect]
    for rec, test in zip(man["tests"], run.campaign.tests):
        path = folder / rec["file"]
        skip = 0
        raw = path.read_bytes().decode(d.encoding)
        lines = raw.splitlines()
        while d.sep not in lines[skip] or (d.metadata and skip < len(d.metadata(test, run.campaign))):
            skip += 1
        df = pd.read_csv(path, sep=d.sep, decimal=d.decimal, encoding=d.encoding,
                         skiprows=list(range(skip)) + ([skip + 1] if d.units_row else []))
        cols = list(df.columns)
        assert len(df) == len(test.t)
        if dialect == "abs-time":
            t = pd.to_datetime(df["Timestamp"])
            tt = (t - t.iloc[0]).dt.total_seconds().to_numpy()
            x, f = df["Displacement (mm)"].to_numpy() * 1e-3, df["Force (N)"].to_numpy()
        else:
            tt = df[cols[0]].to_numpy()
            x = df[cols[1]].to_numpy() * 1e-3
            f = df[cols[2]].to_numpy() * (1e3 if "kN" in cols[2] or dialect == "mts" else 1.0)
        np.testing.assert_allclose(tt, test.t - test.t[0], atol=2e-6)
        np.testing.assert_allclose(x, test.x, atol=1e-9)
        np.testing.assert_allclose(f, test.force, atol=0.011)
    assert (folder / f"continuous{d.suffix}").exists()


def test_campaign_folder_not_overwritten(tmp_path, run):
    writers.write_campaign(run.campaign, tmp_path / "c")
    before = sorted(p.name for p in (tmp_path / "c").iterdir())
    with pytest.raises(FileExistsError):
        writers.write_campaign(run.campaign, tmp_path / "c")
    writers.write_campaign(run.campaign, tmp_path / "c", "de", force=True)
    after = sorted(p.name for p in (tmp_path / "c").iterdir())
    assert before == after
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


