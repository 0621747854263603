"""Build hook of the wheel (hatchling): compile the FMUs and the native stepper into the package.

A wheel (``pip install .``, ``python -m build``, ``pip wheel``) runs the developer's command,
``python build_fmu.py``, into a temporary folder and ships its output inside the ``cosim``
package, where :mod:`cosim.engine.locate` looks first::

    cosim/data/fmu/fmi2/<Model>.fmu, cosim/data/fmu/fmi3/<Model>.fmu, cosim/data/native/<lib>

The FMUs carry binaries for every platform whose compiler is installed (build_fmu.py says which
were left out and why); the environment variable ISM_FMU_PLATFORMS (names separated by spaces,
as ``build_fmu.py --platforms`` takes them) narrows that. The native stepper is a Linux (or
whatever platform built it) binary loaded through ctypes, and no binary links against the
Python C API: the wheel's tag is ``py3-none-<platform>``.  An
editable install (``pip install -e .``) builds nothing here; ``python build_fmu.py`` writes
the same layout into the checkout's cosim/data/.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

from hatchling.builders.hooks.plugin.interface import BuildHookInterface

DATA = "cosim/data"  # the package folder cosim.engine.locate.PACKAGE_DATA, as seen from the wheel's root


class FmuBuildHook(BuildHookInterface):
    PLUGIN_NAME = "custom"

    def initialize(self, version: str, build_data: dict) -> None:
        if self.target_name != "wheel" or version == "editable":
            return
        self._tmp = Path(tempfile.mkdtemp(prefix="ism-dubins-fmi-wheel-"))
        fmu, native = self._tmp / "fmu", self._tmp / "native"
        cmd = [sys.executable, str(Path(self.root) / "build_fmu.py"), "--out", str(fmu),
               "--work", str(self._tmp / "work"), "--native-dir", str(native), "--require-native"]
        if os.environ.get("ISM_FMU_PLATFORMS"):
            cmd += ["--platforms", *os.environ["ISM_FMU_PLATFORMS"].split()]
        self.app.display_info("compiling the FMUs and the native stepper: " + " ".join(cmd))
        if subprocess.run(cmd, cwd=self.root).returncode != 0:
            raise RuntimeError("building the FMUs or the native stepper failed (see above); "
                               "the wheel needs a C compiler and CMake (installed with fmpy)")
        build_data["force_include"][str(fmu)] = f"{DATA}/fmu"
        build_data["force_include"][str(native)] = f"{DATA}/native"
        build_data["pure_python"] = False
        platform = sysconfig.get_platform().replace("-", "_").replace(".", "_")
        build_data["tag"] = f"py3-none-{platform}"

    def finalize(self, version: str, build_data: dict, artifact_path: str) -> None:
        tmp = getattr(self, "_tmp", None)
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
