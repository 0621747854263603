"""Figures and the Markdown report of a step-size study (matplotlib, no display needed)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from ism_controller.sampling import predicted_onset_step

from ...experiments.tables import markdown_table
from ..plotting import pyplot, save
from .analysis import CURVE_COLUMNS, EXPONENT_METRICS, Bounds, disturbance_cases

__all__ = ["plot_metrics_vs_h", "plot_onset", "markdown_report", "ordering_label"]

_LABELS = {
    "y_tilde_bound": "y_tilde bound [m]",
    "theta_tilde_bound": "theta_tilde bound [rad]",
    "switching_rate": "switching rate [1/s]",
    "omega_tv_rate": "omega total variation [rad/s^2]",
}
_SHORT = {"gauss-seidel": "GS", "jacobi": "J"}


def ordering_label(o: str) -> str:
    return _SHORT.get(o, o)


def _curve_label(controller, law, phi, ordering, tau_omega, delay_omega,
                 many_controllers) -> str:
    law_text = f"phi={phi:g}" if law == "sign" else (f"layer phi={phi:g}" if law == "layer" else law)
    actuator = f" lag {tau_omega:g} s delay {delay_omega:g} s" if tau_omega or delay_omega else ""
    base = f"{law_text} {ordering_label(ordering)}{actuator}"
    return f"{controller} {base}" if many_controllers else base


def plot_metrics_vs_h(curves: pd.DataFrame, curve_exponents: pd.DataFrame, path: str | Path,
                      title: str = "") -> Path:
    """One log-log panel per metric against h: the worst case over the cases for every
    (controller, phi, ordering), the fitted exponent in the legend."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(12, 9))
    many = curves["controller"].nunique() > 1
    exps = curve_exponents.set_index(list(CURVE_COLUMNS)) if not curve_exponents.empty else None
    for ax, metric in zip(axes.ravel(), EXPONENT_METRICS):
        for key, grp in curves.groupby(list(CURVE_COLUMNS), sort=True):
            grp = grp.sort_values("h")
            y = grp[metric].to_numpy(float)
            keep = np.isfinite(y) & (y > 0)
            if not keep.any():
                continue
            a = math.nan
            if exps is not None and key in exps.index:
                a = float(exps.loc[key, f"{metric}_exponent"])
            label = _curve_label(*key, many) + (f"  (slope {a:.2f})" if math.isfinite(a) else "")
            ls = "-" if dict(zip(CURVE_COLUMNS, key))["ordering"] == "gauss-seidel" else "--"
            ax.loglog(grp["h"].to_numpy(float)[keep], y[keep], ls, marker="o", ms=3, label=label)
        ax.set_xlabel("communication step h [s]")
        ax.set_ylabel(_LABELS[metric])
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title or "Worst case over initial errors and disturbances, against h")
    return save(fig, path)


