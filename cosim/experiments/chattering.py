"""A chattering check on one co-simulation result: extra metrics and a plain-language verdict.

The metrics of docs/design.md, "Metrics" (:func:`cosim.experiments.metrics.summarize`) say how large the errors
and the switching are; this module says what sets them.  Three facts from the sampled-relay theory
and from :mod:`ism_controller.sampling` decide the verdict:

- a sign law (eq. 8) sampled at h chatters at the sampling rate: omega changes sign on about
  half of the communication steps (switching rate ~ 1/(2h)), the heading bound grows like h
  and the lateral bound like h^2;
- a boundary layer (eq. 15-16) that holds (|sigma| < phi throughout) leaves only a slow
  oscillation inside the layer: omega changes sign on a tiny fraction of the steps and the
  bounds are set by phi, not by h;
- a boundary layer that is too thin for h is left by the sampled loop, which then chatters
  at the sampling rate again (the onset is :func:`ism_controller.sampling.predicted_onset_step`);
  just below the onset the loop may already oscillate at the sampling rate inside the layer.

Extra metrics (same evaluation window as the metrics of docs/design.md, "Metrics", default the last
half):

- ``switches_per_step``: switching rate times h, the fraction of communication steps at
  which omega changes sign (0.5 for the period-two relay of a sampled sign law);
- ``sigma_bound``: max |sigma| (the controller's ``sigma`` output);
- ``layer_exit_fraction``: fraction of samples with |sigma| > phi (NaN for phi = 0 or when the
  controller has no ``sigma`` output).

The limit cycle of a sign law with actuator lag, delay and sampling, measured for its prediction
(:func:`ism_controller.chattering_prediction.predict_limit_cycle`, docs/chattering.md):
``measure_limit_cycle(t, theta_tilde, y_tilde, sigma, u, window=None) -> MeasuredCycle``
measures the same quantities on recorded samples, by the definitions the study and the tests
share: over the window (default: the last half of the record, the evaluation window of
:mod:`cosim.experiments.metrics`), the switching rate is the number of sign changes of ``u`` per
second (exact zeros skipped, as :func:`cosim.experiments.metrics.sign_changes`), counted between
the first and the last sign change in the window, (n - 1)/(t_n - t_1), so that a window holding
a fraction of a cycle more or less does not bias it (n/duration with n < 2); the period is
2/switching rate, and each amplitude is half of (max - min) of the signal over the window. ``u``
is the controller's omega output (the command whose sign the relay sets); :func:`measure_result`
takes a whole :class:`cosim.engine.master.CosimResult`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .metrics import evaluation_mask, sign_changes

__all__ = [
    "SAMPLING_RATE_SWITCHING",
    "VERDICTS",
    "Verdict",
    "chattering_metrics",
    "verdict",
    "assess",
    "predicted_onset",
    "MeasuredCycle",
    "measure_limit_cycle",
    "measure_result",
    "arc_radii_in_window",
    "outside_line_reason",
]

#: omega changing sign on at least this fraction of the steps (once every 20 steps) is
#: switching set by the sampling; a sampled relay sits near 0.5, a boundary layer that holds
#: on the paper scenario below 0.01 (``ism-cosim study step-size`` shows both).
SAMPLING_RATE_SWITCHING = 0.05

#: verdict codes, as they appear in the study tables
VERDICTS = ("sampling-chattering", "no-chattering", "layer-holds", "layer-oscillating",
            "layer-grazed", "layer-broken")


@dataclass(frozen=True)
class Verdict:
    """``code`` (one of :data:`VERDICTS`) and ``text``, a sentence for the user."""

    code: str
    text: str

    def __str__(self) -> str:
        return self.text


def chattering_metrics(result, window: tuple[float, float] | None = None,
                       phi: float | None = None) -> dict:
    """switches_per_step, sigma_bound and layer_exit_fraction of a
    :class:`cosim.engine.master.CosimResult` (module docstring).  ``phi`` defaults to the controller
    parameter recorded in the result's meta (0 if it has none)."""
    if phi is None:
        phi = float(result.meta.get("controller_params", {}).get("phi", 0.0))
    t = result["time"]
    m = evaluation_mask(t, window)
    steps = max(1, int(np.count_nonzero(m)) - 1)  # communication steps in the window
    out = {"switches_per_step": sign_changes(result["controller.omega"][m]) / steps,
           "sigma_bound": math.nan, "layer_exit_fraction": math.nan}
    if "controller.sigma" in result:
        sigma = np.abs(result["controller.sigma"][m])
        out["sigma_bound"] = float(np.max(sigma))
        if phi > 0:
            out["layer_exit_fraction"] = float(np.mean(sigma > phi))
    return out


