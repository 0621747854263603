"""One scenario: the vehicle, the iSM design, the plant's disturbance, the path, the initial
errors, the co-simulation settings and the controller of a closed loop, as one frozen dataclass
(:class:`Scenario`, the one place where their defaults live) and one TOML document
(docs/design.md, "Master: scenarios"; docs/manual/your-vehicle.md).

Sections and keys of the document (every key optional; a missing key keeps its default)::

    [vehicle]      R, v, tau_omega, delay_omega          eq. (2); the turn rate's lag and delay
    [design]       d1_bar, d2_bar, p, q, y_R_d, phi,     eq. (1) bounds the design is made for,
                   allow_q_below_p                       eq. (9)-(13), (15)-(16), (18)
    [disturbance]  profile, d1_bar, d2_bar, d1_freq,     what the plant applies (eq. 1); its
                   d2_freq, seed                         bounds default to the design's
    [path]         name | file | document                a built-in name, a JSON file, the JSON inline
    [initial]      y_tilde0, theta_tilde0_deg | errors   errors = [[y_tilde0, theta_tilde0_deg], ...]
    [cosim]        h, ordering, fmi_version, t_end
    [controller]   model                                 ism, balluchi, fosm, sosm, lqdg

The design's disturbance bounds (what Theorems 1-2 are checked for) and the plant's (what the
disturbance profile applies) are separate: a plant disturbed beyond the design's bounds is how a
user tests the margin of a design.

:func:`read_scenario` reads a document (standard library ``tomllib``); :func:`scenario_toml`
writes one by hand, every float by its repr so that it reads back bit-identical;
:func:`check_scenario` lists every inadmissible value at once, each message led by the key
path that holds it (``design.q: ...``).
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path

from ism_controller.design import (COND_ADMISSIBLE, COND_DBAR, COND_P, COND_PHI, COND_Q,
                                   COND_Q_AT_LEAST_P, COND_R_V, COND_RADIUS, COND_Y_R_D,
                                   DesignParameters, check_design)
from plant_models.disturbances import KINDS as _PROFILES

__all__ = ["Scenario", "ScenarioError", "SECTIONS", "read_scenario", "scenario_from_document",
           "scenario_toml", "template_toml", "check_scenario", "checked", "fmu_tables",
           "write_scenario", "run_loop", "SCENARIO_FILE", "RUN_ERROR", "initial_error_notes",
           "step_warning", "H_WARN_FRACTION", "scenario_path", "names_path"]

#: h above this fraction of the loop's time scale R/v draws a warning, above R/v itself a
#: refusal: the sampled law (8) holds omega for h while the heading turns at up to v/R
H_WARN_FRACTION = 0.1

#: the file every output folder gets: the scenario that ran
SCENARIO_FILE = "scenario.toml"

#: (y_tilde0 [m], theta_tilde0 [deg]) of a single run unless given: the paper's Fig. 1 (a)
RUN_ERROR = (-0.5, 30.0)

_FLOAT, _INT, _STR, _BOOL = "a number", "an integer", "a string", "true or false"

#: the plant's actuator parameters a scenario's [vehicle] sets (where not 0)
ACTUATOR_PARAMETERS = ("tau_omega", "delay_omega")
#: [vehicle] model -> the plant FMU; the car-like plants' steering chain and speed lag
VEHICLE_MODELS = {"dubins": "DubinsPlant", "bicycle": "BicyclePlant",
                  "single_track": "SingleTrackPlant"}
CAR_PARAMETERS = ("tau_delta", "delay_delta", "tau_v")

#: section -> key -> (Scenario field, expected kind, comment of the template)
SECTIONS: dict[str, dict[str, tuple[str, str, str]]] = {
    "vehicle": {
        "R": ("R", _FLOAT, "minimum turning radius [m], |omega/v| <= 1/R (eq. 2)"),
        "v": ("v", _FLOAT, "forward speed [m/s] (the controller's v, the plant's v_max)"),
        "tau_omega": ("tau_omega", _FLOAT,
                      "first-order lag of the applied turn rate [s], 0 = none (the plant's tau_omega)"),
        "delay_omega": ("delay_omega", _FLOAT,
                        "transport delay of the turn-rate command [s], 0 = none (the plant's delay_omega)"),
        "model": ("vehicle_model", _STR, " | ".join(VEHICLE_MODELS)
                  + " (docs/manual/your-vehicle.md, \"A car-like vehicle\")"),
        "parameter_set": ("parameter_set", _STR, "a car's documented parameters: passenger_car | "
                          "f1tenth | indoor_robot (plant_models/vehicle_parameters.py)"),
        "tau_delta": ("tau_delta", _FLOAT, "a car's steering lag [s], 0 = none (with its set's "
                      "steering-rate limit)"),
        "delay_delta": ("delay_delta", _FLOAT, "a car's steering dead time [s], 0 = none"),
        "tau_v": ("tau_v", _FLOAT, "a car's speed lag [s], 0 = none"),
        "mu": ("mu", _FLOAT, "single_track: the friction coefficient (default: the set's)"),
    },
    "design": {
        "d1_bar": ("d1_bar", _FLOAT, "speed-disturbance bound the design is made for, |d1| <= d1_bar (eq. 1)"),
        "d2_bar": ("d2_bar", _FLOAT, "turn-rate-disturbance bound the design is made for (eq. 1)"),
        "p": ("p", _FLOAT, "shape of S, p_min <= p < 1 (eq. 13)"),
        "q": ("q", _FLOAT, "sliding-manifold slope, max(p, p_min) <= q <= q_max (eq. 18, corrected Theorem 1)"),
        "y_R_d": ("y_R_d", _FLOAT, "(y/R)_d, lateral extent of S in units of R, 0 < (y/R)_d <= 1 (eq. 10-12)"),
        "phi": ("phi", _FLOAT, "boundary-layer width of eq. (15)-(16); 0 = the sign law (8)"),
        "allow_q_below_p": ("allow_q_below_p", _BOOL,
                            "admit q < p, the paper's eq. (13) and (18) alone (S is then not invariant)"),
    },
    "disturbance": {
        "profile": ("disturbance", _STR, " | ".join(_PROFILES)),
        "d1_bar": ("plant_d1_bar", _FLOAT, "bound of the plant's d1 (default: the design's d1_bar)"),
        "d2_bar": ("plant_d2_bar", _FLOAT, "bound of the plant's d2 (default: the design's d2_bar)"),
        "d1_freq": ("d1_freq", _FLOAT, "frequency of d1 [Hz] (sine, random spectrum, telegraph rate)"),
        "d2_freq": ("d2_freq", _FLOAT, "frequency of d2 [Hz]"),
        "seed": ("seed", _INT, "seed of the random and telegraph profiles"),
    },
    "path": {
        "name": ("path", _STR, "a built-in path: paper, straight, circle"),
        "file": ("path", _STR, "or a JSON path document file (relative to this file)"),
        "document": ("path", _STR, "or the JSON path document inline"),
    },
    "initial": {
        "y_tilde0": ("initial_errors", _FLOAT, "initial lateral error at s = 0 [m] (eq. 4)"),
        "theta_tilde0_deg": ("initial_errors", _FLOAT, "initial heading error at s = 0 [deg]"),
        "errors": ("initial_errors", "a list of [y_tilde0, theta_tilde0_deg] pairs",
                   "or several: [[y_tilde0, theta_tilde0_deg], ...]"),
    },
    "cosim": {
        "h": ("h", _FLOAT, "communication step = controller sampling period [s]"),
        "ordering": ("ordering", _STR, "gauss-seidel (no delay) | jacobi (one step of delay)"),
        "fmi_version": ("fmi_version", _INT, "FMI version of the FMUs: 2 | 3"),
        "t_end": ("t_end", _FLOAT, "stop time [s] (default: 3 L/v, L the path length)"),
    },
    "controller": {
        "model": ("controller", _STR, "ism | balluchi | fosm | sosm | lqdg (the baselines take their own gains)"),
    },
}


class ScenarioError(ValueError):
    """Every problem of a scenario, each a ``key.path: message`` line; ``inadmissible``: values
    refused by :func:`check_scenario` (else the document itself is malformed)."""

    def __init__(self, problems: Sequence[str], source: str = "scenario",
                 inadmissible: bool = False):
        self.problems = list(problems)
        self.inadmissible = inadmissible
        super().__init__(f"{source}: {len(self.problems)} problem(s):\n"
                         + "\n".join(f"  {p}" for p in self.problems))


@dataclass(frozen=True)
class Scenario:
    """A whole closed-loop run; the defaults are the paper's Sec. 4 scenario, column (a).

    ``plant_d1_bar``, ``plant_d2_bar`` None: the design's bounds; ``d1_freq``, ``d2_freq`` None:
    the plant FMU's defaults; ``initial_errors`` None: the command's own (one run from the
    paper's first error, or the paper's four); ``t_end`` None: 3 L/v
    (:func:`cosim.experiments.scenarios.default_t_end`).  :meth:`resolved` fills all of them in."""

    R: float = DesignParameters.R
    v: float = DesignParameters.v
    #: the plant's first-order lag on the applied turn rate and transport delay on the
    #: turn-rate command [s] (docs/chattering.md); 0: none, and then not set on the plant
    tau_omega: float = 0.0
    delay_omega: float = 0.0
    d1_bar: float = DesignParameters.d1_bar
    d2_bar: float = DesignParameters.d2_bar
    p: float = DesignParameters.p
    q: float = DesignParameters.q
    y_R_d: float = DesignParameters.y_R_d
    phi: float = 0.0
    allow_q_below_p: bool = False
    disturbance: str = "random"
    plant_d1_bar: float | None = None
    plant_d2_bar: float | None = None
    d1_freq: float | None = None
    d2_freq: float | None = None
    seed: int = 0
    path: str = "paper"
    #: (y_tilde0 [m], theta_tilde0 [deg]) at s = 0 of the path
    initial_errors: tuple[tuple[float, float], ...] | None = None
    h: float = 1e-3
    ordering: str = "gauss-seidel"
    fmi_version: int = 2
    t_end: float | None = None
    controller: str = "ism"
    vehicle_model: str = "dubins"
    parameter_set: str = "indoor_robot"
    tau_delta: float = 0.0
    delay_delta: float = 0.0
    tau_v: float = 0.0
    mu: float | None = None

    @property
    def plant_model(self) -> str:
        """The plant FMU of [vehicle] model."""
        return VEHICLE_MODELS.get(self.vehicle_model, "DubinsPlant")

    @property
    def car(self) -> bool:
        return self.vehicle_model in VEHICLE_MODELS and self.vehicle_model != "dubins"

    def car_parameters(self) -> dict:
        """A car-like plant's parameters from [vehicle]: the set's (a steering-rate limit only
        with a lag, where it acts), the lags and the dead time where given, the set's v_max
        left to the design's v as for the Dubins plant."""
        from plant_models.vehicle_parameters import PARAMETER_SETS, fmu_parameters

        out = fmu_parameters(self.parameter_set, self.plant_model)
        out.pop("v_max")
        if self.tau_delta > 0:
            out["delta_rate_max"] = PARAMETER_SETS[self.parameter_set]["delta_rate_max"]
        for name in CAR_PARAMETERS:
            if getattr(self, name) != 0.0:
                out[name] = float(getattr(self, name))
        if self.mu is not None and self.plant_model == "SingleTrackPlant":
            out["mu"] = float(self.mu)
        return out

    @property
    def design(self) -> DesignParameters:
        return DesignParameters(R=self.R, v=self.v, d1_bar=self.d1_bar, d2_bar=self.d2_bar,
                                p=self.p, q=self.q, y_R_d=self.y_R_d,
                                allow_q_below_p=self.allow_q_below_p)

    @cached_property
    def reference_path(self):
        """The path, parsed once with this design's R_low (eq. 10) for ``"radius": "R_low"``."""
        from .scenarios import resolve_path

        return resolve_path(self.path, self.design)

    def errors(self, default: Sequence[tuple[float, float]] = (RUN_ERROR,)
               ) -> tuple[tuple[float, float], ...]:
        """The initial errors, else ``default`` (one run from :data:`RUN_ERROR`)."""
        return tuple(default) if self.initial_errors is None else self.initial_errors

    def one_error(self, what: str) -> tuple[float, float]:
        """The one initial error of a command that takes one (``what`` names it in the
        message), else :data:`RUN_ERROR`; ValueError naming ``initial.errors`` if there are
        several."""
        if self.initial_errors is not None and len(self.initial_errors) != 1:
            raise ValueError(f"initial.errors: {what} takes one initial error, the scenario has "
                             f"{len(self.initial_errors)}")
        (error,) = self.errors()
        return error

    def controller_parameters(self) -> dict:
        """The controller FMU's parameters (:func:`cosim.experiments.compare.default_controller_parameters`:
        iSM the whole design, a baseline R, v and its own gains)."""
        from .compare import default_controller_parameters

        return default_controller_parameters(self.controller, self.design, self.path, self.phi)

    def plant_overrides(self) -> dict:
        """What the plant takes beyond :func:`cosim.experiments.scenarios.plant_parameters` of the design:
        its own bounds and the frequencies, where given."""
        out = {}
        for name, value in (("d1_bar", self.plant_d1_bar), ("d2_bar", self.plant_d2_bar),
                            ("d1_freq", self.d1_freq), ("d2_freq", self.d2_freq)):
            if value is not None:
                out[name] = float(value)
        if self.car:
            return {**out, **self.car_parameters()}
        # the actuator's lag and delay only where the vehicle has them, so a vehicle without
        # them sets exactly the parameters it always did
        for name in ACTUATOR_PARAMETERS:
            value = getattr(self, name)
            if value != 0.0:
                out[name] = float(value)
        return out

    def plant_parameters(self, y_tilde0: float, theta_tilde0_deg: float) -> dict:
        from .scenarios import plant_parameters

        pose = self.reference_path.pose_from_error(0.0, y_tilde0, math.radians(theta_tilde0_deg))
        params = {**plant_parameters(pose, self.design, self.disturbance, self.seed),
                  **self.plant_overrides()}
        if self.car:  # a car's smallest radius is its steering's, L/tan(delta_max)
            params.pop("R")
        return params

    def stop_time(self) -> float:
        return 3.0 * self.reference_path.length / self.v if self.t_end is None else self.t_end

    def resolved(self, default_errors: Sequence[tuple[float, float]] | None = None) -> Scenario:
        """Every default filled in: what :func:`scenario_toml` writes after a run."""
        plant = fmu_tables()["DubinsPlant"]
        return replace(
            self,
            plant_d1_bar=self.d1_bar if self.plant_d1_bar is None else self.plant_d1_bar,
            plant_d2_bar=self.d2_bar if self.plant_d2_bar is None else self.plant_d2_bar,
            d1_freq=float(plant.by_name("d1_freq").start) if self.d1_freq is None else self.d1_freq,
            d2_freq=float(plant.by_name("d2_freq").start) if self.d2_freq is None else self.d2_freq,
            initial_errors=self.errors(default_errors or ()) or None,
            t_end=self.stop_time())


