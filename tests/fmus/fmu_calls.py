"""Calls straight to an FMU's C functions through fmpy's low-level slave (``fmu._slave``), so
that it is the FMU's state machine and range checks answering, not the Python wrapper's own
guards; shared by the FMU contract tests of this folder."""
from __future__ import annotations

from conftest import FMI_VERSIONS, MODELS, REBUILT_MODELS
from cosim.engine.fmus import Fmu

#: every (model, FMI version) the project builds
PAIRS = [(m, v) for m in MODELS for v in FMI_VERSIONS]
#: the pairs that conftest's rebuilt_from_sources rebuilds
REBUILT_PAIRS = [(m, v) for m in REBUILT_MODELS for v in FMI_VERSIONS]


def messages(fmu: Fmu) -> str:
    """Everything the FMU logged, one message per line."""
    return "\n".join(m.message for m in fmu.log)


def set_real(fmu: Fmu, name: str, value: float) -> None:
    slave, vr = fmu._slave, [fmu.variables[name].valueReference]
    (slave.setReal if fmu.fmi_major == 2 else slave.setFloat64)(vr, [value])


def get_real(fmu: Fmu, name: str) -> float:
    slave, vr = fmu._slave, [fmu.variables[name].valueReference]
    return (slave.getReal if fmu.fmi_major == 2 else slave.getFloat64)(vr)[0]
