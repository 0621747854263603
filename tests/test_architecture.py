"""The layout is the architecture: no import cycle among the project's modules, and only the
command line (cosim/cli/) parses arguments, so no library module imports it."""
from __future__ import annotations

import ast
from pathlib import Path

from conftest import ROOT

PACKAGES = ("cosim", "ism_controller", "plant_models", "fmu_build")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path, module: str) -> set[str]:
    """Project modules that ``module`` imports at module level or inside functions."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            found.add(target)
            found.update(f"{target}.{a.name}" for a in node.names)
    return {m for m in found if m.split(".")[0] in PACKAGES}


def _graph() -> dict[str, set[str]]:
    files = {_module_name(p): p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")}
    graph = {}
    for module, path in files.items():
        # an import of a name inside a module counts as an import of that module
        graph[module] = {m if m in files else m.rpartition(".")[0]
                         for m in _imports(path, module)} & files.keys() - {module}
    return graph


def test_no_library_module_imports_the_command_line():
    offenders = sorted(m for m, deps in _graph().items()
                       if not m.startswith("cosim.cli") and m != "cosim.__main__"
                       and any(d == "cosim.cli" or d.startswith("cosim.cli.") for d in deps))
    assert offenders == []


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    # A module's import of its own ancestor package (``from . import x`` runs the package's
    # __init__) is not a cycle of roles: the package only re-exports its modules.
    graph = {m: {d for d in deps if not m.startswith(d + ".")} for m, deps in graph.items()}
    state: dict[str, int] = {}
    cycles = []

    def visit(node, stack):
        state[node] = 1
        stack.append(node)
        for d in sorted(graph[node]):
            if state.get(d) == 1:
                cycles.append(stack[stack.index(d):] + [d])
            elif d not in state:
                visit(d, stack)
        stack.pop()
        state[node] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [])
    return cycles


def test_no_import_cycle_among_the_project_modules():
    assert _cycles(_graph()) == []


def test_the_cycle_check_sees_a_cycle(tmp_path, monkeypatch):
    """The checker itself, on a small tree: two modules importing each other are a cycle."""
    pkg = tmp_path / "cosim"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from . import b\n")
    (pkg / "b.py").write_text("from .a import x\n")
    module = __import__(__name__)
    monkeypatch.setattr(module, "ROOT", tmp_path)
    monkeypatch.setattr(module, "PACKAGES", ("cosim",))
    assert _cycles(_graph()) == [["cosim.a", "cosim.b", "cosim.a"]]
