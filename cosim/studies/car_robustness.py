"""Robustness of the Dubins design on car-like vehicles (docs/manual/your-vehicle.md, "Where the
guarantees hold"; ``ism-cosim study car-robustness``).

An iSM designed for the Dubins vehicle of eq. (1) with the paper's bounds d1_bar = d2_bar = 0.1
drives a car-like plant (BicyclePlant or SingleTrackPlant with a documented parameter set) along
a path scaled to the design's R. One factor at a time is moved away from an ideal base car: the
speed v (the design's v and the plant's v_max), the friction mu (single-track only), the steering
lag tau_delta and the steering dead time delay_delta. Each run gives the ultimate lateral error
bound (:func:`cosim.experiments.metrics.summarize`) and whether the pose ever left S (the
controller's ``in_S``); each point is marked by what
:func:`ism_controller.car_equivalence.equivalent_bounds` predicts: the guarantees hold when every
condition holds and the equivalent bounds lie within the design's.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..experiments.metrics import summarize
from ..experiments.scenario import Scenario, run_loop

__all__ = ["CarCase", "CASES", "AXES", "base_scenario", "run_study", "plot_study", "report_text"]


@dataclass(frozen=True)
class CarCase:
    """A parameter set on a plant, with the design radius and base speed it is studied at."""

    parameter_set: str
    vehicle_model: str
    R: float
    v: float


CASES = {
    "passenger_car": CarCase("passenger_car", "single_track", R=10.0, v=8.0),
    "f1tenth": CarCase("f1tenth", "single_track", R=1.0, v=2.0),
    "passenger_car_bicycle": CarCase("passenger_car", "bicycle", R=10.0, v=8.0),
    "f1tenth_bicycle": CarCase("f1tenth", "bicycle", R=1.0, v=2.0),
}

#: axis -> (Scenario field, values as multiples of the base speed for "v", else absolute)
AXES = {
    "v": ("v", (0.5, 1.0, 1.5, 2.0, 2.5)),
    "mu": ("mu", (1.0489, 0.6, 0.4, 0.25, 0.15, 0.1)),
    "tau_delta": ("tau_delta", (0.0, 0.05, 0.1, 0.27, 0.5, 0.8)),
    "delay_delta": ("delay_delta", (0.0, 0.05, 0.1, 0.24, 0.4, 0.6)),
}

#: The design the Dubins vehicle's user would take: the paper's bounds and p, q.
DESIGN_BOUNDS = 0.1


def _path_document(R: float) -> str:
    """A line, a quarter turn of radius 2.5 R (>= R_low = 1.445 R of the paper's p) and a line."""
    return json.dumps({"start": [0, 0, 0],
                       "segments": [{"line": 5 * R}, {"arc": [2.5 * R, 90]}, {"line": 5 * R}]})


def base_scenario(case: CarCase, h: float = 2e-3) -> Scenario:
    """The ideal car of ``case`` on its path, from an initial error of (-0.25 R, 20 deg)."""
    return Scenario(R=case.R, v=case.v, vehicle_model=case.vehicle_model,
                    parameter_set=case.parameter_set, path=_path_document(case.R),
                    initial_errors=((-0.25 * case.R, 20.0),), h=h, disturbance="none",
                    d1_bar=DESIGN_BOUNDS, d2_bar=DESIGN_BOUNDS)


def _prediction(s: Scenario):
    from ism_controller.car_equivalence import equivalent_bounds

    params = s.car_parameters()
    eq = equivalent_bounds(s.vehicle_model, params, s.R, s.v)
    within = eq.d1_bar <= DESIGN_BOUNDS and eq.d2_bar <= DESIGN_BOUNDS
    failed = [c.name for c in eq.conditions if not c.holds]
    if not within:
        failed.append(f"d2_bar = {eq.d2_bar:.3g} > {DESIGN_BOUNDS}")
    return eq, failed


def run_study(cases: Sequence[str], fmu_dir=None, h: float = 2e-3,
              progress: Callable[[str], None] | None = None) -> list[dict]:
    """One row per (case, axis, value): the measured bound and exit from S, and the prediction."""
    rows = []
    for name in cases:
        case = CASES[name]
        base = base_scenario(case, h)
        for axis, (field, values) in AXES.items():
            if axis == "mu" and case.vehicle_model != "single_track":
                continue
            for value in values:
                x = value * case.v if axis == "v" else value
                s = replace(base, **{field: float(x)})
                eq, failed = _prediction(s)
                result = run_loop(s, fmu_dir)
                m = summarize(result)
                rows.append({"case": name, "parameter_set": case.parameter_set,
                             "vehicle": case.vehicle_model, "axis": axis, "value": float(x),
                             "y_tilde_bound": m["y_tilde_bound"], "in_S_always": m["in_S_always"],
                             "path_done": m["path_done"],
                             "max_abs_y_tilde": float(np.max(np.abs(result["controller.y_tilde"]))),
                             "d1_bar_eq": eq.d1_bar, "d2_bar_eq": eq.d2_bar,
                             "predicted": not failed, "failed": "; ".join(failed)})
                if progress is not None:
                    r = rows[-1]
                    progress(f"  [{name}] {axis} = {x:g}: y_tilde bound {r['y_tilde_bound']:.3g} m, "
                             f"{'in S' if r['in_S_always'] else 'LEFT S'}, predicted "
                             f"{'holds' if r['predicted'] else 'breaks (' + r['failed'] + ')'}")
    return rows


def plot_study(rows: list[dict], out: Path, dpi: int = 110):
    """One row of panels per case, one panel per axis: the lateral error bound against the
    factor, a filled marker where the pose stayed in S, a cross where it left S; the predicted
    range of the guarantees shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = list(dict.fromkeys(r["case"] for r in rows))
    axes_names = list(AXES)
    fig, grid = plt.subplots(len(cases), len(axes_names), figsize=(3.2 * len(axes_names),
                                                                  2.6 * len(cases)),
                             squeeze=False, constrained_layout=True)
    for i, case in enumerate(cases):
        for j, axis in enumerate(axes_names):
            ax = grid[i][j]
            sel = [r for r in rows if r["case"] == case and r["axis"] == axis]
            if not sel:
                ax.set_visible(False)
                continue
            x = np.array([r["value"] for r in sel])
            y = np.array([max(r["y_tilde_bound"], 1e-6) for r in sel])
            ax.plot(x, y, color="0.6", lw=1)
            for r, xi, yi in zip(sel, x, y):
                ax.plot(xi, yi, "o" if r["in_S_always"] else "x",
                        color="tab:green" if r["in_S_always"] else "tab:red", ms=6)
                if r["predicted"]:
                    ax.axvspan(xi - 1e-9, xi + 1e-9, color="tab:green", alpha=0.3, lw=6)
            ax.set_yscale("log")
            ax.set_xlabel({"v": "speed v [m/s]", "mu": "friction mu [-]",
                           "tau_delta": "steering lag tau_delta [s]",
                           "delay_delta": "steering dead time delay_delta [s]"}[axis])
            if j == 0:
                ax.set_ylabel(f"{case}\nlateral error bound [m]")
            ax.grid(True, which="both", alpha=0.3)
    fig.suptitle("Dubins iSM design (d1_bar = d2_bar = 0.1) on car-like plants: o stayed in S, "
                 "x left S; green band: guarantees predicted", fontsize=9)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def _first(sel, key):
    """The first value along the axis (in sweep order) where ``key`` is false, else None."""
    for r in sel:
        if not r[key]:
            return r
    return None


def report_text(rows: list[dict]) -> str:
    """The study in words: per case and axis, where the prediction breaks and where the pose
    first leaves S."""
    lines = ["# Car-like robustness of the Dubins iSM design", "",
             "Design: the paper's d1_bar = d2_bar = 0.1, p = 0.182, q = 0.59, phi = 0; each "
             "factor moved alone from the ideal car. 'Predicted' means every condition of the "
             "equivalent disturbance holds and its bounds lie within the design's.", ""]
    for case in dict.fromkeys(r["case"] for r in rows):
        lines.append(f"## {case}")
        for axis in AXES:
            sel = [r for r in rows if r["case"] == case and r["axis"] == axis]
            if not sel:
                continue
            pred = _first(sel, "predicted")
            exit_ = _first(sel, "in_S_always")
            worst = max(sel, key=lambda r: r["y_tilde_bound"])
            text = f"- {axis}: "
            text += ("the guarantees are predicted over the whole sweep" if pred is None else
                     f"the prediction first breaks at {axis} = {pred['value']:g} ({pred['failed']})")
            text += "; " + ("the pose stays in S at every point" if exit_ is None else
                            f"the pose first leaves S at {axis} = {exit_['value']:g}")
            text += (f"; the lateral error bound reaches {worst['y_tilde_bound']:.3g} m at "
                     f"{axis} = {worst['value']:g}.")
            lines.append(text)
        lines.append("")
    return "\n".join(lines)
