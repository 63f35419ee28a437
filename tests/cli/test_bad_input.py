"""Bad input across every command: a clear one-paragraph error naming the file or flag, exit
code 2, no traceback (unless --debug), and no output file left behind or overwritten."""
import subprocess
import sys

import numpy as np
import pytest

from dampfit.bench import writers
from dampfit.cli.main import main
from dampfit.models.card import Card

GOOD_ROWS = "\n".join(f"{i * 0.01:.2f},{5 * np.sin(i * 0.0628):.4f},{1000 * np.cos(i * 0.0628):.2f}"
                      for i in range(700))
HEAD = "time_s,displacement_mm,force_n\n"


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    f = {}

    def put(name, text, mode="w"):
        p = d / name
        (p.write_bytes if mode == "wb" else p.write_text)(text)
        f[name] = p
        return p

    put("empty.csv", "")
    put("header_only.csv", HEAD)
    put("no_force.csv", "time_s,displacement_mm,temp_c\n" + GOOD_ROWS)
    put("non_numeric.csv", HEAD + GOOD_ROWS.replace("1000.00", "abc", 1))
    put("backwards.csv", HEAD + GOOD_ROWS.replace("3.00,", "2.00,", 1))
    put("duplicated.csv", HEAD + GOOD_ROWS.replace("3.00,", "2.99,", 1))
    put("one_cycle.csv", HEAD + "\n".join(GOOD_ROWS.splitlines()[:110]))
    put("mixed_units.csv", "time,displacement,force [N]\ns,mm,kN\n" + GOOD_ROWS)
    put("truncated.blf", b"LOGG\x90\x00\x00\x00\x01\x02", "wb")
    put("other.dbc", 'VERSION ""\nBS_:\nBU_: A\nBO_ 1 X: 8 A\n SG_ Load : 0|16@1+ (1,0) [0|1] "N" A\n')
    put("bad_plan.toml", '[plan]\nname = "x"\n[[test]]\nname = "a"\namplitud_mm = 3\n')
    put("not_toml.toml", "[plan\nname = ")
    put("broken_card.json", '{"schema": "dampfit-card/1"')
    put("foreign.json", '{"hello": 1}')
    put("bad_param_card.json", '{"schema": "dampfit-card/1", "model": "maxwell", '
                               '"params": {"k_q": {"value": 1}}}')
    put("bad_value_card.json", '{"schema": "dampfit-card/1", "model": "maxwell", '
                               '"params": {"k_s": {"value": -5}}}')
    put("drive_text.csv", "time_s,displacement_mm\n0,0\n0.001,abc\n")
    put("bad_table.csv", "not,a,table\n1,2,3\n")
    put("afile", "x")
    put("deep.toml", "x = " + "[" * 100_000 + "]" * 100_000 + "\n")
    put("nan_spec.toml", "[[point]]\nvelocity_mms = nan\nrebound_kn = 4\n")
    card = Card.from_values("maxwell", {}, characterise=False)
    card.save(d / "card.json")
    f["card.json"] = d / "card.json"
    f["dir"] = d
    return f


