"""The benchmark's table, figure and report (docs/rivals.md): every metric of
:data:`~cosim.studies.benchmark.spec.METRICS` per controller as the mean over the held-out runs
with its 95 % confidence interval (Student's t on the runs' values, which the runs' number and
their spread make an approximation: the runs are conditions, not draws of one distribution), the
winner of each (disturbance, h, lag) cell, and the CPU time per controller step relative to the
iSM's where a timing file from benchmarks/bench_rival_step.py is given."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from .spec import CONTROLLERS, METRICS

__all__ = ["summary_table", "winners", "plot_winners", "markdown_report", "GUARANTEES"]

UNITS = {"rms_y": "m", "max_y": "m", "rms_theta": "rad", "outside_S": "-",
         "tv_omega": "rad/s^2", "convergence_time": "s"}

#: what each controller guarantees on this benchmark's plant, stated in the report
GUARANTEES = {
    "ism": "Theorems 1-2 (corrected: q >= p): the error stays in S and converges to the path for "
           "any disturbance within d1_bar, d2_bar, with the sign law (phi = 0) in continuous time; "
           "a boundary layer phi > 0 and sampling leave a residual error the guarantee does not "
           "cover, and the actuator lag is outside the theorems",
    "pure-pursuit": "none under disturbances or the turn-rate limit (a geometric law; it converges "
                    "on an undisturbed path for a look-ahead long enough for the curvature)",
    "stanley": "none here: its convergence (Hoffmann et al. 2007) is for the front-axle error of a "
               "bicycle without a turn-rate limit; it is applied to the Dubins vehicle's only point",
    "rear-wheel": "Lyapunov-stable without disturbances and without the turn-rate limit (Samson "
                  "1992); none under either",
    "lqr": "optimal and stable for the linearised model only; none under the limit, the "
           "disturbances or large errors",
}


def _ci(values: np.ndarray) -> tuple[float, float, float]:
    from scipy.special import stdtrit  # the t quantile, without the import of scipy.stats

    values = values[np.isfinite(values)]
    if len(values) == 0:
        return math.nan, math.nan, math.nan
    mean = float(np.mean(values))
    if len(values) < 2:
        return mean, math.nan, math.nan
    sem = float(np.std(values, ddof=1)) / math.sqrt(len(values))
    half = float(stdtrit(len(values) - 1, 0.975)) * sem
    return mean, mean - half, mean + half


def summary_table(rows: pd.DataFrame, cpu: pd.DataFrame | None = None) -> pd.DataFrame:
    """One row per (plant, controller): n runs, failed runs, settled fraction, and each metric's
    mean with the bounds of its 95 % CI (columns ``<metric>``, ``<metric>_lo``, ``<metric>_hi``);
    ``cpu_ratio`` from the timing table where given."""
    out = []
    for (plant, key), g in rows.groupby(["plant", "controller"], sort=False):
        ok = g[g["error"].fillna("") == ""]
        entry = {"plant": plant, "controller": key, "runs": len(g), "failed": len(g) - len(ok),
                 "settled": float(ok["settled"].astype(bool).mean()) if len(ok) else math.nan}
        for m in METRICS:
            entry[m], entry[f"{m}_lo"], entry[f"{m}_hi"] = _ci(ok[m].to_numpy(dtype=float))
        out.append(entry)
    table = pd.DataFrame(out)
    if cpu is not None and not table.empty:
        table = table.merge(cpu[["controller", "cpu_ratio"]], on="controller", how="left")
    return table


def winners(rows: pd.DataFrame, metric: str = "rms_y") -> pd.DataFrame:
    """For each (plant, disturbance, h, tau_omega) cell, the mean of ``metric`` per controller
    and the controller with the lowest (``winner``)."""
    ok = rows[rows["error"].fillna("") == ""]
    means = ok.groupby(["plant", "disturbance", "h", "tau_omega", "controller"])[metric].mean()
    cells = means.unstack("controller")
    cells["winner"] = cells.idxmin(axis=1)
    return cells.reset_index()


def plot_winners(rows: pd.DataFrame, file: Path, metric: str = "rms_y") -> Path:
    """Who wins where: one heat-map cell per (disturbance) x (h, lag), coloured by the
    controller with the lowest mean ``metric`` and labelled with it and its value; beside it the
    metric's mean and 95 % CI per controller over the whole held-out set."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    keys = [k for k in CONTROLLERS if k in set(rows["controller"])]
    colours = {k: f"C{i}" for i, k in enumerate(CONTROLLERS)}
    cells = winners(rows, metric)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [1.6, 1]})
    ax = axes[0]
    plant_rows = cells[cells["plant"] == cells["plant"].iloc[0]] if len(cells) else cells
    dists = list(dict.fromkeys(plant_rows["disturbance"]))
    columns = sorted({(h, tau) for h, tau in zip(plant_rows["h"], plant_rows["tau_omega"])})
    for i, dist in enumerate(dists):
        for j, (h, tau) in enumerate(columns):
            hit = plant_rows[(plant_rows["disturbance"] == dist) & (plant_rows["h"] == h)
                             & (plant_rows["tau_omega"] == tau)]
            if hit.empty:
                continue
            w = hit["winner"].iloc[0]
            ax.add_patch(plt.Rectangle((j, i), 1, 1, color=colours[w], alpha=0.55))
            ax.text(j + 0.5, i + 0.5, f"{w}\n{hit[w].iloc[0]:.3g}", ha="center", va="center",
                    fontsize=8)
    ax.set_xlim(0, len(columns))
    ax.set_ylim(0, len(dists))
    ax.set_xticks(np.arange(len(columns)) + 0.5,
                  [f"h={h * 1e3:g} ms\nlag={tau * 1e3:g} ms" for h, tau in columns], fontsize=8)
    ax.set_yticks(np.arange(len(dists)) + 0.5, dists)
    ax.set_title(f"lowest mean {metric} [{UNITS[metric]}] per condition "
                 f"({plant_rows['plant'].iloc[0] if len(plant_rows) else ''})")
    ax.legend(handles=[Patch(color=colours[k], alpha=0.55, label=k) for k in keys],
              loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    ax = axes[1]
    table = summary_table(rows)
    table = table[table["plant"] == table["plant"].iloc[0]] if len(table) else table
    for i, r in enumerate(table.itertuples()):
        mean, lo, hi = getattr(r, metric), getattr(r, f"{metric}_lo"), getattr(r, f"{metric}_hi")
        err = [[mean - lo], [hi - mean]] if math.isfinite(lo) else None
        ax.barh(i, mean, xerr=err, color=colours[r.controller], alpha=0.7, capsize=3)
    ax.set_yticks(range(len(table)), list(table["controller"]))
    ax.set_xscale("log")
    ax.set_xlabel(f"{metric} [{UNITS[metric]}], mean and 95 % CI over the held-out runs")
    fig.tight_layout()
    fig.savefig(file, dpi=120)
    plt.close(fig)
    return file


def _fmt(x: float) -> str:
    return "nan" if not math.isfinite(x) else f"{x:.3g}"


def markdown_table(table: pd.DataFrame) -> str:
    head = ["plant", "controller", "runs", "failed", "settled"] + [
        f"{m} [{UNITS[m]}]" for m in METRICS] + (["CPU/step vs iSM"] if "cpu_ratio" in table else [])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in table.to_dict("records"):
        cells = [r["plant"], r["controller"], str(r["runs"]), str(r["failed"]), _fmt(r["settled"])]
        cells += [f"{_fmt(r[m])} [{_fmt(r[m + '_lo'])}, {_fmt(r[m + '_hi'])}]" for m in METRICS]
        if "cpu_ratio" in table:
            cells.append(_fmt(r["cpu_ratio"]))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def markdown_report(rows: pd.DataFrame, tuned: dict, *, command: str, budget: dict,
                    figures: Sequence[str], cpu: pd.DataFrame | None) -> str:
    table = summary_table(rows, cpu)
    cells = winners(rows)
    lines = ["# Benchmark: the iSM against the controllers users pick instead", ""]
    if command:
        lines += ["Reproduce with", "", "```", command, "```", ""]
    lines += [f"Tuning: Optuna TPE, {budget['trials']} trials per controller, each on the "
              f"{budget['training_runs']} training runs: {budget['trials'] * budget['training_runs']} "
              "closed-loop evaluations per controller (docs/rivals.md, \"Tuning\").", "",
              "## Tuned parameters", ""]
    for key, t in tuned.items():
        params = ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                           for k, v in t["params"].items())
        lines.append(f"- **{key}**: {params} (training cost J = {t['cost']:.4g})")
    lines += ["", "## Held-out set: mean [95 % CI] over the runs", "", markdown_table(table), ""]
    if cpu is None:
        lines += ["CPU time per step: not measured here (python benchmarks/bench_rival_step.py "
                  "--out cpu.csv, then --cpu-time cpu.csv).", ""]
    lines += ["## Who wins where (lowest mean RMS lateral error)", ""]
    n_cells = len(cells)
    ism_wins = int((cells["winner"] == "ism").sum()) if n_cells else 0
    lines.append(f"The iSM has the lowest mean RMS lateral error in {ism_wins} of {n_cells} "
                 "conditions (disturbance x h x lag x plant).")
    if n_cells and ism_wins < n_cells:
        by_winner = cells[cells["winner"] != "ism"].groupby("winner")
        lines.append("Where the iSM loses, the winner: " + "; ".join(
            f"{w} in {len(g)} ({', '.join(sorted(set(g['disturbance'])))})"
            for w, g in by_winner) + " (winners.csv gives every cell).")
    lines.append("Max |y_tilde| is the initial error in most runs (the same for every "
                 "controller); RMS values within each other's confidence intervals do not rank.")
    lines.append("")
    lines += [f"![who wins where]({f})" for f in figures] + [""]
    lines += ["## Guarantees", ""] + [f"- **{k}**: {GUARANTEES[k]}." for k in tuned] + [""]
    return "\n".join(lines)
