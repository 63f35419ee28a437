"""The docstrings' examples run (issue 39, point 5): every ``>>>`` example in src/dampfit,
found by doctest in every module and run as written; at least ten public functions and
classes carry one.  And the README's "Use it from Python" block runs as it stands."""
import doctest
import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"


def module_names():
    for p in sorted((SRC / "dampfit").rglob("*.py")):
        name = ".".join(p.relative_to(SRC).with_suffix("").parts).removesuffix(".__init__")
        if name.endswith("__main__"):
            continue
        yield name


def examples():
    finder = doctest.DocTestFinder(exclude_empty=True)
    out = []
    for name in module_names():
        mod = importlib.import_module(name)
        for t in finder.find(mod, name):
            if t.examples and t.name.startswith(name):
                out.append(t)
    return out


EXAMPLES = examples()


def test_ten_public_objects_or_more_show_how_they_are_used():
    public = {t.name for t in EXAMPLES if not t.name.rsplit(".", 1)[-1].startswith("_")}
    assert len(public) >= 10, sorted(public)


@pytest.mark.parametrize("test", EXAMPLES, ids=[t.name for t in EXAMPLES])
def test_an_example_runs_as_written(test):
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    runner.run(test)
    res = runner.summarize(verbose=False)
    assert res.failed == 0, f"{test.name}: {res.failed} of {res.attempted} failed"


def test_the_readme_s_python_example_runs(tmp_path, monkeypatch):
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(r"## Use it from Python\n.*?```python\n(.*?)```", text, re.S)
    assert m, "README.md has no 'Use it from Python' section with a python block"
    monkeypatch.chdir(tmp_path)
    exec(compile(m.group(1), "README.md", "exec"), {})
    assert (tmp_path / "yaw-damper.json").exists() and (tmp_path / "yaw-damper.dpr").exists()
