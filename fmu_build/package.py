"""Stage an FMU's files, compile its binaries (the host's with ``fmpy.build``, the others with
cross compilers: :mod:`platforms`) and zip it."""
from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
from fmpy.build import build_platform_binary

from . import codegen, platforms, xml_writer
from cosim.engine.variables import Model, load_model

ROOT = Path(__file__).resolve().parent.parent
FMU_SRC = ROOT / "fmu_src"
FRAMEWORK = FMU_SRC / "framework"
LIB = FMU_SRC / "lib"
MODELS = FMU_SRC / "models"

FMI_VERSIONS = (2, 3)
SHIMS = {2: "fmi2_shim.c", 3: "fmi3_shim.c"}
#: FMI headers come from the installed fmpy so the project does not carry its own copies.
FMI_HEADERS = {
    2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
    3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"),
}


def model_names() -> list[str]:
    return sorted(p.parent.name for p in MODELS.glob("*/variables.toml"))


def _source_digest(name: str) -> bytes:
    files = sorted(FRAMEWORK.glob("*")) + sorted(LIB.glob("*")) + sorted((MODELS / name).glob("*"))
    return b"".join(f.name.encode() + f.read_bytes() for f in files if f.is_file())


class UnknownModelError(ValueError):
    """A model name with no folder fmu_src/models/<name>/variables.toml."""


def load(name: str) -> Model:
    if name not in model_names():
        raise UnknownModelError(f"unknown model {name!r}; models: {', '.join(model_names())}")
    return load_model(MODELS / name, extra_digest=_source_digest(name))


#: The Model Exchange core, compiled into the FMUs of models with continuous states only.
ME_CORE = "fmu_me.c"


def compiled_sources(model: Model, version: int) -> list[str]:
    me = [ME_CORE] if model.states else []
    return ["fmu_core.c", *me, SHIMS[version], "model_vars.c", *model.sources, "model.c"]


def stage(model: Model, version: int, stage_dir: Path) -> None:
    """Lay out an unzipped FMU: modelDescription.xml and sources/ (everything to rebuild it)."""
    if stage_dir.exists():
        shutil.rmtree(stage_dir)
    sources = stage_dir / "sources"
    sources.mkdir(parents=True)
    headers = [FRAMEWORK / "fmu_core.h", *sorted(LIB.glob("*.h")), model.directory / "model.h"]
    c_files = [FRAMEWORK / "fmu_core.c", *([FRAMEWORK / ME_CORE] if model.states else []),
               FRAMEWORK / SHIMS[version],
               *(LIB / s for s in model.sources), model.directory / "model.c"]
    for f in headers + c_files:
        shutil.copy2(f, sources / f.name)
    fmpy_c = Path(fmpy.__file__).parent / "c-code"
    for h in FMI_HEADERS[version]:
        shutil.copy2(fmpy_c / h, sources / h)
    # The table travels with the FMU: ism-cosim export reads it from there (also from a wheel).
    shutil.copy2(model.directory / "variables.toml", sources / "variables.toml")
    (sources / "model_vars.h").write_text(codegen.model_vars_h(model))
    (sources / "model_vars.c").write_text(codegen.model_vars_c(model))
    files = compiled_sources(model, version)
    (sources / "buildDescription.xml").write_text(xml_writer.build_description(model, files))
    if version == 2:
        md = xml_writer.model_description_fmi2(model, files)
    else:
        md = xml_writer.model_description_fmi3(model)
    (stage_dir / "modelDescription.xml").write_text(md)
    # the licence the modelDescription's license attribute names, where FMI 3.0 (2.5) puts it
    licenses = stage_dir / "documentation" / "licenses"
    licenses.mkdir(parents=True)
    shutil.copy2(ROOT / "LICENSE", licenses / "LICENSE.txt")


def compile_binary(stage_dir: Path, cmake_dir: Path, quiet: bool = True) -> None:
    """Compile with fmpy's CMake project, all warnings on and warnings as errors."""
    if cmake_dir.exists():
        shutil.rmtree(cmake_dir)
    cmake_dir.mkdir(parents=True)
    options = {"CMAKE_C_FLAGS:STRING": " ".join(platforms.COMMON_CFLAGS),
               "CMAKE_C_EXTENSIONS:BOOL": "OFF"}
    if fmpy.system != "windows":
        # fmpy's CMake project links no libm; without it the binary only loads into hosts that
        # happen to have libm loaded already (Python does, a bare C importer does not).
        options["CMAKE_C_STANDARD_LIBRARIES:STRING"] = "-lm"
    if not quiet:
        build_platform_binary(stage_dir, cmake_dir, all_warnings=True, cmake_options=options)
        return
    log = cmake_dir / "build.log"
    try:
        with _output_to(log):
            build_platform_binary(stage_dir, cmake_dir, all_warnings=True, cmake_options=options)
    except subprocess.CalledProcessError:
        sys.stderr.write(log.read_text(errors="replace"))
        raise


@contextlib.contextmanager
def _output_to(log: Path):
    """Send file descriptors 1 and 2 to ``log`` for the duration, and with them the output of
    the child processes started meanwhile.

    fmpy's build_platform_binary runs cmake with ``subprocess.check_call`` and takes no output
    stream; its children inherit this process's descriptors 1 and 2, so redirecting those (not
    ``sys.stdout``, which children never see) silences cmake without patching fmpy or the global
    ``subprocess`` module, and without calling cmake ourselves with fmpy's settings."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    try:
        with open(log, "ab") as out:
            os.dup2(out.fileno(), 1)
            os.dup2(out.fileno(), 2)
            try:
                yield
            finally:
                sys.stdout.flush()
                sys.stderr.flush()
                os.dup2(saved[0], 1)
                os.dup2(saved[1], 2)
    finally:
        os.close(saved[0])
        os.close(saved[1])


def zip_fmu(stage_dir: Path, fmu_path: Path) -> None:
    fmu_path.parent.mkdir(parents=True, exist_ok=True)
    tmp = fmu_path.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        for f in sorted(stage_dir.rglob("*")):
            if f.is_file():
                zf.write(f, f.relative_to(stage_dir).as_posix())
    tmp.replace(fmu_path)  # atomic: a concurrent reader never sees half an FMU


def build(name: str, version: int, out_dir: Path, work_dir: Path, quiet: bool = True,
          targets: list[platforms.Platform] | None = None) -> Path:
    """Build one FMU with binaries for ``targets`` (default: the host only) that FMI ``version``
    has a folder for."""
    model = load(name)
    stage_dir = work_dir / f"fmi{version}" / name / "fmu"
    stage(model, version, stage_dir)
    for target in targets or [platforms.BY_NAME["x86_64-linux"]]:
        folder = target.folders.get(version)
        if folder is None:
            continue
        if target.compiler is None:
            compile_binary(stage_dir, work_dir / f"fmi{version}" / name / "cmake", quiet=quiet)
        else:
            platforms.cross_compile(target, stage_dir / "sources", compiled_sources(model, version),
                                    stage_dir / "binaries" / folder / f"{name}{target.suffix}")
    fmu_path = out_dir / f"fmi{version}" / f"{name}.fmu"
    zip_fmu(stage_dir, fmu_path)
    return fmu_path
