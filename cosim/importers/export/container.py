"""Build the closed loop as one co-simulation FMU (``ClosedLoop.fmu``) with fmu-manipulation-toolbox.

The toolbox's ``fmucontainer`` wraps FMUs into a container FMU whose binary runs them at a fixed
internal step.  fmpy has a container of its own (``fmpy.fmucontainer``); with FMI 2.0
components it fails ("unknown variant `Real`") and the String start values it writes are
rejected by its own schema, so the toolbox is used.  It is a build tool, installed with the
optional extra: ``python -m pip install -e ".[export]"`` in a checkout
(:data:`INSTALL_ADVICE`).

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
  both FMUs exposed under its own name, and the inputs the loop leaves open (the plant's
  d1_in, d2_in) as the container's inputs;
- the scenario's default experiment (stopTime t_end, stepSize h) and the components' licence.

The FMI 2.0 container carries the scenario (the system's ``default`` parameter set) as its
start values, so that it runs the exported loop as it is, and an importer's values win over
them.  The FMI 3.0 container keeps the variable tables' defaults and the scenario is the SSP's
alone: the toolbox (2.0) re-applies the container's start values when an FMI 3.0 container
enters initialization mode, which would silently override every parameter an importer set
before it (fmpy's simulate_fmu does); tests/cosim/test_export.py checks that this is still so.
"""
from __future__ import annotations

import json
import logging
import re
import shutil
import tempfile
import zipfile
from contextlib import contextmanager
from pathlib import Path
from xml.sax.saxutils import quoteattr

from .system import CONTROLLER, PLANT, SHARED_PARAMETERS, ClosedLoopSystem

__all__ = ["CONTAINER_NAME", "CARRIES_SCENARIO", "container_interface", "container_start_values",
           "build_container", "ContainerBuildError", "INSTALL_ADVICE"]

#: what to do when fmu-manipulation-toolbox is missing: commands that work from a checkout
INSTALL_ADVICE = ("building ClosedLoop.fmu needs fmu-manipulation-toolbox: in the checkout run "
                  "python -m pip install -e \".[export]\" (or python -m pip install "
                  "fmu-manipulation-toolbox), or give --no-container to write ClosedLoop.ssp alone")

CONTAINER_NAME = "ClosedLoop"
#: Order of the embedded FMUs in the container: the sequential schedule steps them in this order.
SCHEDULE = (PLANT, CONTROLLER)
#: FMI versions whose container carries the scenario as its start values (module docstring)
CARRIES_SCENARIO = (2,)


class ContainerBuildError(RuntimeError):
    """fmu-manipulation-toolbox is missing or could not build the container."""


def container_interface(system: ClosedLoopSystem) -> tuple[dict[str, list[tuple[str, str]]],
                                                           dict[str, tuple[str, str]]]:
    """(inputs, outputs) of the container: exposed name -> [(component, variable), ...] for the
    parameters (fan-out for the shared ones) and the inputs no connection of the loop drives
    (the plant's disturbance inputs d1_in, d2_in, which its ``input`` profile applies), exposed
    name -> (component, variable) for the outputs."""
    ctrl, plant = system.component(CONTROLLER), system.component(PLANT)
    inputs: dict[str, list[tuple[str, str]]] = {}
    for v in ctrl.connectors:
        if v.causality == "parameter":
            inputs[v.name] = [(CONTROLLER, v.name)]
            if v.name in SHARED_PARAMETERS:
                inputs[v.name].append((PLANT, SHARED_PARAMETERS[v.name]))
    shared_plant = set(SHARED_PARAMETERS.values())
    driven = {(c.end_element, c.end_connector) for c in system.connections}
    for comp in (ctrl, plant):  # inputs the loop leaves open (the plant's d1_in, d2_in)
        for v in comp.connectors:
            if v.causality == "input" and (comp.name, v.name) not in driven:
                inputs[v.name] = [(comp.name, v.name)]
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


