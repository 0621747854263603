"""Where the FMUs and the native stepper library are: the one place that looks them up.

An installed package carries what it needs in its own folder (``cosim/data/``), compiled when
the package is built (``hatch_build.py``, for ``pip install .`` and wheels) or, in a checkout,
by ``python build_fmu.py``::

    cosim/data/fmu/fmi2/<Model>.fmu     FMI 2.0 co-simulation FMUs
    cosim/data/fmu/fmi3/<Model>.fmu     FMI 3.0 co-simulation FMUs
    cosim/data/native/<library>         the master's native stepping loop (cosim/engine/native/)

An explicit FMU folder (``--fmu-dir DIR``, ``fmu_dir=DIR``: ``DIR/fmi<version>/<Model>.fmu``,
as ``python build_fmu.py --out DIR`` lays it out) wins over the shipped FMUs; the environment
variable ``ISM_COSIM_NATIVE_LIB`` wins over the shipped native library.  Every lookup that
fails says what is missing and how to build it.
"""

from __future__ import annotations

import os
import shutil
import sys
from collections.abc import Iterable
from pathlib import Path

__all__ = ["PACKAGE_DATA", "SHIPPED_FMUS", "CHECKOUT_MODELS", "SHIPPED_NATIVE", "ENV_LIBRARY", "FMI_VERSIONS",
           "FmuNotFoundError", "fmu_root", "fmu_file", "fmu_files", "resolve_fmu", "export_fmus",
           "library_filename", "native_library", "NATIVE_BUILD_HINT"]

PACKAGE_DATA = Path(__file__).resolve().parent.parent / "data"
SHIPPED_FMUS = PACKAGE_DATA / "fmu"
SHIPPED_NATIVE = PACKAGE_DATA / "native"
ENV_LIBRARY = "ISM_COSIM_NATIVE_LIB"
FMI_VERSIONS = (2, 3)
#: the model sources (variable tables) of a checkout; an installed package has none and reads
#: the table each FMU carries (cosim.engine.variables.load_table)
CHECKOUT_MODELS = Path(__file__).resolve().parents[2] / "fmu_src" / "models"

_BUILD_HINT = ("reinstall the package (`pip install .` or a wheel compiles and ships them), or "
               "in a checkout run `python build_fmu.py`")
NATIVE_BUILD_HINT = ("reinstall the package (`pip install .` compiles it), or in a checkout run "
                     "`python build_fmu.py` (needs a C compiler)")


class FmuNotFoundError(FileNotFoundError):
    """An FMU is not where it was looked for; the message names it and how to build it."""


def _version(fmi_version) -> int:
    if int(fmi_version) not in FMI_VERSIONS:
        raise ValueError(f"fmi_version must be 2 or 3, got {fmi_version!r}")
    return int(fmi_version)


def fmu_root(fmu_dir: str | Path | None = None) -> Path:
    """The FMU folder in use: ``fmu_dir`` if given, else the FMUs shipped in the package."""
    return SHIPPED_FMUS if fmu_dir is None else Path(fmu_dir)


def fmu_files(models: Iterable[str], fmi_version: int = 2,
              fmu_dir: str | Path | None = None) -> tuple[Path, ...]:
    """``<root>/fmi<version>/<model>.fmu`` for each model (root: :func:`fmu_root`).

    Raises :class:`FmuNotFoundError` naming every missing file and how to build it.
    """
    d = fmu_root(fmu_dir) / f"fmi{_version(fmi_version)}"
    paths = tuple(d / f"{m}.fmu" for m in models)
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        if fmu_dir is None:
            raise FmuNotFoundError(
                f"FMU(s) not found: {', '.join(missing)}. This installation of the package does "
                f"not ship them: {_BUILD_HINT}; or give --fmu-dir DIR with FMUs built by "
                f"`python build_fmu.py --out DIR`.")
        raise FmuNotFoundError(
            f"FMU(s) not found: {', '.join(missing)}. Build them with `python build_fmu.py "
            f"--out {fmu_dir}` in a checkout, or leave out --fmu-dir to use the FMUs shipped in "
            f"the package.")
    return paths


def fmu_file(model: str, fmi_version: int = 2, fmu_dir: str | Path | None = None) -> Path:
    """One FMU, ``<root>/fmi<version>/<model>.fmu``; see :func:`fmu_files`.

    Parameters
    ----------
    model : str
        Model name, for example ``"IsmController"``.
    fmi_version : {2, 3}
        FMI version.
    fmu_dir : str or Path, optional
        Root of the FMUs (default: the FMUs the package ships).

    Returns
    -------
    Path
        The FMU file.
    """
    return fmu_files([model], fmi_version, fmu_dir)[0]


def resolve_fmu(spec: str | Path, fmi_version: int = 2, fmu_dir: str | Path | None = None) -> Path:
    """An FMU given as a path to an ``.fmu`` file or as a model name (looked up by :func:`fmu_file`)."""
    p = Path(spec)
    if p.suffix == ".fmu" or p.is_file():
        if not p.is_file():
            raise FmuNotFoundError(f"FMU not found: {p}")
        return p
    return fmu_file(str(spec), fmi_version, fmu_dir)


def exported_fmus(out: str | Path, fmu_dir: str | Path | None = None) -> list[tuple[Path, Path]]:
    """(FMU, its copy) of :func:`export_fmus`, written nowhere yet."""
    root = fmu_root(fmu_dir)
    found = sorted(f for v in FMI_VERSIONS for f in (root / f"fmi{v}").glob("*.fmu"))
    if not found:
        hint = (_BUILD_HINT if fmu_dir is None else
                f"build them with `python build_fmu.py --out {fmu_dir}` in a checkout")
        raise FmuNotFoundError(f"no FMUs in {root / 'fmi2'} or {root / 'fmi3'}: {hint}")
    return [(f, Path(out) / f.parent.name / f.name) for f in found]


def export_fmus(out: str | Path, fmu_dir: str | Path | None = None) -> list[Path]:
    """Copy every FMU of the FMU folder (default: the shipped ones) to
    ``out/fmi2/<Model>.fmu`` and ``out/fmi3/<Model>.fmu``; returns the written paths."""
    written = []
    for f, target in exported_fmus(out, fmu_dir):
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(f, target)
        written.append(target)
    return written


def library_filename() -> str:
    """File name of the native stepper library on this platform."""
    if sys.platform == "win32":
        return "ism_stepper.dll"
    if sys.platform == "darwin":
        return "libism_stepper.dylib"
    return "libism_stepper.so"


def native_library() -> Path:
    """The native stepper library to load: ``$ISM_COSIM_NATIVE_LIB`` if set, else the shipped one."""
    env = os.environ.get(ENV_LIBRARY)
    return Path(env) if env else SHIPPED_NATIVE / library_filename()
