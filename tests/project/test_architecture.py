"""The layout is the architecture: no import cycle among the project's modules nor among its
packages, ``cosim``'s layers import only the layers below them, the build tool (fmu_build) is
imported by no runtime package, and only the command line (cosim/cli/) parses arguments, so no
library module imports it."""
from __future__ import annotations

import ast
from pathlib import Path

from conftest import ROOT

PACKAGES = ("cosim", "ism_controller", "plant_models", "fmu_build")

#: cosim's layers and the layers each may import (besides itself); the command line may import
#: every one.  ``cosim`` itself (its __init__ re-exports the public names) and ``cosim.__main__``
#: are the package's front door, outside the layers.
LAYERS = {
    "cosim.engine": set(),
    "cosim.experiments": {"cosim.engine"},
    "cosim.studies": {"cosim.engine", "cosim.experiments"},
    "cosim.importers": {"cosim.engine", "cosim.experiments"},
    "cosim.cli": {"cosim.engine", "cosim.experiments", "cosim.studies", "cosim.importers"},
}
FRONT_DOOR = ("cosim", "cosim.__main__")
#: the runtime: what the wheel ships, which must run without the build tool
RUNTIME = ("cosim", "ism_controller", "plant_models")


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


def _package(module: str) -> str:
    """The unit of the package-level checks: a layer of cosim, else the top-level package."""
    parts = module.split(".")
    if parts[0] == "cosim" and module not in FRONT_DOOR:
        return ".".join(parts[:2])
    return parts[0]


def _package_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    packages: dict[str, set[str]] = {}
    for module, deps in graph.items():
        packages.setdefault(_package(module), set()).update(_package(d) for d in deps)
    return {p: deps - {p} for p, deps in packages.items()}


def _layer_violations(graph: dict[str, set[str]]) -> list[str]:
    found = []
    for module, deps in sorted(graph.items()):
        if not module.startswith("cosim") or module in FRONT_DOOR:
            continue
        layer = _package(module)
        if layer not in LAYERS:
            found.append(f"{module} is in no layer of cosim ({', '.join(LAYERS)})")
            continue
        for d in sorted(deps):
            target = _package(d)
            if d.startswith("cosim") and target != layer and target not in LAYERS[layer]:
                found.append(f"{module} imports {d}")
    return found


def test_every_cosim_module_is_in_a_layer_and_imports_only_the_layers_below():
    assert _layer_violations(_graph()) == []


def test_no_import_cycle_among_the_packages():
    assert _cycles(_package_graph(_graph())) == []


def test_the_runtime_does_not_import_the_build_tool():
    """fmu_build may use cosim (the table reader, the native stepper's sources), never the
    other way round: the wheel does not ship fmu_build."""
    offenders = sorted(f"{m} imports {d}" for m, deps in _graph().items()
                       if _package(m).split(".")[0] in RUNTIME
                       for d in deps if d.split(".")[0] == "fmu_build")
    assert offenders == []


def test_the_layer_check_sees_an_upward_import_and_a_module_outside_the_layers(tmp_path,
                                                                              monkeypatch):
    """The checker itself, on a small tree: the engine importing an experiment, a package cycle
    between two layers, and a module beside the layers."""
    for folder in ("cosim", "cosim/engine", "cosim/experiments"):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "__init__.py").write_text("")
    (tmp_path / "cosim" / "engine" / "master.py").write_text("from ..experiments import metrics\n")
    (tmp_path / "cosim" / "experiments" / "metrics.py").write_text("from ..engine import fmus\n")
    (tmp_path / "cosim" / "engine" / "fmus.py").write_text("")
    (tmp_path / "cosim" / "stray.py").write_text("")
    module = __import__(__name__)
    monkeypatch.setattr(module, "ROOT", tmp_path)
    monkeypatch.setattr(module, "PACKAGES", ("cosim",))
    graph = _graph()
    assert _layer_violations(graph) == [
        "cosim.engine.master imports cosim.experiments",  # the package's __init__ runs too
        "cosim.engine.master imports cosim.experiments.metrics",
        f"cosim.stray is in no layer of cosim ({', '.join(LAYERS)})"]
    assert _cycles(_package_graph(graph)) == [["cosim.engine", "cosim.experiments", "cosim.engine"]]


#: tests/<folder>/ -> what its tests cover; the folders mirror the packages and the FMUs
TEST_FOLDERS = {"fmus": "the C FMUs, one file per contract of the FMI interface",
                "paths": "the path feature: geometry, documents, C modules, FMUs, CLI, planner",
                "ism_controller": "the design math and the Python references of the control laws",
                "plant_models": "the plant: its physics in the FMU against the Python reference",
                "cosim": "the master, the experiments, the studies, the importers and the CLI",
                "project": "the layout, the docs and the manual, the package"}


def test_tests_mirror_the_packages():
    tests = ROOT / "tests"
    misplaced = sorted(str(p.relative_to(tests)) for p in tests.rglob("test_*.py")
                       if p.parent == tests or p.parent.parent != tests
                       or p.parent.name not in TEST_FOLDERS)
    assert misplaced == [], f"put each test file in one of tests/{{{','.join(TEST_FOLDERS)}}}/"
    names = [p.name for p in tests.rglob("test_*.py")]
    # pytest imports test files by their base name (rootdir conftest, no __init__.py)
    assert len(names) == len(set(names))
