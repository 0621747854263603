"""Figures: the paper's Fig. 1 from co-simulation results (paper Sec. 4), a path with its
tube of S and the eq. (10) check (:func:`plot_path`, ``ism-cosim path show``), and the
counterexample to Theorem 1 as stated (:func:`plot_theorem1_counterexample`,
``ism-cosim counterexample``).

One figure function for every use: the paper scenario draws one controller, ``ism-cosim
compare`` draws several on the same axes. Layout as in the paper: one column per initial
error, three rows

(a) x-y path of the vehicle with the reference path and the lateral band |y_tilde| <= (y/R)_d R
    of the invariant set S,
(b) phase portrait (y_tilde, theta_tilde in degrees) with the boundary of S (eqs. (11)-(12),
    "appendix" reading, the one the FMU's ``in_S`` output uses) and the sliding manifold
    sigma = 0 (eq. (9)) of the iSM design,
(c) y_tilde against time.

The errors are computed from the recorded plant pose (:func:`cosim.experiments.metrics.frenet_trajectory`),
so every controller is drawn by the same rule, whatever errors its own FMU reports.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path as FsPath

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection

from ism_controller.design import DesignParameters
from ism_controller.invariant_set import boundary, sliding_manifold

from .figure_layout import fit_titles
from .metrics import frenet_trajectory
from .scenarios import resolve_path

__all__ = ["plot_fig1", "plot_path", "plot_theorem1_counterexample", "run_label", "run_figure",
           "plot_run", "RUN_PANELS", "plot_tradeoff"]


def run_label(result) -> str:
    """Column title from a result's initial error (meta y_tilde0, theta_tilde0), if known."""
    m = result.meta
    if "y_tilde0" in m and "theta_tilde0" in m:
        return (f"$\\tilde y_0 = {m['y_tilde0']:g}$ m, "
                f"$\\tilde\\theta_0 = {math.degrees(m['theta_tilde0']):g}^\\circ$")
    return ""


def _offset_curve(path, offset: float, n: int = 600):
    ss = np.linspace(0.0, path.length, n)
    x, y, th = np.array([path.evaluate(s)[:3] for s in ss]).T
    return x - offset * np.sin(th), y + offset * np.cos(th)