def plot_onset(onset: pd.DataFrame, design, path_name: str, out: str | Path,
               phi_range: tuple[float, float] | None = None) -> Path:
    """Predicted onset step against phi (worst case solid, nominal dashed, per ordering)
    beside the measured brackets (h_inside, h_outside] of each disturbance profile."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 6))
    from ...experiments.scenarios import resolve_path

    r_hat = resolve_path(path_name, design).min_radius
    phis = onset["phi"].to_numpy(float)
    lo, hi = phi_range or (phis.min() / 3, phis.max() * 3)
    grid = np.geomspace(lo, hi, 12)  # the prediction is a smooth power law in phi
    colours = {"gauss-seidel": "tab:blue", "jacobi": "tab:red"}
    kinds = sorted(onset["disturbance"].unique())
    markers = dict(zip(kinds, "osD^v<>"))
    for o in sorted(onset["ordering"].unique()):
        c = colours.get(o, "k")
        worst = disturbance_cases("random", design)["worst"]
        ax.loglog(grid, [predicted_onset_step(p, design, o, r_hat, *worst) for p in grid], "-",
                  color=c, label=f"predicted, {o}, d1=+d1_bar, d2=-d2_bar")
        ax.loglog(grid, [predicted_onset_step(p, design, o, r_hat, 0.0, 0.0) for p in grid], ":",
                  color=c, label=f"predicted, {o}, no disturbance")
        sel = onset[onset["ordering"] == o]
        for kind in kinds:
            k = sel[sel["disturbance"] == kind]
            if k.empty:
                continue
            h_in = k["h_inside"].to_numpy(float)
            h_out = k["h_outside"].to_numpy(float)
            finite = np.isfinite(h_in) & np.isfinite(h_out)
            mid = np.where(finite, np.sqrt(h_in * h_out), np.where(np.isfinite(h_in), h_in, h_out))
            jitter = 1.0 + 0.04 * (kinds.index(kind) - (len(kinds) - 1) / 2)
            x = k["phi"].to_numpy(float) * jitter
            ax.errorbar(x, mid, yerr=[np.where(finite, mid - h_in, 0), np.where(finite, h_out - mid, 0)],
                        fmt=markers[kind], color=c, mfc="none", capsize=3,
                        label=f"measured, {o}, {kind}")
            above = ~np.isfinite(h_out)  # never left the layer in the sweep: onset above h_in
            if above.any():
                ax.plot(x[above], h_in[above], "^", color=c, ms=9,
                        label=f"{o}, {kind}: inside the layer up to the largest h swept")
    ax.set_xlabel("boundary layer phi")
    ax.set_ylabel("onset step h [s] (sampled loop leaves the layer)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title("Onset of sampling-induced chattering: ZOH layer analysis vs co-simulation")
    return save(fig, out)


def markdown_report(*, command: str, n_runs: int, n_rows: int, judged: pd.DataFrame,
                    admissible: pd.DataFrame, curve_exponents: pd.DataFrame,
                    onset: pd.DataFrame, bounds: Bounds, figures: list[str],
                    laws: pd.DataFrame | None = None, targets: pd.DataFrame | None = None) -> str:
    """The short report: what ran, the exponents, which (h, phi) meet the bounds, the onset."""
    out = ["# Step-size study", "",
           f"Command: `{command}`", "",
           f"{n_rows} of {n_runs} runs in the table" + ("" if n_rows >= n_runs else
                                                          " (incomplete: rerun the command to resume)") + ".",
           "Bounds and rates over the last half of each run (docs/design.md, \"Metrics\"); each "
           "value below is the worst case over the initial errors, disturbance profiles and seeds.",
           ""]
    if not curve_exponents.empty:
        e = curve_exponents[[*CURVE_COLUMNS, "h_min", "h_max",
                             *(f"{m}_exponent" for m in EXPONENT_METRICS)]].copy()
        slopes = ["y bound", "theta bound", "switching rate", "omega TV rate"]
        e.columns = [*CURVE_COLUMNS, "h_min", "h_max", *slopes]
        out += ["## Fitted exponents (metric ~ h^a, worst-case curves)", "",
                "Sampled-relay theory for the sign law (phi = 0): switching rate a = -1, theta bound "
                "a = 1, y bound a = 2. For phi > 0 the fit uses the h at which every run stayed "
                "inside the layer (h_min..h_max); a layer that holds gives a ~ 0 for the bounds.", "",
                markdown_table(e, ".3g", formats=dict.fromkeys(slopes, ".2f")), ""]
    out += [f"## Which (h, phi) meet the bounds: {bounds.describe()}", ""]
    if not admissible.empty:
        a = admissible.rename(columns={"largest_h": "largest h meeting the bounds",
                                       "meets_at": "h meeting", "of": "h swept"})
        out += [markdown_table(a, ".3g"), ""]
    for o, grp in judged.groupby("ordering", sort=True):
        hs = sorted(grp["h"].unique())
        out += [f"### {o}", "", "| phi \\ h | " + " | ".join(f"{h:g}" for h in hs) + " |",
                "|---|" + "---|" * len(hs)]
        for key, g in grp.groupby(["controller", "law", "phi", "tau_omega", "delay_omega"],
                                  sort=True):
            cell = {r["h"]: ("yes" if r["meets"] else f"no ({r['why_not']})") for _, r in g.iterrows()}
            _controller, law, phi, tau, delay = key
            name = _curve_label(_controller, law, phi, o, tau, delay, False).replace(
                f" {ordering_label(o)}", "")
            out.append(f"| {name} | " + " | ".join(cell.get(h, "") for h in hs) + " |")
        out.append("")
    if not onset.empty:
        o = onset.rename(columns={"h_inside": "largest h inside the layer",
                                  "h_outside": "smallest h leaving it",
                                  "predicted_min": "predicted (worst d)",
                                  "predicted_max": "predicted (mildest d)"})
        out += ["## Onset of sampling-induced chattering (phi > 0)", "",
                "Measured: the sweep's bracket of the smallest h at which a run leaves the layer "
                "(|sigma| > phi in the evaluation window). Predicted: the boundary-layer loop "
                "linearised inside the layer, discretised with a zero-order hold at h "
                "(`ism_controller.sampling`), whose limit cycle around the tightest arc's "
                "equilibrium reaches phi; 'none' is predicted at d = 0, 'constant' at its "
                "d1 = +d1_bar, d2 = -d2_bar, time-varying profiles between the two.", "",
                markdown_table(o, ".3g"), ""]
    if laws is not None and not laws.empty:
        out += ["## The laws side by side", "",
                "Worst case over the initial errors, disturbances, seeds and orderings: switching "
                "rate [1/s], total variation of omega [rad/s per s], max |sigma|, late max "
                "|y_tilde| [m] and |theta_tilde| [rad], settling time [s] (NaN: not settled), "
                "every run in S.", "", markdown_table(laws, ".3g"), ""]
    if targets is not None and not targets.empty:
        out += ["## The implicit law's targets", "", markdown_table(targets, ".3g"), ""]
    if figures:
        out += ["## Figures", ""] + [f"- `{f}`" for f in figures] + [""]
    return "\n".join(out)
