"""What a chattering study's table says, its figure and its Markdown report
(:mod:`cosim.studies.chattering`; matplotlib, no display needed).

A grid point's **status** (:func:`judge`), for the tolerance the derivation claims at that point
(the prediction's ``tolerance``, column ``prediction_tolerance``) or one the user gives:

- ``holds``: the prediction claims validity there and every compared quantity
  (:func:`compared_quantities`) is within the tolerance of the measurement;
- ``fails``: the prediction claims validity, but some quantity is off by more than the
  tolerance (or no cycle was measured to compare with);
- ``invalid``: outside the prediction's own validity range (its ``reason`` says why);
- ``error``: the run failed (its ``error`` says why).

A **regime boundary** lies between two neighbouring grid values of h (at one ordering, delay
and lag) or of tau_omega (at one ordering, delay and h) whose statuses differ, e.g. where
the prediction stops holding as h grows and the sampling starts to set the cycle
(:func:`regimes`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from ...experiments.figure_layout import fit_titles
from ...experiments.tables import markdown_table
from ..plotting import DPI, pyplot

__all__ = ["STATUSES", "compared_quantities", "judge", "regimes", "worst_errors",
           "describe_point", "chattering_figure", "plot_chattering", "markdown_report"]

STATUSES = ("holds", "fails", "invalid", "error")
#: fewer sign changes than this in the measured window are reported as a short window
MIN_SWITCHES = 20
_CURVE = ["ordering", "delay_omega", "tau_omega"]
_POINT = ["tau_omega", "delay_omega", "h", "ordering"]


def compared_quantities(rows: pd.DataFrame) -> list[str]:
    """The quantities the table compares: those with a ``rel_error_`` column
    (:data:`cosim.studies.chattering.QUANTITIES`)."""
    return [c.removeprefix("rel_error_") for c in rows.columns if c.startswith("rel_error_")]


def judge(rows: pd.DataFrame, tolerance: float | None = None) -> pd.DataFrame:
    """``rows`` with the columns ``tolerance`` (``tolerance``, else the one the derivation
    claims at each point) and ``status`` (module docstring)."""
    out = rows.copy()
    failed = out["error"].fillna("").astype(str).ne("")
    valid = out["prediction_valid"].astype(bool)
    worst = out["worst_rel_error"].to_numpy(float)
    out["tolerance"] = (out["prediction_tolerance"].astype(float) if tolerance is None
                        else float(tolerance))
    within = np.isfinite(worst) & (worst <= out["tolerance"].to_numpy(float))
    out["status"] = np.select([failed, ~valid, within], ["error", "invalid", "holds"], "fails")
    return out


def regimes(judged: pd.DataFrame) -> pd.DataFrame:
    """The regime boundaries (module docstring): for every curve along h (one ordering, delay
    and lag) and along tau_omega (one ordering, delay and h), each pair of neighbouring grid
    values between which the status changes: ``below`` and ``above`` (the two values of
    ``along``), their statuses, and why the side that does not hold does not (the validity
    reason, the worst error or the run's error)."""
    cols = ["along", "ordering", "delay_omega", "fixed", "below", "below_status", "above",
            "above_status", "why"]
    rows = []
    for along, other in (("h", "tau_omega"), ("tau_omega", "h")):
        for (o, delay, fixed), grp in judged.groupby(["ordering", "delay_omega", other],
                                                    sort=True):
            grp = grp.sort_values(along)
            for (_, lo), (_, hi) in zip(grp.iloc[:-1].iterrows(), grp.iloc[1:].iterrows()):
                if lo["status"] == hi["status"]:
                    continue
                why = "; ".join(_why(r) for r in (lo, hi) if r["status"] != "holds")
                rows.append({"along": along, "ordering": o, "delay_omega": delay,
                             "fixed": f"{other} = {fixed:g} s", "below": float(lo[along]),
                             "below_status": lo["status"], "above": float(hi[along]),
                             "above_status": hi["status"], "why": why})
    return pd.DataFrame(rows, columns=cols)


def _why(r) -> str:
    if r["status"] == "error":
        return str(r["error"])
    if r["status"] == "invalid":
        return str(r["prediction_reason"])
    if not math.isfinite(r["worst_rel_error"]):
        return "no cycle measured to compare with"
    return (f"{r['worst_quantity']} off by {r['worst_rel_error']:.1%} (tolerance "
            f"{r['tolerance']:.1%})")


def _point(r) -> dict:
    return {"worst_rel_error": float(r["worst_rel_error"]), "quantity": r["worst_quantity"],
            **{c: r[c] for c in _POINT}, "method": r["prediction_method"],
            "run_id": r["run_id"]}


def worst_errors(judged: pd.DataFrame) -> dict:
    """The worst relative error between prediction and measurement and its grid point:
    ``"valid"`` over the points inside the prediction's validity range (what the prediction
    claims), ``"all"`` over every point with a measured cycle; None where there is none."""
    ok = judged[judged["status"].ne("error")]
    ok = ok[np.isfinite(ok["worst_rel_error"].to_numpy(float))]
    out = {}
    for name, sel in (("valid", ok[ok["prediction_valid"].astype(bool)]), ("all", ok)):
        out[name] = None if sel.empty else _point(sel.loc[sel["worst_rel_error"].idxmax()])
    return out


def describe_point(p: dict) -> str:
    return (f"{p['worst_rel_error']:.1%} in {p['quantity']} at tau_omega = {p['tau_omega']:g} s, "
            f"delay_omega = {p['delay_omega']:g} s, h = {p['h']:g} s, {p['ordering']} "
            f"({p['method']}; run {p['run_id']})")


# --- the figure -----------------------------------------------------------------------------
_PANELS = (("switching_rate", "switching rate [1/s]"), ("amplitude_sigma", "sigma amplitude"))
_DELAY_STYLES = ("-", "--", ":", "-.")
_DELAY_MARKERS = "osD^v<>p*"


def _shade_invalid(ax, xs: np.ndarray, invalid: np.ndarray, log: bool) -> None:
    """Shade the x of the grid at which no curve of the panel has a valid prediction: a band
    reaching half-way (geometrically on a log axis) to the neighbouring grid values."""
    if not invalid.any():
        return
    u = np.log(xs) if log else xs
    half = np.diff(u) / 2 if len(u) > 1 else np.array([0.25 if log else 0.5 * max(abs(u[0]), 1e-3)])
    lo = np.concatenate([[u[0] - half[0]], u[1:] - half])
    hi = np.concatenate([u[:-1] + half, [u[-1] + half[-1]]])
    for i in np.flatnonzero(invalid):
        a, b = (math.exp(lo[i]), math.exp(hi[i])) if log else (lo[i], hi[i])
        ax.axvspan(a, b, color="0.88", zorder=0, lw=0)


def _panel(ax, points: pd.DataFrame, quantity: str, x: str, colour_by: str, log_x: bool,
           colours: dict, styles: dict) -> None:
    for (c_value, delay), grp in points.groupby([colour_by, "delay_omega"], sort=True):
        grp = grp.sort_values(x)
        xs = grp[x].to_numpy(float)
        colour = colours[c_value]
        line, marker = styles[delay]
        valid = grp["prediction_valid"].astype(bool).to_numpy()
        predicted = np.where(valid, grp[f"predicted_{quantity}"].to_numpy(float), np.nan)
        # a bar at each predicted point, so that one valid point between invalid ones shows
        ax.plot(xs, predicted, line, marker="_", ms=12, mew=1.5, color=colour, lw=1.2)
        measured = grp[f"measured_{quantity}"].to_numpy(float)
        ax.plot(xs[valid], measured[valid], marker, color=colour, ms=5, ls="none")
        ax.plot(xs[~valid], measured[~valid], marker, color=colour, mfc="none", ms=5, ls="none")
    grid = np.array(sorted(points[x].unique()), dtype=float)
    invalid = np.array([not points.loc[points[x] == g, "prediction_valid"].astype(bool).any()
                        for g in grid])
    _shade_invalid(ax, grid, invalid, log_x)
    if log_x:
        from matplotlib.ticker import NullFormatter

        ax.set_xscale("log")
        ax.set_xticks(grid, [f"{g:g}" for g in grid])  # the grid's own values, not decades
        ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)