# --- reading ---------------------------------------------------------------------------------
def _kind_ok(value, kind: str) -> bool:
    if kind == _FLOAT:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind == _INT:
        return isinstance(value, int) and not isinstance(value, bool)
    if kind == _STR:
        return isinstance(value, str)
    if kind == _BOOL:
        return isinstance(value, bool)
    return True


def _pairs(value, key: str, problems: list[str]) -> tuple[tuple[float, float], ...] | None:
    if not isinstance(value, list) or not value:
        problems.append(f"{key}: must be a non-empty list of [y_tilde0, theta_tilde0_deg] pairs, "
                        f"got {value!r}")
        return None
    out = []
    for i, pair in enumerate(value):
        if not (isinstance(pair, list) and len(pair) == 2 and all(_kind_ok(x, _FLOAT) for x in pair)):
            problems.append(f"{key}[{i}]: must be [y_tilde0, theta_tilde0_deg] (two numbers), "
                            f"got {pair!r}")
            continue
        out.append((float(pair[0]), float(pair[1])))
    return tuple(out)


def _read_path(section: Mapping, base: Path, problems: list[str]) -> str | None:
    given = [k for k in ("name", "file", "document") if k in section]
    if len(given) > 1:
        problems.append(f"path: give one of name, file, document, not {' and '.join(given)}")
        return None
    if not given:
        return None
    key = given[0]
    value = section[key]
    if key == "document" and isinstance(value, dict):  # the document written as a TOML table
        return json.dumps(value)
    if not isinstance(value, str):
        problems.append(f"path.{key}: must be a string, got {type(value).__name__} {value!r}")
        return None
    if key == "file":
        f = Path(value) if Path(value).is_absolute() else base / value
        try:
            return f.read_text(encoding="utf-8").strip()
        except (OSError, UnicodeDecodeError) as e:
            problems.append(f"path.file: cannot read {f}: {e}")
            return None
    return value


