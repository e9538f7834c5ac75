"""Measure the house rules of the package (issue 12): import cycles, module and function sizes,
private names imported across modules.

Run ``python scripts/house_rules.py`` for a report; ``tests/test_house_rules.py`` asserts the
limits so they stay true.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "shapedesign"

#: Longest module, in lines.
MAX_MODULE_LINES = 500
#: Longest function body, in lines, its docstring excluded.
MAX_FUNCTION_LINES = 80
#: Most private names (``_name``, not a module) one module may import from another.
MAX_PRIVATE_IMPORTS = 3


def modules(package: Path = PACKAGE) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` file of the package."""
    out = {}
    for path in sorted(package.rglob("*.py")):
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = module.split(".")
    if not is_package:
        base = base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def import_graph(package: Path = PACKAGE, top_level_only: bool = True):
    """``{module: {imported module, ...}}`` over the package's own modules.

    With ``top_level_only`` only imports executed when the module is imported count (not those
    inside functions, nor under ``if TYPE_CHECKING``): the ones that can form a cycle at import.
    """
    mods = modules(package)
    graph: dict[str, set[str]] = {name: set() for name in mods}
    for name, path in mods.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        nodes = tree.body if top_level_only else list(ast.walk(tree))
        for node in nodes:
            targets = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = _resolve(name, path.name == "__init__.py", node)
                targets = [base] + [f"{base}.{alias.name}" for alias in node.names]
            for target in targets:
                if target in mods and target != name:
                    graph[name].add(target)
    return graph


def import_cycles(graph) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    sys.setrecursionlimit(10_000)
    for v in graph:
        if v not in index:
            visit(v)
    return out


def _is_parent_package_edge(a: str, b: str) -> bool:
    """A package's ``__init__`` importing its own submodules (and they its siblings) is how a
    package exports names, not a cycle between rooms."""
    return b.startswith(a + ".") or a.startswith(b + ".")


def room_cycles(package: Path = PACKAGE) -> list[list[str]]:
    """Import cycles, ignoring the edges between a package and its own submodules."""
    graph = import_graph(package)
    trimmed = {v: {w for w in ws if not _is_parent_package_edge(v, w)} for v, ws in graph.items()}
    return import_cycles(trimmed)


def long_modules(package: Path = PACKAGE, limit: int = MAX_MODULE_LINES):
    """``[(module, lines)]`` of the modules longer than ``limit`` lines."""
    out = []
    for name, path in modules(package).items():
        n = len(path.read_text(encoding="utf-8").splitlines())
        if n > limit:
            out.append((name, n))
    return sorted(out, key=lambda x: -x[1])


def _body_lines(fn) -> int:
    body = fn.body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        if isinstance(body[0].value.value, str):
            body = body[1:]
    if not body:
        return 0
    return body[-1].end_lineno - body[0].lineno + 1


def long_functions(package: Path = PACKAGE, limit: int = MAX_FUNCTION_LINES):
    """``[(module, function, body lines)]`` of the functions whose body (docstring excluded)
    is longer than ``limit`` lines."""
    out = []
    for name, path in modules(package).items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = _body_lines(node)
                if n > limit:
                    out.append((name, node.name, n))
    return sorted(out, key=lambda x: -x[2])


def private_imports(package: Path = PACKAGE):
    """``[(module, source, name)]``: private names (not modules) imported from another module."""
    mods = modules(package)
    out = []
    for name, path in mods.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if not isinstance(node, ast.ImportFrom):
                continue
            base = _resolve(name, path.name == "__init__.py", node)
            if base not in mods:
                continue
            for alias in node.names:
                private = alias.name.startswith("_") and not alias.name.startswith("__")
                if private and f"{base}.{alias.name}" not in mods:
                    out.append((name, base, alias.name))
    return out


def main() -> int:
    cycles = room_cycles()
    print(f"import cycles: {len(cycles)}")
    for c in cycles:
        print("  " + " -> ".join(c))
    longm = long_modules()
    print(f"modules over {MAX_MODULE_LINES} lines: {len(longm)}")
    for name, n in longm:
        print(f"  {name}: {n}")
    longf = long_functions()
    print(f"function bodies over {MAX_FUNCTION_LINES} lines: {len(longf)}")
    for mod, fn, n in longf:
        print(f"  {mod}.{fn}: {n}")
    priv = private_imports()
    print(f"private names imported across modules: {len(priv)}")
    for mod, src, nm in priv:
        print(f"  {mod} <- {src}.{nm}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
