"""What a Monte-Carlo table says (counts, Clopper-Pearson bounds, the boundary-layer bound
test), its figures and report.md.  Tables in, DataFrames / text / files out."""

from __future__ import annotations

import math
import shlex
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import binomtest

from ism_controller.invariant_set import boundary

from ...experiments.metrics import fit_exponent
from ...experiments.tables import format_value, markdown_table
from ..plotting import pyplot, save
from .spec import PAPER_ONLY_REASON

__all__ = ["clopper_pearson_upper", "clopper_pearson_interval", "groups", "paper_only", "exit_vs_h",
           "layer_bound_test", "replay_command", "plot_phase_portrait", "plot_exit_vs_h",
           "markdown_report"]


def clopper_pearson_upper(k: int, n: int, confidence: float = 0.95) -> float:
    """One-sided exact (Clopper-Pearson) upper confidence bound on a probability from k
    events in n trials (scipy's binomtest; 1 - 0.05**(1/n) for k = 0)."""
    if n <= 0:
        return math.nan
    return float(binomtest(int(k), int(n), alternative="less").proportion_ci(confidence, "exact").high)


def clopper_pearson_interval(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Two-sided exact (Clopper-Pearson) confidence interval of a rate."""
    if n <= 0:
        return (math.nan, math.nan)
    ci = binomtest(int(k), int(n)).proportion_ci(confidence, "exact")
    return (float(ci.low), float(ci.high))


def _ok(rows: pd.DataFrame) -> pd.DataFrame:
    return rows[rows["error"].fillna("") == ""]


def _left(rows: pd.DataFrame) -> pd.Series:
    """Left S: for an initial error in S, some sample outside it; for one outside S, never
    entered S or left it again after entering (column ``in_S_after_entry``)."""
    return ~rows["in_S_after_entry"].astype(bool)


def _not_converged(rows: pd.DataFrame) -> pd.Series:
    return ~rows["converged"].astype(bool)


def sign_law_inside(rows: pd.DataFrame) -> pd.DataFrame:
    """The runs inside the (corrected) guarantees."""
    ok = _ok(rows)
    return ok[ok["inside_guarantees"].astype(bool)]


def paper_only(rows: pd.DataFrame) -> pd.DataFrame:
    """The runs inside the paper's conditions whose one shortfall is q < p."""
    ok = _ok(rows)
    return ok[ok["outside_reasons"].fillna("") == PAPER_ONLY_REASON]


INSIDE = "inside the guarantees (sign law, q >= p, in S, at the bounds)"
PAPER_ONLY = "paper-only designs, q < p (otherwise inside the guarantees)"


def groups(rows: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """The populations the report counts separately (runs without an error)."""
    ok = _ok(rows)
    sign = ok["phi"] == 0
    layer = ok["phi"] > 0
    return {
        INSIDE: sign_law_inside(rows),
        PAPER_ONLY: paper_only(rows),
        "initial error in the shell outside S (sign law)": ok[(ok["population"] == "outside-S") & sign],
        "disturbance 1.2 x the bounds (sign law)": ok[(ok["population"] == "beyond-1.2x") & sign],
        "disturbance 2 x the bounds (sign law)": ok[(ok["population"] == "beyond-2x") & sign],
        "boundary layer phi > 0, in S, at the bounds": ok[(ok["population"] == "inside") & layer],
        "boundary layer phi > 0, outside S or beyond the bounds":
            ok[(ok["population"] != "inside") & layer],
    }


def count_table(rows: pd.DataFrame) -> pd.DataFrame:
    """Per group: runs, runs that left S / did not converge, rates, 95% Clopper-Pearson
    upper bound and two-sided interval of each."""
    out = []
    for name, g in groups(rows).items():
        n = len(g)
        rec = {"group": name, "runs": n}
        for key, mask in (("left_S", _left(g)), ("not_converged", _not_converged(g))):
            k = int(mask.sum())
            lo, hi = clopper_pearson_interval(k, n)
            rec.update({key: k, f"{key}_rate": k / n if n else math.nan,
                        f"{key}_upper95": clopper_pearson_upper(k, n),
                        f"{key}_ci95": f"[{lo:.3g}, {hi:.3g}]" if n else ""})
        out.append(rec)
    return pd.DataFrame(out)


def _by_condition(rows: pd.DataFrame) -> tuple[tuple[str, pd.DataFrame], ...]:
    return (("q >= p", sign_law_inside(rows)), ("q < p", paper_only(rows)))


def exit_vs_h(rows: pd.DataFrame, n_bins: int = 6) -> tuple[pd.DataFrame, dict]:
    """max_exit against h in log-spaced bins, for the runs inside the guarantees (q >= p) and
    the paper-only runs (q < p); and the fitted exponent a (max_exit ~ h^a) of the exits of
    each (NaN if fewer than two distinct h)."""
    both = _by_condition(rows)
    g = pd.concat([sub for _, sub in both])
    if g.empty:
        return pd.DataFrame(), {}
    edges = np.geomspace(g["h"].min(), g["h"].max() * (1 + 1e-12), n_bins + 1)
    out = []
    for label, sub in both:
        for lo, hi in zip(edges[:-1], edges[1:]):
            b = sub[(sub["h"] >= lo) & (sub["h"] < hi)]
            if b.empty:
                continue
            left = _left(b)
            out.append({"condition": label, "h_from": lo, "h_to": hi, "runs": len(b),
                        "left_S": int(left.sum()), "left_S_rate": float(left.mean()),
                        "max_exit_max": float(b["max_exit"].max()),
                        "max_exit_median_of_exits": float(b.loc[left, "max_exit"].median())
                        if left.any() else 0.0})
    fits = {}
    for label, sub in both:
        e = sub[sub["max_exit"] > 0]
        fits[label] = fit_exponent(e["h"], e["max_exit"]) if e["h"].nunique() >= 2 else math.nan
    return pd.DataFrame(out), fits


def layer_bound_test(rows: pd.DataFrame) -> pd.DataFrame:
    """Every boundary-layer run with its late-window maxima against the rigorous bound of
    :func:`ism_controller.boundary_layer.layer_bound` (docs/boundary-layer-bound.md).

    ``y_ratio``, ``theta_ratio``, ``sigma_ratio``: the last window's maximum over the ultimate
    bound (> 1 exceeds it); ``Y0_ratio``: the largest late |y_tilde| over Y0 and ``phi_ratio`` the
    largest late |sigma| over phi, the invariant set that holds across the joints of a path;
    ``decay``: last window's |y_tilde| maximum over the first's (< 1: a transient still decaying,
    about 1: a stationary oscillation)."""
    g = _ok(rows)
    g = g[g["phi"] > 0].copy()
    g["y_ratio"] = g["y_tilde_late3"] / g["y_tilde_ult_bound"]
    g["theta_ratio"] = g["theta_tilde_late3"] / g["theta_tilde_ult_bound"]
    g["sigma_ratio"] = g["sigma_late3"] / g["sigma_ult_bound"]
    late_y = g[["y_tilde_late1", "y_tilde_late2", "y_tilde_late3"]].max(axis=1)
    late_s = g[["sigma_late1", "sigma_late2", "sigma_late3"]].max(axis=1)
    g["Y0_ratio"] = late_y / g["layer_Y0"]
    g["phi_ratio"] = late_s / g["phi"]
    g["decay"] = g["y_tilde_late3"] / g["y_tilde_late1"]
    g["exceeds"] = ((g[["y_ratio", "theta_ratio", "sigma_ratio", "Y0_ratio", "phi_ratio"]] > 1)
                    .any(axis=1) & g["layer_bound_holds"].astype(bool))
    return g


def replay_command(results_csv: str | Path, run_id: str, fmu_dir: str | None = None) -> str:
    cmd = ["ism-cosim", "run", "--from-results", str(results_csv), "--run-id", str(run_id)]
    if fmu_dir:
        cmd += ["--fmu-dir", str(fmu_dir)]
    return shlex.join(cmd)


# --- figures ------------------------------------------------------------------------------
_OUTCOME_STYLE = (("stayed in S (from outside: entered, stayed), converged", "tab:green"),
                  ("left S, converged", "tab:orange"),
                  ("did not converge", "tab:red"))


def _outcome(rows: pd.DataFrame) -> pd.Series:
    out = pd.Series(_OUTCOME_STYLE[0][0], index=rows.index)
    out[_left(rows)] = _OUTCOME_STYLE[1][0]
    out[_not_converged(rows)] = _OUTCOME_STYLE[2][0]
    return out


def plot_phase_portrait(rows: pd.DataFrame, out: str | Path) -> Path:
    """S (its boundary for the smallest and largest sampled p, in y_tilde/R) and the sampled
    initial errors of the sign-law runs (phi = 0, the law of Theorems 1-2) coloured by outcome;
    at the bounds (left) and beyond them (right)."""
    plt = pyplot()
    ok = _ok(rows)
    ok = ok[ok["phi"] == 0]
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.5), sharey=True)
    panels = (("disturbance at the design bounds", ok[ok["disturbance_scale"] <= 1]),
              ("disturbance 1.2 x and 2 x the bounds", ok[ok["disturbance_scale"] > 1]))
    y_R_d = float(ok["y_R_d"].iloc[0]) if not ok.empty else 1.0
    for ax, (title, g) in zip(axes, panels):
        if not ok.empty:
            # one boundary per distinct p (a study of one p has one, and one legend entry)
            for p, style in zip(sorted({float(ok["p"].min()), float(ok["p"].max())}), ("-", "--")):
                yy, tt = boundary(1.0, p, y_R_d)
                ax.plot(yy, np.degrees(tt), "k" + style, lw=1.2, label=f"boundary of S, p = {p:.3g}")
        kinds = _outcome(g)
        for label, colour in _OUTCOME_STYLE:
            m = kinds == label
            if m.any():
                ax.scatter(g.loc[m, "y_tilde0"] / g.loc[m, "R"], g.loc[m, "theta_tilde0_deg"], s=6,
                           c=colour, label=f"{label} ({int(m.sum())})", alpha=0.7, lw=0)
        ax.set_title(f"{title} ({len(g)} runs)")
        ax.set_xlabel("y_tilde0 / R")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower left")
    axes[0].set_ylabel("theta_tilde0 [deg]")
    fig.suptitle("Monte-Carlo initial errors of the sign law (phi = 0) by outcome "
                 "(S of Theorem 1, eq. 11-12)")
    return save(fig, out)


