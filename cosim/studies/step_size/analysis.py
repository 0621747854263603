"""What a step-size study's table says: exponents, worst cases, user bounds, chattering onset.

All functions take the results table (one row per run, :data:`cosim.studies.step_size.spec.COLUMNS`) as
a pandas DataFrame and return DataFrames; plotting and Markdown are in
:mod:`cosim.studies.step_size.report`.

- a **case** is one initial error, disturbance profile and seed; a **curve** is one controller,
  law, phi, ordering and actuator (tau_omega, delay_omega).  ``worst_case`` takes, for every
  curve and h, the worst metric over the cases (the largest bound or rate): what a user must design for;
- exponents are least-squares slopes of log(metric) against log(h)
  (:func:`cosim.experiments.metrics.fit_exponent`, docs/design.md, "Metrics") over the h values where the metric
  is positive;
- the measured **onset** of sampling-induced chattering for a phi > 0 is the smallest h at
  which a run leaves the boundary layer (some sample with |sigma| > phi in the evaluation
  window), bracketed by the largest smaller h at which every run stayed inside.  The prediction
  is :func:`ism_controller.sampling.predicted_onset_step` for the path's tightest arc.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ism_controller.design import DesignParameters
from ism_controller.sampling import predicted_onset_step

from ...experiments.metrics import fit_exponent

__all__ = [
    "EXPONENT_METRICS",
    "CURVE_COLUMNS",
    "CASE_COLUMNS",
    "Bounds",
    "worst_case",
    "exponents",
    "apply_bounds",
    "largest_admissible_h",
    "measured_onset",
    "predicted_onsets",
    "design_of",
    "disturbance_cases",
    "LAW_METRICS",
    "law_comparison",
    "implicit_targets",
]

EXPONENT_METRICS = ("y_tilde_bound", "theta_tilde_bound", "switching_rate", "omega_tv_rate")
CURVE_COLUMNS = ("controller", "law", "phi", "ordering", "tau_omega", "delay_omega")
CASE_COLUMNS = ("y_tilde0", "theta_tilde0_deg", "disturbance", "seed")
_WORST = {"y_tilde_bound": "max", "theta_tilde_bound": "max", "switching_rate": "max",
          "omega_tv_rate": "max", "switches_per_step": "max", "layer_exit_fraction": "max",
          "sigma_bound": "max", "settling_time": "max"}


@dataclass(frozen=True)
class Bounds:
    """A user's requirements; None leaves a metric free."""

    max_y_tilde: float | None = None          # m
    max_theta_tilde_deg: float | None = None  # deg
    max_switching_rate: float | None = None   # sign changes of omega per second

    def describe(self) -> str:
        parts = []
        if self.max_y_tilde is not None:
            parts.append(f"y_tilde bound <= {self.max_y_tilde:g} m")
        if self.max_theta_tilde_deg is not None:
            parts.append(f"theta_tilde bound <= {self.max_theta_tilde_deg:g} deg")
        if self.max_switching_rate is not None:
            parts.append(f"switching rate <= {self.max_switching_rate:g}/s")
        return ", ".join(parts) or "no bounds given"


def _ok(df: pd.DataFrame) -> pd.Series:
    return df["error"].fillna("").astype(str).eq("")


def worst_case(df: pd.DataFrame) -> pd.DataFrame:
    """Per curve and h: the worst value over the cases of each metric, the number of runs,
    failed runs, and whether every run reached the path end."""
    if df.empty:
        return pd.DataFrame(columns=[*CURVE_COLUMNS, "h", *_WORST, "runs", "failed", "all_path_done"])
    d = df.assign(_failed=~_ok(df), _done=df["path_done"].astype(bool))
    g = d.groupby(list(CURVE_COLUMNS) + ["h"], sort=True)
    out = g.agg(**{m: (m, how) for m, how in _WORST.items()},
                runs=("run_id", "size"), failed=("_failed", "sum"),
                all_path_done=("_done", "all"))
    return out.reset_index()


def _fit(h: np.ndarray, m: np.ndarray) -> tuple[float, int]:
    keep = np.isfinite(m) & (m > 0)
    if np.unique(h[keep]).size < 2:
        return math.nan, int(keep.sum())
    return fit_exponent(h[keep], m[keep]), int(keep.sum())


