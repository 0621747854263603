"""The FMUs' binaries for every platform: what they export and import, and the closed loop run by
a bare C importer (benchmarks/plain_loop.c, the benchmark's plain C master) on each platform:
Windows x86-64 under wine, Linux aarch64 under qemu-user, Linux x86-64 natively, each loading
that platform's binaries.

The toolchains and emulators are Debian packages (docs/manual/getting-started.md, "Requirements"); without them
these tests skip with the reason, and in CI (CI=true, where .ci/run installs them) they fail.
"""
from __future__ import annotations

import os
import re
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract
from fmpy.validation import validate_fmu

from conftest import FMI_VERSIONS, ROOT, missing

from fmu_build import platforms

pytestmark = pytest.mark.cross

HARNESS = ROOT / "benchmarks" / "plain_loop.c"
MODELS = ("IsmController", "DubinsPlant")
#: The runner of a program built for a platform, and the packages that provide it.
RUNNERS = {
    "x86_64-linux": ([], None),
    "x86_64-windows": (["wine"], "wine64"),
    "aarch64-linux": (["qemu-aarch64", "-L", "/usr/aarch64-linux-gnu"], "qemu-user"),
}
#: What each platform's binary may import, and the tool that lists it.
SYSTEM_DLLS = {"KERNEL32.dll", "msvcrt.dll"}
STEPS = 3000  # 3 s of the paper's scenario at the paper's step (bench_stepping.H = 1e-3 s)
#: Windows' C library (wine's msvcrt) computes sin/cos to within an ulp of glibc's but not always
#: to the same bit, so a few rows differ in the last bits (measured: 17 of 3001 rows, at most
#: 2.7e-16, in the random disturbance's sum of sines and what it feeds); aarch64 runs glibc's
#: libm built from the same sources and agrees bit for bit.
WINDOWS_ATOL = 1e-12


def _unavailable(p: platforms.Platform) -> str | None:
    reason = p.missing()
    runner, package = RUNNERS[p.name]
    if not reason and runner and not shutil.which(runner[0]):
        reason = f"{runner[0]} not found (apt-get install {package})"
    if not reason and p.name == "aarch64-linux" and not Path("/usr/aarch64-linux-gnu/lib").is_dir():
        reason = "no aarch64 C library in /usr/aarch64-linux-gnu (apt-get install libc6-arm64-cross)"
    return reason


def _require(p: platforms.Platform) -> None:
    reason = _unavailable(p)
    if reason:
        missing(f"{p.name}: {reason}")


@pytest.fixture(scope="module")
def cross(tmp_path_factory):
    """The controller and plant FMUs with every platform's binaries this machine can build, and
    the plain loop compiled for each of those platforms: {"fmus": root, "harness": {name: exe}}."""
    import build_fmu

    out = tmp_path_factory.mktemp("cross")
    usable = [p.name for p in platforms.PLATFORMS if _unavailable(p) is None]
    args = ["--out", str(out / "fmu"), "--work", str(out / "work"), "--native-dir",
            str(out / "native"), "--platforms", *usable]
    for m in MODELS:
        args += ["--model", m]
    assert build_fmu.main(args) == 0
    include = Path(__import__("fmpy").__file__).parent / "c-code"
    harness = {}
    for name in usable:
        p = platforms.BY_NAME[name]
        exe = out / f"fmu_harness-{name}{'.exe' if p.suffix == '.dll' else ''}"
        libs = [] if p.suffix == ".dll" else ["-ldl"]
        cmd = [p.compiler or "cc", *platforms.CMAKE_RELEASE_CFLAGS, *platforms.COMMON_CFLAGS,
               *p.cflags, f"-I{include}", "-o", str(exe), str(HARNESS),
               *[f for f in p.ldflags if f != "-lm"], *libs]
        subprocess.run(cmd, check=True)
        harness[name] = exe
    env = dict(os.environ, WINEPREFIX=str(out / "wine"), WINEDEBUG="-all",
               WINEDLLOVERRIDES="mscoree,mshtml=")  # no Mono or Gecko installer dialogs
    return {"root": out, "fmus": out / "fmu", "harness": harness, "env": env}


def _unzipped(cross, model: str, version: int) -> Path:
    d = cross["root"] / "unzipped" / f"fmi{version}" / model
    if not d.is_dir():
        extract(str(cross["fmus"] / f"fmi{version}" / f"{model}.fmu"), unzipdir=str(d))
    return d


def _binary(cross, p: platforms.Platform, model: str, version: int) -> Path:
    return _unzipped(cross, model, version) / "binaries" / p.folders[version] / f"{model}{p.suffix}"


