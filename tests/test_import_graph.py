"""No import circle anywhere in src/ (issue 39, point 3): every import of every module, the
ones inside functions too (a lazy import is a circle that only waits to bite), as a directed
graph between dampfit's modules; its strongly connected components must all be single
modules.  import-linter checks the layers between packages; this checks inside them."""
import ast
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"


def modules() -> dict[str, Path]:
    out = {}
    for p in SRC.rglob("*.py"):
        name = ".".join(p.relative_to(SRC).with_suffix("").parts)
        out[name.removesuffix(".__init__")] = p
    return out


def targets(mods, cur, node) -> set[str]:
    """The dampfit modules an import statement of module ``cur`` names (a name imported
    from a package is its submodule when there is one)."""
    names = []
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
    else:
        base = node.module or ""
        if node.level:
            parts = cur.split(".")
            pkg = parts if mods[cur].name == "__init__.py" else parts[:-1]
            pkg = pkg[:len(pkg) - node.level + 1]
            base = ".".join(pkg + ([base] if base else []))
        names = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
    out = set()
    for n in names:
        while n and n not in mods:
            n = n.rpartition(".")[0]
        if n.startswith("dampfit") and n != cur:
            out.add(n)
    return out


def circles(graph) -> list[list[str]]:
    sys.setrecursionlimit(max(10000, sys.getrecursionlimit()))
    index, low, stack, on, found, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return found


def test_no_module_of_dampfit_imports_itself_through_others():
    mods = modules()
    graph = {m: set() for m in mods}
    for m, p in mods.items():
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                graph[m] |= targets(mods, m, node)
    assert len(mods) > 100
    assert circles(graph) == []


def test_the_check_finds_a_circle():
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert circles({"a": {"b"}, "b": set()}) == []


def test_no_two_modules_share_a_name():
    """Two modules of one name in different packages (a ``result`` here and a ``result``
    there) are confused in imports and in the docs: every module's name is unique."""
    by_name: dict[str, list[str]] = {}
    for m, path in modules().items():
        if path.name != "__init__.py":   # a package and the command group named after it
            by_name.setdefault(m.rsplit(".", 1)[-1], []).append(m)
    shared = {k: v for k, v in by_name.items() if len(v) > 1}
    assert not shared, shared