def scenario_from_document(doc: Mapping, base: str | Path = ".", start: Scenario | None = None,
                           source: str = "scenario") -> Scenario:
    """The Scenario of a parsed TOML document (``start`` gives what the document leaves out);
    unknown sections and keys and values of the wrong type are errors naming the key.  Values
    are not judged here (:func:`check_scenario`)."""
    problems: list[str] = []
    values: dict[str, object] = {}
    for section, body in doc.items():
        if section not in SECTIONS:
            problems.append(f"{section}: unknown section; known: {', '.join(SECTIONS)}")
            continue
        if not isinstance(body, dict):
            problems.append(f"{section}: must be a table ([{section}]), got {body!r}")
            continue
        for key, value in body.items():
            spec = SECTIONS[section].get(key)
            if spec is None:
                problems.append(f"{section}.{key}: unknown key; known in [{section}]: "
                                f"{', '.join(SECTIONS[section])}")
                continue
            field_name, kind, _ = spec
            if section in ("path", "initial"):
                continue  # read below, as a whole
            if not _kind_ok(value, kind):
                problems.append(f"{section}.{key}: must be {kind}, got {type(value).__name__} "
                                f"{value!r}")
                continue
            values[field_name] = float(value) if kind == _FLOAT else value
    path_section = doc.get("path")
    if isinstance(path_section, dict):
        path = _read_path(path_section, Path(base), problems)
        if path is not None:
            values["path"] = path
    initial = doc.get("initial")
    if isinstance(initial, dict):
        if "errors" in initial:
            if {"y_tilde0", "theta_tilde0_deg"} & set(initial):
                problems.append("initial: give errors or y_tilde0 and theta_tilde0_deg, not both")
            pairs = _pairs(initial["errors"], "initial.errors", problems)
            if pairs:
                values["initial_errors"] = pairs
        elif {"y_tilde0", "theta_tilde0_deg"} & set(initial):
            base_error = (start or Scenario()).errors()[0]
            pair = []
            for i, key in enumerate(("y_tilde0", "theta_tilde0_deg")):
                value = initial.get(key, base_error[i])
                if not _kind_ok(value, _FLOAT):
                    problems.append(f"initial.{key}: must be a number, got "
                                    f"{type(value).__name__} {value!r}")
                pair.append(value)
            if all(_kind_ok(x, _FLOAT) for x in pair):
                values["initial_errors"] = ((float(pair[0]), float(pair[1])),)
    if problems:
        raise ScenarioError(problems, source)
    return replace(start or Scenario(), **values)