def _start_text(name: str, value) -> str:
    """A value as the toolbox's start-value text: floats by their repr (read back exactly); a
    JSON document (a path) without its insignificant white space, since the toolbox's
    container file separates values by spaces."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    text = str(value)
    if isinstance(value, str) and text.lstrip().startswith("{"):
        text = json.dumps(json.loads(text), separators=(",", ":"), ensure_ascii=False)
    if isinstance(value, str) and any(c.isspace() for c in text):
        raise ContainerBuildError(
            f"the container cannot carry {name} = {value!r} as its start value: "
            "fmu-manipulation-toolbox's container file cannot hold white space in a String; "
            "use a value without spaces, or the SSP archive (export --no-container)")
    return text


def container_start_values(system: ClosedLoopSystem) -> dict[tuple[str, str], str]:
    """(component, variable) -> start value of the container: the system's ``default``
    parameter set where it differs from the variable table's default."""
    out = {}
    default = system.parameter_sets[0]
    for comp, values in default.values.items():
        table = system.component(comp)
        for name, value in values.items():
            start = table.variable(name).start
            if value != start:
                out[(comp, name)] = _start_text(f"{comp}.{name}", value)
    return out


#: how the toolbox (2.0) writes a String start value in modelDescription.xml: after a line feed
#: that its container file does not have, so the XML would tell importers that set start
#: values "\ntelegraph", which the plant refuses, while the container runs "telegraph"
_STRING_START_LF = (('<String start="&#10;', '<String start="'), ('<Start value="&#10;', '<Start value="'))


def _model_description_fixed(text: str, system: ClosedLoopSystem) -> str:
    """The toolbox's model description with what it cannot be told: the String start values
    without the line feed (the values the container runs); the default experiment of the
    scenario (the toolbox writes stopTime 1.0 whatever the system's); and the components'
    licence and copyright (the toolbox writes "Proprietary", while the embedded FMUs are free
    to hand on under theirs)."""
    from fmpy import read_model_description

    for wrong, right in _STRING_START_LF:
        text = text.replace(wrong, right)
    text, n = re.subn(r"<DefaultExperiment\b[^>]*/>",
                      f'<DefaultExperiment startTime="0.0" stopTime="{system.t_end!r}" '
                      f'stepSize="{system.h!r}"/>', text, count=1)
    if n != 1:
        raise ContainerBuildError("the toolbox's modelDescription.xml has no DefaultExperiment")
    plant = read_model_description(str(system.component(PLANT).fmu))
    head = re.search(r"<fmiModelDescription\b[^>]*>", text)
    tag = head.group(0)
    for name in ("license", "copyright"):
        value = quoteattr(getattr(plant, name) or "")
        tag, n = re.subn(rf'\b{name}="[^"]*"', lambda _m, n=name, v=value: f"{n}={v}", tag)
        if n == 0:
            tag = tag[:-1] + f" {name}={value}>"
    return text[:head.start()] + tag + text[head.end():]


def _copy_finished(fmu: Path, dest: Path, system: ClosedLoopSystem) -> None:
    """Copy the container FMU with its model description fixed (:func:`_model_description_fixed`);
    every other entry byte for byte."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as out:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = _model_description_fixed(data.decode("utf-8"), system).encode("utf-8")
            out.writestr(item, data)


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


def build_container(system: ClosedLoopSystem, path: str | Path, start_values: bool | None = None
                    ) -> Path:
    """Write the container FMU to ``path`` (FMI version of the system's FMUs), with the scenario
    as its start values if ``start_values`` (default: for the versions in
    :data:`CARRIES_SCENARIO`)."""
    try:
        from fmu_manipulation_toolbox.assembly import AssemblyNode
    except ImportError as e:
        raise ContainerBuildError(INSTALL_ADVICE) from e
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
        if system.fmi_version in CARRIES_SCENARIO if start_values is None else start_values:
            for (comp, var), text in container_start_values(system).items():
                node.add_start_value(files[comp], var, text)
        try:
            with _quiet_toolbox():
                node.make_fmu(work, fmi_version=system.fmi_version)
        except Exception as e:  # the toolbox raises its own error classes and plain exceptions
            raise ContainerBuildError(f"fmu-manipulation-toolbox could not build the container: "
                                      f"{e}") from e
        built = work / f"{CONTAINER_NAME}.fmu"
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        _copy_finished(built, tmp, system)
        tmp.replace(path)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return path
