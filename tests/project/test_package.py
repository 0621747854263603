"""The package is self-contained: building it (sdist -> wheel) compiles the 12 FMUs and the
native stepper into it, and the wheel, installed in a fresh virtual environment, runs from an
empty folder with no checkout in sight.

Speed (about 25 s, most of it the FMU build): the sdist and the wheel are built once per
module without build isolation (the backend, hatchling, comes with the test extra and the
hook's build dependency fmpy is installed already; an isolated build would download both).
The venv is made without pip (the running pip installs into it with ``--python``) and without
dependencies of its own: after the wheel is installed with ``--no-deps``, a ``.pth`` line lets
it see the site-packages folders of this interpreter, where numpy, fmpy, ... are installed.
Unlike ``--system-site-packages``, a ``.pth`` line does not run the ``.pth`` files of those
folders, so this checkout's own editable install stays out of the venv, and pip never sees an
installed copy of this project it might try to replace.  Deselect with ``-m "not packaging"``
(or ``-m "not slow"``, which also skips the sanitizer fuzz runs).
"""
from __future__ import annotations

import json
import os
import site
import subprocess
import sys
import sysconfig
import tarfile
import zipfile
from pathlib import Path

import pytest
from conftest import FMI_VERSIONS, MODELS, ROOT

pytestmark = [pytest.mark.packaging, pytest.mark.slow]

#: every model of fmu_src/models/ (the wheel ships them all; conftest.MODELS is a subset of them)
SHIPPED = {f"cosim/data/fmu/fmi{v}/{m}.fmu" for v in FMI_VERSIONS
           for m in sorted(p.name for p in (ROOT / "fmu_src" / "models").iterdir() if p.is_dir())}
assert {f"cosim/data/fmu/fmi{v}/{m}.fmu" for v in FMI_VERSIONS for m in MODELS} <= SHIPPED


def _run(cmd, **kw) -> subprocess.CompletedProcess:
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    assert proc.returncode == 0, f"{' '.join(map(str, cmd))} failed:\n{proc.stdout}\n{proc.stderr}"
    return proc


@pytest.fixture(scope="module")
def dist(tmp_path_factory) -> Path:
    """The sdist and the wheel built from it (``python -m build`` builds the wheel from the
    unpacked sdist, so a file missing from the sdist breaks the wheel)."""
    out = tmp_path_factory.mktemp("dist")
    # The host's binaries: the cross-compiled ones double the build and tests/fmus/test_cross.py has
    # them; this test is about what the wheel carries and runs.
    env = dict(os.environ, ISM_FMU_PLATFORMS="x86_64-linux")
    _run([sys.executable, "-m", "build", "--no-isolation", "--outdir", out, ROOT], env=env)
    return out


@pytest.fixture(scope="module")
def wheel(dist) -> Path:
    (whl,) = dist.glob("*.whl")
    return whl


@pytest.fixture(scope="module")
def venv(wheel, tmp_path_factory) -> Path:
    """A fresh venv with the wheel installed; returns its bin/ folder."""
    root = tmp_path_factory.mktemp("venv")
    _run([sys.executable, "-m", "venv", "--without-pip", root])
    python = root / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", python, "install", "--no-deps", "--no-index",
          "--no-compile", "--disable-pip-version-check", wheel])
    venv_site = Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"])
                     .stdout.strip())
    deps = [p for p in [*site.getsitepackages(), site.getusersitepackages()] if Path(p).is_dir()]
    (venv_site / "installed-dependencies.pth").write_text("".join(f"{p}\n" for p in deps))
    return root / "bin"