def chattering_figure(judged: pd.DataFrame):
    """The matplotlib Figure: rows switching rate and sigma amplitude; per ordering a column
    against tau_omega (a colour per h) and one against h (a colour per tau_omega).  Lines
    predicted, markers measured (hollow where the prediction is outside its validity range;
    grey bands where it is for every curve of the panel); line style and marker the delay."""
    from matplotlib.lines import Line2D

    plt = pyplot()
    points = judged[judged["status"] != "error"]
    orderings = sorted(points["ordering"].unique())
    fig, axes = plt.subplots(2, 2 * len(orderings), figsize=(6.5 * len(orderings), 9),
                             squeeze=False)
    hs = sorted(points["h"].unique())
    taus = sorted(points["tau_omega"].unique())
    delays = sorted(points["delay_omega"].unique())
    h_colours = {h: plt.get_cmap("viridis")(0.9 * i / max(1, len(hs) - 1))
                 for i, h in enumerate(hs)}
    tau_colours = {t: plt.get_cmap("plasma")(0.85 * i / max(1, len(taus) - 1))
                   for i, t in enumerate(taus)}
    styles = {d: (_DELAY_STYLES[i % len(_DELAY_STYLES)], _DELAY_MARKERS[i % len(_DELAY_MARKERS)])
              for i, d in enumerate(delays)}
    for k, o in enumerate(orderings):
        sel = points[points["ordering"] == o]
        for row, (quantity, label) in enumerate(_PANELS):
            vs_tau, vs_h = axes[row, 2 * k], axes[row, 2 * k + 1]
            _panel(vs_tau, sel, quantity, "tau_omega", "h", False, h_colours, styles)
            _panel(vs_h, sel, quantity, "h", "tau_omega", True, tau_colours, styles)
            vs_tau.set_xlabel("actuator lag tau_omega [s]")
            vs_h.set_xlabel("communication step h [s]")
            for ax in (vs_tau, vs_h):
                ax.set_ylabel(label)
                ax.set_title(o, fontsize=10)
    kinds = [Line2D([], [], color="k", ls="-", marker="_", ms=12, label="predicted"),
             Line2D([], [], color="k", marker="o", ls="none", label="measured"),
             Line2D([], [], color="k", marker="o", mfc="none", ls="none",
                    label="measured; prediction outside its validity")]
    kinds += [Line2D([], [], color="k", ls=styles[d][0], marker=styles[d][1],
                     label=f"delay_omega = {d:g} s") for d in delays]
    handles = (kinds + [Line2D([], [], color=c, label=f"h = {h:g} s (against tau_omega)")
                        for h, c in h_colours.items()]
               + [Line2D([], [], color=c, label=f"tau_omega = {t:g} s (against h)")
                  for t, c in tau_colours.items()])
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=8, frameon=False)
    fig.suptitle("Chattering of the sign law with actuator lag and delay: predicted (lines) "
                 "and measured on the FMUs (markers)")
    rows_of_legend = math.ceil(len(handles) / 4)
    fit_titles(fig)
    fig.tight_layout(rect=(0, 0.025 * rows_of_legend + 0.01, 1, 0.97))
    return fig


