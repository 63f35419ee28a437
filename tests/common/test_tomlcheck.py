"""The one TOML reader and number check (dampfit.common.tomlcheck), and the files that use
it: a plan, a specification and a vehicle file refuse the same bad values with the same
words."""
import math

import pytest

from dampfit.common import tomlcheck as T


class Bad(Exception):
    pass


@pytest.mark.parametrize("value, rule, says", [
    (True, {}, "true (a boolean): expected a number"),
    ("3", {}, "'3': expected a number"),
    ([1, 2], {}, "an array of 2: expected a number"),
    ({"a": 1}, {}, "a table: expected a number"),
    (math.nan, {}, "nan: expected a finite number"),
    (math.inf, {}, "inf: expected a finite number"),
    (2.5, {"integer": True}, "2.5: expected a whole number"),
    (0, {"positive": True}, "0: must be positive"),
    (-1, {"nonnegative": True}, "-1: must not be negative"),
    (-300, {"above": -273.15}, "-300: must be above -273.15"),
    (5e4, {"maximum": 2e4, "beyond": "beyond any damper test"},
     "50000.0: more than 20000, beyond any damper test"),
])
def test_number_refuses_with_the_key_the_value_and_the_rule(value, rule, says):
    with pytest.raises(Bad) as e:
        T.number(value, "f.toml: [point]", "velocity_mms", Bad, **rule)
    assert str(e.value) == f"f.toml: [point]: velocity_mms = {says}"


def test_number_accepts_and_converts():
    assert T.number(3, "w", "k", Bad) == 3.0 and isinstance(T.number(3, "w", "k", Bad), float)
    assert T.number(3.0, "w", "k", Bad, integer=True) == 3
    assert isinstance(T.number(3.0, "w", "k", Bad, integer=True), int)
    assert T.number(0, "w", "k", Bad, nonnegative=True) == 0.0


def test_read_names_the_file(tmp_path):
    with pytest.raises(Bad, match="no such plan file"):
        T.read(tmp_path / "none.toml", Bad, "plan file")
    (tmp_path / "latin1.toml").write_bytes("name = 'M\xfcller'".encode("latin-1"))
    with pytest.raises(Bad, match=r"latin1\.toml: not a UTF-8 text file"):
        T.read(tmp_path / "latin1.toml", Bad)
    (tmp_path / "bad.toml").write_text("a = = 1\n")
    with pytest.raises(Bad, match=r"bad.toml: not valid TOML \("):
        T.read(tmp_path / "bad.toml", Bad)
    (tmp_path / "deep.toml").write_text("a = " + "[" * 100_000 + "]" * 100_000 + "\n")
    with pytest.raises(Bad, match=r"deep\.toml: arrays or tables nested too deeply"):
        T.read(tmp_path / "deep.toml", Bad)
    (tmp_path / "ok.toml").write_text("[plan]\nname = 'x'\n")
    assert T.read(tmp_path / "ok.toml", Bad) == {"plan": {"name": "x"}}


def test_check_keys_lists_the_allowed():
    with pytest.raises(Bad, match=r"w: unknown key 'mas' \(units in the name\); keys: mass_kg"):
        T.check_keys({"mas": 1}, {"mass_kg"}, "w", Bad, hint="units in the name")
    T.check_keys({"mass_kg": 1}, {"mass_kg"}, "w", Bad)


def test_a_vehicle_file_with_nan_is_one_line_not_a_linalg_traceback(tmp_path, capsys):
    """A vehicle file's NaN used to reach the eigenvalue solver (LinAlgError traceback)."""
    from importlib.resources import files

    from dampfit.cli.main import main

    text = files("dampfit.vehicle").joinpath("presets", "coach-003.toml").read_text("utf-8")
    key = next(line.split("=")[0].strip() for line in text.splitlines()
               if line.strip().endswith(tuple("0123456789")) and "=" in line
               and not line.strip().startswith(("#", "name", "source")))
    lines = [(line.split("=")[0] + "= nan") if line.split("=")[0].strip() == key else line
             for line in text.splitlines()]
    veh = tmp_path / "nan.toml"
    veh.write_text("\n".join(lines) + "\n")
    code = main(["vehicle", "none", "--vehicle", str(veh), "--speeds", "20:40:10"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert f"{key} = nan: expected a finite number" in err and str(veh) in err


def test_a_plan_file_with_inf_names_test_and_key(tmp_path):
    from dampfit.bench.planfile import PlanFileError, load_plan

    p = tmp_path / "p.toml"
    p.write_text("[plan]\nname = 'p'\n[[test]]\nname = 'a'\namplitude_mm = inf\n"
                 "frequency_hz = 1\n")
    with pytest.raises(PlanFileError, match=r"test 1 \('a'\): amplitude_mm = inf: expected a "
                                            "finite number"):
        load_plan(p)
