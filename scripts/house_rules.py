"""Measure the house rules of the package (issues 12 and 26): import cycles, module and function
sizes, private names imported across modules, the top floor, the order of the rooms, and the one
vibration kernel.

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
#: Longest function, in lines from its ``def``, its docstring excluded.
MAX_FUNCTION_LINES = 80
#: Most private names (``_name``, not a module) one module may import from another.
MAX_PRIVATE_IMPORTS = 3
#: The only modules on the package's top floor: entry points and the value type.
TOP_FLOOR = ("__init__", "__main__", "_version", "shaper")
#: The rooms from the ground up (docs/contributing.md draws the map). A module may import its
#: own room and the rooms of lower rank, never a higher one; rooms of one rank may import each
#: other (no module-level cycle is allowed anywhere). The top floor (``shapedesign``,
#: ``__main__``) may import every room.
RANKS = {
    # the ground floor: argument checks, sample grids, output files; and the one vibration
    # formula that the sample-grid split and everything above it evaluates
    "core": 0,
    "sensitivity": 0,
    "_version": 0,
    "shaper": 1,  # the value type
    "library": 2,  # closed-form shapers
    "firmware": 3,  # what each firmware release loads and executes
    "plants": 3,  # models to simulate, python-control interop
    "solvers": 3,  # the cone program and its backends
    "measure": 3,  # spectra and ring-downs in
    "realtime": 3,  # streaming filters and C generation
    "problems": 3,  # shipped problem files (data)
    "spec": 4,  # problem models: pure data, no solver
    "verify": 5,  # the independent checks
    "export": 5,  # file formats
    "design": 6,
    "command": 6,
    "feedforward": 6,
    "plotting": 6,  # figures and their data
    "tuning": 7,
    "batch": 7,
    "cli": 8,  # thin glue over every room
    "web": 8,  # the tuning page, over the same handlers as the command line
}
#: Room imports that break the order, each with the reason it stands: may shrink, never grow.
#: plants -> spec: python-control interop returns spec modes, and a problem's ``plant:`` model
#: becomes its modes through that interop.
RANK_EXCEPTIONS = {("plants", "spec")}
#: Functions whose product of an exponential and a cosine or sine is the vibration kernel: only
#: :mod:`shapedesign.sensitivity` writes them.
KERNEL_ROOM = "sensitivity"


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


def _is_type_checking(test: ast.expr) -> bool:
    """``TYPE_CHECKING`` or ``typing.TYPE_CHECKING``: a block that never runs."""
    if isinstance(test, ast.Attribute):
        return test.attr == "TYPE_CHECKING"
    return isinstance(test, ast.Name) and test.id == "TYPE_CHECKING"


def _executed_nodes(tree: ast.Module):
    """Every node that can run: at module level, in classes and in functions alike, but not in
    the body of an ``if TYPE_CHECKING:`` block (its ``else`` does run)."""
    todo = [tree]
    while todo:
        node = todo.pop()
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            todo.extend(node.orelse)
            continue
        yield node
        todo.extend(ast.iter_child_nodes(node))


def _imported_modules(module: str, is_package: bool, node, mods) -> set[str]:
    """The package modules one import statement names.

    ``import a.b`` names ``a.b``; ``from a import b`` names the submodule ``a.b`` when there is
    one, else the package ``a`` (``b`` is one of its attributes). The parents Python imports
    first, unwritten, are not counted: a child that reads none of its parent's names does not
    care how far the parent's ``__init__`` has run, so a package importing its own submodules is
    no circle; a child reading one of its parent's names (``from .. import name``) is, and counts.
    """
    if isinstance(node, ast.Import):
        return {alias.name for alias in node.names if alias.name in mods}
    base = _resolve(module, is_package, node)
    out = set()
    for alias in node.names:
        sub = f"{base}.{alias.name}"
        out.add(sub if sub in mods else base)
    return out & set(mods)


def _is_dotted_name(text: str) -> bool:
    return all(part.isidentifier() for part in text.split("."))


def _is_import_module(node) -> bool:
    if not (isinstance(node, ast.Call) and node.args):
        return False
    func = node.func
    name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
    return name == "import_module"


def _dynamic_modules(module: str, is_package: bool, call: ast.Call, strings, mods) -> set[str]:
    """The package modules an ``importlib.import_module`` call may load.

    A constant name is resolved (a leading dot against the caller's package). A computed one, as
    in a lazy ``__getattr__`` (``import_module(_LAZY[name])``, ``f"pkg.{name}"``), may be any
    string constant of the calling module after the f-string's fixed head: more than it loads,
    never less.
    """
    arg = call.args[0]
    if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
        names = [arg.value]
    else:
        parts = arg.values if isinstance(arg, ast.JoinedStr) else []
        head = parts[0].value if parts and isinstance(parts[0], ast.Constant) else ""
        names = [head + s for s in strings]
    out = set()
    for name in names:
        level = len(name) - len(name.lstrip("."))
        node = ast.ImportFrom(module=name[level:] or None, names=[], level=level)
        out.add(_resolve(module, is_package, node))
    return out & set(mods)


def import_graph(package: Path = PACKAGE) -> dict[str, set[str]]:
    """``{module: {imported module, ...}}`` over the package's own modules.

    Every import that can run counts, those inside functions too (a lazy import closes a circle
    as surely as one at the top, only later), and ``importlib.import_module`` calls; only those
    under ``if TYPE_CHECKING:`` do not.
    """
    mods = modules(package)
    graph: dict[str, set[str]] = {name: set() for name in mods}
    for name, path in mods.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        is_package = path.name == "__init__.py"
        strings = {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)}
        strings = {s for s in strings if isinstance(s, str) and _is_dotted_name(s)}
        for node in _executed_nodes(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                graph[name] |= _imported_modules(name, is_package, node, mods)
            elif _is_import_module(node):
                graph[name] |= _dynamic_modules(name, is_package, node, strings, mods)
        graph[name].discard(name)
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


def room_cycles(package: Path = PACKAGE) -> list[list[str]]:
    """Import cycles among the package's modules, every import that can run counted."""
    return import_cycles(import_graph(package))


def long_modules(package: Path = PACKAGE, limit: int = MAX_MODULE_LINES):
    """``[(module, lines)]`` of the modules longer than ``limit`` lines."""
    out = []
    for name, path in modules(package).items():
        n = len(path.read_text(encoding="utf-8").splitlines())
        if n > limit:
            out.append((name, n))
    return sorted(out, key=lambda x: -x[1])


def _body_lines(fn) -> int:
    """Lines of ``fn`` from its ``def`` (the signature counts) to its end, less the docstring."""
    lines = fn.end_lineno - fn.lineno + 1
    first = fn.body[0] if fn.body else None
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
        if isinstance(first.value.value, str):
            lines -= first.end_lineno - first.lineno + 1
    return lines


def long_functions(package: Path = PACKAGE, limit: int = MAX_FUNCTION_LINES):
    """``[(module, function, lines)]`` of the functions longer than ``limit`` lines, signature
    included and docstring excluded."""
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
    """``[(module, source, name)]``: private names imported from another module (a private
    module imported by name, ``from pkg import _mod``, counts too)."""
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
                if private:
                    out.append((name, base, alias.name))
    return out


def top_floor(package: Path = PACKAGE) -> list[str]:
    """Modules on the package's top floor beyond :data:`TOP_FLOOR` (should be none)."""
    return sorted(p.stem for p in package.glob("*.py") if p.stem not in TOP_FLOOR)


def room_of(module: str) -> str:
    """The room of a dotted module name: its first part below the package (``""``: top)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] != "__main__" else ""


def rank_violations(package: Path = PACKAGE):
    """``[(module, imported module)]``: imports of a room of higher rank (or of a room that has
    no rank yet), :data:`RANK_EXCEPTIONS` aside."""
    out = []
    for name, imported in import_graph(package).items():
        here = room_of(name)
        if not here:
            continue
        for other in sorted(imported):
            there = room_of(other)
            if there in ("", here) or (here, there) in RANK_EXCEPTIONS:
                if there == "":
                    out.append((name, other))
                continue
            if here not in RANKS or there not in RANKS or RANKS[there] > RANKS[here]:
                out.append((name, other))
    return sorted(out)


def _call_name(node) -> str:
    if not isinstance(node, ast.Call):
        return ""
    func = node.func
    return func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")


def _calls(node, names) -> bool:
    return any(_call_name(n) in names for n in ast.walk(node))


def kernel_copies(package: Path = PACKAGE):
    """``[(module, line)]``: a product of an exponential and a cosine or sine outside
    :data:`KERNEL_ROOM` — the residual-vibration kernel written by hand. A name assigned from an
    exponential in the same function counts as one (``decay = exp(...); decay * cos(...)``)."""
    out = []
    for name, path in modules(package).items():
        if room_of(name) == KERNEL_ROOM:
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        scopes = [n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.Lambda))]
        for scope in [tree, *scopes]:
            decays = {
                t.id
                for n in ast.walk(scope)
                if isinstance(n, ast.Assign) and _calls(n.value, {"exp"})
                for t in n.targets
                if isinstance(t, ast.Name)
            }

            def exponential(node, decays=decays):
                names = {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}
                return _calls(node, {"exp"}) or bool(names & decays)

            for n in ast.walk(scope):
                if isinstance(n, ast.BinOp) and isinstance(n.op, ast.Mult):
                    pair = (n.left, n.right)
                    for a, b in (pair, pair[::-1]):
                        if exponential(a) and _calls(b, {"cos", "sin"}):
                            out.append((name, n.lineno))
                            break
    return sorted(set(out))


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
    extra = top_floor()
    print(f"top-floor modules beyond {', '.join(TOP_FLOOR)}: {len(extra)}")
    for stem in extra:
        print(f"  {stem}")
    ranks = rank_violations()
    print(f"imports of a higher room: {len(ranks)}")
    for mod, other in ranks:
        print(f"  {mod} -> {other}")
    copies = kernel_copies()
    print(f"vibration kernels written outside {KERNEL_ROOM}/: {len(copies)}")
    for mod, line in copies:
        print(f"  {mod}:{line}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