def read_scenario(file: str | Path, start: Scenario | None = None) -> Scenario:
    """The Scenario of a TOML file (:func:`scenario_from_document`)."""
    f = Path(file)
    try:
        doc = tomllib.loads(f.read_text(encoding="utf-8"))
    except OSError as e:
        raise ScenarioError([f"cannot read the file: {e}"], str(f)) from None
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError([f"not a TOML document: {e}"], str(f)) from None
    return scenario_from_document(doc, f.parent, start, str(f))


def names_path(file: str | Path) -> bool:
    """Whether the scenario file (one :func:`read_scenario` reads) names its path: ``[path]``
    with ``name``, ``file`` or ``document``, rather than leaving the paper's to the default."""
    section = tomllib.loads(Path(file).read_text(encoding="utf-8")).get("path")
    return isinstance(section, dict) and any(k in section for k in ("name", "file", "document"))


# --- checking --------------------------------------------------------------------------------
def _path_problem(e: Exception) -> str:
    return str(e) if str(e).startswith("path:") else f"path: {e}"


def scenario_path(text: str, design, source: str = "scenario"):
    """The path ``text`` (a built-in name or a JSON document) parsed once with ``design``'s R_low
    for ``"radius": "R_low"``, the one parse that every command's path goes through; None if the
    design has no R_low (R <= 0 or p >= 1; the document is still parsed, so that a malformed
    one is refused).  A document the FMUs refuse raises ScenarioError in :func:`check_scenario`'s
    words."""
    from ism_controller.paths import PathError, parse_path

    from .scenarios import resolve_path

    has_r_low = design.R > 0 and design.p < 1
    try:
        path = resolve_path(text, design) if has_r_low else parse_path(text)
    except PathError as e:
        raise ScenarioError([_path_problem(e)], source, inadmissible=True) from None
    return path if has_r_low else None


