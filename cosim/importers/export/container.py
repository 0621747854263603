"""Build the closed loop as one co-simulation FMU (``ClosedLoop.fmu``) with fmu-manipulation-toolbox.

The toolbox's ``fmucontainer`` wraps FMUs into a container FMU whose binary runs them at a fixed
internal step.  fmpy has a container of its own (``fmpy.fmucontainer``); with FMI 2.0
components it fails ("unknown variant `Real`") and the String start values it writes are
rejected by its own schema, so the toolbox is used.  It is a build tool, installed with the
optional extra ``pip install ism-dubins-fmi[export]``.

What the container is (generated from the variable tables through :mod:`cosim.importers.export.system`):

- the plant and the controller (instances ``Plant`` and ``Controller``), linked by the five
  connections of the loop, stepped at the internal step h;
- ``sequential`` scheduling with the plant first: the plant steps over [t_k, t_k+1) with the
  controller output of t_k, then the controller reads the plant at t_k+1 and computes its output
  for the next step.  That is the Gauss-Seidel ordering of :mod:`cosim.engine.master` (no delay), and
  at initialisation the controller sees the plant's initial pose;
- every parameter of both FMUs exposed under its own name, the controller's R, v, d1_bar and
  d2_bar each feeding the plant parameter that takes the same value in every scenario
  (:data:`~cosim.importers.export.system.SHARED_PARAMETERS`: R, v_max, d1_bar, d2_bar); every output of
  both FMUs exposed under its own name.

The container keeps the start values of the embedded FMUs (the variable tables' defaults), not
the scenario's: the toolbox (2.0) re-applies container start values when an FMI 3.0 container
enters initialization mode, which silently overrides parameters an importer set before it
(fmpy's simulate_fmu does); importers set the scenario (x0, y0, theta0, disturbance, ...).
"""
from __future__ import annotations

import logging
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

from .system import CONTROLLER, PLANT, SHARED_PARAMETERS, ClosedLoopSystem

__all__ = ["CONTAINER_NAME", "container_interface", "build_container", "ContainerBuildError"]

CONTAINER_NAME = "ClosedLoop"
#: Order of the embedded FMUs in the container: the sequential schedule steps them in this order.
SCHEDULE = (PLANT, CONTROLLER)


class ContainerBuildError(RuntimeError):
    """fmu-manipulation-toolbox is missing or could not build the container."""


def container_interface(system: ClosedLoopSystem) -> tuple[dict[str, list[tuple[str, str]]],
                                                           dict[str, tuple[str, str]]]:
    """(inputs, outputs) of the container: exposed name -> [(component, variable), ...] for the
    parameters (fan-out for the shared ones), exposed name -> (component, variable) for the
    outputs."""
    ctrl, plant = system.component(CONTROLLER), system.component(PLANT)
    inputs: dict[str, list[tuple[str, str]]] = {}
    for v in ctrl.connectors:
        if v.causality == "parameter":
            inputs[v.name] = [(CONTROLLER, v.name)]
            if v.name in SHARED_PARAMETERS:
                inputs[v.name].append((PLANT, SHARED_PARAMETERS[v.name]))
    shared_plant = set(SHARED_PARAMETERS.values())
    for v in plant.connectors:
        if v.causality == "parameter" and v.name not in shared_plant:
            if v.name in inputs:
                raise ValueError(f"parameter name {v.name!r} exists in both FMUs; add it to "
                                 "SHARED_PARAMETERS or rename it")
            inputs[v.name] = [(PLANT, v.name)]
    outputs: dict[str, tuple[str, str]] = {}
    for comp in (ctrl, plant):
        for v in comp.connectors:
            if v.causality == "output":
                if v.name in outputs or v.name in inputs:
                    raise ValueError(f"output name {v.name!r} is not unique in the container")
                outputs[v.name] = (comp.name, v.name)
    for name, targets in inputs.items():
        types = {system.component(c).variable(n).type for c, n in targets}
        if len(types) != 1:
            raise ValueError(f"container parameter {name!r} feeds variables of types {types}")
    return inputs, outputs


@contextmanager
def _quiet_toolbox():
    """The toolbox logs every step of the build at INFO, and warns that the controller-plant
    loop is cut at initialisation (intended: the plant initialises first, from its parameters)."""
    log = logging.getLogger("fmu_manipulation_toolbox")
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        log.setLevel(level)


def build_container(system: ClosedLoopSystem, path: str | Path) -> Path:
    """Write the container FMU to ``path`` (FMI version of the system's FMUs)."""
    try:
        from fmu_manipulation_toolbox.assembly import AssemblyNode
    except ImportError as e:
        raise ContainerBuildError(
            "building ClosedLoop.fmu needs fmu-manipulation-toolbox: "
            "pip install 'ism-dubins-fmi[export]' (or pip install fmu-manipulation-toolbox)") from e
    path = Path(path)
    inputs, outputs = container_interface(system)
    work = Path(tempfile.mkdtemp(prefix="ism_container_"))
    try:
        # The toolbox names embedded FMUs by file name: copy them to <component>.fmu.
        files = {}
        for name in SCHEDULE:
            files[name] = f"{name}.fmu"
            shutil.copy2(system.component(name).fmu, work / files[name])
        node = AssemblyNode(f"{CONTAINER_NAME}.fmu", step_size=system.h, sequential=True,
                            auto_link=False, auto_input=False, auto_output=False,
                            auto_parameter=False, auto_local=False)
        for name in SCHEDULE:
            node.add_fmu(files[name])
        for c in system.connections:
            node.add_link(files[c.start_element], c.start_connector,
                          files[c.end_element], c.end_connector)
        for exposed, targets in inputs.items():
            for comp, var in targets:
                node.add_input(exposed, files[comp], var)
        for exposed, (comp, var) in outputs.items():
            node.add_output(files[comp], var, exposed)
        try:
            with _quiet_toolbox():
                node.make_fmu(work, fmi_version=system.fmi_version)
        except Exception as e:  # the toolbox raises its own error classes and plain exceptions
            raise ContainerBuildError(f"fmu-manipulation-toolbox could not build the container: "
                                      f"{e}") from e
        built = work / f"{CONTAINER_NAME}.fmu"
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        shutil.copy2(built, tmp)
        tmp.replace(path)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return path
