"""What the benchmark runs (``ism-cosim benchmark``, docs/rivals.md): its controllers and
plants by name, the training and held-out sets, one run's specification and its row.

Controllers (:data:`CONTROLLERS`) and plants (:data:`PLANTS`) are registered by name: a plant
is a model name and the function that gives its parameters for a run, so a further plant (a
car-like one) plugs in as one more entry.  Every run is judged by one rule, from the recorded
plant pose by the projection rules of :func:`cosim.experiments.metrics.frenet_trajectory`
(computed by the controllers' shared C path follower, which reports them for the pose it was
given; a controller without that output is measured in Python):

- ``rms_y``, ``max_y``: RMS and maximum of |y_tilde| [m]; ``rms_theta``: RMS of theta_tilde [rad];
- ``outside_S``: the fraction of the samples outside the invariant set S of the paper's design
  (R = 0.8 m, p = 0.182, (y/R)_d = 1; eq. 11-12), the same tube for every controller;
- ``tv_omega``: total variation of the applied turn rate per second [rad/s^2] (actuator effort);
- ``convergence_time``: the settling time of docs/design.md, "Metrics" (|y_tilde| <= 0.02 m,
  |theta_tilde| <= 2 deg for the rest of the run); a run that never settles counts with its
  duration (censored: ``settled`` is false).

Sets (:func:`training_set`, :func:`held_out_set`), drawn from ``numpy.random.default_rng``
with the study seed and an index, the held-out set from seeds the training set never uses:

- training: random open paths (:func:`ism_controller.paths.random_path_document`) under the
  random and telegraph disturbances, h = 10 ms;
- held-out: the paper's path, random open paths and a random closed circuit; disturbances none,
  random, telegraph, antiphase (``antiphase_sine``); h = 1 ms and 10 ms; with and without an
  actuator lag (``tau_omega``); each plant named.

Every path has arcs of radius >= :data:`PATH_RADIUS` = 2 m, the paper path's, so that the iSM's
eq. (10) holds for every p the tuning may choose (:data:`ISM_P_MAX`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ism_controller.design import DesignParameters, R_low, p_min

from ..spec import FmuInfo, SpecIdentity, failed_row

__all__ = ["CONTROLLERS", "PLANTS", "Plant", "BenchmarkSpec", "COLUMNS", "METRICS",
           "PATH_RADIUS", "ISM_P_MAX", "TAU_LAG", "training_set", "held_out_set",
           "execute_benchmark_run", "run_metrics", "DESIGN"]

#: the paper's vehicle and disturbance bounds (Sec. 4): the plant of every run
DESIGN = DesignParameters()
#: smallest arc radius of every benchmark path [m] (the paper path's)
PATH_RADIUS = 2.0
#: the largest p whose R_low (eq. 10) fits PATH_RADIUS: 2R/(1-p) - R <= PATH_RADIUS
ISM_P_MAX = 1.0 - 2.0 * DESIGN.R / (PATH_RADIUS + DESIGN.R)
#: the actuator lag of the held-out runs with lag [s] (a first-order lag on omega, DubinsPlant)
TAU_LAG = 0.05
#: the held-out set's disturbance profiles
HELD_OUT_DISTURBANCES = ("none", "random", "telegraph", "antiphase_sine")
HELD_OUT_H = (1e-3, 1e-2)
#: the training set's
TRAINING_DISTURBANCES = ("random", "telegraph")
TRAINING_H = 1e-2
#: longest run [s]; an open path ends earlier, at its end
T_MAX = 30.0

#: benchmark key -> FMU model name
CONTROLLERS = {
    "ism": "IsmController",
    "pure-pursuit": "PurePursuitController",
    "stanley": "StanleyController",
    "rear-wheel": "RearWheelFeedbackController",
    "lqr": "LqrController",
}


@dataclass(frozen=True)
class Plant:
    """A plant of the benchmark: its FMU model and its parameters for a run."""

    model: str
    parameters: Callable[[tuple[float, float, float], str, int, float], dict]


def _dubins_parameters(pose, disturbance: str, seed: int, tau_omega: float) -> dict:
    from ...experiments.scenarios import plant_parameters

    params = plant_parameters(pose, DESIGN, disturbance=disturbance, seed=seed)
    if tau_omega > 0:
        params["tau_omega"] = float(tau_omega)
    return params


#: plant name -> Plant; a car-like plant plugs in here with its model and parameters
PLANTS = {"dubins": Plant("DubinsPlant", _dubins_parameters)}


@dataclass(frozen=True)
class Condition:
    """A run without its controller: path, disturbance, step, lag, initial error."""

    path_kind: str           # paper, random, circuit
    path: str                # the path document
    disturbance: str
    seed: int
    h: float
    tau_omega: float
    y_tilde0: float
    theta_tilde0_deg: float
    t_end: float


@dataclass(frozen=True)
class BenchmarkSpec(SpecIdentity, Condition):
    """One closed-loop run of the benchmark: a condition and the controller on the plant."""

    controller: str
    plant: str
    params: str              # the controller's tuned parameters, JSON with sorted keys
    controller_token: str
    plant_token: str

    def label(self) -> str:
        return (f"{self.controller} on {self.plant}: {self.path_kind} {self.disturbance} "
                f"h={self.h:g} tau={self.tau_omega:g}")

    def controller_parameters(self) -> dict:
        params = {"R": DESIGN.R, "v": DESIGN.v, "path": self.path, **json.loads(self.params)}
        if self.controller == "ism":
            params.update(d1_bar=DESIGN.d1_bar, d2_bar=DESIGN.d2_bar)
        return params


METRICS = ("rms_y", "max_y", "rms_theta", "outside_S", "tv_omega", "convergence_time")
COLUMNS = ("run_id", "controller", "plant", "params", "path_kind", "path", "disturbance", "seed",
           "h", "tau_omega", "y_tilde0", "theta_tilde0_deg", "t_end", "controller_token",
           "plant_token", *METRICS, "settled", "t_final", "stopped_by", "steps", "verdict",
           "error")


def _path_document(kind: str, rng: np.random.Generator) -> str:
    from ism_controller.paths import random_path_document

    if kind == "paper":
        return "paper"
    if kind == "random":
        return random_path_document(rng, PATH_RADIUS, n_segments=4)
    if kind == "circuit":
        return random_path_document(rng, PATH_RADIUS, form="waypoints", closed=True,
                                    n_segments=8)
    raise ValueError(f"unknown path kind {kind!r}: paper, random, circuit")


def _circuit(study_seed: int) -> str:
    """A random closed circuit: the first of the study's circuit streams whose filleted polygon
    the generator closes (it gives up on some draws)."""
    for attempt in range(100):
        try:
            return _path_document("circuit", np.random.default_rng([study_seed, 2, attempt]))
        except RuntimeError:
            continue
    raise RuntimeError(f"no closed circuit in 100 draws of study seed {study_seed}")  # pragma: no cover


def _t_end(document: str, t_max: float) -> float:
    """One lap of a closed path, 1.5 travel times of an open one (which ends at its end), at
    most ``t_max``."""
    from ism_controller.paths import load_path

    path = load_path(document)
    return min(t_max, (1.0 if path.closed else 1.5) * path.length / DESIGN.v)


def _initial_error(rng: np.random.Generator) -> tuple[float, float]:
    """Within S of the paper's design's tube: |y_tilde0| <= 0.5 m, |theta_tilde0| <= 30 deg."""
    return float(rng.uniform(-0.5, 0.5)), float(rng.uniform(-30.0, 30.0))


def training_conditions(study_seed: int, n_paths: int, t_max: float = T_MAX) -> list[Condition]:
    """``n_paths`` random paths, each under every training disturbance."""
    out = []
    for i in range(n_paths):
        rng = np.random.default_rng([study_seed, 0, i])
        doc = _path_document("random", rng)
        y0, th0 = _initial_error(rng)
        for j, kind in enumerate(TRAINING_DISTURBANCES):
            out.append(Condition("random", doc, kind, 1000 * i + j, TRAINING_H, 0.0, y0, th0,
                                 _t_end(doc, t_max)))
    return out


def held_out_conditions(study_seed: int, n_random: int, disturbances=HELD_OUT_DISTURBANCES,
                        hs=HELD_OUT_H, lags=(0.0, TAU_LAG), t_max: float = T_MAX) -> list[Condition]:
    """The paper's path, ``n_random`` random paths and a closed circuit, each under every
    disturbance, step and lag (seeds of their own: stream 1 of the study seed)."""
    paths = [("paper", "paper")]
    for i in range(n_random):
        paths.append(("random", _path_document("random", np.random.default_rng([study_seed, 1, i]))))
    paths.append(("circuit", _circuit(study_seed)))
    out = []
    for k, (kind, doc) in enumerate(paths):
        rng = np.random.default_rng([study_seed, 3, k])
        y0, th0 = _initial_error(rng)
        for j, dist in enumerate(disturbances):
            for h in hs:
                for tau in lags:
                    out.append(Condition(kind, doc, dist, 7919 + 100 * k + j, float(h),
                                         float(tau), y0, th0, _t_end(doc, t_max)))
    return out


def specs_for(conditions: Sequence[Condition], controller: str, plant: str, params: dict,
              controller_info: FmuInfo, plant_info: FmuInfo) -> list[BenchmarkSpec]:
    text = json.dumps(params, sort_keys=True)
    return [BenchmarkSpec(controller=controller, plant=plant, params=text,
                          controller_token=controller_info.token, plant_token=plant_info.token,
                          **c.__dict__) for c in conditions]


def training_set(study_seed: int, n_paths: int, controller: str, plant: str, params: dict,
                 controller_info: FmuInfo, plant_info: FmuInfo,
                 t_max: float = T_MAX) -> list[BenchmarkSpec]:
    return specs_for(training_conditions(study_seed, n_paths, t_max), controller, plant, params,
                     controller_info, plant_info)


def held_out_set(study_seed: int, n_random: int, controller: str, plant: str, params: dict,
                 controller_info: FmuInfo, plant_info: FmuInfo, **grid) -> list[BenchmarkSpec]:
    return specs_for(held_out_conditions(study_seed, n_random, **grid), controller, plant,
                     params, controller_info, plant_info)


# --- one run -------------------------------------------------------------------------------
def run_metrics(result, path) -> dict:
    """The metrics of the module docstring of one recorded run."""
    from ism_controller.invariant_set import in_S

    from ...experiments.metrics import frenet_trajectory, omega_tv_rate, settling_time

    t = result.time
    if "controller.y_tilde" in result:
        # every controller of the benchmark follows its path with the shared C path follower
        # (fmu_src/lib/path_follower.c) and reports the Frenet errors of the plant pose it was
        # given, which under Gauss-Seidel is the recorded pose: the rule of frenet_trajectory,
        # computed in C (the Python loop costs about 1 ms per sample)
        y_t, th_t = result["controller.y_tilde"], result["controller.theta_tilde"]
    else:
        y_t, th_t, _ = frenet_trajectory(result, path)
    settle = settling_time(t, y_t, th_t)
    inside = in_S(y_t, th_t, DESIGN.R, DESIGN.p, DESIGN.y_R_d)
    return {"rms_y": float(np.sqrt(np.mean(y_t ** 2))), "max_y": float(np.max(np.abs(y_t))),
            "rms_theta": float(np.sqrt(np.mean(th_t ** 2))),
            "outside_S": float(1.0 - np.mean(inside)),
            "tv_omega": omega_tv_rate(t, result["plant.omega_applied"]),
            "convergence_time": float(t[-1]) if math.isnan(settle) else float(settle),
            "settled": not math.isnan(settle), "t_final": float(t[-1])}


def run_spec(spec: BenchmarkSpec, controller_fmu, plant_fmu):
    from ism_controller.paths import load_path

    from ...engine.master import run_closed_loop
    from ...experiments.scenarios import initial_pose

    path = load_path(spec.path, R_low=R_low(DESIGN.R, DESIGN.p, DESIGN.y_R_d))
    pose = initial_pose(spec.y_tilde0, math.radians(spec.theta_tilde0_deg), path=path)
    plant_params = PLANTS[spec.plant].parameters(pose, spec.disturbance, spec.seed, spec.tau_omega)
    result = run_closed_loop(controller_fmu, plant_fmu, h=spec.h, t_end=spec.t_end,
                             controller_params=spec.controller_parameters(),
                             plant_params=plant_params)
    return result, path


def execute_benchmark_run(spec: BenchmarkSpec, controller_fmu: str | Path,
                          plant_fmu: str | Path) -> dict:
    """The results row of one spec (:data:`COLUMNS`); a refused parameter or a failed
    co-simulation becomes a row with its message in ``error``."""
    from ...engine.fmus import FmuError

    try:
        result, path = run_spec(spec, controller_fmu, plant_fmu)
    except (FmuError, ValueError) as e:
        return failed_row(spec, METRICS + ("settled", "t_final"), str(e), settled=False)
    row = {**spec.row(), **run_metrics(result, path), "stopped_by": result.meta["stopped_by"],
           "steps": len(result.time) - 1, "verdict": "ok", "error": ""}
    return row


def ism_p_range() -> tuple[float, float]:
    """The p the tuning may choose: eq. (13)'s p_min to :data:`ISM_P_MAX`."""
    return p_min(DESIGN.d1_bar, DESIGN.d2_bar), ISM_P_MAX