#: condition of check_design -> the key that holds the value to fix
_CONDITION_KEYS = {COND_P: "design.p", COND_Q: "design.q", COND_Q_AT_LEAST_P: "design.q",
                   COND_Y_R_D: "design.y_R_d", COND_RADIUS: "path", COND_PHI: "design.phi",
                   COND_ADMISSIBLE: "design.d2_bar"}

#: FMU parameter -> the key it comes from, per side (x0, y0, theta0: the initial errors)
_CONTROLLER_KEYS = {"R": "vehicle.R", "v": "vehicle.v", "v_max": "vehicle.v", "p": "design.p",
                    "q": "design.q", "phi": "design.phi", "d1_bar": "design.d1_bar",
                    "d2_bar": "design.d2_bar", "y_R_d": "design.y_R_d", "path": "path"}
_PLANT_KEYS = {"R": "vehicle.R", "v_max": "vehicle.v", "tau_omega": "vehicle.tau_omega",
               "delay_omega": "vehicle.delay_omega", "d1_bar": "disturbance.d1_bar",
               "d2_bar": "disturbance.d2_bar", "d1_freq": "disturbance.d1_freq",
               "d2_freq": "disturbance.d2_freq", "seed": "disturbance.seed",
               "x0": "initial", "y0": "initial", "theta0": "initial",
               "tau_delta": "vehicle.tau_delta", "delay_delta": "vehicle.delay_delta",
               "tau_v": "vehicle.tau_v", "mu": "vehicle.mu",
               **{n: "vehicle.parameter_set" for n in ("L", "lf", "lr", "m", "I_z", "h_s", "C_Sf",
                                                       "C_Sr", "delta_max", "delta_rate_max")}}


def fmu_tables(fmu_dir: str | Path | None = None, fmi_version: int = 2,
               models: Sequence[str] = ("DubinsPlant",)) -> dict:
    """The variable tables (:func:`cosim.engine.variables.load_table`) of the FMUs a scenario
    runs, read from the FMUs found by :mod:`cosim.engine.locate`, else from the checkout's sources."""
    from ..engine.variables import load_table
    from ..engine.locate import FmuNotFoundError, fmu_file

    tables = {}
    for model in models:
        try:
            tables[model] = load_table(fmu_file(model, fmi_version, fmu_dir))
        except FmuNotFoundError:
            tables[model] = load_table(model)
    return tables


def _range_problems(table, values: Mapping[str, object], keys: Mapping[str, str],
                    default_key: str) -> list[str]:
    problems = []
    for name, value in values.items():
        var = table.by_name(name)
        if var.type not in ("Real", "Integer") or isinstance(value, str):
            continue
        key = keys.get(name, default_key)
        if not math.isfinite(value):
            problems.append(f"{key}: {table.name}.{name} = {value!r} must be finite")
        elif ((var.min is not None and value < var.min)
              or (var.max is not None and value > var.max)):
            problems.append(f"{key}: {table.name}.{name} = {value!r} outside the FMU's range "
                            f"[{var.min:g}, {var.max:g}]")
    return problems


