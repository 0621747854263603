"""One FMU binary among others in one process: it exports the FMI functions only (also when
rebuilt from its own sources), declares the math library it needs, and runs a correct loop when
every FMU is loaded with RTLD_GLOBAL (no symbol of one FMU interposes another's).
"""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import fuzz_fmi
from conftest import FMI_VERSIONS, ROOT, fmu_path
from fmu_calls import REBUILT_PAIRS


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_binary_declares_the_math_library(fmu_dir, version, tmp_path):
    """A bare C importer (no libm loaded) must be able to dlopen the binary."""
    readelf = shutil.which("readelf")
    if readelf is None:
        pytest.skip("readelf (binutils) not installed")
    binary = "binaries/linux64/" if version == 2 else "binaries/x86_64-linux/"
    with zipfile.ZipFile(fmu_path(fmu_dir, "DubinsPlant", version)) as zf:
        so = zf.extract(f"{binary}DubinsPlant.so", tmp_path)
    dynamic = subprocess.run([readelf, "-d", so], capture_output=True, text=True, check=True).stdout
    assert "Shared library: [libm.so" in dynamic


def _exported(so: Path) -> list[str]:
    out = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True,
                         check=True).stdout
    return [line.split()[-1] for line in out.splitlines() if line.strip()]


def _binary(fmu_dir, model, version, tmp_path) -> Path:
    unzipped = fuzz_fmi.unzip(fmu_path(fmu_dir, model, version), tmp_path / f"fmi{version}" / model)
    return fuzz_fmi.binary_of(unzipped, version, model)


@pytest.mark.skipif(shutil.which("nm") is None, reason="nm (binutils) not installed")
@pytest.mark.parametrize("model,version", REBUILT_PAIRS)
def test_only_fmi_functions_are_exported_also_when_rebuilt_from_the_sources(
        fmu_dir, rebuilt_from_sources, model, version, tmp_path):
    """What the project builds, and what fmpy compile builds from sources/ with no flags of ours."""
    prefix = f"fmi{version}"
    exported = _exported(_binary(fmu_dir, model, version, tmp_path / "built"))
    assert exported and all(s.startswith(prefix) for s in exported), exported
    rebuilt_root = rebuilt_from_sources[model, version].parent.parent
    rebuilt = _exported(_binary(rebuilt_root, model, version, tmp_path / "rebuilt"))
    assert rebuilt and all(s.startswith(prefix) for s in rebuilt), rebuilt
    assert f"{prefix}DoStep" in rebuilt