def plot_exit_vs_h(rows: pd.DataFrame, out: str | Path) -> Path:
    """max_exit against h for the runs that left S, inside the guarantees (q >= p) and
    paper-only (q < p)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 5))
    any_exit = False
    for (label, sub), colour in zip(_by_condition(rows), ("tab:blue", "tab:red")):
        e = sub[sub["max_exit"] > 0]
        any_exit = any_exit or not e.empty
        ax.scatter(e["h"], e["max_exit"], s=10, c=colour, label=f"{label}: {len(e)} of {len(sub)} left S")
    ax.set_title("Depth of the exits from S, sign law in S at the bounds")
    if not any_exit:  # nothing to draw: the figure says so rather than showing empty axes
        counts = "; ".join(f"{label}: {len(sub)} runs" for label, sub in _by_condition(rows))
        ax.text(0.5, 0.5, f"no run left S\n({counts or 'no sign-law run in S at the bounds'})",
                ha="center", va="center", fontsize=11, transform=ax.transAxes)
        ax.set_axis_off()
        return save(fig, out)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("h [s]")
    ax.set_ylabel("max_exit [units of R]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return save(fig, out)


# --- report -------------------------------------------------------------------------------
def _fmt(x, fmt: str = ".3g") -> str:
    return format_value(x, fmt)


def _table(df: pd.DataFrame, columns: list[str]) -> str:
    return markdown_table(df[columns], ".3g")


def _run_list(df: pd.DataFrame, results_csv, fmu_dir, extra: list[str]) -> str:
    if df.empty:
        return "None.\n"
    lines = []
    for _, r in df.iterrows():
        facts = ", ".join(f"{c} {_fmt(r[c])}" for c in extra)
        lines.append(f"- `{r['run_id']}` ({facts}): `{replay_command(results_csv, r['run_id'], fmu_dir)}`")
    return "\n".join(lines) + "\n"


def markdown_report(rows: pd.DataFrame, *, command: str, n_runs: int, results_csv: str | Path,
                    fmu_dir: str | None, speed: dict, figures: list[str]) -> str:
    """report.md of a Monte-Carlo study (module docstring of cosim.studies.monte_carlo.spec)."""
    ok = _ok(rows)
    errors = rows[rows["error"].fillna("") != ""]
    counts = count_table(rows)
    inside = sign_law_inside(rows)
    bins, fits = exit_vs_h(rows)
    layer = layer_bound_test(rows)
    facts = ["population", "q", "p", "h", "ordering", "disturbance", "max_exit", "converged"]
    text = ["# Monte-Carlo verification of Theorems 1-2\n\n",
            f"Command: `{command}`\n\n" if command else "",
            f"{len(rows)} of {n_runs} runs in the table ({len(errors)} with an error)."
            + (" **The study is incomplete**: rerun the command to finish it.\n\n" if len(rows) < n_runs else "\n\n"),
            "Definitions: a run is *inside the guarantees* when its design satisfies eq. (10), "
            "(13), (18), (19) and the corrected Theorem 1's q >= p, the controller is the sign law "
            "(phi = 0), the disturbance stays within the design bounds and the initial error lies "
            "in S; *paper-only* when q < p is its one shortfall (inside the paper's conditions; "
            "it runs with allow_q_below_p). *Left S*: some "
            "communication point with the controller's `in_S` false. *max_exit*: the largest "
            "lateral distance (in units of R) of the error outside S at the same heading error "
            "(`ism_controller.invariant_set.exit_depth`). *Converged*: the settling time exists "
            "(|y_tilde| <= 0.02 m and |theta_tilde| <= 2 deg from some time to the end). For an "
            "initial error outside S, *left S* means it never entered S or left it again after "
            "entering. Upper bounds are one-sided 95% Clopper-Pearson, intervals two-sided 95% "
            "exact.\n\n",
            "## Counts\n\n",
            _table(counts, ["group", "runs", "left_S", "left_S_rate", "left_S_upper95",
                            "not_converged", "not_converged_rate", "not_converged_upper95"]),
            "\n## Inside the guarantees\n\n"]
    k_left, k_nc, n_in = int(_left(inside).sum()), int(_not_converged(inside).sum()), len(inside)
    text.append(f"{n_in} runs: {k_left} left S (95% upper bound on the probability "
                f"{_fmt(clopper_pearson_upper(k_left, n_in))}), {k_nc} did not converge (95% upper "
                f"bound {_fmt(clopper_pearson_upper(k_nc, n_in))}).\n")
    if "S_h_proved" in inside:
        sampled = inside[inside["S_h_proved"].astype(bool)]
        k_s = int(_left(sampled).sum())
        text.append(f"\nAt its own step h: {len(sampled)} of these runs have h below the sampled "
                    f"loop's h_max (docs/sampled-loop.md, Theorem S_h: S_h = S is proved), and "
                    f"{k_s} of them left S (a theorem's counterexample if > 0); the other "
                    f"{n_in - len(sampled)} run above h_max, where S is not guaranteed.\n")
    text.append("\nEvery run inside the guarantees that left S or did not converge:\n\n")
    text.append(_run_list(inside[_left(inside) | _not_converged(inside)], results_csv, fmu_dir, facts))
    qlt = paper_only(rows)
    k_q, n_q = int(_left(qlt).sum()), len(qlt)
    lo, hi = clopper_pearson_interval(k_q, n_q)
    text.append(
        "\n## Paper-only designs (q < p): the counterexample to Theorem 1 as stated\n\n"
        f"{n_q} runs inside the paper's conditions with q < p: {k_q} left S (rate "
        f"{_fmt(k_q / n_q if n_q else math.nan)}, two-sided 95% interval [{_fmt(lo)}, "
        f"{_fmt(hi)}]), {int(_not_converged(qlt).sum())} did not converge. The proof of Theorem 1 "
        "(appendix, Boundaries 3 and 4) assumes sigma <= 0 on Gamma1 = 0 and sigma >= 0 on "
        "Gamma2 = 0. At the corner of Gamma2 = 0 with L2 = 0, (y_tilde/R, 1 - cos theta_tilde) = "
        "((y/R)_d, (1-p)(y/R)_d), eq. (9) gives sigma = (q - p)(y/R)_d: for q < p the sign law "
        "turns the error out of S there (Gamma2' < 0), also in continuous time, so the theorem "
        "needs q >= p as well (docs/design.md, \"Theorem 1: the missing condition q >= p\"). "
        "Exits with q < p are that counterexample, not a sampling effect.\n")
    text.append("\nEvery paper-only run that left S or did not converge:\n\n")
    text.append(_run_list(qlt[_left(qlt) | _not_converged(qlt)], results_csv, fmu_dir, facts))
    text.append("\n### max_exit against h (does the depth vanish as h -> 0?)\n\n")
    if not bins.empty:
        text.append(_table(bins, ["condition", "h_from", "h_to", "runs", "left_S", "left_S_rate",
                                  "max_exit_max", "max_exit_median_of_exits"]))
        text.append("\nFitted exponent a of max_exit ~ h^a over the runs that left S: "
                    + ", ".join(f"{k}: {_fmt(v, '.2f')}" for k, v in fits.items()) + ".\n")
        a = fits.get("q >= p", math.nan)
        exits_ge = int((inside["max_exit"] > 0).sum())
        if exits_ge == 0:
            text.append("With q >= p no run left S at any sampled h: nothing to vanish.\n")
        elif math.isfinite(a) and a > 0.5:
            text.append(f"With q >= p the exits are a sampling effect: their depth falls like "
                        f"h^{a:.2f} and vanishes as h -> 0.\n")
        else:
            text.append("With q >= p the depth of the exits does not clearly fall with h "
                        f"(exponent {_fmt(a, '.2f')}).\n")
    text.append("\n## Outside the guarantees\n\nRates of leaving S and of not converging "
                "(two-sided 95% Clopper-Pearson intervals):\n\n")
    outside = counts[~counts["group"].isin([INSIDE, PAPER_ONLY])]
    text.append(_table(outside, ["group", "runs", "left_S", "left_S_rate", "left_S_ci95",
                                 "not_converged", "not_converged_rate", "not_converged_ci95"]))
    outside_fail = ok[~ok["inside_guarantees"].astype(bool) & (ok["phi"] == 0)
                      & (_left(ok) | _not_converged(ok))]
    text.append(f"\nRuns outside the guarantees (sign law) that did not converge: "
                f"{int(_not_converged(outside_fail).sum())}; with the replay command:\n\n")
    text.append(_run_list(outside_fail[_not_converged(outside_fail)], results_csv, fmu_dir,
                          ["population", "disturbance", "disturbance_scale", "exit0"]))
    text.append("\n## The boundary layer's ultimate bound (docs/boundary-layer-bound.md)\n\n")
    if layer.empty:
        text.append("No boundary-layer run in this study.\n")
    else:
        holds = layer[layer["layer_bound_holds"].astype(bool)]
        text.append(
            f"{len(layer)} boundary-layer runs, {len(holds)} inside (A1)-(A2) (the bound's "
            "hypotheses, for the disturbance bounds the plant applies, from an initial error in "
            "S). The bound is "
            "continuous-time and ultimate on a segment followed long enough; the invariant set "
            "|y_tilde| <= Y0, |sigma| <= phi holds across joints. Ratios are measured/bound over "
            "the late windows (last window for the ultimate bounds).\n\n")
        for name, g in (("inside (A1)-(A2)", holds),
                        ("inside (A1)-(A2), disturbance profile antiphase_sine or "
                         "antiphase_square", holds[holds["disturbance"].astype(str)
                                                   .str.startswith("antiphase")])):
            if g.empty:
                continue
            worst = {c: _fmt(g[c].max()) for c in ("y_ratio", "theta_ratio", "sigma_ratio",
                                                   "Y0_ratio", "phi_ratio")}
            text.append(f"- {name}: {len(g)} runs; worst ratios " + ", ".join(
                f"{k} {v}" for k, v in worst.items())
                + f"; {int(g['exceeds'].sum())} exceed (95% upper bound on the probability "
                f"{_fmt(clopper_pearson_upper(int(g['exceeds'].sum()), len(g)))}); "
                f"{int((g['decay'] > 0.9).sum())} stationary (decay > 0.9), "
                f"{int((g['decay'] <= 0.9).sum())} still decaying.\n")
        text.append("\nEvery run inside (A1)-(A2) that exceeds the bound:\n\n")
        text.append(_run_list(holds[holds["exceeds"]], results_csv, fmu_dir,
                              ["population", "phi", "h", "ordering", "disturbance", "y_ratio",
                               "theta_ratio", "sigma_ratio", "Y0_ratio", "phi_ratio", "decay"]))
    text.append("\n## Speed\n\n")
    if speed.get("ran"):
        text.append(f"This invocation ran {speed['ran']} runs in {speed['elapsed']:.1f} s on "
                    f"{speed['where']}: {speed['ran'] / speed['elapsed']:.1f} runs/s "
                    f"(engine: {', '.join(sorted(set(ok['engine'].dropna().astype(str))))}).\n")
    else:
        text.append("Every run was already in the table (no new runs timed).\n")
    if figures:
        text.append("\n## Figures\n\n" + "".join(f"![{f}]({f})\n" for f in figures))
    return "".join(text)
