"""Shared fixtures: the FMUs are built once per test session from the current sources."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

#: the controllers users pick instead of the iSM (docs/rivals.md)
RIVALS = ("PurePursuitController", "StanleyController", "RearWheelFeedbackController",
          "LqrController")
MODELS = ("IsmController", "DubinsPlant", "BalluchiController", "FosmController", "SosmController",
          "LqdgController") + RIVALS
#: the models whose FMUs the rebuild-from-sources tests rebuild (a CMake build each): the rivals
#: share their framework, build and sources layout, so one of them stands for all
REBUILT_MODELS = tuple(m for m in MODELS if m not in RIVALS[1:])
FMI_VERSIONS = (2, 3)


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    """Root holding fmi2/<Model>.fmu and fmi3/<Model>.fmu, freshly built (a few seconds), so a
    test never runs against FMUs left over from older sources."""
    import build_fmu

    from cosim.engine import native

    out = tmp_path_factory.mktemp("fmu")
    # The host's binaries only: the cross-compiled ones are built and run by tests/fmus/test_cross.py.
    assert build_fmu.main(["--out", str(out), "--work", str(out / "work"),
                           "--native-dir", str(out / "native"), "--platforms", "x86_64-linux"]) == 0
    # run_closed_loop (engine "auto") uses the native stepper built just now, not the one in
    # the package folder (cosim/data/native/, cosim.engine.locate)
    os.environ[native.ENV_LIBRARY] = str(out / "native" / native.library_filename())
    return out


def fmu_path(root: Path, model: str, version: int) -> Path:
    return root / f"fmi{version}" / f"{model}.fmu"


def missing(reason: str) -> None:
    """A test needs what this machine lacks: outside CI it skips with the reason; in CI
    (CI=true), where tests/install-system-packages.sh and the test extra install everything,
    it fails, so that a green CI never hides a test that did not run."""
    if os.environ.get("CI") == "true":
        pytest.fail(f"{reason}; in CI every test dependency is installed, so this fails")
    pytest.skip(reason)


def importer(module: str, package: str):
    """The optional importer or tool ``module`` (from the PyPI package ``package`` of the test
    extra), or :func:`missing` with the reason it cannot be imported."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        missing(f"{module} is not installed (pip install {package}, or pip install -e '.[test]')")
    except OSError as e:  # a package whose own library needs a system library
        missing(f"{module} cannot load its library: {e}")


@pytest.fixture(scope="session")
def rebuilt_from_sources(fmu_dir, tmp_path_factory) -> dict[tuple[str, int], Path]:
    """(model, version) -> the FMU rebuilt by ``fmpy compile``'s own build (fmpy.build, no flags
    of ours) from the archive's sources/ alone: what a user on another platform gets. The
    CMake builds run once per session, two at a time (they are subprocesses)."""
    import shutil
    import zipfile
    from concurrent.futures import ThreadPoolExecutor

    from fmpy.build import build_platform_binary

    root = tmp_path_factory.mktemp("rebuilt")

    def rebuild(pair: tuple[str, int]) -> Path:
        model, version = pair
        unzipped = root / f"fmi{version}-{model}"
        with zipfile.ZipFile(fmu_path(fmu_dir, model, version)) as zf:
            zf.extractall(unzipped)
        shutil.rmtree(unzipped / "binaries")
        cmake = root / f"cmake-fmi{version}-{model}"
        cmake.mkdir()
        build_platform_binary(unzipped, cmake)
        rebuilt = root / f"fmi{version}" / f"{model}.fmu"
        rebuilt.parent.mkdir(exist_ok=True)
        shutil.make_archive(str(rebuilt.with_suffix("")), "zip", unzipped)
        shutil.move(str(rebuilt.with_suffix(".zip")), rebuilt)
        return rebuilt

    pairs = [(m, v) for m in REBUILT_MODELS for v in FMI_VERSIONS]
    with ThreadPoolExecutor(max_workers=2) as pool:
        return dict(zip(pairs, pool.map(rebuild, pairs)))


def sphinx_build(src: Path, out: Path) -> subprocess.CompletedProcess:
    """Build the Sphinx site in ``src`` into ``out`` with warnings as errors (all of them reported)."""
    return subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                           str(src), str(out)], capture_output=True, text=True, cwd=ROOT)


@pytest.fixture(scope="session")
def manual_site(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    """The manual (docs/) built once per session, for the build's checks
    (tests/project/test_manual.py) and the browser's (tests/project/test_manual_browser.py)."""
    out = tmp_path_factory.mktemp("manual")
    return out, sphinx_build(ROOT / "docs", out)


#: Head of a killable study script: ``progress`` prints READY once ``k`` rows are on disk and
#: waits; the script's own ``if __name__ == "__main__":`` block starts the study with it.
KILLABLE_STUDY_HEAD = """
import sys

finished = 0


def progress(line):
    global finished
    if line.startswith("  ["):
        finished += 1
        if finished == k:            # k rows are on disk: hand over to the test and wait
            print("READY", flush=True)
            sys.stdin.readline()

"""


def kill_study_after_rows(script: Path, args: list[str], rows: int) -> None:
    """Run ``script args rows`` (a study that prints READY once ``rows`` rows are written) in a
    session of its own and kill the whole process group, pool workers included, at READY: the
    interruption the resumption tests recover from."""
    import signal
    import subprocess

    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen([sys.executable, str(script), *map(str, args), str(rows)],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env,
                            cwd=ROOT, start_new_session=True)
    try:
        for line in proc.stdout:           # blocks until the child has written the rows
            if line.strip() == "READY":
                break
        else:
            pytest.fail(f"the study ended before {rows} rows (status {proc.wait()})")
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()

