"""The dampfit command as a user runs it (in this process: tests/helpers.run_cli): exit codes,
messages, outputs."""
import json

import numpy as np
import pytest

from dampfit.cli.main import main

from tests.helpers import run_cli


def run(*args, cwd=None):
    r = run_cli(args, cwd=cwd)
    return r.returncode, r.stdout, r.stderr


def test_help_and_version():
    code, out, _err = run("--help")
    assert code == 0 and "simulate" in out and "demo" in out
    code, out, _err = run("--version")
    assert code == 0 and out.startswith("dampfit ")


def test_models_listing_and_json(capsys):
    assert main(["models"]) == 0
    out = capsys.readouterr().out
    for name in ["maxwell", "ifsd", "pdyd", "equivalent", "fsd_bypass", "backlash"]:
        assert name in out
    assert main(["models", "maxwell+friction", "--json", "-"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["params"]["k_s"]["unit"] == "N/m"
    assert doc["params"]["f_c"]["unit"] == "N"


def test_simulate_sine_writes_csv_and_refuses_overwrite(tmp_path, capsys):
    out = tmp_path / "f.csv"
    args = ["simulate", "ifsd", "--sine", "25,0.0637,1", "--param", "t_open=0.5", "--states",
            "--out", str(out)]
    assert main(args) == 0
    lines = out.read_text().splitlines()
    assert lines[0].startswith("time_s,displacement_m,force_n,piston_displacement_m")
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape[1] == 8 and data[:, 5].max() > 0.99  # the by-pass opened
    before = out.read_text()
    assert main(args) == 2
    assert "exists already" in capsys.readouterr().err
    assert out.read_text() == before
    assert main([*args, "--force"]) == 0
    assert (tmp_path / "f.csv.json").is_file()


def test_simulate_from_drive_file(tmp_path):
    drive = tmp_path / "drive.csv"
    t = np.arange(0, 2, 1e-3)
    np.savetxt(drive, np.column_stack([t, 2.5 * np.sin(2 * np.pi * 1.91 * t)]), delimiter=",",
               header="time_s,displacement_mm", comments="")
    out = tmp_path / "force.csv"
    assert main(["simulate", "maxwell", "--drive", str(drive), "--out", str(out)]) == 0
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, 1], 2.5e-3 * np.sin(2 * np.pi * 1.91 * t), atol=1e-12)


@pytest.mark.parametrize("args, message", [
    (["simulate", "maxwel", "--sine", "1,1", "--out", "x.csv"], "unknown model"),
    (["simulate", "maxwell", "--sine", "1,1", "--param", "k_s", "--out", "x.csv"], "NAME=VALUE"),
    (["simulate", "maxwell", "--sine", "1,1", "--param", "k_s=-5", "--out", "x.csv"], "bounds"),
    (["simulate", "maxwell", "--sine=-1,1", "--out", "x.csv"], "positive"),
    (["simulate", "maxwell", "--out", "x.csv"], "--drive"),
    (["simulate", "maxwell", "--drive", "missing.csv", "--out", "x.csv"], "no such drive"),
    (["simulate", "maxwell", "--sine", "1,1", "--out", "nodir/x.csv"], "does not exist"),
    (["kstar", "maxwell", "--freq", "0,1"], "positive"),
])
def test_bad_input_exit_2_without_traceback(tmp_path, args, message):
    code, _out, err = run(*args, cwd=tmp_path)
    assert code == 2
    assert message in err
    assert "Traceback" not in err
    assert not (tmp_path / "x.csv").exists()


def test_kstar_matches_closed_form(capsys):
    assert main(["kstar", "maxwell+linear", "--param", "k_s=8e6", "--param", "c=250e3",
                 "--freq", "1,5,10", "--json", "-"]) == 0
    text = capsys.readouterr().out
    doc = json.loads(text[text.index("{"):])
    for row in doc["rows"]:
        cf = row["closed_form"]
        assert row["k_storage_n_per_m"] == pytest.approx(cf["k_storage_n_per_m"], rel=5e-3)
        assert row["k_loss_n_per_m"] == pytest.approx(cf["k_loss_n_per_m"], rel=5e-3)


def test_output_tables_read_with_pandas_and_no_options(tmp_path):
    """simulate --out, plan --drive and ingest --out write tables that pandas.read_csv reads
    as they are; the metadata goes into a sidecar JSON (or a --comment line on request)."""
    import json as _json

    import pandas as pd

    from dampfit.cli.main import main

    out = tmp_path / "f.csv"
    assert main(["simulate", "maxwell", "--sine", "2.5,1.91", "--out", str(out)]) == 0
    df = pd.read_csv(out)
    assert list(df.columns)[:3] == ["time_s", "displacement_m", "force_n"] and len(df) > 100
    meta = _json.loads((tmp_path / "f.csv.json").read_text())
    assert meta["model"] == "maxwell" and meta["samples"] == len(df)
    assert main(["simulate", "maxwell", "--sine", "2.5,1.91", "--out", str(out)]) == 2
    assert main(["simulate", "maxwell", "--sine", "2.5,1.91", "--out", str(out), "--force",
                 "--comment"]) == 0
    assert out.read_text().startswith("# dampfit")
    assert main(["plan", "crh380b-4hz", "--drive", str(tmp_path / "d.csv")]) in (0, 1)
    assert list(pd.read_csv(tmp_path / "d.csv").columns) == ["time_s", "displacement_mm"]
    assert main(["bench", "crh380b-4hz", "--model", "maxwell", "--out", str(tmp_path / "c")]) == 0
    assert main(["ingest", str(tmp_path / "c"), "--out", str(tmp_path / "cond")]) == 0
    first = sorted((tmp_path / "cond").glob("*.csv"))[0]
    assert "force_n" in pd.read_csv(first).columns