def _clean_env() -> dict:
    """No checkout on the path and no native library pointed to (conftest sets one)."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "ISM_COSIM_NATIVE_LIB")}
    env["MPLBACKEND"] = "Agg"
    return env


def test_sdist_carries_the_sources_and_the_wheel_the_built_files(dist, wheel):
    (sdist,) = dist.glob("*.tar.gz")
    with tarfile.open(sdist) as tf:
        names = {n.split("/", 1)[1] for n in tf.getnames() if "/" in n}
    assert {"build_fmu.py", "hatch_build.py", "fmu_src/framework/fmu_core.c",
            "fmu_src/models/IsmController/variables.toml", "cosim/engine/native/stepper.c",
            "fmu_build/package.py"} <= names
    assert not any(n.startswith("cosim/data/") for n in names)  # built outputs are not sources
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
    assert {n for n in names if n.startswith("cosim/data/fmu/")} == SHIPPED
    assert {n for n in names if n.startswith("cosim/data/native/")} == {
        "cosim/data/native/libism_stepper.so"}
    assert "cosim/engine/native/stepper.c" in names  # its digest detects a stale library
    # the build tool (fmu_build/, build_fmu.py) stays in the checkout and the sdist
    assert not any(n.startswith(("fmu_src/", "build_fmu", "fmu_build/", "tests/")) for n in names)
    assert "cosim/engine/variables.py" in names  # the table reader of ism-cosim export
    # binaries loaded through ctypes, none linked against the Python C API
    platform = sysconfig.get_platform().replace("-", "_").replace(".", "_")
    assert wheel.name.endswith(f"-py3-none-{platform}.whl")


def test_installed_paper_scenario_runs_from_an_empty_folder(venv, tmp_path):
    proc = _run([venv / "ism-cosim", "paper"], cwd=tmp_path, env=_clean_env())
    assert proc.stdout.count("stopped by path_done") == 4
    assert "Python master" not in proc.stderr  # no fallback from the native loop
    assert (tmp_path / "results" / "paper" / "fig1.png").stat().st_size > 10_000
    assert len((tmp_path / "results" / "paper" / "summary.csv").read_text().splitlines()) == 5


def test_installed_closed_loop_runs_on_the_shipped_native_stepper(venv, tmp_path):
    script = """
import json, warnings
warnings.simplefilter("error", RuntimeWarning)  # a fallback to the Python loop fails the run
import cosim
from cosim.engine import locate, native
from cosim.engine.master import run_closed_loop
c, p = locate.fmu_files(["IsmController", "DubinsPlant"], 3)
res = run_closed_loop(c, p, h=0.01, t_end=2.0, engine="auto")
print(json.dumps({"engine": res.meta["engine"], "steps": res.meta["steps"],
                  "files": [cosim.__file__, str(native.library_path()), str(c), str(p)]}))
"""
    proc = _run([venv / "python", "-c", script], cwd=tmp_path, env=_clean_env())
    out = json.loads(proc.stdout.splitlines()[-1])
    assert out["engine"] == "native" and out["steps"] == 200
    venv_root = venv.parent.resolve()
    for f in out["files"]:
        assert Path(f).resolve().is_relative_to(venv_root), f"{f} is not from the installed package"


def test_installed_fmus_command_writes_every_shipped_fmu_valid(venv, tmp_path):
    from fmpy.validation import validate_fmu

    proc = _run([venv / "ism-cosim", "fmus", "--out", "fmus"], cwd=tmp_path, env=_clean_env())
    out = tmp_path / "fmus"
    written = {p.relative_to(out).as_posix() for p in out.rglob("*.fmu")}
    assert {f"cosim/data/fmu/{name}" for name in written} == SHIPPED
    assert proc.stdout.count("wrote ") == len(SHIPPED)
    for name in sorted(written):
        assert validate_fmu(str(out / name)) == [], name


def test_installed_export_writes_the_ssp_archive_from_an_empty_folder(venv, tmp_path):
    """ism-cosim export reads the variable tables from the shipped FMUs, not from a checkout."""
    import zipfile

    _run([venv / "ism-cosim", "export", "--out", "export", "--no-container"], cwd=tmp_path,
         env=_clean_env())
    with zipfile.ZipFile(tmp_path / "export" / "ClosedLoop.ssp") as z:
        names = set(z.namelist())
    assert {"SystemStructure.ssd", "resources/IsmController.fmu",
            "resources/DubinsPlant.fmu"} <= names


def test_the_wheel_build_fails_rather_than_ship_without_the_native_stepper(tmp_path, monkeypatch,
                                                                           capsys):
    import build_fmu
    from fmu_build import native as native_build

    monkeypatch.setattr(native_build, "compiler", lambda: ["false"])  # a C compiler that fails
    args = ["--out", str(tmp_path / "fmu"), "--work", str(tmp_path / "work"),
            "--native-dir", str(tmp_path / "native"), "--model", "DubinsPlant", "--fmi-version", "2"]
    assert build_fmu.main([*args, "--require-native"]) == 1  # what hatch_build.py asks for
    assert "native stepper not built" in capsys.readouterr().err
    assert (tmp_path / "fmu" / "fmi2" / "DubinsPlant.fmu").is_file()  # it did get that far
    assert not (tmp_path / "native").exists() or not any((tmp_path / "native").iterdir())