def plot_chattering(judged: pd.DataFrame, path: str | Path) -> Path:
    # not plotting.save: its tight_layout would undo the room kept for the legend
    fig = chattering_figure(judged)
    path = Path(path)
    fig.savefig(path, dpi=DPI)
    pyplot().close(fig)
    return path


# --- the report -----------------------------------------------------------------------------
def _cell(r) -> str:
    if r["status"] == "error":
        return "error"
    if r["status"] == "invalid":
        return "invalid"
    e = r["worst_rel_error"]
    text = f"{e:.0%}" if math.isfinite(e) else "no cycle"
    return text if r["status"] == "holds" else f"**{text}**"


def _grid_tables(judged: pd.DataFrame) -> list[str]:
    out = []
    hs = sorted(judged["h"].unique())
    for (o, delay), grp in judged.groupby(["ordering", "delay_omega"], sort=True):
        out += [f"### {o}, delay_omega = {delay:g} s", "",
                "| tau_omega \\ h | " + " | ".join(f"{h:g}" for h in hs) + " |",
                "|---|" + "---|" * len(hs)]
        for tau, g in grp.groupby("tau_omega", sort=True):
            cell = {r["h"]: _cell(r) for _, r in g.iterrows()}
            out.append(f"| {tau:g} | " + " | ".join(cell.get(h, "") for h in hs) + " |")
        out.append("")
    return out


