"""The FMUs as an importer sees them: validity, and errors (never crashes) for misuse.

Misuse goes straight to the FMU through fmpy's low-level slave (``fmu._slave``) so that it is
the C state machine and range checks answering, not the Python wrapper's own guards.
"""
from __future__ import annotations

import math
import shutil
import subprocess
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from conftest import FMI_VERSIONS, MODELS, fmu_path
from cosim.engine.fmus import Fmu, FmuError

PAIRS = [(m, v) for m in MODELS for v in FMI_VERSIONS]


def _messages(fmu: Fmu) -> str:
    return "\n".join(m.message for m in fmu.log)


def _set_real(fmu: Fmu, name: str, value: float) -> None:
    slave, vr = fmu._slave, [fmu.variables[name].valueReference]
    (slave.setReal if fmu.fmi_major == 2 else slave.setFloat64)(vr, [value])


def _get_real(fmu: Fmu, name: str) -> float:
    slave, vr = fmu._slave, [fmu.variables[name].valueReference]
    return (slave.getReal if fmu.fmi_major == 2 else slave.getFloat64)(vr)[0]


@pytest.mark.parametrize("model,version", PAIRS)
def test_fmpy_validate_finds_no_problem(fmu_dir, model, version):
    assert validate_fmu(str(fmu_path(fmu_dir, model, version))) == []


@pytest.mark.parametrize("model,version", PAIRS)
def test_fmu_carries_binary_and_rebuildable_sources(fmu_dir, rebuilt_from_sources, model, version):
    """`fmpy compile` needs sources/buildDescription.xml; rebuilding from the archive's own
    sources gives a binary that behaves the same (checked on the first outputs)."""
    path = fmu_path(fmu_dir, model, version)
    names = zipfile.ZipFile(path).namelist()
    binary = "binaries/linux64/" if version == 2 else "binaries/x86_64-linux/"
    assert f"{binary}{model}.so" in names
    assert "sources/buildDescription.xml" in names and "sources/model.c" in names
    md = read_model_description(str(path))
    assert md.buildConfigurations and md.buildConfigurations[0].sourceFileSets[0].sourceFiles
    values = []
    for p in (path, rebuilt_from_sources[model, version]):
        with Fmu(p) as fmu:
            fmu.setup()
            values.append(fmu.get(list(fmu.output_names)))
    assert values[0] == values[1]


def test_platforms_left_out_are_named_with_the_package_that_brings_them(monkeypatch):
    """By default a platform whose compiler is missing is left out with the reason; asked for by
    name, it is an error. (The binaries themselves: tests/test_cross.py.)"""
    import build_fmu
    from fmu_build import platforms

    real_which = shutil.which
    monkeypatch.setattr(platforms.shutil, "which",
                        lambda name: None if name == "aarch64-linux-gnu-gcc" else real_which(name))
    chosen, left_out = platforms.select(None)
    assert "aarch64-linux" not in [p.name for p in chosen]
    assert ("aarch64-linux: aarch64-linux-gnu-gcc not found (apt-get install gcc-aarch64-linux-gnu)"
            in left_out)
    with pytest.raises(platforms.CrossBuildError, match="cannot build aarch64-linux"):
        platforms.select(["x86_64-linux", "aarch64-linux"])
    assert build_fmu.main(["--platforms", "aarch64-linux", "--model", "DubinsPlant"]) == 2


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


@pytest.mark.parametrize("model,version", PAIRS)
def test_call_in_wrong_state_is_an_error_with_a_reason(fmu_dir, model, version):
    with Fmu(fmu_path(fmu_dir, model, version)) as fmu:
        with pytest.raises(FMICallException):
            fmu._slave.doStep(0.0, 1e-3)
        assert "must not be called in Instantiated" in _messages(fmu)
        with pytest.raises(FMICallException):
            fmu._slave.exitInitializationMode()
        assert "ExitInitializationMode must not be called in Instantiated" in _messages(fmu)
        fmu.setup()
        fmu.exit_init()
        parameter = "R"
        with pytest.raises(FMICallException):
            _set_real(fmu, parameter, 1.0)
        assert "parameter 'R' is fixed after initialization" in _messages(fmu)
        output = fmu.output_names[0]
        with pytest.raises(FMICallException):
            _set_real(fmu, output, 1.0)
        assert f"variable '{output}' is an output and cannot be set" in _messages(fmu)
        # a step from the wrong time is refused: it would shift the disturbance profiles
        with pytest.raises(FMICallException):
            fmu._slave.doStep(0.5, 1e-3)
        assert "does not match the FMU time" in _messages(fmu)