def exponents(df: pd.DataFrame, by=CURVE_COLUMNS + CASE_COLUMNS,
              metrics=EXPONENT_METRICS) -> pd.DataFrame:
    """Fitted exponent of each metric against h for every group ``by`` (columns
    ``<metric>_exponent`` and ``<metric>_points``), plus the h range used.

    For phi > 0 only the h at which the loop stayed inside the layer (layer_exit_fraction 0)
    enter the fit: that is the regime a boundary layer is designed for, and above the onset the
    law is a sampled relay again (those points stay in the tables and plots).
    """
    rows = []
    ok = df[_ok(df)] if "error" in df else df
    ok = ok[(ok["phi"] == 0) | (ok["layer_exit_fraction"] == 0)]
    for key, grp in ok.groupby(list(by), sort=True):
        h = grp["h"].to_numpy(float)
        row = dict(zip(by, key if isinstance(key, tuple) else (key,)))
        row.update(h_min=float(h.min()), h_max=float(h.max()))
        for m in metrics:
            row[f"{m}_exponent"], row[f"{m}_points"] = _fit(h, grp[m].to_numpy(float))
        rows.append(row)
    return pd.DataFrame(rows)


def apply_bounds(curves: pd.DataFrame, bounds: Bounds) -> pd.DataFrame:
    """``curves`` (from :func:`worst_case`) with columns ``meets`` and ``why_not``: a (h, phi)
    meets the bounds when every run finished without error at the path end and the worst
    case of each bounded metric is within its bound."""
    out = curves.copy()
    reasons = []
    for _, r in out.iterrows():
        why = []
        if r["failed"] > 0:
            why.append(f"{int(r['failed'])} run(s) failed")
        if not r["all_path_done"]:
            why.append("a run did not reach the path end")
        if bounds.max_y_tilde is not None and not r["y_tilde_bound"] <= bounds.max_y_tilde:
            why.append(f"y {r['y_tilde_bound']:.3g} m")
        if (bounds.max_theta_tilde_deg is not None
                and not math.degrees(r["theta_tilde_bound"]) <= bounds.max_theta_tilde_deg):
            why.append(f"theta {math.degrees(r['theta_tilde_bound']):.3g} deg")
        if (bounds.max_switching_rate is not None
                and not r["switching_rate"] <= bounds.max_switching_rate):
            why.append(f"switching {r['switching_rate']:.3g}/s")
        reasons.append("; ".join(why))
    out["why_not"] = reasons
    out["meets"] = out["why_not"].eq("")
    return out


def largest_admissible_h(judged: pd.DataFrame) -> pd.DataFrame:
    """Per curve: the largest h of the sweep meeting the bounds such that every smaller h of the
    sweep meets them too (NaN if the smallest h already fails)."""
    rows = []
    for key, grp in judged.groupby(list(CURVE_COLUMNS), sort=True):
        grp = grp.sort_values("h")
        ok = grp["meets"].to_numpy()
        n = len(ok) if ok.all() else int(np.argmin(ok))
        rows.append({**dict(zip(CURVE_COLUMNS, key)),
                     "largest_h": float(grp["h"].iloc[n - 1]) if n else math.nan,
                     "meets_at": int(ok.sum()), "of": len(ok)})
    return pd.DataFrame(rows)


def design_of(df: pd.DataFrame) -> DesignParameters:
    """The design (R, v, q, p, d1_bar, d2_bar, y_R_d) of a table; one design per table."""
    cols = ["R", "v", "q", "p", "d1_bar", "d2_bar", "y_R_d"]
    designs = df[cols].drop_duplicates()
    if len(designs) != 1:
        raise ValueError(f"the table holds {len(designs)} designs; analyse one at a time")
    return DesignParameters(**{c: float(designs[c].iloc[0]) for c in cols})


def disturbance_cases(kind: str, design: DesignParameters) -> dict[str, tuple[float, float]]:
    """Constant (d1, d2) standing for a profile in the onset prediction: 'nominal' and 'worst'
    (d1 = +d1_bar, d2 = -d2_bar, the largest equilibrium offset inside the layer)."""
    worst = (abs(design.d1_bar), -abs(design.d2_bar))
    if kind == "none":
        return {"nominal": (0.0, 0.0), "worst": (0.0, 0.0)}
    if kind == "constant":  # the study's constant profile is the worst constant case
        return {"nominal": worst, "worst": worst}
    return {"nominal": (0.0, 0.0), "worst": worst}


