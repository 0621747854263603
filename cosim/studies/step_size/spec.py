"""One run of the step-size study: its parameters, the grid of runs, and the code a worker
executes.

A :class:`RunSpec` holds every parameter that changes a run's result, including the
instantiation tokens of the two FMUs (a digest of their variable tables and C sources, so a
rebuild of unchanged sources keeps the ids and a changed model gets new ones).  The run id is a
hash of those parameters only (:class:`cosim.studies.spec.SpecIdentity`): the same run has the
same id on every machine, which is what lets an interrupted study resume and a Dask cluster
return rows identical to a local pool.

:func:`execute_run` is the worker side.  It is a module-level function of picklable arguments
(a spec and two FMU paths), returns one table row (a dict) and never raises for a failed
co-simulation: an FMU or parameter error becomes a row with NaN metrics and the message in
``error`` (the same error would recur on a rerun).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from ism_controller.design import DesignParameters

from ...experiments.metrics import frenet_trajectory
from ..spec import (PLANT_DISTURBANCE, PROFILES, FmuInfo, SpecIdentity, failed_row, fmu_info,
                    plant_disturbance, worst_constant)

__all__ = [
    "RunSpec",
    "PARAMETER_COLUMNS",
    "METRIC_COLUMNS",
    "COLUMNS",
    "step_size_grid",
    "LAWS",
    "law_phis",
    "log_spaced",
    "execute_run",
]

_SEEDED = ("random", "telegraph")  # profiles that depend on the seed

#: metric columns of the results table (docs/design.md, "Metrics" and cosim.experiments.chattering)
METRIC_COLUMNS = (
    "settling_time", "y_tilde_bound", "theta_tilde_bound", "switching_rate", "omega_tv_rate",
    "t_final", "path_done", "in_S_always", "switches_per_step", "sigma_bound",
    "layer_exit_fraction", "initial_in_S", "verdict", "stopped_by", "steps", "error",
)


@dataclass(frozen=True)
class RunSpec(SpecIdentity):
    """Every parameter of one closed-loop run of a study (see the module docstring)."""

    controller: str
    controller_token: str
    plant: str
    plant_token: str
    fmi_version: int
    h: float
    phi: float
    ordering: str
    y_tilde0: float
    theta_tilde0_deg: float
    disturbance: str
    seed: int
    path: str
    t_end: float
    R: float
    v: float
    q: float
    p: float
    d1_bar: float
    d2_bar: float
    y_R_d: float
    #: what the plant applies (cosim.studies.spec.PLANT_DISTURBANCE) and its actuator [s]
    plant_d1_bar: float
    plant_d2_bar: float
    d1_freq: float
    d2_freq: float
    law: str = "sign"
    tau_omega: float = 0.0
    delay_omega: float = 0.0

    def label(self) -> str:
        actuator = (f" tau_omega={self.tau_omega:g} delay_omega={self.delay_omega:g}"
                    if self.tau_omega or self.delay_omega else "")
        return f"{self.law} {super().label()}{actuator}"


#: the laws of the law axis (IsmController's ``law``)
LAWS = ("sign", "layer", "implicit")


def law_phis(laws: Sequence[str] | None, phis: Sequence[float]) -> list[tuple[str, float]]:
    """The (law, phi) pairs of a study: without ``laws`` every phi with the default law (sign,
    whose phi > 0 is the layer of eq. 15-16); with them, sign and implicit at phi = 0 and the
    layer at every phi > 0 of ``phis``."""
    if not laws:
        return [("sign", float(phi)) for phi in phis]
    pairs = []
    for law in laws:
        if law not in LAWS:
            raise ValueError(f"unknown law {law!r}; choose from {', '.join(LAWS)}")
        if law == "layer":
            layers = [float(phi) for phi in phis if phi > 0]
            if not layers:
                raise ValueError("the layer law needs a phi > 0 in --phi")
            pairs += [("layer", phi) for phi in layers]
        else:
            pairs.append((law, 0.0))
    return list(dict.fromkeys(pairs))


PARAMETER_COLUMNS = ("run_id",) + tuple(f.name for f in fields(RunSpec))
COLUMNS = PARAMETER_COLUMNS + METRIC_COLUMNS


def log_spaced(h_min: float, h_max: float, n: int) -> list[float]:
    """n log-spaced steps from h_min to h_max, rounded to 4 significant digits so that the run
    ids (and the table) carry readable, reproducible values."""
    if not (0 < h_min <= h_max and math.isfinite(h_max)):
        raise ValueError(f"need 0 < h_min <= h_max, got h_min={h_min!r}, h_max={h_max!r}")
    if int(n) < 1:
        raise ValueError(f"need at least one step size, got n={n!r}")
    if n == 1 or h_min == h_max:
        return [float(f"{h_min:.4g}")]
    return sorted({float(f"{x:.4g}") for x in np.geomspace(h_min, h_max, int(n))})


def step_size_grid(controller: FmuInfo, plant: FmuInfo, h_values: Sequence[float],
                   phis: Sequence[float], initial_errors: Iterable[tuple[float, float]],
                   disturbances: Sequence[str], orderings: Sequence[str],
                   seeds: Sequence[int] = (0,), design: DesignParameters | None = None,
                   path: str = "paper", t_end: float | None = None,
                   laws: Sequence[str] | None = None,
                   actuators: Sequence[tuple[float, float]] | None = None,
                   plant_params: dict | None = None) -> list[RunSpec]:
    """The full factorial grid of a step-size study (one RunSpec per combination).

    ``initial_errors`` are (y_tilde0 [m], theta_tilde0 [deg]) pairs.  Seeds only multiply the
    seeded profiles (random, telegraph); the others run once with seed 0.  ``laws`` and
    ``phis`` give the (law, phi) pairs of :func:`law_phis`; ``actuators`` are the plant's
    (tau_omega, delay_omega) pairs [s] (default: the one pair of ``plant_params``).
    ``plant_params``: the plant's disturbance bounds and frequencies and its actuator's
    tau_omega and delay_omega, by DubinsPlant name, where not the defaults
    (:func:`cosim.studies.spec.plant_disturbance`).  Raises ValueError for a bad value (with
    the admissible ones) before any run starts.
    """
    from ...engine.master import ORDERINGS
    from ...experiments.scenarios import default_t_end, resolve_path

    d = design or DesignParameters()
    resolve_path(path, d)  # PathError (a ValueError) saying what is wrong with the path
    if controller.fmi_version != plant.fmi_version:
        raise ValueError(f"controller is FMI {controller.fmi_version}, plant FMI "
                         f"{plant.fmi_version}: use FMUs of one FMI version")
    for h in h_values:
        if not (math.isfinite(h) and h > 0):
            raise ValueError(f"step sizes must be finite and > 0, got {h!r}")
    for phi in phis:
        if not (math.isfinite(phi) and phi >= 0):
            raise ValueError(f"boundary layers phi must be finite and >= 0, got {phi!r}")
    if any(phi != 0 for phi in phis) and "phi" not in controller.parameters:
        raise ValueError(f"controller {controller.model_name} has no parameter 'phi'; "
                         "sweep phi only for a controller with a boundary layer (use --phi 0)")
    pairs = law_phis(laws, phis)
    if any(law != "sign" for law, _ in pairs) and "law" not in controller.parameters:
        raise ValueError(f"controller {controller.model_name} has no parameter 'law'; "
                         "sweep the laws only for the IsmController")
    for kind in disturbances:
        if kind not in PROFILES:
            raise ValueError(f"unknown disturbance profile {kind!r}; choose from {', '.join(PROFILES)}")
    for o in orderings:
        if o not in ORDERINGS:
            raise ValueError(f"unknown ordering {o!r}; choose from {', '.join(ORDERINGS)}")
    for s in seeds:
        if int(s) != s or s < 0:
            raise ValueError(f"seeds must be integers >= 0, got {s!r}")
    t_stop = float(default_t_end(path, d) if t_end is None else t_end)
    plant_fields = plant_disturbance(d, plant_params)
    if actuators is None:
        actuators = [tuple(float((plant_params or {}).get(k) or 0.0)
                           for k in ("tau_omega", "delay_omega"))]
    for tau, delay in actuators:
        if not (math.isfinite(tau) and tau >= 0 and math.isfinite(delay) and delay >= 0):
            raise ValueError(f"tau_omega and delay_omega must be finite and >= 0, got "
                             f"{tau!r}, {delay!r}")
    specs: dict[str, RunSpec] = {}
    for y0, th0_deg in initial_errors:
        for kind in disturbances:
            for seed in (seeds if kind in _SEEDED else (0,)):
                for o in orderings:
                    for (law, phi), (tau, delay), h in itertools.product(pairs, actuators,
                                                                          h_values):
                        spec = RunSpec(
                            controller=controller.model_name, controller_token=controller.token,
                            plant=plant.model_name, plant_token=plant.token,
                            fmi_version=controller.fmi_version, h=float(h), phi=float(phi),
                            ordering=o, y_tilde0=float(y0), theta_tilde0_deg=float(th0_deg),
                            disturbance=kind, seed=int(seed), path=path, t_end=t_stop,
                            R=d.R, v=d.v, q=d.q, p=d.p, d1_bar=d.d1_bar, d2_bar=d.d2_bar,
                            y_R_d=d.y_R_d, law=law, tau_omega=float(tau),
                            delay_omega=float(delay), **plant_fields)
                        specs.setdefault(spec.run_id, spec)
    return list(specs.values())


# --- worker side --------------------------------------------------------------------------
def plant_parameters_for(spec) -> dict:
    """The DubinsPlant parameters of a run spec: the pose at its initial error, the design's
    R and v, the disturbance the spec carries (PLANT_DISTURBANCE) and, where not 0 (the
    plant's instantaneous actuator), the actuator's lag and delay."""
    from ...experiments.scenarios import initial_pose, plant_parameters

    pose = initial_pose(spec.y_tilde0, math.radians(spec.theta_tilde0_deg), spec.path,
                        design=spec.design)
    params = plant_parameters(pose, spec.design, spec.disturbance, spec.seed)
    params.update({name: getattr(spec, field) for field, name in PLANT_DISTURBANCE.items()})
    for name in ("tau_omega", "delay_omega"):
        if getattr(spec, name) != 0:
            params[name] = getattr(spec, name)
    return worst_constant(params)


def controller_parameters_for(spec: RunSpec, accepted: Sequence[str]) -> dict:
    """The iSM parameters (cosim.experiments.scenarios.controller_parameters) that this controller FMU
    declares; another controller gets only those it has (e.g. R, v, path)."""
    from ...experiments.scenarios import controller_parameters

    wanted = controller_parameters(spec.design, spec.phi, spec.path, spec.law, spec.h)
    return {k: v for k, v in wanted.items() if k in accepted}


def _add_frenet_signals(result, path_name: str, design: DesignParameters) -> None:
    """For a controller FMU without the iSM outputs: y_tilde, theta_tilde, in_S and path_done
    from the plant's pose through the Python reference geometry (eq. 4-5, 11-12)."""
    from ...experiments.scenarios import resolve_path
    from ism_controller.invariant_set import in_S

    path = resolve_path(path_name, design)
    missing = [n for n in ("y_tilde", "theta_tilde", "in_S", "path_done")
               if f"controller.{n}" not in result]
    if not missing:
        return
    y_tilde, theta_tilde, s_hat = frenet_trajectory(result, path)
    computed = {
        "y_tilde": y_tilde,
        "theta_tilde": theta_tilde,
        "in_S": np.asarray(in_S(y_tilde, theta_tilde, design.R, design.p, design.y_R_d), dtype=bool),
        "path_done": (s_hat >= path.length) & (not path.closed),
    }
    for n in missing:
        result.arrays[f"controller.{n}"] = computed[n]


def initial_in_S(spec) -> bool:
    """Whether the run starts inside S (eq. 11-12): outside it Theorem 1 promises nothing."""
    from ism_controller.invariant_set import in_S

    d = spec.design
    return bool(in_S(spec.y_tilde0, math.radians(spec.theta_tilde0_deg), d.R, d.p, d.y_R_d))


def execute_run(spec: RunSpec, controller_fmu: str | Path, plant_fmu: str | Path) -> dict:
    """Run one co-simulation and return its table row (:data:`COLUMNS`)."""
    from ...experiments.chattering import chattering_metrics, verdict
    from ...engine.fmus import FmuError
    from ...engine.master import run_closed_loop
    from ...experiments.metrics import summarize

    try:
        info = fmu_info(controller_fmu)
        stop_on_done = "path_done" in info.outputs
        result = run_closed_loop(
            controller_fmu, plant_fmu, h=spec.h, t_end=spec.t_end, ordering=spec.ordering,
            controller_params=controller_parameters_for(spec, info.parameters),
            plant_params=plant_parameters_for(spec), stop_on_path_done=stop_on_done)
        _add_frenet_signals(result, spec.path, spec.design)
        metrics = summarize(result)
        metrics.update(chattering_metrics(result, phi=spec.phi))
    except (FmuError, ValueError, FileNotFoundError) as e:
        return failed_row(spec, METRIC_COLUMNS, f"{type(e).__name__}: {e}",
                          initial_in_S=initial_in_S(spec))
    metrics["initial_in_S"] = initial_in_S(spec)
    row = {**spec.row(), **metrics}
    row.update(verdict=verdict(metrics, spec.h, spec.phi).code,
               stopped_by=result.meta["stopped_by"], steps=int(result.meta["steps"]), error="")
    return {c: row[c] for c in COLUMNS}