CASES = [  # (argv with {name} placeholders, expected fragment of the error)
    (["ingest", "{empty.csv}"], "empty"),
    (["ingest", "{header_only.csv}"], "no numeric data"),
    (["ingest", "{no_force.csv}"], "no force column"),
    (["ingest", "{non_numeric.csv}"], "is not a number"),
    (["ingest", "{backwards.csv}"], "time goes backwards"),
    (["ingest", "{duplicated.csv}"], "duplicated time stamp"),
    (["ingest", "{one_cycle.csv}"], "no steady sinusoidal test"),
    (["ingest", "{mixed_units.csv}"], "mixed units"),
    (["ingest", "{truncated.blf}", "--dbc", str(writers.BENCH_DBC)], "truncated.blf"),
    (["ingest", "{dir}/missing.csv"], "no such file"),
    (["ingest", "{no_force.csv}", "--column", "speed=x"], "unknown channel"),
    (["ingest", "{no_force.csv}", "--shift", "force=abc"], "milliseconds"),
    (["fit", "{no_force.csv}", "--model", "maxwell"], "no force column"),
    (["fit", "{empty.csv}", "--model", "nosuch"], "unknown model"),
    (["diagnose", "{one_cycle.csv}"], "no steady sinusoidal test"),
    (["diagnose", "{empty.csv}", "--base", "nosuch"], "unknown model"),
    (["plan", "nosuch"], "neither a preset"),
    (["plan", "{bad_plan.toml}"], "unknown key 'amplitud_mm'"),
    (["plan", "{not_toml.toml}"], "not_toml.toml"),
    (["plan", "--velocity", "30", "--frequency", "a,b"], "comma-separated numbers"),
    (["plan", "ifsd-paper", "--rig", "nosuch"], "nosuch"),
    (["bench", "ifsd-paper", "--model", "nosuch", "--out", "{dir}/o.csv"], "unknown model"),
    (["bench", "ifsd-paper", "--card", "{broken_card.json}", "--out", "{dir}/o.csv"],
     "not a JSON damper card"),
    (["bench", "ifsd-paper", "--model", "maxwell", "--out", "{afile}/o.csv"], "not a folder"),
    (["simulate", "maxwell", "--drive", "{drive_text.csv}", "--out", "{dir}/s.csv"],
     "line 3: non-numeric"),
    (["simulate", "maxwell", "--drive", "{header_only.csv}", "--out", "{dir}/s.csv"],
     "a drive needs at least two samples"),
    (["simulate", "{foreign.json}", "--sine", "1,1", "--out", "{dir}/s.csv"], "not a dampfit card"),
    (["simulate", "{bad_param_card.json}", "--sine", "1,1", "--out", "{dir}/s.csv"], "k_q"),
    (["simulate", "{bad_value_card.json}", "--sine", "1,1", "--out", "{dir}/s.csv"], "k_s"),
    (["simulate", "maxwell", "--param", "k_s", "--sine", "1,1", "--out", "{dir}/s.csv"],
     "NAME=VALUE"),
    (["simulate", "maxwell", "--sine", "1,-1", "--out", "{dir}/s.csv"], "positive"),
    (["simulate", "maxwell", "--sine", "1,1", "--out", "{afile}/s.csv"], "not a folder"),
    (["export", "{broken_card.json}", "--out", "{dir}/a.dpr"], "not a JSON damper card"),
    (["export", "{card.json}", "--out", "{dir}/a.xyz"], "--format"),
    (["export", "{card.json}", "--out", "{dir}/nofolder/a.dpr"], "does not exist"),
    (["export", "{card.json}", "--format", "dpr", "--out", "{afile}/a.dpr"], "not a folder"),
    (["fit-table", "{bad_table.csv}"], "no velocity column"),
    (["fit-table", "{dir}/missing.csv"], "no such table"),
    (["models", "nosuch"], "unknown model"),
    (["kstar", "maxwell", "--freq", "x"], "comma-separated numbers"),
    (["kstar", "nosuch"], "unknown model"),
    (["demo", "--out", "{afile}"], "not a folder"),
    (["vehicle", "none", "--vehicle", "{deep.toml}"], "nested too deeply"),
    (["plan", "--spec", "{deep.toml}"], "nested too deeply"),
    (["accept", "{no_force.csv}", "--spec", "{nan_spec.toml}"], "velocity_mms = nan"),
    (["batch", "{dir}", "--spec", "{not_toml.toml}", "--workers", "0"], "not valid TOML"),
    (["batch", "{dir}/missing", "--spec", "{nan_spec.toml}", "--workers", "0"],
     "expected a finite number"),
    (["kstar", "{bad_value_card.json}"], "k_s"),
    (["vehicle", "{broken_card.json}"], "not a JSON damper card"),
]


def _argv(argv, files):
    out = []
    for a in argv:
        for k, v in files.items():
            a = a.replace("{" + k + "}", str(v))
        out.append(a)
    return out


