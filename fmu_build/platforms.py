"""The platforms an FMU carries binaries for, and how each binary is compiled.

The host's binary (x86-64 Linux) is compiled through ``fmpy.build`` (CMake); the others with
Debian's cross compilers, called directly with the same sources (:func:`package.compiled_sources`)
and the same flags. FMI 2.0 defines binary folders for Linux and Windows on x86-64 but none for
64-bit ARM, so aarch64 binaries go into the FMI 3.0 FMUs only.
"""
from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

#: The flags of every binary on every platform. -ffp-contract=off: no fused multiply-add where
#: the instruction set has one (aarch64 has, baseline x86-64 has not), so that every platform
#: rounds the same operations the same way; no -ffast-math anywhere for the same reason.
#: -fvisibility=hidden repeats what the sources declare (fmu_core.h), for a header that forgets.
COMMON_CFLAGS = ("-ffp-contract=off", "-fvisibility=hidden", "-Werror")
#: What fmpy.build's CMake project (Release, all warnings) adds to the host's build, given to the
#: cross compilers so that every binary is compiled alike.
CMAKE_RELEASE_CFLAGS = ("-std=c99", "-O3", "-DNDEBUG", "-Wall", "-Wextra", "-Wpedantic")


@dataclass(frozen=True)
class Platform:
    name: str                 #: FMI 3.0's platform tuple, the name build_fmu.py --platforms takes
    folders: dict[int, str]   #: FMI version -> folder under binaries/ (absent: no binary)
    compiler: str | None      #: the cross compiler; None: the host, through fmpy.build
    package: str              #: the Debian package of the compiler
    suffix: str = ".so"
    cflags: tuple[str, ...] = ()
    ldflags: tuple[str, ...] = ()

    def missing(self) -> str | None:
        """Why this platform cannot be built here, or None."""
        if self.compiler and not shutil.which(self.compiler):
            return f"{self.compiler} not found (apt-get install {self.package})"
        return None


PLATFORMS = (
    Platform("x86_64-linux", {2: "linux64", 3: "x86_64-linux"}, None, "gcc"),
    # The DLL imports only KERNEL32 and msvcrt: libgcc is linked in (-static-libgcc), and
    # MinGW's own C99 printf (__USE_MINGW_ANSI_STDIO) is linked in too, so that messages print
    # %zu and numbers as on Linux. Only what the FMI headers mark dllexport is exported.
    Platform("x86_64-windows", {2: "win64", 3: "x86_64-windows"}, "x86_64-w64-mingw32-gcc",
             "gcc-mingw-w64-x86-64", ".dll", ("-D__USE_MINGW_ANSI_STDIO=1",), ("-static-libgcc",)),
    Platform("aarch64-linux", {3: "aarch64-linux"}, "aarch64-linux-gnu-gcc",
             "gcc-aarch64-linux-gnu", ".so", ("-fPIC",), ("-lm",)),
)
BY_NAME = {p.name: p for p in PLATFORMS}


class CrossBuildError(RuntimeError):
    """A cross compiler failed; the message holds its command and output."""


def select(names: list[str] | None) -> tuple[list[Platform], list[str]]:
    """(platforms to build, why each other one is left out). ``names`` None: every platform
    whose compiler is installed. A named platform whose compiler is missing is an error."""
    chosen, left_out = [], []
    for p in PLATFORMS:
        reason = p.missing()
        if names is not None and p.name not in names:
            left_out.append(f"{p.name}: not asked for (--platforms)")
        elif reason and names is not None:
            raise CrossBuildError(f"cannot build {p.name}: {reason}")
        elif reason:
            left_out.append(f"{p.name}: {reason}")
        else:
            chosen.append(p)
    return chosen, left_out


def cross_compile(platform: Platform, sources: Path, files: list[str], target: Path) -> None:
    """Compile ``files`` (in ``sources``) into the shared library ``target``."""
    target.parent.mkdir(parents=True, exist_ok=True)
    cmd = [platform.compiler, *CMAKE_RELEASE_CFLAGS, *COMMON_CFLAGS, *platform.cflags, "-shared",
           f"-I{sources}", "-o", str(target), *(str(sources / f) for f in files), *platform.ldflags]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise CrossBuildError(f"{' '.join(cmd)}\n{proc.stdout}{proc.stderr}")