def markdown_report(judged: pd.DataFrame, regime_table: pd.DataFrame, worst: dict, *,
                    command: str, n_runs: int, tolerance: float | None,
                    figures: list[str]) -> str:
    """The report: the worst relative error and its grid point, the comparison at every point,
    where the prediction holds, fails or does not apply, and the figures."""
    n_rows = len(judged)
    out = ["# Chattering study: actuator lag and delay, predicted and measured", "",
           f"Command: `{command}`", "",
           f"{n_rows} of {n_runs} runs in the table" + ("" if n_rows >= n_runs else
                                                          " (incomplete: rerun the command to resume)") + ".",
           "The sign law (8)-(9) near sigma = 0; prediction and measurement are "
           "`ism_controller.chattering_prediction` (`predict_limit_cycle`) and "
           "`cosim.experiments.chattering` (`measure_limit_cycle`), "
           "the measurement over the last half of each run. Relative error: "
           "|predicted - measured| / |measured| of the switching rate and of the amplitudes of "
           "theta_tilde, y_tilde and sigma; a point's error is the worst of the four.", ""]
    out += ["## Worst relative error", ""]
    if worst.get("valid"):
        out.append(f"- inside the prediction's validity range: {describe_point(worst['valid'])}")
    else:
        out.append("- inside the prediction's validity range: no grid point")
    if worst.get("all") and worst["all"] != worst.get("valid"):
        out.append(f"- over the whole grid (also where the prediction does not claim validity): "
                   f"{describe_point(worst['all'])}")
    counts = judged["status"].value_counts()
    which = ("the tolerance the derivation claims at each point (`prediction_tolerance`: the "
             "largest error, relative to the measurement, of a cycle between the ends of the exact "
             "bracket the sampling leaves)" if tolerance is None
             else f"a tolerance of {tolerance:.0%} (--tolerance)")
    out += ["", f"Judged with {which}: " + ", ".join(
        f"{int(counts.get(s, 0))} {s}" for s in STATUSES) + " (holds: valid and within the "
        "tolerance; fails: valid and beyond it; invalid: outside the validity range).", ""]
    out += ["## Where the prediction holds", "",
            "Worst relative error at each grid point; **bold**: beyond the tolerance; invalid: "
            "outside the prediction's validity range.", ""]
    out += _grid_tables(judged)
    out += ["## Regime boundaries", ""]
    if regime_table.empty:
        out += ["No boundary on this grid: the status is the same at neighbouring grid values "
                "of h and of tau_omega everywhere.", ""]
    else:
        out += ["Neighbouring grid values of h (at a lag) or of tau_omega (at an h) between "
                "which the status changes, and why the side that does not hold does not.", "",
                markdown_table(regime_table, ".3g"), ""]
    compared = (f"{w}_{q}" for q in compared_quantities(judged) for w in ("predicted", "measured"))
    cols = ["tau_omega", "delay_omega", "h", "ordering", "prediction_method", "prediction_exact",
            "prediction_valid", *compared,
            "worst_rel_error", "tolerance", "status"]
    out += ["## Prediction and measurement", "", markdown_table(judged[cols], ".3g"), ""]
    invalid = judged[judged["status"] == "invalid"]
    if not invalid.empty:
        reasons = invalid["prediction_reason"].value_counts()
        out += ["## Why the prediction does not apply", ""]
        out += [f"- {reason} ({n} point(s))" for reason, n in reasons.items()] + [""]
    few = judged[(judged["status"] != "error") & (judged["measured_switches"] < MIN_SWITCHES)]
    if not few.empty:
        out += ["## Short measurement windows", "",
                f"At these points the measured window holds fewer than {MIN_SWITCHES} switches "
                f"({MIN_SWITCHES // 2} periods), so the measured rate and amplitudes may still "
                "carry the reaching phase; a longer --t-end measures them better.", ""] + [
            f"- tau_omega = {r['tau_omega']:g}, delay_omega = {r['delay_omega']:g}, "
            f"h = {r['h']:g}, {r['ordering']}: {int(r['measured_switches'])} switch(es)"
            for _, r in few.iterrows()] + [""]
    errors = judged[judged["status"] == "error"]
    if not errors.empty:
        out += ["## Failed runs", ""] + [
            f"- tau_omega = {r['tau_omega']:g}, delay_omega = {r['delay_omega']:g}, h = {r['h']:g}, "
            f"{r['ordering']}: {r['error']}" for _, r in errors.iterrows()] + [""]
    if figures:
        out += ["## Figures", ""] + [f"- `{f}`" for f in figures] + [""]
    return "\n".join(out)