def check_scenario(s: Scenario, fmu_dir: str | Path | None = None) -> list[str]:
    """Every inadmissible value of ``s``, each message led by its key: the choices, Theorems
    1-2 with the corrected q range (:func:`ism_controller.design.check_design`), the path and
    eq. (10) on it, and the ranges of the FMUs' variable tables (min/max)."""
    from ism_controller.paths import PathError, parse_path
    from plant_models.disturbances import KINDS

    from .compare import CONTROLLERS
    from ..engine.master import ORDERINGS
    from .scenarios import plant_parameters

    problems: list[str] = []
    for key, value, choices in (("disturbance.profile", s.disturbance, tuple(KINDS)),
                                ("cosim.ordering", s.ordering, ORDERINGS),
                                ("cosim.fmi_version", s.fmi_version, (2, 3)),
                                ("controller.model", s.controller, tuple(CONTROLLERS)),
                                ("vehicle.model", s.vehicle_model, tuple(VEHICLE_MODELS))):
        if value not in choices:
            problems.append(f"{key}: {value!r} is not one of {', '.join(map(str, choices))}")
    if not (math.isfinite(s.h) and s.h > 0):
        problems.append(f"cosim.h: must be a finite number > 0, got {s.h!r}")
    elif s.R > 0 and s.v > 0 and math.isfinite(s.R / s.v) and s.h > s.R / s.v:
        problems.append(f"cosim.h: h = {s.h:g} s exceeds the loop's time scale R/v = "
                        f"{s.R / s.v:.4g} s: the controller would hold each turn-rate command "
                        f"longer than the vehicle takes to turn a radian; take h well below "
                        f"R/v (at most {H_WARN_FRACTION:g} R/v = {H_WARN_FRACTION * s.R / s.v:.4g} s)")
    if s.t_end is not None and not (math.isfinite(s.t_end) and s.t_end > 0):
        problems.append(f"cosim.t_end: must be a finite number > 0, got {s.t_end!r}")
    refused = set()  # refused here, so neither looked up nor range-checked on the FMU below
    for name in ACTUATOR_PARAMETERS:
        value = getattr(s, name)
        if not (math.isfinite(value) and value >= 0):
            refused.add(name)
            problems.append(f"vehicle.{name}: must be a finite number >= 0 [s] (0: none), "
                            f"got {value!r}")
    problems += _car_problems(s)
    for i, (y0, th0) in enumerate(s.initial_errors or ()):
        if not (math.isfinite(y0) and math.isfinite(th0)):
            problems.append(f"initial.errors[{i}]: ({y0!r}, {th0!r}) must be finite")
        elif not -180.0 < th0 <= 180.0:
            same = 180.0 - (180.0 - th0) % 360.0
            problems.append(f"initial.errors[{i}]: theta_tilde0_deg = {th0:g} deg is outside "
                            f"(-180, 180], where a heading error has one value; the same "
                            f"heading is {same:g} deg")

    d = s.design
    has_r_low = 0 < d.R < math.inf and d.p < 1  # else the design's own messages below say why
    path = None
    try:  # the one parse of the command (cached on s), with this design's R_low
        path = s.reference_path if has_r_low else parse_path(s.path)
    except PathError as e:
        problems.append(_path_problem(e))
    report = check_design(d, path.min_radius if path is not None and has_r_low else None, s.phi)
    for v in report.violations:
        key = _CONDITION_KEYS.get(v.condition)
        if v.condition == COND_DBAR:
            key = "design." + v.message.split(" ", 1)[0]
        elif v.condition == COND_R_V:
            key = "vehicle.R" if not 0 < d.R < math.inf else "vehicle.v"
        problems.append(f"{key}: {v}")
    if not (0 < d.R < math.inf and 0 < d.v < math.inf):
        return problems  # the FMU parameters cannot be formed without a vehicle

    version = s.fmi_version if s.fmi_version in (2, 3) else 2  # its own message is above
    plant_model = s.plant_model
    models = (plant_model,) + ((CONTROLLERS[s.controller].model,)
                               if s.controller in CONTROLLERS else ())
    tables = fmu_tables(fmu_dir, version, models)
    if s.controller in CONTROLLERS:
        problems += _range_problems(tables[models[1]], s.controller_parameters(),
                                    _CONTROLLER_KEYS, "controller.model")
    missing = [n for n in ACTUATOR_PARAMETERS if getattr(s, n) != 0.0 and n not in refused
               and not s.car  # a car's own message is above (_car_problems)
               and n not in {v.name for v in tables[plant_model].all_variables}]
    for name in missing:
        problems.append(f"vehicle.{name}: this DubinsPlant FMU has no parameter {name} (it "
                        "models no actuator lag or delay); use FMUs built with it or set 0")
    if path is not None and not missing and not (s.car and problems):
        for y0, th0 in s.errors():
            pose = path.pose_from_error(0.0, y0, math.radians(th0))
            plant = {**plant_parameters(pose, d, s.disturbance, s.seed),
                     **{k: x for k, x in s.plant_overrides().items() if k not in refused}}
            if s.car:
                plant.pop("R")
            problems += [p for p in _range_problems(tables[plant_model], plant, _PLANT_KEYS,
                                                    "initial") if p not in problems]
    return problems


