"""The FMUs as an importer sees them: valid model descriptions, the binary and the sources to
rebuild it, the platforms, and a state machine that answers a call in the wrong state, a wrong
token or an interface the FMU lacks with an error and its reason (never a crash).

Misuse goes straight to the FMU through fmpy's low-level slave (``fmu._slave``) so that it is
the C state machine answering, not the Python wrapper's own guards.
"""
from __future__ import annotations

import shutil
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from conftest import FMI_VERSIONS, fmu_path
from cosim.engine.fmus import Fmu, FmuError
from fmu_calls import PAIRS, REBUILT_PAIRS, messages, set_real


@pytest.mark.parametrize("model,version", PAIRS)
def test_fmpy_validate_finds_no_problem(fmu_dir, model, version):
    assert validate_fmu(str(fmu_path(fmu_dir, model, version))) == []


@pytest.mark.parametrize("model,version", REBUILT_PAIRS)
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
    name, it is an error. (The binaries themselves: tests/fmus/test_cross.py.)"""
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


@pytest.mark.parametrize("model,version", PAIRS)
def test_call_in_wrong_state_is_an_error_with_a_reason(fmu_dir, model, version):
    with Fmu(fmu_path(fmu_dir, model, version)) as fmu:
        with pytest.raises(FMICallException):
            fmu._slave.doStep(0.0, 1e-3)
        assert "must not be called in Instantiated" in messages(fmu)
        with pytest.raises(FMICallException):
            fmu._slave.exitInitializationMode()
        assert "ExitInitializationMode must not be called in Instantiated" in messages(fmu)
        fmu.setup()
        fmu.exit_init()
        parameter = "R"
        with pytest.raises(FMICallException):
            set_real(fmu, parameter, 1.0)
        assert "parameter 'R' is fixed after initialization" in messages(fmu)
        output = fmu.output_names[0]
        with pytest.raises(FMICallException):
            set_real(fmu, output, 1.0)
        assert f"variable '{output}' is an output and cannot be set" in messages(fmu)
        # a step from the wrong time is refused: it would shift the disturbance profiles
        with pytest.raises(FMICallException):
            fmu._slave.doStep(0.5, 1e-3)
        assert "does not match the FMU time" in messages(fmu)


def test_fmi3_refuses_model_exchange_with_a_message(fmu_dir):
    """The controllers are sampled: co-simulation only (the plant serves Model Exchange too,
    tests/fmus/test_model_exchange.py)."""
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


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_start_time_beyond_the_horizon_is_refused(fmu_dir, version):
    """startTime 1e300 with the telegraph profile never returned from exitInitializationMode."""
    with Fmu(fmu_path(fmu_dir, "DubinsPlant", version)) as fmu:
        with pytest.raises(FmuError, match=r"start time 1e\+300 is outside the time horizon "
                                           r"\[-1e\+09, 1e\+09\] s"):
            fmu.setup(start_time=1e300)
    with Fmu(fmu_path(fmu_dir, "DubinsPlant", version)) as fmu:
        with pytest.raises(FmuError, match="stop time"):
            fmu.setup(start_time=0.0, stop_time=2e9)