@pytest.mark.parametrize("model,version", PAIRS)
def test_non_finite_and_out_of_range_values_are_rejected_not_clamped(fmu_dir, model, version):
    with Fmu(fmu_path(fmu_dir, model, version)) as fmu:
        fmu.setup()
        name = fmu.input_names[0]
        before = _get_real(fmu, name)
        for bad in (math.nan, math.inf, -math.inf):
            with pytest.raises(FMICallException):
                _set_real(fmu, name, bad)
            assert _get_real(fmu, name) == before  # the rejected value was not applied
        assert "is not a finite number; the value was rejected" in _messages(fmu)
        with pytest.raises(FMICallException):
            _set_real(fmu, "R", -1.0)
        assert "R = -1 is below its minimum" in _messages(fmu)
        assert _get_real(fmu, "R") == 0.8
        # strings of any length are held (a long path document), not refused or cut
        string_name = "disturbance" if model == "DubinsPlant" else "path"
        long_text = "x" * 3000
        fmu.set(**{string_name: long_text})
        assert fmu.get(string_name) == long_text
        with pytest.raises(FMICallException):
            fmu._slave.doStep(0.0, -1e-3)


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("params,condition", [
    ({"p": 0.1}, "eq. (13) p range violated: p = 0.1, admissible 0.181818 <= p < 1"),
    ({"p": 1.0}, "eq. (13) p range"),
    ({"q": 0.9}, "eq. (18) q range violated: q = 0.9, admissible 0.181818 <= q <= 0.818182"),
    ({"q": 0.1}, "eq. (18) q range"),
    ({"d1_bar": 0.2, "d2_bar": 0.5}, "eq. (19) admissible disturbances violated"),
    ({"R": 2.0}, "eq. (10) minimum path radius violated"),
    ({"path": "nowhere"}, "unknown path 'nowhere'; known paths: paper"),
])
def test_inadmissible_controller_parameters_are_refused_with_the_condition(
        fmu_dir, version, params, condition):
    with Fmu(fmu_path(fmu_dir, "IsmController", version)) as fmu:
        fmu.setup()
        fmu.set(**params)
        with pytest.raises(FmuError) as info:
            fmu.exit_init()
        assert condition in str(info.value)


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_admissible_bounds_are_accepted(fmu_dir, version):
    """Remark 1: p exactly at its minimum (computed in Python) is admissible."""
    from ism_controller.design import p_min

    with Fmu(fmu_path(fmu_dir, "IsmController", version)) as fmu:
        fmu.setup()
        fmu.set(p=p_min(0.1, 0.1), q=p_min(0.1, 0.1))
        fmu.exit_init()
        assert fmu.state == "step"


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_unknown_disturbance_is_refused(fmu_dir, version):
    with Fmu(fmu_path(fmu_dir, "DubinsPlant", version)) as fmu:
        fmu.setup()
        fmu.set(disturbance="gusty")
        with pytest.raises(FmuError, match="Unknown disturbance 'gusty'; known profiles: none, constant"):
            fmu.exit_init()


def test_fmi3_refuses_model_exchange_with_a_message(fmu_dir):
    """The controllers are sampled: co-simulation only (the plant serves Model Exchange too,
    tests/test_model_exchange.py)."""
    from fmpy import extract
    from fmpy.fmi3 import FMU3Model

    path = fmu_path(fmu_dir, "IsmController", 3)
    md = read_model_description(str(path))
    messages = []
    model = FMU3Model(guid=md.guid, unzipDirectory=extract(str(path)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="me")
    with pytest.raises(Exception, match="Failed to instantiate"):
        model.instantiate(logMessage=lambda env, status, cat, msg: messages.append(msg.decode()))
    model.freeLibrary()
    assert messages == ["IsmController implements co-simulation only, not model exchange."]


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_wrong_instantiation_token_is_refused(fmu_dir, version):
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    path = fmu_path(fmu_dir, "IsmController", version)
    md = read_model_description(str(path))
    cls = FMU2Slave if version == 2 else FMU3Slave
    slave = cls(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=extract(str(path)),
                modelIdentifier=md.coSimulation.modelIdentifier, instanceName="stale")
    with pytest.raises(Exception, match="Failed to instantiate"):
        if version == 2:
            slave.instantiate()
        else:
            slave.instantiate(logMessage=lambda *a: None)
    slave.freeLibrary()
