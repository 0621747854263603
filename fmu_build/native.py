"""Compile the master's native stepping loop (cosim/engine/native/stepper.c) into a shared library.

Built by ``python build_fmu.py`` next to the FMUs (default ``cosim/data/native/``), with the same
strictness as the FMU binaries (all warnings, warnings as errors).  A plain compiler call is
enough for one C file without dependencies; CMake (what fmpy.build uses for the FMUs) would add
nothing but start-up time.  The library embeds the digest of its source so that
:mod:`cosim.engine.native` refuses a stale build.
"""
from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import fmpy

from cosim.engine.native import SOURCE, library_filename, source_digest

__all__ = ["NativeBuildError", "compiler", "build"]

# -ffp-contract=off: no fused multiply-add in t0 + k*h (bit-identity with the Python master).
CFLAGS = ("-std=c99", "-O2", "-shared", "-fPIC", "-fvisibility=hidden", "-ffp-contract=off",
          "-Wall", "-Wextra", "-Wpedantic", "-Werror")


class NativeBuildError(RuntimeError):
    """The native stepper could not be compiled (no compiler, or it failed); says why."""


def compiler() -> list[str]:
    """The C compiler: $CC, else the one Python was built with, else cc (or gcc/clang)."""
    for candidate in (os.environ.get("CC"), sysconfig.get_config_var("CC")):
        if candidate:
            cmd = shlex.split(candidate)
            if cmd and shutil.which(cmd[0]):
                return cmd
    for name in ("cc", "gcc", "clang"):
        if shutil.which(name):
            return [name]
    raise NativeBuildError("no C compiler found (set CC or install cc/gcc/clang)")


def build(out_dir: Path, digest: str | None = None) -> Path:
    """Compile stepper.c into ``out_dir/<library>``; raise NativeBuildError with the compiler
    output on failure.  The library is written atomically (a running process never loads half
    a file).  ``digest`` overrides the embedded source digest (the tests build a "stale" one)."""
    if sys.platform == "win32":
        raise NativeBuildError("building the native stepper on Windows is not supported; "
                               "the Python master is used")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / library_filename()
    tmp = target.with_name(target.name + f".tmp{os.getpid()}")
    include = Path(fmpy.__file__).parent / "c-code"  # the FMI headers, as for the FMUs
    cmd = [*compiler(), *CFLAGS, f"-I{include}",
           f'-DISM_STEPPER_SOURCE_DIGEST="{digest or source_digest()}"', "-o", str(tmp), str(SOURCE)]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True)
    except OSError as e:
        raise NativeBuildError(f"cannot run the C compiler {cmd[0]}: {e}") from None
    if proc.returncode != 0:
        tmp.unlink(missing_ok=True)
        raise NativeBuildError(f"compiling {SOURCE} failed:\n{' '.join(cmd)}\n"
                               f"{proc.stdout}{proc.stderr}")
    tmp.replace(target)
    return target
