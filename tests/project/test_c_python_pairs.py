"""C and Python pair by name: the Python reference of ``fmu_src/lib/X.c`` is the module X in
ism_controller/ or plant_models/, whose docstring names ``fmu_src/lib/X.c``; and every header of
fmu_src/lib is the interface of the C file of its name, or is header-only."""
from __future__ import annotations

import ast
from pathlib import Path

from conftest import ROOT

REFERENCE_PACKAGES = ("ism_controller", "plant_models")

#: C modules without a Python module of their name, and why.
WITHOUT_REFERENCE = {
    # The Python reference reads JSON with the standard library: json.loads in
    # ism_controller/path_format.py (_load), whose hooks keep duplicate keys for the duplicate-key
    # check, read integers as floats and refuse NaN/Infinity, and whose errors are mapped to
    # this reader's messages; a small scanner there (_scan) runs only on a refusal, to name the
    # bracket and the position as the C does. There is no Python JSON reader to pair with.
    "json_reader",
}

#: Headers with no C file: static inline helpers, nothing to compile or list in `sources`; and
#: the car-like plants' model hooks and model options, which reach the model's generated
#: ModelData and so are included by each model.c and model.h rather than compiled on their own.
HEADER_ONLY = {"scalar", "car_hooks", "car_state"}


def _docstring(module: Path) -> str:
    return ast.get_docstring(ast.parse(module.read_text(), str(module))) or ""


def unpaired_c_modules(root: Path, exempt=frozenset(WITHOUT_REFERENCE)) -> list[str]:
    """The C modules of root/fmu_src/lib with no Python module of their name whose docstring
    names them, each with what was found instead."""
    problems = []
    for c_file in sorted((root / "fmu_src" / "lib").glob("*.c")):
        name = c_file.stem
        if name in exempt:
            continue
        citation = f"fmu_src/lib/{name}.c"
        modules = [root / pkg / f"{name}.py" for pkg in REFERENCE_PACKAGES]
        found = [m for m in modules if m.is_file()]
        if not found:
            problems.append(f"{citation}: no {' or '.join(str(m.relative_to(root)) for m in modules)}")
        elif not any(citation in _docstring(m) for m in found):
            problems.append(f"{citation}: the docstring of "
                            f"{' or '.join(str(m.relative_to(root)) for m in found)} does not name it")
    return problems


def headers_without_c_file(root: Path, header_only=frozenset(HEADER_ONLY)) -> list[str]:
    lib = root / "fmu_src" / "lib"
    return sorted(h.name for h in lib.glob("*.h")
                  if h.stem not in header_only and not (lib / f"{h.stem}.c").is_file())


def test_every_c_module_has_its_python_reference_under_its_name():
    assert unpaired_c_modules(ROOT) == []


def test_every_header_is_the_interface_of_the_c_file_of_its_name():
    assert headers_without_c_file(ROOT) == []


def test_the_exceptions_still_describe_the_tree():
    """An exception names a C module that exists and that really has no Python namesake, and
    a header-only header has no C file."""
    lib = ROOT / "fmu_src" / "lib"
    for name in WITHOUT_REFERENCE:
        assert (lib / f"{name}.c").is_file(), name
        assert not any((ROOT / pkg / f"{name}.py").exists() for pkg in REFERENCE_PACKAGES), name
    for name in HEADER_ONLY:
        assert (lib / f"{name}.h").is_file() and not (lib / f"{name}.c").exists(), name


def _tree(tmp_path: Path, c_modules: dict[str, str], python: dict[str, str]) -> Path:
    lib = tmp_path / "fmu_src" / "lib"
    lib.mkdir(parents=True)
    for name, text in c_modules.items():
        (lib / name).write_text(text)
    for rel, doc in python.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(f'"""{doc}"""\n')
    return tmp_path


def test_the_check_sees_a_c_module_without_its_pair(tmp_path):
    """The checker itself, on a small tree: a new lib/wind.c fails it until a module wind.py
    whose docstring names fmu_src/lib/wind.c exists in one of the reference packages."""
    root = _tree(tmp_path, {"wind.c": "", "wind.h": "", "gust.c": ""},
                 {"plant_models/gust.py": "Gusts; the Python reference of fmu_src/lib/gust.c."})
    assert unpaired_c_modules(root, exempt=frozenset()) == [
        "fmu_src/lib/wind.c: no ism_controller/wind.py or plant_models/wind.py"]
    (root / "ism_controller").mkdir()
    (root / "ism_controller" / "wind.py").write_text('"""Wind, without saying of what C."""\n')
    assert unpaired_c_modules(root, exempt=frozenset()) == [
        "fmu_src/lib/wind.c: the docstring of ism_controller/wind.py does not name it"]
    (root / "ism_controller" / "wind.py").write_text('"""Wind (fmu_src/lib/wind.c)."""\n')
    assert unpaired_c_modules(root, exempt=frozenset()) == []
    (root / "fmu_src" / "lib" / "wind.c").unlink()
    assert headers_without_c_file(root, header_only=frozenset()) == ["wind.h"]
