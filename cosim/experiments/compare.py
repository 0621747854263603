"""The paper's comparison (its Fig. 1, Sec. 4; docs/design.md, "Baselines: comparison"): iSM side by
side with the Balluchi (1996), FOSM, SOSM and LQDG baselines, all as FMUs on the same plant FMU.

Every controller runs on the same path, from the same initial errors, against the same
disturbance realisation (same profile and seed) and the same actuator limits (the plant's
``v_max = v``, ``|omega| <= v_applied/R``).  Every number in the table is recomputed here from
the recorded trajectories and judged the same way for every controller:

- the Frenet errors (eq. 4) ``y_tilde, theta_tilde`` and the nearest-point arc length ``s_hat``
  are computed from the recorded *plant pose* with :mod:`ism_controller.paths` (not read from
  the controllers, whose own error outputs differ: FOSM/SOSM track a moving point);
- settling time, ultimate bounds (last half of the run), switching rate and omega total-variation
  rate are :mod:`cosim.experiments.metrics` (docs/design.md, "Metrics"), the rates of the turn rate the vehicle
  applied (``plant.omega_applied``);
- mean forward speed is the time average of ``plant.v_applied`` (each sample holds the speed
  applied over the step that ends there, see :mod:`cosim.engine.master`);
- time to the path end is the first sample time with ``s_hat >= path length``.

The figure has the paper's three rows (paths with the lateral band of the invariant set S,
phase portraits (y_tilde, theta_tilde) with S, lateral error against time), one column per
initial error and one colour per controller.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path as FsPath

import numpy as np
import pandas as pd

from ism_controller.design import DesignParameters
from ism_controller.lqdg import design_lqdg
from ism_controller.paths import Path

from ..engine.locate import fmu_files
from ..engine.master import CosimResult, run_closed_loop
from .metrics import frenet_trajectory, omega_tv_rate, settling_time, switching_rate, ultimate_bounds
from .scenarios import (
    PAPER_INITIAL_ERRORS,
    controller_parameters,
    default_t_end,
    initial_pose,
    path_parameter,
    plant_parameters,
    resolve_path,
)

__all__ = [
    "ControllerSpec",
    "CONTROLLERS",
    "DEFAULT_CONTROLLERS",
    "PAPER_ORDER",
    "Comparison",
    "default_controller_parameters",
    "frenet_trajectory",
    "run_metrics",
    "comparison_table",
    "controller_summary",
    "ordering_report",
    "run_comparison",
    "plot_comparison",
]


@dataclass(frozen=True)
class ControllerSpec:
    """A controller of the comparison: command-line key, FMU model name, label, plot colour."""

    key: str
    model: str
    label: str
    color: str


CONTROLLERS: dict[str, ControllerSpec] = {
    s.key: s for s in (
        ControllerSpec("ism", "IsmController", "iSM", "C0"),
        ControllerSpec("balluchi", "BalluchiController", "Balluchi (q = 0)", "C1"),
        ControllerSpec("fosm", "FosmController", "FOSM", "C2"),
        ControllerSpec("sosm", "SosmController", "SOSM (super-twisting substitute)", "C3"),
        ControllerSpec("lqdg", "LqdgController", "LQDG (substitute)", "C4"),
    )
}
DEFAULT_CONTROLLERS = tuple(CONTROLLERS)

#: The paper's claim (Sec. 4): iSM converges fastest, then SOSM, FOSM slowest.
PAPER_ORDER = ("ism", "sosm", "fosm")

#: Columns of the comparison table, in order (units in the docs and the Markdown header).
TABLE_COLUMNS = ("controller", "y_tilde0", "theta_tilde0_deg", "settling_time", "y_tilde_bound",
                 "theta_tilde_bound", "switching_rate", "omega_tv_rate", "mean_speed",
                 "t_path_end", "y_tilde_max", "stopped_by")


def default_controller_parameters(key: str, design: DesignParameters | None = None,
                                  path_name="paper", phi: float = 0.0) -> dict:
    """FMU parameters of controller ``key`` for a design (default: the paper's Sec. 4).

    Every controller gets the vehicle's R and speed limit v; the laws' own gains keep their
    FMU defaults (documented in each variable table), except LQDG, whose gains are designed
    for the speed v with :func:`ism_controller.lqdg.design_lqdg`.  ``phi`` (boundary layer)
    applies to the two sign laws iSM and Balluchi.
    """
    d = design or DesignParameters()
    if key == "ism":
        return controller_parameters(d, phi, path_name)
    if key == "balluchi":
        return {"R": d.R, "v": d.v, "phi": float(phi), "path": path_parameter(path_name)}
    if key in ("fosm", "sosm"):
        return {"R": d.R, "v_max": d.v, "path": path_parameter(path_name)}
    if key == "lqdg":
        return {"R": d.R, "path": path_parameter(path_name), **design_lqdg(v=d.v)}
    raise ValueError(f"unknown controller {key!r}; known: {', '.join(CONTROLLERS)}")


# --- metrics from recorded trajectories -------------------------------------------------------
def run_metrics(result: CosimResult, path: Path,
                window: tuple[float, float] | None = None) -> dict:
    """The comparison metrics of one run, recomputed from its recorded plant signals (see the
    module docstring).  Switching counts need every step recorded (``record_every=1``)."""
    if result.meta.get("record_every", 1) != 1:
        raise ValueError("run_metrics needs every communication step recorded (record_every=1)")
    t = result.time
    y_t, th_t, s_hat = frenet_trajectory(result, path)
    omega = result["plant.omega_applied"]
    v_applied = result["plant.v_applied"]
    y_bound, th_bound = ultimate_bounds(t, y_t, th_t, window)
    at_end = np.flatnonzero(s_hat >= path.length)
    return {
        "settling_time": settling_time(t, y_t, th_t),
        "y_tilde_bound": y_bound,
        "theta_tilde_bound": th_bound,
        "switching_rate": switching_rate(t, omega, window),
        "omega_tv_rate": omega_tv_rate(t, omega, window),
        # sample k holds the speed applied over [t_k-1, t_k); equal steps, so the plain mean
        # of samples 1..n is the time average
        "mean_speed": float(np.mean(v_applied[1:])) if len(t) > 1 else float(v_applied[0]),
        "t_path_end": float(t[at_end[0]]) if at_end.size else math.nan,
        "y_tilde_max": float(np.max(np.abs(y_t))),
    }


def comparison_table(results: Mapping[str, Sequence[CosimResult]], path: Path,
                     window: tuple[float, float] | None = None) -> pd.DataFrame:
    """One row per (controller, initial error), every number from :func:`run_metrics`."""
    rows = []
    for key, runs in results.items():
        for res in runs:
            m = res.meta
            rows.append({"controller": key, "y_tilde0": m.get("y_tilde0", math.nan),
                         "theta_tilde0_deg": round(math.degrees(m.get("theta_tilde0", math.nan)), 9),
                         **run_metrics(res, path, window), "stopped_by": m["stopped_by"]})
    return pd.DataFrame(rows, columns=list(TABLE_COLUMNS))


def controller_summary(table: pd.DataFrame) -> pd.DataFrame:
    """One row per controller over its initial errors: mean and worst settling time, worst
    ultimate bounds, mean switching rate, mean forward speed, mean and worst time to the path
    end.  A run that never settled makes the worst settling time NaN (shown as 'nan')."""
    rows = []
    for key, g in table.groupby("controller", sort=False):
        rows.append({
            "controller": key,
            "settling_time_mean": float(g["settling_time"].mean(skipna=False)),
            "settling_time_max": float(g["settling_time"].max(skipna=False)),
            "y_tilde_bound_max": float(g["y_tilde_bound"].max()),
            "theta_tilde_bound_max": float(g["theta_tilde_bound"].max()),
            "switching_rate_mean": float(g["switching_rate"].mean()),
            "mean_speed": float(g["mean_speed"].mean()),
            "t_path_end_mean": float(g["t_path_end"].mean(skipna=False)),
            "t_path_end_max": float(g["t_path_end"].max(skipna=False)),
        })
    return pd.DataFrame(rows)


def ordering_report(table: pd.DataFrame, order: Sequence[str] = PAPER_ORDER) -> dict:
    """Does the settling-time ordering ``order`` (default: the paper's iSM < SOSM < FOSM) hold?

    Returns ``{"mean": bool, "per_error": [bool, ...], "held_in": int, "n": int, "text": str}``,
    judged on the mean settling time over the initial errors and for each initial error.
    Controllers of ``order`` missing from the table make the report empty (``n = 0``).
    """
    order = [k for k in order]
    if not set(order) <= set(table["controller"]):
        return {"mean": None, "per_error": [], "held_in": 0, "n": 0,
                "text": "the paper's ordering needs " + ", ".join(order) + " in the comparison"}
    labels = [CONTROLLERS[k].label.split(" (")[0] if k in CONTROLLERS else k for k in order]
    by_key = {k: table[table["controller"] == k].reset_index(drop=True) for k in order}
    means = [float(by_key[k]["settling_time"].mean(skipna=False)) for k in order]
    mean_ok = bool(all(a < b for a, b in zip(means, means[1:])))
    n = len(by_key[order[0]])
    per_error = []
    for i in range(n):
        ts = [float(by_key[k]["settling_time"][i]) for k in order]
        per_error.append(bool(all(a < b for a, b in zip(ts, ts[1:]))))
    chain = " < ".join(f"{lab} {m:.2f} s" for lab, m in zip(labels, means))
    text = (f"mean settling time {chain}: the ordering {' < '.join(labels)} "
            f"{'holds' if mean_ok else 'does not hold'} on average; for the individual initial "
            f"errors it holds in {sum(per_error)} of {n}")
    return {"mean": mean_ok, "per_error": per_error, "held_in": sum(per_error), "n": n, "text": text}


# --- running -----------------------------------------------------------------------------------
@dataclass
class Comparison:
    """Results per controller key (in initial-error order), the per-run table, the
    per-controller summary and the settings of the runs."""

    results: dict[str, list[CosimResult]]
    table: pd.DataFrame
    summary: pd.DataFrame
    meta: dict = field(default_factory=dict)


def run_comparison(fmu_dir: str | FsPath | None = None, fmi_version: int = 2,
                   controllers: Iterable[str] = DEFAULT_CONTROLLERS,
                   initial_errors: Iterable[tuple[float, float]] = PAPER_INITIAL_ERRORS,
                   h: float = 1e-3, disturbance: str = "random", seed: int = 0,
                   ordering: str = "gauss-seidel", phi: float = 0.0,
                   design: DesignParameters | None = None, path_name="paper",
                   t_end: float | None = None,
                   controller_params: Mapping[str, Mapping[str, object]] | None = None,
                   plant_params: Mapping[str, object] | None = None,
                   progress: Callable[[str, int, int, CosimResult], None] | None = None,
                   plant_model: str = "DubinsPlant") -> Comparison:
    """Run every controller from every initial error (placed at s = 0) on the same plant FMU.

    The default is the paper's Fig. 1 setting: R = v = 0.8, d1_bar = d2_bar = 0.1, iSM with
    p = 0.182, q = 0.59, the four initial errors, the paper path, h = 1e-3 s, the ``random``
    disturbance (the paper does not give its signals).  ``controller_params[key]`` overrides
    FMU parameters of one controller, ``plant_params`` those of the plant (for example
    ``{"d2_bar": -0.1}`` with ``disturbance="constant"`` for the worst constant case d1 = +d1_bar,
    d2 = -d2_bar).  ``progress(key, i, n, result)`` is called after each run.  The FMUs are
    ``<fmu_dir>/fmi<version>/`` (default: those shipped in the package, :mod:`cosim.engine.locate`).
    ``plant_model`` is the plant FMU: the DubinsPlant, or a car-like plant (BicyclePlant,
    SingleTrackPlant), whose smallest radius is its steering's, so that it takes no R.
    """
    keys = list(controllers)
    unknown = [k for k in keys if k not in CONTROLLERS]
    if unknown or not keys:
        raise ValueError(f"unknown controller(s) {', '.join(unknown) or '(none given)'}; "
                         f"known: {', '.join(CONTROLLERS)}")
    d = design or DesignParameters()
    path = resolve_path(path_name, d)
    path_name = path_parameter(path_name)
    errors = list(initial_errors)
    overrides = dict(controller_params or {})
    bad = set(overrides) - set(keys)
    if bad:
        raise ValueError(f"parameters given for controllers not in the run: {', '.join(sorted(bad))}")
    plant_fmu, *controller_fmus = fmu_files([plant_model, *(CONTROLLERS[k].model for k in keys)],
                                            fmi_version, fmu_dir)
    fmus = dict(zip(keys, controller_fmus, strict=True))
    stop = default_t_end(path, d) if t_end is None else float(t_end)
    results: dict[str, list[CosimResult]] = {}
    for key in keys:
        params = default_controller_parameters(key, d, path_name, phi)
        params.update(overrides.get(key, {}))
        runs = []
        for i, (y0, th0) in enumerate(errors, start=1):
            pose = initial_pose(y0, th0, path, design=d)
            plant = plant_parameters(pose, d, disturbance, seed)
            if plant_model != "DubinsPlant":
                plant.pop("R")
            plant.update(plant_params or {})
            res = run_closed_loop(fmus[key], plant_fmu, h=h, t_end=stop, ordering=ordering,
                                  controller_params=params, plant_params=plant)
            res.meta.update(controller=key, y_tilde0=float(y0), theta_tilde0=float(th0),
                            path_name=path_name, disturbance=disturbance, seed=int(seed))
            runs.append(res)
            if progress is not None:
                progress(key, i, len(errors), res)
        results[key] = runs
    table = comparison_table(results, path)
    meta = {"fmi_version": int(fmi_version), "h": float(h), "disturbance": disturbance,
            "seed": int(seed), "ordering": ordering, "phi": float(phi), "path_name": path_name,
            "design": d, "t_end": stop, "plant_params": dict(plant_params or {})}
    return Comparison(results, table, controller_summary(table), meta)


# --- figure ------------------------------------------------------------------------------------
def plot_comparison(comparison: Comparison, out_png, title: str | None = None, dpi: int = 110,
                    max_points: int = 4000):
    """The paper's Fig. 1 with every controller of ``comparison`` (:func:`cosim.experiments.plotting.plot_fig1`:
    paths with the band of iSM's S, phase portraits with S and iSM's sigma = 0, y_tilde against
    time; errors from the plant pose). Returns the path."""
    from .plotting import plot_fig1

    results = comparison.results
    if not results:
        raise ValueError("plot_comparison needs at least one controller")
    runs = {CONTROLLERS[key].label: results[key] for key in results}
    colors = {CONTROLLERS[key].label: CONTROLLERS[key].color for key in results}
    path = resolve_path(comparison.meta.get("path_name", "paper"), comparison.meta.get("design"))
    return plot_fig1(runs, path, out_png, design=comparison.meta.get("design"), colors=colors,
                     title=title, dpi=dpi, max_points=max_points)
