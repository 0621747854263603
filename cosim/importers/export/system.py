"""The closed loop as a system: components, connectors, connections and parameter sets.

This is what the SSP archive (:mod:`cosim.importers.export.ssp`) and the container FMU
(:mod:`cosim.importers.export.container`) are written from.  Connectors come from the variable tables
(``fmu_src/models/<Model>/variables.toml``, read by :mod:`cosim.engine.variables`), the five
connections from :mod:`cosim.engine.wiring` (the master's), and the parameter values from the scenario
functions the master's runs use (:mod:`cosim.experiments.scenarios`), so an exported system cannot drift
from the co-simulation it reproduces.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from ...engine.locate import fmu_files
from ...engine.variables import Model, Variable, load_table
from ...engine.wiring import CONTROLLER_TO_PLANT, PLANT_TO_CONTROLLER
from ...experiments.scenarios import (MODELS, PAPER_INITIAL_ERRORS, controller_parameters, default_t_end,
                         initial_pose, plant_parameters)

__all__ = ["CONTROLLER", "PLANT", "SHARED_PARAMETERS", "Component", "Connection", "ParameterSet",
           "ClosedLoopSystem", "closed_loop_system"]

#: Component names in the exported system.
CONTROLLER = "Controller"
PLANT = "Plant"

#: Controller design parameter -> the plant parameter that takes the same value in every
#: scenario (cosim.experiments.scenarios.plant_parameters: the plant's limits and disturbance bounds are
#: the design's; the lag and delay IsmController's sampling check assumes are the plant's).  The
#: container exposes each pair as one parameter.
SHARED_PARAMETERS = {"R": "R", "v": "v_max", "d1_bar": "d1_bar", "d2_bar": "d2_bar",
                     "tau_omega": "tau_omega", "delay_omega": "delay_omega"}


@dataclass(frozen=True)
class Component:
    name: str          # instance name in the system: CONTROLLER or PLANT
    model: Model       # its variable table
    fmu: Path          # the built FMU

    @property
    def connectors(self) -> tuple[Variable, ...]:
        """Inputs, outputs and parameters, in table order."""
        return self.model.variables

    def variable(self, name: str) -> Variable:
        return self.model.by_name(name)


@dataclass(frozen=True)
class Connection:
    start_element: str
    start_connector: str
    end_element: str
    end_connector: str


@dataclass(frozen=True)
class ParameterSet:
    """Named values for the parameters of each component (``values[component][variable]``)."""

    name: str
    description: str
    values: Mapping[str, Mapping[str, object]]


@dataclass(frozen=True)
class ClosedLoopSystem:
    """The closed loop of a scenario as a system of FMUs: what the SSP and container exports write."""

    components: tuple[Component, ...]
    connections: tuple[Connection, ...]
    parameter_sets: tuple[ParameterSet, ...]   # the default one first
    fmi_version: int
    h: float
    t_end: float

    def component(self, name: str) -> Component:
        for c in self.components:
            if c.name == name:
                return c
        raise KeyError(name)


def _connections() -> tuple[Connection, ...]:
    return tuple([Connection(PLANT, src, CONTROLLER, dst) for src, dst in PLANT_TO_CONTROLLER]
                 + [Connection(CONTROLLER, src, PLANT, dst) for src, dst in CONTROLLER_TO_PLANT])


def _check_component(component: Component, connections) -> None:
    """The built FMU has the table's interface (else it is stale: rebuild), and the connections
    join an output to an input of the same type."""
    from fmpy import read_model_description

    md = read_model_description(str(component.fmu))
    built = {v.name: v for v in md.modelVariables}
    for v in component.connectors:
        b = built.get(v.name)
        if b is None or b.causality != v.causality:
            raise ValueError(f"{component.fmu} does not match its variable table ({v.name!r}); "
                             "rebuild it with `python build_fmu.py`")
    for c in connections:
        for element, connector, causality in ((c.start_element, c.start_connector, "output"),
                                              (c.end_element, c.end_connector, "input")):
            if element == component.name:
                var = component.variable(connector)
                if var.causality != causality or var.type != "Real":
                    raise ValueError(f"connection {c}: {element}.{connector} is a {var.causality} "
                                     f"{var.type}, not a Real {causality}")


def _check_values(component: Component, values: Mapping[str, object]) -> None:
    for name, value in values.items():
        var = component.variable(name)
        if var.causality != "parameter":
            raise ValueError(f"{component.name}.{name} is not a parameter")
        if var.type == "Real" and not (isinstance(value, float) and math.isfinite(value)):
            raise ValueError(f"{component.name}.{name} = {value!r} is not a finite real")


def _check_design(design, path_name, phi: float) -> None:
    """Refuse, before anything is written, a design that the controller FMU would refuse in the
    importer's hands: Theorems 1-2 with the corrected Theorem 1 (q >= p unless the design
    allows q < p) and eq. (10) on the path."""
    from ism_controller.design import DesignParameters, check_design

    from ...experiments.scenarios import resolve_path

    d = design or DesignParameters()
    report = check_design(d, resolve_path(path_name, d).min_radius, phi)
    if report.violations:
        raise ValueError("the exported loop's design is inadmissible (the controller FMU would "
                         "refuse it):\n" + "\n".join(f"  - {v}" for v in report.violations))


def scenario_parameter_set(name: str, description: str, y_tilde0: float, theta_tilde0: float, *,
                           phi: float, disturbance: str, seed: int, path_name: str,
                           design=None, plant_overrides: Mapping[str, object] | None = None
                           ) -> ParameterSet:
    """The parameters :func:`cosim.experiments.scenarios.run_scenario` sets, as a named set;
    ``plant_overrides``: the plant's parameters beyond the design's
    (:meth:`cosim.experiments.scenario.Scenario.plant_overrides`)."""
    pose = initial_pose(y_tilde0, theta_tilde0, path_name, design=design)
    return ParameterSet(name, description, {
        CONTROLLER: controller_parameters(design, phi, path_name),
        PLANT: {**plant_parameters(pose, design, disturbance, seed), **(plant_overrides or {})},
    })


def closed_loop_system(fmu_dir: str | Path | None, fmi_version: int = 2, *, h: float = 1e-3,
                       y_tilde0: float = -0.5, theta_tilde0: float = math.radians(30.0),
                       phi: float = 0.0, disturbance: str = "random", seed: int = 0,
                       path_name: str = "paper", t_end: float | None = None,
                       design=None, plant_overrides: Mapping[str, object] | None = None
                       ) -> ClosedLoopSystem:
    """The iSM closed loop of the FMUs in ``fmu_dir`` (None: those shipped in the package;
    cosim.engine.locate).

    Parameter sets: ``default`` (the given scenario) first, then ``fig1a`` ... ``fig1d``, the
    paper's four initial errors (Fig. 1 columns) with the same phi, disturbance, seed and path.
    """
    if not (math.isfinite(h) and h > 0):
        raise ValueError(f"communication step h must be a finite number > 0, got {h!r}")
    _check_design(design, path_name, phi)
    controller_fmu, plant_fmu = fmu_files(MODELS, fmi_version, fmu_dir)
    connections = _connections()
    components = (Component(CONTROLLER, load_table(controller_fmu), controller_fmu),
                  Component(PLANT, load_table(plant_fmu), plant_fmu))
    for c in components:
        _check_component(c, connections)
    common = dict(phi=float(phi), disturbance=disturbance, seed=int(seed), path_name=path_name,
                  design=design, plant_overrides=plant_overrides)
    sets = [scenario_parameter_set(
        "default", f"y_tilde0 = {y_tilde0:g} m, theta_tilde0 = {math.degrees(theta_tilde0):g} deg, "
                   f"phi = {phi:g}, disturbance {disturbance} (seed {seed}), path {path_name}",
        y_tilde0, theta_tilde0, **common)]
    for letter, (y0, th0) in zip("abcd", PAPER_INITIAL_ERRORS):
        sets.append(scenario_parameter_set(
            f"fig1{letter}", f"the paper's Fig. 1 ({letter}): y_tilde0 = {y0:g} m, theta_tilde0 = "
                             f"{round(math.degrees(th0), 9):g} deg", y0, th0, **common))
    for s in sets:
        for c in components:
            _check_values(c, s.values[c.name])
        ctrl, plant = s.values[CONTROLLER], s.values[PLANT]
        for cname, pname in SHARED_PARAMETERS.items():
            # the lag and delay are set on the plant alone, as the master sets them: the
            # controller's sampling check then assumes its default (none)
            if cname not in ctrl or pname not in plant:
                continue
            if ctrl[cname] != plant[pname]:
                raise AssertionError(f"scenario {s.name}: {CONTROLLER}.{cname} != {PLANT}.{pname}")
    return ClosedLoopSystem(
        fmi_version=int(fmi_version), h=float(h),
        t_end=float(default_t_end(path_name, design) if t_end is None else t_end),
        components=components, connections=connections, parameter_sets=tuple(sets))