def _car_problems(s: Scenario) -> list[str]:
    """A car-like vehicle's own checks: its set, its chain's values, the Dubins actuator's keys
    it has no use for, and the steering reach of the design's R
    (:func:`ism_controller.car_equivalence.equivalent_bounds`)."""
    from plant_models.vehicle_parameters import PARAMETER_SETS

    if not s.car:
        return [f"vehicle.{n}: only a car-like vehicle (model = bicycle | single_track) has it"
                for n in (*CAR_PARAMETERS, "mu") if getattr(s, n) not in (0.0, None)]
    problems = [f"vehicle.{n}: the {s.vehicle_model} vehicle has a steering lag and dead time "
                f"(tau_delta, delay_delta), not {n}" for n in ACTUATOR_PARAMETERS
                if getattr(s, n) != 0.0]
    if s.parameter_set not in PARAMETER_SETS:
        return problems + [f"vehicle.parameter_set: {s.parameter_set!r} is not one of "
                           f"{', '.join(PARAMETER_SETS)}"]
    for name in CAR_PARAMETERS:
        value = getattr(s, name)
        if not (math.isfinite(value) and value >= 0):
            problems.append(f"vehicle.{name}: must be a finite number >= 0 [s], got {value!r}")
    if s.R > 0 and s.v > 0 and not problems:
        from ism_controller.car_equivalence import equivalent_bounds

        eq = equivalent_bounds(s.vehicle_model, s.car_parameters(), s.R, s.v)
        problems += [f"vehicle.R: {c.name}: {c.detail}" for c in eq.conditions
                     if c.name == "steering reach" and not c.holds]
    return problems


def step_warning(s: Scenario) -> str | None:
    """A warning where h is admissible (<= R/v, :func:`check_scenario`) but above
    :data:`H_WARN_FRACTION` of R/v, else None."""
    if s.R > 0 and s.v > 0 and H_WARN_FRACTION * s.R / s.v < s.h <= s.R / s.v:
        return (f"h = {s.h:g} s is {s.h * s.v / s.R:.2g} of the loop's time scale R/v = "
                f"{s.R / s.v:.4g} s: expect the sampled law to chatter and to leave S "
                f"(h <= {H_WARN_FRACTION:g} R/v keeps it near the continuous law)")
    return None


def initial_error_notes(s: Scenario, errors: Sequence[tuple[float, float]]
                        ) -> tuple[list[str], list[str]]:
    """(warnings, problems) of initial errors (y_tilde0 [m], theta_tilde0 [deg]) at s = 0 of
    the path: outside S (Theorem 1 promises nothing from there) is a warning; a pose whose
    nearest path point (eq. 5) is not s = 0 is a warning, and at the end of an open path, where
    the run would stop at once, a problem."""
    from ism_controller.invariant_set import in_S

    warnings_, problems = [], []
    d, path = s.design, s.reference_path
    for y0, th0 in errors:
        what = f"initial error ({y0:g} m, {th0:g} deg)"
        if not bool(in_S(y0, math.radians(th0), d.R, d.p, d.y_R_d)):
            warnings_.append(f"{what} is outside S (eq. 11-12 with R = {d.R:g} m, p = {d.p:g}, "
                             f"(y/R)_d = {d.y_R_d:g}: |y_tilde| <= {d.y_R_d * d.R:.4g} m at "
                             "theta_tilde = 0); Theorems 1-2 promise nothing from there")
        x, y, _ = path.pose_from_error(0.0, y0, math.radians(th0))
        s_hat = path.project(x, y).s
        if not path.closed and s_hat >= path.length - 1e-9:
            problems.append(f"initial.y_tilde0: the {what} puts the vehicle beyond the path: "
                            f"its nearest path point is the end (s = {path.length:.4g} m), so "
                            "the run would stop at once; give a |y_tilde0| the path's first "
                            "segment is nearest to")
        elif s_hat > 1e-6 * max(1.0, path.length):
            warnings_.append(f"{what}: the vehicle's nearest path point is s = {s_hat:.4g} m, "
                             "not s = 0; the controller tracks from there")
    return warnings_, problems


def checked(s: Scenario, fmu_dir: str | Path | None = None, source: str = "scenario") -> Scenario:
    """``s`` if :func:`check_scenario` finds nothing, else ScenarioError with every problem."""
    problems = check_scenario(s, fmu_dir)
    if problems:
        raise ScenarioError(problems, source, inadmissible=True)
    return s