def _fmt_rate(x: float) -> str:
    return f"{x:.3g}/s"


def verdict(metrics: dict, h: float, phi: float = 0.0,
            onset_h: float | None = None) -> Verdict:
    """Plain-language verdict from the metrics of docs/design.md, "Metrics" plus
    :func:`chattering_metrics`.

    ``metrics`` needs switching_rate, y_tilde_bound, theta_tilde_bound, switches_per_step and
    (for phi > 0) layer_exit_fraction / sigma_bound.  ``onset_h``, the predicted onset step of
    :func:`ism_controller.sampling.predicted_onset_step` for this phi, sharpens the advice.
    """
    h = float(h)
    phi = float(phi)
    per_step = float(metrics["switches_per_step"])
    rate = float(metrics["switching_rate"])
    yb, thb = float(metrics["y_tilde_bound"]), float(metrics["theta_tilde_bound"])
    chatters = per_step >= SAMPLING_RATE_SWITCHING
    bounds = f"y_tilde bound {yb:.3g} m, theta_tilde bound {math.degrees(thb):.3g} deg"
    onset = ""
    if onset_h is not None and math.isfinite(onset_h):
        onset = (f" The sampled layer loop is predicted to leave the layer above "
                 f"h ~ {onset_h:.3g} s (h is {onset_h / h:.2g} x below it)." if h < onset_h else
                 f" The sampled layer loop is predicted to leave the layer above "
                 f"h ~ {onset_h:.3g} s (h is {h / onset_h:.2g} x above it).")

    if phi <= 0:
        if chatters:
            return Verdict("sampling-chattering", (
                f"Chattering set by the sampling rate: omega changes sign on {per_step:.0%} of "
                f"the steps (switching rate {_fmt_rate(rate)}, 1/(2h) = {_fmt_rate(0.5 / h)}); "
                f"{bounds}. Halving h would double the switching rate, halve the heading bound "
                "and quarter the lateral bound (sampled relay); a boundary layer phi > 0 "
                "removes the chattering at the price of a bound set by phi."))
        return Verdict("no-chattering", (
            f"No sampling-rate chattering: omega changes sign on only {per_step:.2%} of the "
            f"steps (switching rate {_fmt_rate(rate)}); {bounds}."))

    exit_fraction = float(metrics.get("layer_exit_fraction", math.nan))
    sigma_ratio = float(metrics.get("sigma_bound", math.nan)) / phi
    if math.isnan(exit_fraction):  # a controller without a sigma output
        exit_fraction = 1.0 if chatters else 0.0
    if exit_fraction == 0 and chatters:
        return Verdict("layer-oscillating", (
            f"Sampling-rate oscillation inside the boundary layer: |sigma| stayed below phi "
            f"(max {sigma_ratio:.2f} phi), but omega changes sign on {per_step:.0%} of the steps "
            f"(switching rate {_fmt_rate(rate)}): the sampled loop inside the layer is close to "
            f"leaving it; {bounds}. Reduce h (or widen phi) for margin." + onset))
    if exit_fraction == 0:
        return Verdict("layer-holds", (
            f"The boundary layer has removed the chattering: |sigma| stayed inside the layer "
            f"(max {sigma_ratio:.2f} phi) and omega changes sign on only {per_step:.2%} of the "
            f"steps (switching rate {_fmt_rate(rate)}, a slow oscillation inside the layer, "
            f"not the sampling); {bounds}, set by phi = {phi:g}, not by h: halving h changes "
            f"them little." + onset))
    if not chatters:
        return Verdict("layer-grazed", (
            f"The loop grazes the edge of the boundary layer: |sigma| > phi on "
            f"{exit_fraction:.1%} of the samples (max {sigma_ratio:.2f} phi), but omega changes "
            f"sign on only {per_step:.2%} of the steps; {bounds}. h is close to the onset of "
            "sampling-induced chattering: a smaller h or a wider phi gives margin." + onset))
    return Verdict("layer-broken", (
        f"Chattering set by the sampling rate despite the boundary layer: the sampled loop "
        f"leaves the layer (|sigma| > phi on {exit_fraction:.0%} of the samples, max "
        f"{sigma_ratio:.3g} phi) and omega changes sign on {per_step:.0%} of the steps "
        f"(switching rate {_fmt_rate(rate)}); {bounds}. h = {h:g} s is too long for "
        f"phi = {phi:g}: reduce h or widen phi." + onset))


