"""The card's measured complex-stiffness grid (kstar_grid) and the vehicle linearised on it:
the Maxwell element of a complex stiffness against its closed form; a yaw damper with a free
play measured on the hunting-amplitude plan (virtual bench), fitted: the grid's measured loops
against the model's, the picture, and the linear critical speed against the damper's
amplitude, measured and modelled alike, lowest where the play takes most of the stroke."""
import json

import numpy as np
import pytest

from dampfit.bench import presets, virtual
from dampfit.vehicle.gridspeed import maxwell_of

from tests.helpers import run_cli

TRUTH = {"k_s": 13.74e6, "c1_rebound": 280e3, "v_knee_rebound": 0.035, "c2_rebound": 22e3,
         "c1_compression": 240e3, "v_knee_compression": 0.03, "c2_compression": 18e3,
         "play": 0.15e-3}


def test_the_maxwell_element_of_a_complex_stiffness():
    k, c, w = 9.5e6, 2.4e5, 2 * np.pi * 4.3
    ks = k * 1j * w * c / (k + 1j * w * c)
    got = maxwell_of(ks, w)
    assert got == pytest.approx((k, c), rel=1e-12)
    assert maxwell_of(complex(-1e6, 1e5), w) is None       # no spring-and-dashpot


@pytest.mark.slow
def test_the_grid_and_the_critical_speed_against_the_damper_s_amplitude(tmp_path):
    from dampfit.bench.writers import write_campaign

    plan = presets.preset("yaw-hunting-grid")
    assert {t.cycle.amplitude for t in plan.tests} == {0.25e-3, 0.5e-3, 1e-3, 2e-3}
    run = virtual.run_plan(plan, "maxwell+backlash", TRUTH, virtual.DAQ(seed=2, force_noise=20.0),
                           virtual.BenchTerms(offset=80.0))
    folder = write_campaign(run.campaign, tmp_path / "grid")
    card = tmp_path / "c.json"
    r = run_cli(["fit", str(folder), "--model", "maxwell+backlash", "--card", str(card),
                 "--quiet"])
    assert r.returncode == 0, r.stderr
    grid = json.loads(card.read_text())["kstar_grid"]
    assert len(grid) >= 24
    for row in grid:   # the fitted model meets every measured loop's first harmonic
        assert row["model_storage_n_per_m"] == pytest.approx(row["storage_n_per_m"], rel=0.03)
        assert row["model_loss_n_per_m"] == pytest.approx(row["loss_n_per_m"], rel=0.03)
    png = tmp_path / "grid.png"
    r = run_cli(["kstar", str(card), "--grid", "--plot", str(png)])
    assert r.returncode == 0, r.stderr
    assert "K' meas" in r.stdout and png.stat().st_size > 20_000
    r = run_cli(["vehicle", str(card), "--kstar-grid", "--speeds", "20:160:2", "--json", "-"])
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)["cards"][0]["kstar_grid"]
    assert [round(g["amplitude_mm"], 2) for g in rows] == [0.25, 0.5, 1.0, 2.0]
    vm = [g["measured"]["critical_speed_ms"] for g in rows]
    vs = [g["model"]["critical_speed_ms"] for g in rows]
    assert all(v is not None for v in vm + vs)
    assert vm == pytest.approx(vs, rel=0.03)
    # the play takes most of a 0.25 mm stroke: the damper stiffens with the amplitude
    assert vm[0] < 0.85 * vm[2]
    ks = [g["measured"]["k_s_eq_n_per_m"] for g in rows]
    assert ks[0] < ks[1] < ks[2]
    # the exports: the CSV table, Modelica's CombiTable2Ds-layout matrices, a note elsewhere
    from dampfit.models.card import load_card
    from dampfit.models.exporters import export
    from tests.models.test_exporters import modelica_ok

    c = load_card(card)
    folder = export(c, "csv", tmp_path / "tables")
    lines = (folder / "kstar_grid.csv").read_text().splitlines()
    assert lines[0].startswith("test,amplitude_mm,frequency_hz,storage_n_per_m")
    assert len(lines) == len(grid) + 1
    text = export(c, "modelica", tmp_path / "Grid.mo").read_text()
    assert modelica_ok(text) == "Grid"
    assert "parameter Real kstar_storage_table[5, 7] = [0, " in text
    assert "parameter Real kstar_loss_table[5, 7]" in text
    assert "kstar_grid.csv" in export(c, "dpr", tmp_path / "g.dpr").read_text()
