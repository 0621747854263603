"""Run the FMI 2.0 closed loop in libcosim (OSP, through ``libcosimpy``) as a third-party check:
from the loose FMUs (:func:`run_libcosim`) or from an SSP archive alone (:func:`run_libcosim_ssp`,
e.g. the ``ClosedLoop.ssp`` of ``ism-cosim export``).

libcosim is an independent importer: its trajectory must match this project's master in the
ordering libcosim uses. Its fixed-step algorithm steps every slave from the values exchanged at
the end of the previous step, which is the Jacobi ordering of docs/design.md, "Master: orderings"
(the tests show it). libcosim counts time in integer nanoseconds, so h must be a whole number of
them.
"""
from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from fmpy import read_model_description

from ..engine.wiring import CONNECTIONS

NANOSECONDS = 1_000_000_000


def _import_libcosim():
    try:
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimObserver import CosimObserver
        from libcosimpy.CosimSlave import CosimLocalSlave
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise RuntimeError("libcosim comparison needs the libcosimpy package: pip install libcosimpy") from exc
    return CosimExecution, CosimLogLevel, log_output_level, CosimObserver, CosimLocalSlave


def run_libcosim(controller_fmu: str | Path, plant_fmu: str | Path, h: float, n_steps: int,
                 controller_params: Mapping[str, object] | None = None,
                 plant_params: Mapping[str, object] | None = None) -> dict[str, np.ndarray]:
    """Step the closed loop ``n_steps`` times at ``h`` and return the real outputs of both slaves
    after each step, keyed like :class:`cosim.engine.master.CosimResult` ("plant.x", "controller.omega",
    "time"). Samples are at t = (k+1) h, k = 0..n_steps-1."""
    CosimExecution, CosimLogLevel, log_output_level, CosimObserver, CosimLocalSlave = _import_libcosim()
    step_ns = round(h * NANOSECONDS)
    if step_ns <= 0 or abs(step_ns - h * NANOSECONDS) > 1e-6 * step_ns:
        raise ValueError(f"h = {h} s is not a whole number of nanoseconds, as libcosim needs")
    if n_steps < 1:
        raise ValueError("n_steps must be at least 1")
    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_step_size(step_ns)
    paths = {"controller": Path(controller_fmu), "plant": Path(plant_fmu)}
    params = {"controller": dict(controller_params or {}), "plant": dict(plant_params or {})}
    slaves, index, variables = {}, {}, {}
    for name, path in paths.items():
        md = read_model_description(str(path))
        if md.fmiVersion != "2.0":
            raise ValueError(f"libcosim imports FMI 2.0 only; {path} is FMI {md.fmiVersion}")
        variables[name] = {v.name: v for v in md.modelVariables}
        slave = CosimLocalSlave(fmu_path=str(path.resolve()), instance_name=name)
        # libcosimpy does not check the pointer and add_local_slave segfaults on NULL
        # (docs/design.md, "Importers").
        if not slave.ptr():
            raise RuntimeError(f"libcosim could not load {path}")
        slaves[name] = slave  # keep alive as long as the execution
        index[name] = execution.add_local_slave(slave)
        if index[name] < 0:
            raise RuntimeError(f"libcosim refused {path}")
    setters = {"Real": execution.real_initial_value, "Integer": execution.integer_initial_value,
               "Boolean": execution.boolean_initial_value, "String": execution.string_initial_value}
    for name, values in params.items():
        for key, value in values.items():
            if key not in variables[name]:
                raise KeyError(f"{name} has no variable {key!r}")
            var = variables[name][key]
            setters[var.type](index[name], var.valueReference, value)
    for (src, out), (dst, inp) in CONNECTIONS:
        execution.connect_real_variables(index[src], variables[src][out].valueReference,
                                         index[dst], variables[dst][inp].valueReference)
    refs = {name: [(v.name, v.valueReference) for v in variables[name].values()
                   if v.causality == "output" and v.type == "Real"] for name in paths}
    return _record(execution, CosimObserver, {name: index[name] for name in paths}, refs, n_steps)


def run_libcosim_ssp(ssp_path: str | Path, n_steps: int) -> dict[str, np.ndarray]:
    """Run an SSP archive (or a directory with SystemStructure.ssd) in libcosim as it stands:
    libcosim reads the step from the archive's ``osp:FixedStepAlgorithm`` annotation and applies
    the first parameter binding of every component.  Returns the real outputs of every
    component after each of the ``n_steps`` steps, keyed ``"<component in lower case>.<name>"``
    (``"plant.x"`` for the component ``Plant``, as in :class:`cosim.engine.master.CosimResult`), and
    ``"time"``."""
    CosimExecution, CosimLogLevel, log_output_level, CosimObserver, _ = _import_libcosim()
    from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType

    if n_steps < 1:
        raise ValueError("n_steps must be at least 1")
    if not Path(ssp_path).exists():
        raise FileNotFoundError(f"SSP archive not found: {ssp_path}")
    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_ssp_file(str(ssp_path))
    if execution is None or execution.num_slaves() < 1:
        raise RuntimeError(f"libcosim could not load {ssp_path}")
    index, refs = {}, {}
    for info in execution.slave_infos():
        name = info.name.decode()
        index[name.lower()] = info.index
        refs[name.lower()] = [
            (v.name.decode(), v.reference) for v in execution.slave_variables(info.index)
            if v.causality == CosimVariableCausality.OUTPUT.value
            and v.type == CosimVariableType.REAL.value]
    return _record(execution, CosimObserver, index, refs, n_steps)


def _record(execution, CosimObserver, index: Mapping[str, int],
            refs: Mapping[str, list[tuple[str, int]]], n_steps: int) -> dict[str, np.ndarray]:
    """Step ``n_steps`` times, recording the listed (name, value reference) reals of each slave."""
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    record = {f"{slave}.{name}": np.empty(n_steps) for slave in refs for name, _ in refs[slave]}
    time = np.empty(n_steps)
    for k in range(n_steps):
        if not execution.step(1):
            raise RuntimeError(f"libcosim failed at step {k}")
        time[k] = execution.status().current_time / NANOSECONDS
        for slave, pairs in refs.items():
            values = observer.last_real_values(index[slave], [vr for _, vr in pairs])
            for (name, _), value in zip(pairs, values):
                record[f"{slave}.{name}"][k] = value
    record["time"] = time
    return record
