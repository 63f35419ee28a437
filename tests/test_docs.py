"""Every public function, class, method and property of dampfit.models, bench, common,
fitting, acceptance, vehicle and cli has a docstring, and in common, fitting, acceptance,
vehicle and cli every public function that takes arguments documents them in a numpydoc
``Parameters`` section (read from the source with ast: nothing is imported, so the check
costs nothing)."""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CHECKED = ("models", "bench", "common", "fitting", "acceptance", "vehicle", "cli")
# the packages whose functions also document their arguments (numpydoc ``Parameters``)
WITH_PARAMETERS = ("common", "fitting", "acceptance", "vehicle", "cli")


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


def missing_parameters(source: str, where: str = "") -> list[str]:
    """Public functions and methods (of public classes) that take arguments besides
    ``self``/``cls`` but whose docstring has no numpydoc ``Parameters`` section.  Properties
    take none; a command group's ``register(sub)`` is one line by convention."""
    out: list[str] = []

    def visit(body, prefix: str) -> None:
        for node in body:
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                continue
            if node.name.startswith("_"):
                continue
            if isinstance(node, ast.ClassDef):
                visit(node.body, f"{prefix}{node.name}.")
                continue
            a = node.args
            names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs
                     if x.arg not in ("self", "cls")]
            names += [x.arg for x in (a.vararg, a.kwarg) if x is not None]
            prop = any(isinstance(d, ast.Name) and d.id == "property"
                       for d in node.decorator_list)
            if not names or prop or node.name == "register":
                continue
            doc = ast.get_docstring(node) or ""
            if "\nParameters\n---" not in "\n" + doc:
                out.append(f"{where}:{node.lineno}: {prefix}{node.name}")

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


def test_the_checker_finds_undocumented_parameters():
    src = '''
def documented(x):
    """Yes.

    Parameters
    ----------
    x : float
        A length [m].
    """
def bare(x):
    """No section."""
def no_args():
    """Nothing to document."""
def register(sub):
    """One line."""
class Thing:
    """A thing."""
    def method(self, y):
        """No section."""
    @property
    def size(self):
        """Its size."""
    def _private(self, z):
        """Not public."""
'''
    assert missing_parameters(src, "m.py") == ["m.py:10: bare", "m.py:18: Thing.method"]


def test_every_public_callable_has_a_docstring():
    files = [p for name in CHECKED for p in package_files(name)]
    assert len(files) > 55  # the packages were found
    missing = [m for p in files
               for m in missing_docstrings(p.read_text(), str(p.relative_to(ROOT)))]
    assert not missing, f"{len(missing)} public callables without a docstring:\n" + \
        "\n".join(missing)


def test_common_fitting_acceptance_vehicle_cli_document_their_parameters():
    files = [p for name in WITH_PARAMETERS for p in package_files(name)]
    assert len(files) > 40  # the packages were found
    missing = [m for p in files
               for m in missing_parameters(p.read_text(), str(p.relative_to(ROOT)))]
    assert not missing, f"{len(missing)} public functions without a Parameters section:\n" + \
        "\n".join(missing)


def test_the_module_map_is_the_tree():
    """docs/development.md's module map names every module of src/dampfit under its package,
    and no module that is not there (issue 39, point 5)."""
    import re

    root = Path(__file__).resolve().parents[1]
    text = (root / "docs" / "development.md").read_text(encoding="utf-8")
    block = text[text.index("```\nsrc/dampfit/"):]
    block = block[:block.index("```", 4)]
    entries, cur = {}, None
    for line in block.splitlines()[2:]:
        m = re.match(r"^  ([a-z_/]+/)\s+(.*)$", line)
        if m:
            cur = m.group(1).rstrip("/")
            entries[cur] = m.group(2)
        elif line.startswith("   ") and cur:
            entries[cur] += " " + line.strip()
        elif not line.startswith(" "):
            cur = None
    src = root / "src" / "dampfit"
    for pkg, words in entries.items():
        if pkg == "datasets":
            continue
        named = set(re.findall(r"(?<![\w.`/])([a-z_][a-z0-9_]*)(?=[\s,;(]|$)",
                               re.sub(r"\([^()]*\)", " ", words)))
        have = {p.stem for p in (src / pkg).glob("*.py") if p.stem != "__init__"}
        assert have <= named, f"{pkg}: not in the map: {sorted(have - named)}"
        listed = {w for w in named if (src / pkg / f"{w}.py").exists() or
                  (src / pkg / w).is_dir()}
        stray = {w for w in named - listed if re.fullmatch(r"[a-z]+(_[a-z]+)*", w) and
                 w not in ENGLISH}
        assert not stray, f"{pkg}: the map names modules that are not there: {sorted(stray)}"
    assert set(entries) >= {p.relative_to(src).as_posix() for p in src.rglob("*")
                            if p.is_dir() and (p / "__init__.py").exists()}


# words of the map's prose between the module names
ENGLISH = {"and", "its", "one", "module", "per", "command", "group", "stages", "every",
           "decision", "their", "table", "the", "a", "of", "shared", "flags", "entry",
           "point", "presets"}
