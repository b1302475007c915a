"""The shape of the code: no import circle in adaptix/ and plugins/, and only the command line
imports the command line (docs/architecture.md).

The graph is read from the source with :mod:`ast`, so it holds every import that runs, including those
inside functions: a circle closed by a late import is a circle all the same. Imports under
``if TYPE_CHECKING:`` never run and are left out (a type annotation may name a module above).
"""

from __future__ import annotations

import ast
import importlib.util
from importlib.metadata import packages_distributions
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SOURCE_FOLDERS = (ROOT / "adaptix", ROOT / "plugins")


def _packages() -> dict[str, Path]:
    """``{top-level package: its folder}`` for the packages of the adaptix distributions whose
    source is under adaptix/ or plugins/ (found where the install says they are)."""
    out = {}
    for name, dists in packages_distributions().items():
        if not any(d.replace("_", "-").startswith("adaptix") for d in dists):
            continue
        spec = importlib.util.find_spec(name)
        for folder in (spec.submodule_search_locations or []) if spec else []:
            folder = Path(folder).resolve()
            if any(folder.is_relative_to(root) for root in SOURCE_FOLDERS):
                out[name] = folder
    return out


def _modules(packages: dict[str, Path]) -> dict[str, Path]:
    """``{dotted module name: file}`` of every .py file of ``packages``."""
    out = {}
    for package, folder in packages.items():
        for path in folder.rglob("*.py"):
            parts = path.relative_to(folder).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join((package, *parts))] = path
    return out


def _runtime_nodes(tree: ast.AST):
    """Every node of ``tree`` except the bodies of ``if TYPE_CHECKING:`` (or ``typing.TYPE_CHECKING``)."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and ast.unparse(child.test) in ("TYPE_CHECKING", "typing.TYPE_CHECKING"):
                stack.extend(child.orelse)
            else:
                stack.append(child)


def _imported(module: str, path: Path, known: set[str]) -> set[str]:
    """The modules of ``known`` that ``module`` imports anywhere in its file. ``from A import b``
    counts as importing ``A.b`` when that is a module, else ``A``."""
    is_package = path.name == "__init__.py"
    out = set()
    for node in _runtime_nodes(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")
                base = base[:len(base) - node.level + (1 if is_package else 0)]
                stem = ".".join([*base, *([node.module] if node.module else [])])
            else:
                stem = node.module
            targets = [f"{stem}.{alias.name}" if f"{stem}.{alias.name}" in known else stem
                       for alias in node.names]
        else:
            continue
        for target in targets:
            while target and target not in known:  # ``import a.b.c`` of a name inside a module
                target = target.rpartition(".")[0]
            if target and target != module:
                out.add(target)
    return out


def import_graph() -> dict[str, set[str]]:
    modules = _modules(_packages())
    return {name: _imported(name, path, set(modules)) for name, path in modules.items()}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle as ``[a, b, ..., a]``, or None (depth-first search, three colours)."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for target in sorted(graph.get(node, ())):
            if state.get(target) == 1:
                return path[path.index(target):] + [target]
            if target not in state:
                found = visit(target)
                if found:
                    return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def is_command_line(module: str) -> bool:
    return module == "adaptix.__main__" or module == "adaptix.cli" or module.startswith("adaptix.cli.")


def test_the_graph_holds_every_package_and_late_imports():
    graph = import_graph()
    assert {"adaptix.hooks", "adaptix.cli", "adaptix_uped.plant", "adaptix_gaits.trot"} <= set(graph)
    assert "adaptix.cli" in graph["adaptix.__main__"]
    # a function-level import counts: the CLI's commands import their machinery inside main()
    assert "adaptix.cli.common" in graph["adaptix.cli.run"]


def test_type_checking_imports_are_left_out(tmp_path):
    path = tmp_path / "m.py"
    path.write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from p import a\nelse:\n"
                    "    from p import b\ndef f():\n    import p.c\n")
    assert _imported("p.m", path, {"p", "p.a", "p.b", "p.c", "p.m"}) == {"p.b", "p.c"}


def test_find_cycle_reports_the_circle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) is None


def test_no_import_circle():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import circle: " + " -> ".join(cycle)


def test_only_the_command_line_imports_the_command_line():
    reaching = sorted(f"{module} imports {target}" for module, targets in import_graph().items()
                      if not is_command_line(module) for target in targets if is_command_line(target))
    assert not reaching, "\n".join(reaching)


#: What each layer may not import: the one-way order of docs/architecture.md (the interfaces at the
#: bottom, the run machinery and the simulation helpers on them, then experiments, real robots, the
#: dashboard and the command line).
_MACHINERY_AND_ABOVE = ("adaptix.runs", "adaptix.experiments", "adaptix.rt", "adaptix.dashboard", "adaptix.cli")
ABOVE = {
    **{interface: _MACHINERY_AND_ABOVE for interface in (
        "adaptix.hooks", "adaptix.plant", "adaptix.parameters", "adaptix.records", "adaptix.metrics",
        "adaptix.registry", "adaptix.sim")},
    "adaptix.runs": _MACHINERY_AND_ABOVE[1:],
}


def _within(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def test_no_layer_reaches_up():
    reaching = sorted(f"{module} imports {target}" for module, targets in import_graph().items()
                      for layer, above in ABOVE.items() if _within(module, layer)
                      for target in targets if any(_within(target, a) for a in above))
    assert not reaching, "\n".join(reaching)



def test_at_most_twelve_modules_at_the_top_level():
    """adaptix/'s top level reads like the architecture: the interfaces and registry; the rest lives in
    subpackages named by their job (docs/architecture.md), old paths served by adaptix/_moved.py."""
    top = sorted(p.name for p in (ROOT / "adaptix").glob("*.py"))
    assert len(top) <= 12, top
