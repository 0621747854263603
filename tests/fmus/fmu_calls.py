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


def replay_after_restore(path, params: dict, drive, k_split: int, k_end: int):
    """Steps k_split..k_end of an uninterrupted run, and of a fresh instance into which the
    state serialised after step k_split was restored: ``drive(fmu, k0, k1, rows)`` takes the
    steps k0..k1 and appends the outputs to rows. Returns (uninterrupted, resumed)."""
    full, resumed = [], []
    with Fmu(path) as f:
        f.setup()
        f.set(**params)
        f.exit_init()
        drive(f, 0, k_split, full)
        s = f._slave.getFMUState()
        image = bytes(f._slave.serializeFMUState(s))
        f._slave.freeFMUState(s)
        drive(f, k_split, k_end, full)
    with Fmu(path) as g:
        g.setup()
        g.set(**params)
        g.exit_init()
        s = g._slave.deserializeFMUState(image)
        g._slave.setFMUState(s)
        g._slave.freeFMUState(s)
        drive(g, k_split, k_end, resumed)
    return full[k_split:], resumed