# --- writing ---------------------------------------------------------------------------------
def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)  # the shortest text that reads back to the same double
    if isinstance(value, str):
        if "'" not in value and value.isprintable():
            return f"'{value}'"  # a literal string: a JSON document reads as written
        # a JSON string is a TOML basic string once DEL is escaped too
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")


def _entries(s: Scenario) -> dict[str, list[tuple[str, object]]]:
    from ism_controller.paths import BUILTIN_DOCUMENTS

    out: dict[str, list[tuple[str, object]]] = {}
    for section, keys in SECTIONS.items():
        rows = []
        for key, (field_name, _, _) in keys.items():
            if section in ("path", "initial"):
                continue
            rows.append((key, getattr(s, field_name)))
        out[section] = rows
    out["path"] = [("name" if s.path.strip() in BUILTIN_DOCUMENTS else "document", s.path.strip())]
    errors = s.initial_errors
    if errors is not None and len(errors) == 1:
        out["initial"] = [("y_tilde0", errors[0][0]), ("theta_tilde0_deg", errors[0][1])]
    else:
        out["initial"] = [("errors", [list(e) for e in errors] if errors else None)]
    return out


def scenario_toml(s: Scenario, header: str = "", comments: bool = False) -> str:
    """``s`` as a TOML document, floats by repr; a value None (a default left to the command)
    is written as a comment."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    for section, rows in _entries(s).items():
        lines += ["", f"[{section}]"]
        for key, value in rows:
            note = f"  # {SECTIONS[section][key][2]}" if comments else ""
            if value is None:
                lines.append(f"# {key} = ...{note or '  (the default)'}")
            else:
                lines.append(f"{key} = {_toml_value(value)}{note}")
        if comments and section == "path":  # the two other ways to give a path
            lines += ["# file = 'my_path.json'  # " + SECTIONS["path"]["file"][2],
                      "# document = '{\"waypoints\": [[0, 0], [12, 0], [12, 8]], \"radius\": "
                      "\"R_low\"}'  # " + SECTIONS["path"]["document"][2]]
    return "\n".join(lines).lstrip("\n") + "\n"


def template_toml() -> str:
    """The commented template of ``ism-cosim scenario init``: the paper's Sec. 4 values."""
    s = replace(Scenario(), initial_errors=(RUN_ERROR,))
    plant = fmu_tables()["DubinsPlant"]
    s = replace(s, d1_freq=float(plant.by_name("d1_freq").start),
                d2_freq=float(plant.by_name("d2_freq").start))
    return scenario_toml(s, comments=True, header=(
        "A whole closed-loop run of ism-cosim (the manual, \"Your vehicle and your path\"): the\n"
        "paper's Sec. 4 values. Every key is optional; a command option (--R, --q, ...) wins\n"
        "over the file. Check it with: ism-cosim scenario check FILE.toml"))


def write_scenario(s: Scenario, folder: str | Path, command: str = "",
                   default_errors: Sequence[tuple[float, float]] | None = None,
                   what: str = "The scenario that ran") -> Path:
    """Write ``folder/scenario.toml``: the complete scenario that ran (:meth:`Scenario.resolved`;
    for a study, ``what`` says it is the base that the study varies)."""
    out = Path(folder) / SCENARIO_FILE
    out.parent.mkdir(parents=True, exist_ok=True)
    header = what + (f": {command}" if command else "")
    out.write_text(scenario_toml(s.resolved(default_errors), header=header), encoding="utf-8")
    return out


def run_loop(s: Scenario, fmu_dir: str | Path | None = None,
             error: tuple[float, float] | None = None, record_every: int = 1):
    """One closed loop of ``s`` from ``error`` (y_tilde0 [m], theta_tilde0 [deg]) at s = 0 of
    its path (default: its first initial error, else the paper's first); the same FMU
    parameters as :func:`cosim.experiments.scenarios.run_scenario` for the same values;
    every ``record_every``-th step recorded (:func:`cosim.engine.master.run_closed_loop`)."""
    from .compare import CONTROLLERS
    from ..engine.locate import fmu_files
    from ..engine.master import run_closed_loop

    controller, plant = fmu_files([CONTROLLERS[s.controller].model, s.plant_model],
                                  s.fmi_version, fmu_dir)
    y0, th0 = error if error is not None else s.errors()[0]
    result = run_closed_loop(controller, plant, h=s.h, t_end=s.stop_time(), ordering=s.ordering,
                             controller_params=s.controller_parameters(),
                             plant_params=s.plant_parameters(y0, th0), record_every=record_every)
    result.meta.update(controller=s.controller, y_tilde0=float(y0),
                       theta_tilde0=math.radians(th0), path_name=s.path, phi=float(s.phi),
                       disturbance=s.disturbance, seed=int(s.seed))
    return result