def _run_loop(cross, p: platforms.Platform, version: int) -> np.ndarray:
    """The plain loop's rows (plant outputs, then controller outputs, per step) of the paper's
    first scenario (bench_stepping's) on platform p's binaries."""
    from benchmarks.bench_stepping import plain_loop_config, scenario_params

    def path(f: Path) -> str:  # wine's drive Z: is the Unix root
        return "Z:" + str(f).replace("/", "\\") if p.suffix == ".dll" else str(f)

    work = cross["root"] / f"loop-{p.name}-fmi{version}"
    work.mkdir(exist_ok=True)
    config = plain_loop_config(cross["fmus"], version, STEPS, work, scenario_params(), platform=p,
                               name_of=path, trace=True)
    runner, _ = RUNNERS[p.name]
    proc = subprocess.run([*runner, str(cross["harness"][p.name]), path(config)],
                          capture_output=True, text=True, env=cross["env"])
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()[:-1]  # the last line is the timing summary
    return np.array([[struct.unpack(">d", bytes.fromhex(w))[0] for w in line.split()]
                     for line in lines])


@pytest.fixture(scope="module")
def native_rows(cross):
    host = platforms.BY_NAME["x86_64-linux"]
    _require(host)
    return {v: _run_loop(cross, host, v) for v in FMI_VERSIONS}


def test_the_host_harness_runs_the_loop_alike_in_both_fmi_versions(native_rows):
    rows = native_rows[2]
    assert rows.shape[0] == STEPS + 1
    np.testing.assert_array_equal(native_rows[3], rows)
    assert np.all(np.isfinite(rows))
    assert np.all(np.ptp(rows[:, :3], axis=0) > 0.1)  # the plant's pose moves


CASES = [(p.name, v) for p in platforms.PLATFORMS if p.name != "x86_64-linux" for v in FMI_VERSIONS
         if v in p.folders]


@pytest.mark.parametrize("name,version", CASES)
def test_the_loop_agrees_with_the_host_on_every_platform(cross, native_rows, name, version):
    p = platforms.BY_NAME[name]
    _require(p)
    rows = _run_loop(cross, p, version)
    assert rows.shape == native_rows[version].shape
    if name == "x86_64-windows":
        np.testing.assert_allclose(rows, native_rows[version], rtol=0, atol=WINDOWS_ATOL)
    else:
        np.testing.assert_array_equal(rows, native_rows[version])


def test_fmi2_has_no_aarch64_folder_and_fmi3_has_every_platform(cross):
    names = {v: {n.split("/")[1] for n in _zip_names(cross["fmus"] / f"fmi{v}" / "IsmController.fmu")
                 if n.startswith("binaries/")} for v in FMI_VERSIONS}
    built = [p for p in platforms.PLATFORMS if _unavailable(p) is None]
    assert names[2] == {p.folders[2] for p in built if 2 in p.folders}
    assert names[3] == {p.folders[3] for p in built}


def _zip_names(fmu: Path) -> list[str]:
    import zipfile

    with zipfile.ZipFile(fmu) as zf:
        return zf.namelist()


@pytest.mark.parametrize("name", [p.name for p in platforms.PLATFORMS])
def test_binaries_export_the_fmi_functions_only_and_import_system_libraries(cross, name):
    p = platforms.BY_NAME[name]
    _require(p)
    for version in FMI_VERSIONS:
        if version not in p.folders:
            continue
        for m in MODELS:
            lib = _binary(cross, p, m, version)
            if p.suffix == ".dll":
                dump = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(lib)],
                                      capture_output=True, text=True, check=True).stdout
                imports = set(re.findall(r"DLL Name: (\S+)", dump))
                table = dump.split("[Ordinal/Name Pointer] Table", 1)[1].split("\n\n", 1)[0]
                exports = re.findall(r"\]\s+(\S+)", table)
                assert imports <= SYSTEM_DLLS, (lib, imports)
            else:
                nm = "nm" if p.compiler is None else p.compiler.replace("-gcc", "-nm")
                out = subprocess.run([nm, "-D", "--defined-only", str(lib)], capture_output=True,
                                     text=True, check=True).stdout
                exports = [line.split()[-1] for line in out.splitlines() if line.strip()]
            assert exports and all(e.startswith(f"fmi{version}") for e in exports), (lib, exports)
            assert f"fmi{version}DoStep" in exports and f"fmi{version}SerializeFMU" + (
                "state" if version == 2 else "State") in exports


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_fmus_with_every_platform_pass_fmpy_validate_and_fmutool(cross, version):
    for m in MODELS:
        fmu = cross["fmus"] / f"fmi{version}" / f"{m}.fmu"
        assert validate_fmu(str(fmu)) == []
        check = subprocess.run([sys.executable, "-m", "fmu_manipulation_toolbox.cli.fmutool",
                                "-input", str(fmu), "-check"], capture_output=True, text=True)
        assert check.returncode == 0 and "ERROR" not in check.stdout + check.stderr, check.stdout