def assess(result, window: tuple[float, float] | None = None,
           onset_h: float | None = None) -> tuple[dict, Verdict]:
    """Metrics (docs/design.md, "Metrics"), :func:`chattering_metrics` and the :func:`verdict` of
    one result."""
    from .metrics import summarize

    phi = float(result.meta.get("controller_params", {}).get("phi", 0.0))
    metrics = {**summarize(result, window), **chattering_metrics(result, window, phi)}
    return metrics, verdict(metrics, result.meta["h"], phi, onset_h)


def predicted_onset(phi: float, ordering: str, design=None, path_name="paper") -> float | None:
    """Predicted onset step (:func:`ism_controller.sampling.predicted_onset_step`, worst constant
    disturbance, the path's tightest arc) for a boundary layer phi > 0; None for the sign law or
    a layer that cannot hold the path's arcs at all."""
    from ism_controller.sampling import predicted_onset_step

    from .scenarios import resolve_path

    if not phi > 0:
        return None
    try:
        return predicted_onset_step(phi, design, ordering,
                                    resolve_path(path_name, design).min_radius)
    except ValueError:
        return None


@dataclass(frozen=True)
class MeasuredCycle:
    """A cycle measured on samples (:func:`measure_limit_cycle`): ``switches`` sign changes of
    u over ``window`` = (t_first, t_last) of the samples in it."""

    period: float
    switching_rate: float
    amplitude_theta_tilde: float
    amplitude_y_tilde: float
    amplitude_sigma: float
    switches: int
    window: tuple[float, float]


def measure_limit_cycle(t, theta_tilde, y_tilde, sigma, u,
                        window: tuple[float, float] | None = None) -> MeasuredCycle:
    """Switching rate, period and half peak-to-peak amplitudes over ``window`` (default: the
    last half of the record), by the definitions of the module docstring."""
    t = np.asarray(t, dtype=float)
    m = evaluation_mask(t, window)
    tw = t[m]
    duration = float(tw[-1] - tw[0]) if tw.size else 0.0
    if not duration > 0:
        raise ValueError("the window holds fewer than two distinct sample times")
    uw = np.asarray(u, dtype=float)[m]
    n = sign_changes(uw)
    nz = np.flatnonzero(uw)
    at = tw[nz[1:][np.sign(uw[nz[1:]]) != np.sign(uw[nz[:-1]])]]  # first sample of each new sign
    # between the first and the last switch the window holds n - 1 whole switching intervals:
    # n/duration would be off by up to one switch per window
    rate = (n - 1) / float(at[-1] - at[0]) if n >= 2 and at[-1] > at[0] else n / duration

    def half_ptp(x) -> float:
        x = np.asarray(x, dtype=float)[m]
        return 0.5 * float(np.max(x) - np.min(x))

    return MeasuredCycle(period=2.0 / rate if n else math.inf, switching_rate=rate,
                         amplitude_theta_tilde=half_ptp(theta_tilde),
                         amplitude_y_tilde=half_ptp(y_tilde), amplitude_sigma=half_ptp(sigma),
                         switches=n, window=(float(tw[0]), float(tw[-1])))


def measure_result(result, window: tuple[float, float] | None = None) -> MeasuredCycle:
    """:func:`measure_limit_cycle` on a :class:`cosim.engine.master.CosimResult` of the iSM
    controller: its ``theta_tilde``, ``y_tilde``, ``sigma`` and ``omega`` outputs (record every
    step, ``record_every = 1``, or the switches between records are lost)."""
    return measure_limit_cycle(result["time"], result["controller.theta_tilde"],
                               result["controller.y_tilde"], result["controller.sigma"],
                               result["controller.omega"], window)


def arc_radii_in_window(result, path, window: tuple[float, float] | None = None) -> list[float]:
    """|R_hat| [m] of the arcs of ``path`` (an :class:`ism_controller.paths.Path`) that the
    nearest path point ``controller.s`` passes over ``window`` (default: the last half, the
    window the cycle is measured on); empty if it stays on lines."""
    m = evaluation_mask(result["time"], window)
    s = np.asarray(result["controller.s"], dtype=float)[m]
    if path.closed:
        s = np.mod(s, path.length)
    starts = np.array([seg.s0 for seg in path.segments])
    passed = np.unique(np.clip(np.searchsorted(starts, s, side="right") - 1, 0, len(starts) - 1))
    return sorted({path.segments[i].radius for i in passed if path.segments[i].kind == "arc"})


def outside_line_reason(result, path, window: tuple[float, float] | None = None) -> str:
    """Why a limit-cycle prediction (ism_controller.chattering_prediction, derived for a straight
    line) does not cover the measured window: the arcs it lies on; empty on a line."""
    radii = arc_radii_in_window(result, path, window)
    if not radii:
        return ""
    return (f"measured on an arc (|R_hat| = {', '.join(f'{r:.4g}' for r in radii)} m): the "
            "prediction covers a straight line only")