def plot_fig1(runs: Mapping[str, Sequence], path, out_png, design: DesignParameters | None = None,
              colors: Mapping[str, str] | None = None, title: str | None = None, dpi: int = 130,
              max_points: int = 4000):
    """Draw Fig. 1 and save it to ``out_png``; returns the output path.

    ``runs`` maps a legend label to that controller's CosimResults, one per column (every
    controller the same initial errors in the same order). ``path`` is an
    ``ism_controller.paths.Path``, a path name or a document; ``design`` (default: the paper's) gives S and
    the sliding manifold. Curves are thinned to at most ``max_points`` points for drawing only.
    """
    labels = list(runs)
    if not labels or not runs[labels[0]]:
        raise ValueError("plot_fig1 needs at least one result")
    n = len(runs[labels[0]])
    if any(len(runs[k]) != n for k in labels):
        raise ValueError("every controller needs one result per initial error")
    d = design or DesignParameters()
    path = resolve_path(path, d)
    colors = dict(colors or {})

    fig, axes = plt.subplots(3, n, figsize=(3.5 * n, 9.2), squeeze=False)
    xs, ys = path.sample(600)
    band = d.y_R_d * d.R
    band_curves = [_offset_curve(path, +band), _offset_curve(path, -band)]

    for j in range(n):
        ax_a, ax_b, ax_c = axes[0, j], axes[1, j], axes[2, j]
        ax_a.plot(xs, ys, "k--", lw=0.9, label="reference")
        for k, (bx, by) in enumerate(band_curves):
            ax_a.plot(bx, by, color="0.75", lw=0.7, label="S: |ỹ| = (y/R)_d R" if k == 0 else None)
        _draw_S_and_manifold(ax_b, d)
        for i, label in enumerate(labels):
            res = runs[label][j]
            color = colors.get(label, f"C{i}")
            y_t, th_t, _ = frenet_trajectory(res, path)
            sel = slice(None, None, max(1, len(y_t) // max_points))
            ax_a.plot(res["plant.x"][sel], res["plant.y"][sel], color=color, lw=1.0, label=label)
            ax_b.plot(y_t[sel], np.degrees(th_t[sel]), color=color, lw=0.9)
            ax_c.plot(res.time[sel], y_t[sel], color=color, lw=0.9, label=label)
        first = runs[labels[0]][j]
        ax_a.plot(first["plant.x"][:1], first["plant.y"][:1], "ko", ms=3)
        ax_a.set_title(run_label(first), fontsize=10)
        ax_a.set_aspect("equal", adjustable="datalim")
        ax_a.set_xlabel("x [m]")
        ax_a.set_ylabel("y [m]")
        ax_b.set_xlabel("ỹ [m]")
        ax_b.set_ylabel("θ̃ [deg]")
        ax_c.axhline(0.0, color="0.6", lw=0.6)
        ax_c.set_xlabel("t [s]")
        ax_c.set_ylabel("ỹ [m]")
        for ax in (ax_a, ax_b, ax_c):
            ax.grid(True, lw=0.3)
    axes[0, 0].legend(fontsize=6.5, loc="best")
    axes[1, 0].legend(fontsize=6.5, loc="best")
    if title:
        fig.suptitle(title, fontsize=11)
    return _save(fig, out_png, dpi)


def _draw_S_and_manifold(ax, d: DesignParameters) -> None:
    """S (eqs. 11-12, the appendix reading of the FMU's ``in_S``) and sigma = 0 (eq. 9) in the
    (y_tilde [m], theta_tilde [deg]) plane of ``ax``."""
    s_y, s_th = boundary(d.R, d.p, d.y_R_d, reading="appendix")
    th_m = np.linspace(-math.pi / 2, math.pi / 2, 401)
    m_y = sliding_manifold(d.R, d.q, th_m)
    keep = np.abs(m_y) <= 1.2 * d.y_R_d * d.R  # the manifold far outside S only squeezes the axes
    ax.fill(s_y, np.degrees(s_th), color="0.5", alpha=0.12, label="S")
    ax.plot(s_y, np.degrees(s_th), color="0.5", lw=0.8)
    ax.plot(m_y[keep], np.degrees(th_m[keep]), "k:", lw=0.8, label="σ = 0")


#: angle between the points that draw an arc of ``plot_path`` [deg]
ARC_STEP_DEG = 3.0
#: the legend order of plot_path's segment styles, by colour
_STYLE_ORDER = {"tab:blue": 0, "tab:green": 1, "tab:red": 2}


def plot_path(path, out_png, design: DesignParameters | None = None, dpi: int = 120,
              title: str | None = None):
    """Draw a path (:class:`ism_controller.paths.Path`, name or document) and save it to
    ``out_png``: its segments (lines and arcs in two colours, joints as dots), the tube
    |y_tilde| <= (y/R)_d R of the invariant set S around it, and in red the arcs whose radius
    is below R_low of eq. (10) for ``design`` (default: the paper's). Returns the output path."""
    from ism_controller.design import R_low, radius_violations

    d = design or DesignParameters()
    r_low = R_low(d.R, d.p, d.y_R_d)
    path = resolve_path(path, d)
    band = d.y_R_d * d.R
    bad = set(radius_violations(path, r_low))
    fig, ax = plt.subplots(figsize=(7.5, 6.5))
    n = max(200, min(20000, int(60 * path.length / max(min(path.min_radius, band), 1e-3))))
    left = _offset_curve(path, +band, n)
    right = _offset_curve(path, -band, n)
    ax.fill(np.concatenate((left[0], right[0][::-1])), np.concatenate((left[1], right[1][::-1])),
            color="0.85", lw=0, label=f"tube of S: |ỹ| <= (y/R)_d R = {band:g} m")
    # one collection per style: an artist per segment makes a long path (tens of thousands of
    # segments) take minutes to lay out and draw
    groups: dict[tuple, list] = {}
    for i, seg in enumerate(path.segments):
        # a line by its ends, an arc by a point every ARC_STEP_DEG degrees
        turn = 0.0 if seg.kind == "line" else math.degrees(seg.length / seg.radius)
        u = np.linspace(0.0, seg.length, max(2, math.ceil(turn / ARC_STEP_DEG) + 1))
        if i in bad:
            style = ("tab:red", 2.4, f"eq. (10) fails: |R_hat| < R_low = {r_low:.4g} m")
        elif seg.kind == "arc":
            style = ("tab:green", 1.4, "arc")
        else:
            style = ("tab:blue", 1.4, "line")
        groups.setdefault(style, []).append([seg.point(v)[:2] for v in u])
    for (color, lw, label), lines in sorted(groups.items(), key=lambda g: _STYLE_ORDER[g[0][0]]):
        ax.add_collection(LineCollection(lines, colors=color, linewidths=lw, label=label))
    joints = np.array([(s.x0, s.y0) for s in path.segments])
    ax.plot(joints[:, 0], joints[:, 1], "k.", ms=3, label="segment joints")
    s0 = path.segments[0]
    arrow = 1.2 * band  # the start heading
    ax.annotate("", xy=(s0.x0 + arrow * s0.cos_th0, s0.y0 + arrow * s0.sin_th0),
                xytext=(s0.x0, s0.y0), arrowprops=dict(arrowstyle="->", color="k", lw=1.2))
    ax.plot([s0.x0], [s0.y0], "ko", ms=5, label="start (s = 0)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=7, loc="best")
    verdict = (f"eq. (10) fails on {len(bad)} segment(s)" if bad else "eq. (10) holds")
    ax.set_title(title or (f"{len(path.segments)} segments, length {path.length:.4g} m"
                           f"{', closed' if path.closed else ''}; min |R_hat| = "
                           f"{path.min_radius:.4g} m, R_low = {r_low:.4g} m: {verdict}"),
                 fontsize=9)
    return _save(fig, out_png, dpi)


def plot_theorem1_counterexample(runs: Mapping[str, Mapping[tuple, object]], design: DesignParameters,
                                 out_png, dpi: int = 130) -> FsPath:
    """The phase plane (y_tilde/R, theta_tilde in degrees) of
    :func:`ism_controller.sliding_reference.counterexample_runs`: S, sigma = 0 for q and for
    q = p, and the Filippov solutions from the start next to the corner Gamma2 = L2 = 0, the
    whole of S on the left and the corner enlarged on the right."""
    from dataclasses import replace

    fig, axes = plt.subplots(1, 2, figsize=(12.5, 5.4))
    yy, tt = boundary(1.0, design.p, design.y_R_d)
    th = np.linspace(-math.pi / 2, math.pi / 2, 721)
    styles = {"q": ("tab:red", f"q = {design.q:g} < p"), "q = p": ("tab:blue", f"q = p = {design.p:g}")}
    first = next(iter(next(iter(runs.values())).values()))
    y0, th0 = first.y_tilde[0] / design.R, math.degrees(first.theta_tilde[0])
    for ax in axes:
        ax.fill(yy, np.degrees(tt), color="0.92", zorder=0)
        ax.plot(yy, np.degrees(tt), "k-", lw=1.2, label=f"boundary of S (p = {design.p:g})")
        for label, (colour, text) in styles.items():
            q = design.q if label == "q" else design.p
            ax.plot(sliding_manifold(1.0, q, th), np.degrees(th), color=colour, ls=":", lw=1.2,
                    label=f"sigma = 0, {text}")
            dq = design if label == "q" else replace(design, q=design.p)
            left = sum(not np.all(r.in_S(dq)) for r in runs[label].values())
            for i, run in enumerate(runs[label].values()):
                ax.plot(run.y_tilde / design.R, np.degrees(run.theta_tilde), color=colour, lw=1.0,
                        alpha=0.85, label=None if i else
                        f"{text}: {left} of {len(runs[label])} disturbances leave S")
        ax.plot([y0], [th0], "ko", ms=4, label="start, next to the corner Gamma2 = L2 = 0")
        ax.set_xlabel("y_tilde / R")
        ax.set_ylabel("theta_tilde [deg]")
        ax.grid(alpha=0.3)
    corner = (design.y_R_d, -math.degrees(math.acos(design.p)))
    axes[0].set_xlim(-1.25 * design.y_R_d, 1.25 * design.y_R_d)
    axes[0].set_ylim(-95, 95)
    axes[0].set_title("The sign law in continuous time (Filippov), straight line")
    axes[1].set_xlim(corner[0] - 0.45, corner[0] + 0.05)
    axes[1].set_ylim(corner[1] - 25, corner[1] + 20)
    axes[1].set_title(f"At the corner: sigma = (q - p)(y/R)_d = {(design.q - design.p) * design.y_R_d:g} "
                      "with q < p")
    axes[0].legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Theorem 1 needs q >= p: R = {design.R:g} m, v = {design.v:g} m/s, p = {design.p:g}, "
                 f"(y/R)_d = {design.y_R_d:g}; no disturbance and the four corners "
                 f"|d1| = {design.d1_bar:g}, |d2| = {design.d2_bar:g}", fontsize=10)
    return _save(fig, out_png, dpi)


def _save(fig, out_png, dpi: int) -> FsPath:
    """Fit the titles (figure_layout.fit_titles), lay out ``fig``, write it to ``out_png``
    (creating its folder) and close it."""
    fit_titles(fig)
    fig.tight_layout()
    out = FsPath(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


#: the panels of :func:`run_figure`, by their titles
RUN_PANELS = ("path and trajectory", "errors", "phase plane", "turn rate")


def run_figure(result, scenario, max_points: int = 4000):
    """The figure of one run of ``ism-cosim run`` (a :class:`cosim.experiments.scenario.Scenario`): the path
    with the tube |y_tilde| <= (y/R)_d R of S and the vehicle's trajectory; y_tilde and
    theta_tilde against time; the phase plane with S (eqs. 11-12) and sigma = 0 (eq. 9); the
    applied turn rate with the limits |omega| <= v/R (eq. 2).  The errors are those of the
    plant pose (eq. 4).  Returns the Figure, its axes titled by :data:`RUN_PANELS`."""
    d = scenario.design
    path = scenario.reference_path
    t = result.time
    y_t, th_t, _ = frenet_trajectory(result, path)
    sel = slice(None, None, max(1, len(t) // max_points))
    band = d.y_R_d * d.R
    fig, axes = plt.subplots(2, 2, figsize=(11.5, 8.5))
    ax_path, ax_err, ax_phase, ax_omega = axes.ravel()

    xs, ys = path.sample(600)
    left, right = _offset_curve(path, +band), _offset_curve(path, -band)
    ax_path.fill(np.concatenate((left[0], right[0][::-1])), np.concatenate((left[1], right[1][::-1])),
                 color="0.88", lw=0, label=f"tube of S: |ỹ| <= (y/R)_d R = {band:g} m")
    ax_path.plot(xs, ys, "k--", lw=0.9, label="reference")
    ax_path.plot(result["plant.x"][sel], result["plant.y"][sel], color="C0", lw=1.1, label="vehicle")
    ax_path.plot(result["plant.x"][:1], result["plant.y"][:1], "ko", ms=3, label="start")
    ax_path.set_aspect("equal", adjustable="datalim")
    ax_path.set_xlabel("x [m]")
    ax_path.set_ylabel("y [m]")

    ax_err.axhline(0.0, color="0.6", lw=0.6)
    ax_err.plot(t[sel], y_t[sel], color="C0", lw=0.9, label="ỹ [m]")
    ax_err.plot(t[sel], th_t[sel], color="C1", lw=0.9, label="θ̃ [rad]")
    ax_err.set_xlabel("t [s]")
    ax_err.set_ylabel("ỹ [m], θ̃ [rad]")

    _draw_S_and_manifold(ax_phase, d)
    ax_phase.plot(y_t[sel], np.degrees(th_t[sel]), color="C0", lw=0.9, label="error")
    ax_phase.set_xlabel("ỹ [m]")
    ax_phase.set_ylabel("θ̃ [deg]")

    limit = d.v / d.R
    rate_axis = _turn_rate_panel(ax_omega, t, result["plant.omega_applied"])
    for sign in (1, -1):
        ax_omega.axhline(sign * limit, color="0.5", ls="--", lw=0.7,
                         label=f"|ω| = v/R = {limit:g} rad/s" if sign > 0 else None)
    ax_omega.set_xlabel("t [s]")
    ax_omega.set_ylabel("ω [rad/s]")

    for ax, title in zip((ax_path, ax_err, ax_phase, ax_omega), RUN_PANELS):
        ax.set_title(title, fontsize=10)
        ax.grid(True, lw=0.3)
        extra = (rate_axis.get_legend_handles_labels() if ax is ax_omega and rate_axis
                 else ([], []))
        handles, labels = ax.get_legend_handles_labels()
        ax.legend(handles + extra[0], labels + extra[1], fontsize=7,
                  loc="lower left" if ax is ax_omega else "best")
    y0, th0 = result.meta.get("y_tilde0", math.nan), math.degrees(result.meta.get("theta_tilde0", math.nan))
    fig.suptitle(f"{scenario.controller}: R = {d.R:g} m, v = {d.v:g} m/s, p = {d.p:g}, q = {d.q:g}, "
                 f"(y/R)_d = {d.y_R_d:g}, phi = {scenario.phi:g}; h = {scenario.h:g} s, "
                 f"{scenario.disturbance} disturbance; ỹ0 = {y0:g} m, θ̃0 = {th0:g}°", fontsize=10)
    return fig


#: bins of the turn-rate panel: a sign law that switches every step fills any line drawn at the
#: figure's resolution, so the panel draws per bin its range, its mean and its switching rate
TURN_RATE_BINS = 200
#: samples of the turn-rate panel's zoom
ZOOM_STEPS = 40


def _turn_rate_panel(ax, t, omega):
    """The applied turn rate on ``ax`` as its envelope (min and max per bin of
    :data:`TURN_RATE_BINS`) with the mean per bin, the turn rate the sign law averages to; the
    switching rate per bin (:func:`cosim.experiments.metrics.sign_changes` per second) on a
    second axis, which is returned.  With fewer than two samples per bin, omega itself (and
    None)."""
    from .metrics import sign_changes, switching_rate

    t, omega = np.asarray(t, float), np.asarray(omega, float)
    k = len(t) // TURN_RATE_BINS
    if k < 2:
        ax.plot(t, omega, color="C0", lw=0.7, label="ω applied")
        return None
    rate_axis = ax.twinx()
    m = k * (len(t) // k)
    bins = [slice(i, min(i + k + 1, len(t))) for i in range(0, m, k)]  # neighbours share a sample
    mid = np.array([0.5 * (t[b][0] + t[b][-1]) for b in bins])
    lo = np.array([omega[b].min() for b in bins])
    hi = np.array([omega[b].max() for b in bins])
    mean = np.array([omega[b].mean() for b in bins])
    rate = np.array([sign_changes(omega[b]) / (t[b][-1] - t[b][0]) for b in bins])
    ax.fill_between(mid, lo, hi, color="C0", alpha=0.25, lw=0,
                    label=f"ω applied: min to max over {k} steps")
    ax.plot(mid, mean, color="C0", lw=0.9, label=f"ω applied: mean over {k} steps")
    rate_axis.plot(mid, rate, color="C3", lw=0.8,
                   label=f"switching rate [1/s] (right; {switching_rate(t, omega):.4g}/s over "
                         "the last half)")
    rate_axis.set_ylabel("switching rate [1/s]", color="C3")
    rate_axis.set_ylim(bottom=0.0, top=max(1.6 * float(rate.max()), 1.0))  # room for the zoom
    # the samples themselves over a few steps of the last half, where the envelope is a band
    first = int(0.75 * len(t))
    zoom = slice(first, min(first + ZOOM_STEPS + 1, len(t)))
    inset = ax.inset_axes((0.56, 0.66, 0.42, 0.3))
    inset.plot(t[zoom], omega[zoom], color="C0", lw=0.8, marker=".", ms=2.5, drawstyle="steps-post")
    inset.set_title(f"zoom: {zoom.stop - zoom.start - 1} steps from t = {t[first]:.4g} s",
                    fontsize=6, pad=2)
    inset.tick_params(labelsize=5.5, pad=1)
    inset.grid(True, lw=0.3)
    return rate_axis


def plot_run(result, scenario, out_png, dpi: int = 110) -> FsPath:
    """:func:`run_figure` written to ``out_png``; returns the output path."""
    return _save(run_figure(result, scenario), out_png, dpi)


def plot_tradeoff(tradeoff, out_png, title: str = "", dpi: int = 120) -> FsPath:
    """The front: late |y_tilde| (filled) and its max over the arcs (open) against the total
    variation of omega, coloured by the convergence time, the recommendation circled
    (``tradeoff``: a :class:`cosim.experiments.tradeoff.Tradeoff`)."""
    fig, ax = plt.subplots(figsize=(8, 5.5))
    ok = [p for p in tradeoff.points if not p.error]
    tv = np.array([p.omega_tv_rate for p in ok])
    y = np.array([p.y_tilde_late for p in ok])
    arcs = np.array([p.y_tilde_late_arcs for p in ok])
    settle = np.array([p.convergence_time for p in ok])
    finite = np.isfinite(settle)
    vmax = float(np.nanmax(settle)) if finite.any() else 1.0
    colours = np.where(finite, settle, vmax)
    sc = ax.scatter(tv, y, c=colours, cmap="viridis", vmin=0, vmax=vmax, s=50, zorder=3,
                    label="late max |y_tilde|")
    ax.scatter(tv, arcs, facecolors="none", edgecolors="k", s=50, zorder=3,
               label="late max |y_tilde| on the arcs")
    layers = sorted((p for p in ok if p.law == "layer"), key=lambda p: p.phi)
    ax.plot([p.omega_tv_rate for p in layers], [p.y_tilde_late for p in layers], "-", color="0.6",
            zorder=2, label="boundary layer, phi increasing to the left")
    for p in ok:
        text = p.label + ("" if math.isfinite(p.convergence_time) else " (not converged)")
        ax.annotate(text, (p.omega_tv_rate, p.y_tilde_late), textcoords="offset points",
                    xytext=(5, 4), fontsize=6)
    r = tradeoff.recommended
    if r is not None and not r.error:
        ax.scatter([r.omega_tv_rate], [r.y_tilde_late], s=220, facecolors="none",
                   edgecolors="r", linewidths=2, zorder=4, label=f"recommended: {r.label}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("total variation of omega per second [rad/s per s]")
    ax.set_ylabel("late max |y_tilde| [m]")
    fig.colorbar(sc, ax=ax, label="convergence time [s] (not converged: the top colour)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(title or f"Law trade-off ({tradeoff.budget})", fontsize=9)
    return _save(fig, out_png, dpi)