@pytest.mark.parametrize("argv, message", CASES, ids=[" ".join(c[0][:2]) + f" #{i}"
                                                       for i, c in enumerate(CASES)])
def test_bad_input_exit_2_clear_message(files, capsys, argv, message):
    before = set(files["dir"].iterdir())
    code = main(_argv(argv, files))
    err = capsys.readouterr().err
    assert code == 2, err
    assert message in err, err
    assert err.startswith(f"dampfit {argv[0]}: error: ")
    assert "Traceback" not in err
    assert set(files["dir"].iterdir()) == before  # nothing written, nothing left half-written


def test_unsupported_export_format_is_an_argparse_error(files, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["export", str(files["card.json"]), "--format", "xls", "--out", "a"])
    assert exc.value.code == 2
    assert "invalid choice: 'xls'" in capsys.readouterr().err


def test_existing_outputs_are_not_overwritten(files, tmp_path, capsys):
    out = tmp_path / "s.csv"
    out.write_text("precious")
    code = main(["simulate", "maxwell", "--sine", "1,1", "--out", str(out)])
    assert code == 2 and "--force" in capsys.readouterr().err
    assert out.read_text() == "precious"
    assert main(["simulate", "maxwell", "--sine", "1,1", "--out", str(out), "--force"]) == 0
    assert "time_s" in out.read_text()
    for cmd in (["export", str(files["card.json"]), "--out", str(out.with_suffix(".dpr"))],):
        assert main(cmd) == 0
        assert main(cmd) == 2


def test_debug_shows_the_traceback():
    r = subprocess.run([sys.executable, "-m", "dampfit", "--debug", "models", "nosuch"],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "Traceback" in r.stderr and "unknown model" in r.stderr
    r = subprocess.run([sys.executable, "-m", "dampfit", "models", "nosuch"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr


def test_no_command_prints_help_and_exit_2(capsys):
    assert main([]) == 2
    assert "usage" in capsys.readouterr().out.lower()


def test_drive_from_a_rig_log_of_another_lab(tmp_path, capsys):
    """A drive as the FSAE dyno writes it: absolute date-times, a raw-voltage column of the
    same name before the engineering one, the stroke around 31 mm."""
    import numpy as np
    import pandas as pd

    t = np.arange(0, 2.0, 1 / 300)
    x_mm = 31.0 + 18.6 * np.sin(2 * np.pi * 1.05 * t)
    stamp = pd.Timestamp("2025-11-14 19:15:18.706515") + pd.to_timedelta(t, unit="s")
    p = tmp_path / "dyno.csv"
    pd.DataFrame({"Timestamp": stamp.astype(str), "Displacement (V)": x_mm / 10.0,
                  "Displacement (mm)": x_mm}).to_csv(p, index=False)
    out = tmp_path / "s.csv"
    args = ["simulate", "maxwell+gas_spring", "--param", "f_gas=100", "--param", "k_gas=2000",
            "--drive", str(p), "--out", str(out)]
    assert main(args) == 0
    got = pd.read_csv(out)
    assert got["time_s"].iloc[1] == pytest.approx(1 / 300, rel=1e-4)
    assert got["displacement_m"].max() == pytest.approx(49.6e-3, rel=1e-3)   # the mm column
    assert "centred on 31" in capsys.readouterr().err
    assert main([*args, "--mid", "31", "--force"]) == 0
    assert pd.read_csv(out)["displacement_m"].max() == pytest.approx(18.6e-3, rel=1e-3)
    assert "centred" not in capsys.readouterr().err
    # a German export: semicolons, decimal commas
    de = tmp_path / "de.csv"
    de.write_text("Zeit [s];Weg [mm]\n0,000;0,00\n0,001;0,16\n0,002;0,31\n")
    assert main(["simulate", "maxwell", "--drive", str(de), "--out", str(out), "--force"]) == 0
    assert pd.read_csv(out)["displacement_m"].tolist() == pytest.approx([0.0, 1.6e-4, 3.1e-4])