def predicted_onsets(phi: float, ordering: str, kind: str, design: DesignParameters,
                     path: str) -> tuple[float, float]:
    """(nominal, worst-case) predicted onset step for a disturbance profile: the profile's own
    constant value for 'none' and 'constant'; for time-varying profiles the band between no
    disturbance and the worst constant case."""
    from ...experiments.scenarios import resolve_path

    r_hat = resolve_path(path, design).min_radius
    c = disturbance_cases(kind, design)
    return tuple(predicted_onset_step(phi, design, ordering, r_hat, *c[k])  # type: ignore[return-value]
                 for k in ("nominal", "worst"))


def measured_onset(df: pd.DataFrame) -> pd.DataFrame:
    """Per controller, phi > 0, ordering and disturbance profile: the bracket
    (h_inside, h_outside] of the onset measured on the sweep, and the predicted onset:
    one value for 'none' (d = 0) and 'constant' (its worst constant d), the range
    [predicted_min, predicted_max] between the worst constant d and d = 0 for the
    time-varying profiles (:func:`predicted_onsets`)."""
    ok = df[_ok(df) & (df["phi"] > 0)]
    rows = []
    if ok.empty:
        return pd.DataFrame(columns=["controller", "phi", "ordering", "disturbance", "h_inside",
                                     "h_outside", "predicted_min", "predicted_max"])
    design = design_of(df)
    path = str(df["path"].iloc[0])
    keys = ["controller", "phi", "ordering", "disturbance"]
    for key, grp in ok.groupby(keys, sort=True):
        per_h = grp.groupby("h")["layer_exit_fraction"].max().sort_index()
        outside = per_h.index[per_h.to_numpy() > 0]
        h_out = float(outside.min()) if len(outside) else math.inf
        inside = per_h.index[per_h.index < h_out]
        h_in = float(inside.max()) if len(inside) else math.nan
        nominal, worst = predicted_onsets(key[1], key[2], key[3], design, path)
        rows.append({**dict(zip(keys, key)), "h_inside": h_in, "h_outside": h_out,
                     "predicted_min": min(nominal, worst), "predicted_max": max(nominal, worst)})
    return pd.DataFrame(rows)


#: the quantities of the side-by-side comparison of the laws, and how a worst case takes them
LAW_METRICS = {"switching_rate": "max", "omega_tv_rate": "max", "sigma_bound": "max",
               "y_tilde_bound": "max", "theta_tilde_bound": "max", "settling_time": "max",
               "in_S_always": "all"}
_ACTUATOR = ("tau_omega", "delay_omega")
#: what identifies a run apart from its law and phi: the same case, ordering, actuator and h
_MATCH = ("controller", "ordering", *_ACTUATOR, *CASE_COLUMNS, "h")


def law_comparison(df: pd.DataFrame) -> pd.DataFrame:
    """The laws side by side: per (law, phi, actuator, h) the worst value of each of
    :data:`LAW_METRICS` over the cases and orderings (in_S_always: every run stayed in S)."""
    ok = df[_ok(df)]
    if ok.empty:
        return pd.DataFrame(columns=["law", "phi", *_ACTUATOR, "h", *LAW_METRICS, "runs"])
    g = ok.groupby(["law", "phi", *_ACTUATOR, "h"], sort=True)
    out = g.agg(**{m: (m, how) for m, how in LAW_METRICS.items()}, runs=("run_id", "size"))
    return out.reset_index()


