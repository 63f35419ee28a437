"""The test configuration: dampfit's own warnings are errors (pyproject.toml filterwarnings),
markers are declared (--strict-markers)."""
import warnings

import pytest

from dampfit.common.warnings import DampfitWarning

from tests.helpers import ROOT


def test_a_dampfit_warning_is_an_error_in_the_tests():
    with pytest.raises(DampfitWarning, match="a test"):
        warnings.warn("a test", DampfitWarning, stacklevel=1)
    with pytest.warns(DampfitWarning, match="expected"):  # where a test provokes one on purpose
        warnings.warn("expected", DampfitWarning, stacklevel=1)
    assert issubclass(DampfitWarning, UserWarning)


def test_markers_are_strict_and_every_one_used_is_declared():
    """--strict-markers makes a misspelt marker an error at collection; and every marker the
    tests and benchmarks use is declared (or one of pytest's own)."""
    import re
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib

    ini = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    assert "--strict-markers" in ini["addopts"].split()
    assert "error::dampfit.common.warnings.DampfitWarning" in ini["filterwarnings"]
    declared = {m.split(":")[0].strip() for m in ini["markers"]}
    builtin = {"parametrize", "skip", "skipif", "xfail", "usefixtures", "filterwarnings"}
    used = set()
    for f in [*(ROOT / "tests").rglob("*.py"), *(ROOT / "benchmarks").rglob("*.py")]:
        used |= set(re.findall(r"pytest\.mark\.(\w+)", f.read_text()))
    assert "slow" in used and used - builtin <= declared, used - builtin - declared
