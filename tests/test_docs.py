"""Every public function, class, method and property of dampfit.models and dampfit.bench has a
docstring (read from the source with ast: nothing is imported, so the check costs nothing)."""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CHECKED = ("models", "bench")


def missing_docstrings(source: str, where: str = "") -> list[str]:
    """Public callables of one module without a docstring: module-level functions and classes
    whose name does not start with an underscore, and the public methods (properties
    included) of public classes, nested classes too.  Functions defined inside functions are
    not part of an interface and are not counted."""
    out: list[str] = []

    def visit(body, prefix: str) -> None:
        for node in body:
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                continue
            if node.name.startswith("_"):
                continue
            if ast.get_docstring(node) is None:
                out.append(f"{where}:{node.lineno}: {prefix}{node.name}")
            if isinstance(node, ast.ClassDef):
                visit(node.body, f"{prefix}{node.name}.")

    visit(ast.parse(source).body, "")
    return out


def package_files(name: str) -> list[Path]:
    base = ROOT / "src" / "dampfit" / name
    return [p for p in sorted(base.rglob("*.py"))
            if not any(part.startswith("_") and part not in ("__init__.py", "__main__.py")
                       for part in p.relative_to(base).parts)]


def test_the_checker_finds_what_has_no_docstring():
    src = '''
def documented():
    """Yes."""
def bare(): pass
def _private(): pass
class Thing:
    """A thing."""
    def method(self): pass
    @property
    def size(self):
        """Its size."""
    def __len__(self): return 0
class _Hidden:
    def method(self): pass
'''
    assert missing_docstrings(src, "m.py") == ["m.py:4: bare", "m.py:8: Thing.method"]


def test_models_and_bench_have_a_docstring_on_every_public_callable():
    files = [p for name in CHECKED for p in package_files(name)]
    assert len(files) > 30  # the packages were found
    missing = [m for p in files
               for m in missing_docstrings(p.read_text(), str(p.relative_to(ROOT)))]
    assert not missing, f"{len(missing)} public callables without a docstring:\n" + \
        "\n".join(missing)