LOOP = r"""
import ctypes, json, os, sys
sys.path.insert(0, {tests!r})
import fuzz_fmi
from fuzz_fmi import c_double, c_uint32, c_bool, byref

mode = os.RTLD_GLOBAL if sys.argv[1] == "global" else os.RTLD_LOCAL
version = {version}
fmus = json.loads(sys.argv[2])  # model -> (binary, unzipped dir)
libs = {{m: ctypes.CDLL(so, mode=mode) for m, (so, _) in fmus.items()}}  # all of them, in order
for lib in libs.values():
    fuzz_fmi.bind(lib, version)
messages = []

def instantiate(model, params):
    from fuzz_fmi import read_variables
    from pathlib import Path
    _, _, token, variables = read_variables(Path(fmus[model][1]))
    vr = {{v.name: v.valueReference for v in variables}}
    lib = libs[model]
    if version == 2:
        cb = fuzz_fmi.Fmi2Callbacks(LOG2, fuzz_fmi.FMI2_ALLOC(0), fuzz_fmi.FMI2_FREE(0),
                                    fuzz_fmi.FMI2_STEP_FINISHED(0), None)
        CALLBACKS.append(cb)
        c = lib.fmi2Instantiate(model.encode(), 1, token.encode(), b"", byref(cb), 0, 0)
        assert lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == 0
        assert lib.fmi2EnterInitializationMode(c) == 0
    else:
        c = lib.fmi3InstantiateCoSimulation(model.encode(), token.encode(), b"", False, False,
                                            False, False, None, 0, None, LOG3,
                                            fuzz_fmi.FMI3_INTERMEDIATE(0))
        assert lib.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0) == 0
    for name, value in params.items():
        set_reals(lib, c, [vr[name]], [value])
    assert (lib.fmi2ExitInitializationMode if version == 2 else lib.fmi3ExitInitializationMode)(c) == 0, messages
    return lib, c, vr

def set_reals(lib, c, vrs, values):
    a, b = (c_uint32 * len(vrs))(*vrs), (c_double * len(vrs))(*values)
    st = lib.fmi2SetReal(c, a, len(vrs), b) if version == 2 else lib.fmi3SetFloat64(c, a, len(vrs), b, len(vrs))
    assert st == 0, messages

def get_reals(lib, c, vrs):
    a, b = (c_uint32 * len(vrs))(*vrs), (c_double * len(vrs))()
    st = lib.fmi2GetReal(c, a, len(vrs), b) if version == 2 else lib.fmi3GetFloat64(c, a, len(vrs), b, len(vrs))
    assert st == 0, messages
    return list(b)

def step(lib, c, t, h):
    if version == 2:
        st = lib.fmi2DoStep(c, t, h, 1)
    else:
        f = [c_bool() for _ in range(3)]
        st = lib.fmi3DoStep(c, t, h, True, *map(byref, f), byref(c_double()))
    assert st == 0, messages

LOG2 = fuzz_fmi.FMI2_LOGGER(lambda env, n, st, cat, fmt, msg: messages.append(msg.decode()))
LOG3 = fuzz_fmi.FMI3_LOG(lambda env, st, cat, msg: messages.append(msg.decode()))
CALLBACKS = []
ctrl, cc, cvr = instantiate("IsmController", {{}})
plant, pc, pvr = instantiate("DubinsPlant", {{"x0": 0.0, "y0": 4.1, "theta0": 3.0}})
h, worst = 1e-3, 0.0
for k in range(4000):
    x, y, th = get_reals(plant, pc, [pvr["x"], pvr["y"], pvr["theta"]])
    set_reals(ctrl, cc, [cvr["x"], cvr["y"], cvr["theta"]], [x, y, th])
    omega, v, y_tilde = get_reals(ctrl, cc, [cvr["omega"], cvr["v_cmd"], cvr["y_tilde"]])
    if k > 3000:
        worst = max(worst, abs(y_tilde))
    set_reals(plant, pc, [pvr["omega"], pvr["v"]], [omega, v])
    step(ctrl, cc, k * h, h)
    step(plant, pc, k * h, h)
print(json.dumps({{"pose": [x, y, th], "worst_y_tilde": worst, "messages": messages}}))
"""


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_fmus_loaded_with_rtld_global_in_one_process_run_a_correct_loop(fmu_dir, version, tmp_path):
    """All six binaries of a version loaded RTLD_GLOBAL into one process (as several importers
    do), then IsmController + DubinsPlant in closed loop: the same trajectory, bit for bit, as
    with RTLD_LOCAL: no binary's internal core_* call may bind to another FMU's copy."""
    fmus = {}
    for model in ("IsmController", "BalluchiController", "FosmController", "SosmController",
                  "LqdgController", "DubinsPlant"):
        so = _binary(fmu_dir, model, version, tmp_path)
        fmus[model] = (str(so), str(so.parents[2]))
    script = tmp_path / "loop.py"
    script.write_text(LOOP.format(tests=str(ROOT / "tests"), version=version))
    results = {}
    for mode in ("global", "local"):
        proc = subprocess.run([sys.executable, str(script), mode, json.dumps(fmus)],
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr[-3000:]
        results[mode] = json.loads(proc.stdout)
    assert results["global"] == results["local"]
    assert results["global"]["messages"] == []
    # the loop tracks the paper path: the lateral error settles within the chattering band
    assert results["global"]["worst_y_tilde"] < 0.01
