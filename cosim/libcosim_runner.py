"""Run the FMI 2.0 closed loop in libcosim (OSP, through ``libcosimpy``) as a third-party check.

libcosim is an independent importer: its trajectory must match this project's master in the
ordering libcosim uses. Its fixed-step algorithm steps every slave from the values exchanged at
the end of the previous step, which is the Jacobi ordering of docs/design.md, "Master: orderings"
(the tests show it). libcosim counts time in integer nanoseconds, so h must be a whole number of
them.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping

import numpy as np
from fmpy import read_model_description

#: Connections of the closed loop: (from slave, output) -> (to slave, input).
CONNECTIONS = (
    (("plant", "x"), ("controller", "x")),
    (("plant", "y"), ("controller", "y")),
    (("plant", "theta"), ("controller", "theta")),
    (("controller", "omega"), ("plant", "omega")),
    (("controller", "v_cmd"), ("plant", "v")),
)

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
    after each step, keyed like :class:`cosim.master.CosimResult` ("plant.x", "controller.omega",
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
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    real_outputs = {name: [v for v in variables[name].values()
                           if v.causality == "output" and v.type == "Real"] for name in paths}
    record = {f"{name}.{v.name}": np.empty(n_steps) for name in paths for v in real_outputs[name]}
    time = np.empty(n_steps)
    for k in range(n_steps):
        if not execution.step(1):
            raise RuntimeError(f"libcosim failed at step {k}")
        time[k] = execution.status().current_time / NANOSECONDS
        for name in paths:
            refs = [v.valueReference for v in real_outputs[name]]
            for v, value in zip(real_outputs[name], observer.last_real_values(index[name], refs)):
                record[f"{name}.{v.name}"][k] = value
    record["time"] = time
    return record
