"""The layering is a checked contract (import-linter: cli -> acceptance, vehicle -> fitting ->
bench -> models -> common) and the code passes ruff; both configured in pyproject.toml.
Skipped (not failed) where the tools are not installed."""
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _tool(name):
    exe = shutil.which(name) or str(Path(sys.executable).with_name(name))
    if not Path(exe).exists():
        pytest.skip(f"{name} is not installed")
    return exe


def test_import_layers_are_kept():
    r = subprocess.run([_tool("lint-imports")], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "0 broken" in r.stdout


def test_ruff_finds_nothing():
    r = subprocess.run([_tool("ruff"), "check", "src", "tests", "benchmarks"],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


# issue 39, point 2: small rooms, measured as a newcomer would (an AST scan of src/)
MAX_FUNCTION_LINES = 120      # outside numba-compiled code
MAX_CLASS_LINES = 400
MAX_PARAMETERS = 8            # beyond it, a parameter object
MAX_SEARCH_MODULE_LINES = 600  # each module of the diagnosis search


def _compiled(node):
    import ast
    return any("jit" in ast.unparse(d) for d in node.decorator_list)


def _scan():
    import ast
    for path in sorted((ROOT / "src").rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            yield path.relative_to(ROOT), node


def test_functions_and_classes_are_small():
    import ast
    long_f, long_c, many = [], [], []
    for path, node in _scan():
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and not _compiled(node):
            n = node.end_lineno - node.lineno + 1
            if n > MAX_FUNCTION_LINES:
                long_f.append(f"{path}:{node.lineno} {node.name} ({n} lines)")
            a = node.args
            names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
            if names and names[0] in ("self", "cls"):
                names = names[1:]
            if len(names) > MAX_PARAMETERS:
                many.append(f"{path}:{node.lineno} {node.name} ({len(names)} parameters)")
        elif isinstance(node, ast.ClassDef):
            n = node.end_lineno - node.lineno + 1
            if n > MAX_CLASS_LINES:
                long_c.append(f"{path}:{node.lineno} {node.name} ({n} lines)")
    assert not long_f, "functions over 120 lines: " + "; ".join(long_f)
    assert not long_c, "classes over 400 lines: " + "; ".join(long_c)
    assert not many, "functions over 8 parameters: " + "; ".join(many)


def test_the_diagnosis_search_modules_are_small():
    big = [f"{p.name} ({n} lines)" for p in sorted(
        (ROOT / "src" / "dampfit" / "fitting" / "diagnosis").glob("*.py"))
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_SEARCH_MODULE_LINES]
    assert not big, "diagnosis modules over 600 lines: " + "; ".join(big)