def implicit_targets(df: pd.DataFrame, flat_factor: float = 2.0,
                     settling_tolerance: float = 0.10) -> pd.DataFrame:
    """The implicit law's targets against the sign law (docs/implicit-law.md, "What is
    measured"), each with whether it holds on every matching run and the worst case:

    - switching rate and total variation of omega flat within ``flat_factor`` over the h
      swept (largest over smallest value of each (ordering, actuator, case) curve);
    - late |y_tilde| at most the sign law's at every h (ratio implicit/sign);
    - convergence (settling) time at most ``settling_tolerance`` longer than the sign law's
      (a run that settles where the sign law does not meets it; one that does not where the
      sign law does misses it);
    - in S throughout wherever the sign law stays in S.

    One row per target and actuator (tau_omega, delay_omega): the lag and the delay are what
    the implicit law's nominal prediction does not model.
    """
    ok = df[_ok(df)]
    columns = [*_ACTUATOR, "target", "met", "worst", "where", "runs"]
    if not (ok["law"] == "implicit").any():
        return pd.DataFrame(columns=columns)
    rows = []
    for (tau, delay), grp in ok.groupby(list(_ACTUATOR), sort=True):
        imp = grp[grp["law"] == "implicit"]
        sign = grp[(grp["law"] == "sign") & (grp["phi"] == 0)]
        if not imp.empty:
            rows += [{"tau_omega": tau, "delay_omega": delay, **r}
                     for r in _targets(imp, sign, flat_factor, settling_tolerance)]
    return pd.DataFrame(rows, columns=columns)


def _targets(imp: pd.DataFrame, sign: pd.DataFrame, flat_factor: float,
             settling_tolerance: float) -> list[dict]:
    rows = []
    curve = [c for c in _MATCH if c != "h"]
    for metric in ("switching_rate", "omega_tv_rate"):
        worst, where, n, met = 1.0, "", 0, True
        for key, grp in imp.groupby(curve, sort=True):
            values = grp[metric].to_numpy(float)
            positive = values[values > 0]
            if positive.size < 2:
                continue
            ratio = float(positive.max() / positive.min()) if positive.size == values.size else math.inf
            n += 1
            if ratio > worst:
                worst, where = ratio, _where(dict(zip(curve, key)))
            met &= ratio <= flat_factor
        rows.append({"target": f"{metric} flat within {flat_factor:g}x over h (max/min)",
                     "met": met, "worst": worst, "where": where, "runs": n})
    pair = imp.merge(sign, on=list(_MATCH), suffixes=("", "_sign"))
    if not pair.empty:
        ratio = pair["y_tilde_bound"] / pair["y_tilde_bound_sign"].where(
            pair["y_tilde_bound_sign"] > 0)
        worse = pair["y_tilde_bound"] > pair["y_tilde_bound_sign"]
        i = int(np.nanargmax(ratio.to_numpy(float))) if ratio.notna().any() else 0
        rows.append({"target": "late |y_tilde| <= the sign law's at every h (ratio)",
                     "met": not bool(worse.any()), "worst": float(ratio.iloc[i]),
                     "where": _where(pair.iloc[i]), "runs": len(pair)})
        both = pair["settling_time"].notna() & pair["settling_time_sign"].notna()
        rel = (pair["settling_time"] / pair["settling_time_sign"] - 1.0).where(both)
        missing = pair["settling_time"].isna() & pair["settling_time_sign"].notna()
        worst_rel = float(rel.max()) if rel.notna().any() else math.nan
        i = int(np.nanargmax(rel.to_numpy(float))) if rel.notna().any() else 0
        rows.append({"target": f"convergence time at most {settling_tolerance:.0%} longer than "
                               "the sign law's (relative excess)",
                     "met": bool(not missing.any() and not (rel > settling_tolerance).any()),
                     "worst": math.inf if missing.any() else worst_rel,
                     "where": _where(pair[missing].iloc[0] if missing.any() else pair.iloc[i]),
                     "runs": int(both.sum() + missing.sum())})
        left = pair["in_S_always_sign"].astype(bool) & ~pair["in_S_always"].astype(bool)
        rows.append({"target": "stays in S wherever the sign law does (runs leaving)",
                     "met": not bool(left.any()), "worst": float(left.sum()),
                     "where": _where(pair[left].iloc[0]) if left.any() else "",
                     "runs": int(pair["in_S_always_sign"].astype(bool).sum())})
    return rows


def _where(r) -> str:
    r = dict(r)
    parts = [f"{r['ordering']}", f"{r['disturbance']} seed {int(r['seed'])}",
             f"({r['y_tilde0']:g} m, {r['theta_tilde0_deg']:g} deg)"]
    if r.get("tau_omega") or r.get("delay_omega"):
        parts.append(f"lag {r['tau_omega']:g} s, delay {r['delay_omega']:g} s")
    if "h" in r:
        parts.append(f"h {r['h']:g} s")
    return ", ".join(parts)
