"""Convergence and chattering metrics, defined once (docs/design.md, "Metrics").

- settling time: the first time after which |y_tilde| <= 0.02 m and |theta_tilde| <= 2 deg for
  the rest of the run;
- ultimate bounds: max |y_tilde| and max |theta_tilde| over an evaluation window (default: the
  last half of the run);
- switching rate: sign changes of omega per second in the window; total variation of omega per
  second in the window;
- fitted exponents: least-squares slope of log(metric) against log(h).

All functions take sampled signals (numpy arrays on a common time grid).  The switching
metrics count what the samples show, so they need every communication step recorded
(``record_every=1`` in :func:`cosim.engine.master.run_closed_loop`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence

import numpy as np

__all__ = [
    "frenet_trajectory",
    "Y_TOL",
    "THETA_TOL",
    "settling_time",
    "evaluation_mask",
    "ultimate_bounds",
    "late_window_maxima",
    "LATE_WINDOWS",
    "switching_rate",
    "sign_changes",
    "omega_tv_rate",
    "fit_exponent",
    "summarize",
]

Y_TOL = 0.02                   # m, docs/design.md, "Metrics"
THETA_TOL = math.radians(2.0)  # rad, docs/design.md, "Metrics"


def _as_1d(name: str, a) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {a.shape}")
    return a


def _same_length(t: np.ndarray, **signals: np.ndarray) -> None:
    for name, s in signals.items():
        if len(s) != len(t):
            raise ValueError(f"{name} has {len(s)} samples but t has {len(t)}")
    if len(t) == 0:
        raise ValueError("empty signal")


def settling_time(t, y_tilde, theta_tilde, y_tol: float = Y_TOL,
                  theta_tol: float = THETA_TOL) -> float:
    """First sample time after which |y_tilde| <= y_tol and |theta_tilde| <= theta_tol hold
    at every remaining sample of the run (docs/design.md, "Metrics").

    ``t[0]`` if the errors are within the tolerances throughout; ``nan`` if the last sample
    is outside (the run never settled).
    """
    t = _as_1d("t", t)
    y = _as_1d("y_tilde", y_tilde)
    th = _as_1d("theta_tilde", theta_tilde)
    _same_length(t, y_tilde=y, theta_tilde=th)
    inside = (np.abs(y) <= y_tol) & (np.abs(th) <= theta_tol)
    if not inside[-1]:
        return math.nan
    outside = np.flatnonzero(~inside)
    return float(t[0] if outside.size == 0 else t[outside[-1] + 1])


def evaluation_mask(t, window: tuple[float, float] | None = None) -> np.ndarray:
    """Boolean mask of the samples in the evaluation window (docs/design.md, "Metrics").

    ``window=None`` is the last half of the run: ``t >= t[0] + (t[-1] - t[0]) / 2``.  Otherwise
    ``window = (t_start, t_stop)`` selects ``t_start <= t <= t_stop``.
    """
    t = _as_1d("t", t)
    if len(t) == 0:
        raise ValueError("empty signal")
    if window is None:
        return t >= t[0] + 0.5 * (t[-1] - t[0])
    t_start, t_stop = window
    if not t_stop >= t_start:
        raise ValueError(f"evaluation window must have t_start <= t_stop, got {window!r}")
    mask = (t >= t_start) & (t <= t_stop)
    if not mask.any():
        raise ValueError(f"no samples in the evaluation window {window!r} "
                         f"(run covers [{t[0]}, {t[-1]}])")
    return mask


def ultimate_bounds(t, y_tilde, theta_tilde,
                    window: tuple[float, float] | None = None) -> tuple[float, float]:
    """(max |y_tilde|, max |theta_tilde|) over the evaluation window (docs/design.md, "Metrics")."""
    t = _as_1d("t", t)
    y = _as_1d("y_tilde", y_tilde)
    th = _as_1d("theta_tilde", theta_tilde)
    _same_length(t, y_tilde=y, theta_tilde=th)
    m = evaluation_mask(t, window)
    return float(np.max(np.abs(y[m]))), float(np.max(np.abs(th[m])))


#: the late windows of :func:`late_window_maxima`, as fractions of the run's duration: three
#: consecutive windows after the first half, so that a decaying transient (maxima falling from
#: window to window) and a stationary oscillation (maxima equal) are told apart
LATE_WINDOWS = ((0.5, 2.0 / 3.0), (2.0 / 3.0, 5.0 / 6.0), (5.0 / 6.0, 1.0))


def late_window_maxima(t, x, windows=LATE_WINDOWS) -> list[float]:
    """max |x| over each window (t_start + a T, t_start + b T) of ``windows`` (fractions of the
    run's duration T; docs/boundary-layer-bound.md, "How it is tested")."""
    t = _as_1d("t", t)
    x = _as_1d("x", x)
    _same_length(t, x=x)
    t0, span = float(t[0]), float(t[-1] - t[0])
    return [float(np.max(np.abs(x[evaluation_mask(t, (t0 + a * span, t0 + b * span))])))
            for a, b in windows]


def sign_changes(x) -> int:
    """Number of sign changes in ``x`` between nonzero samples.

    Exact zeros are skipped, so ``+, 0, +`` is no change and ``+, 0, -`` is one change: a
    sampled sign law that passes through (or rests at) zero does not switch by doing so.
    """
    s = np.sign(_as_1d("x", x))
    s = s[s != 0]
    return int(np.count_nonzero(s[1:] != s[:-1]))


def _window_duration(t: np.ndarray, m: np.ndarray) -> float:
    tw = t[m]
    duration = float(tw[-1] - tw[0]) if tw.size else 0.0
    if not duration > 0:
        raise ValueError("the evaluation window holds fewer than two distinct sample times")
    return duration


def switching_rate(t, omega, window: tuple[float, float] | None = None) -> float:
    """Sign changes of omega per second in the evaluation window (docs/design.md, "Metrics").

    Counts :func:`sign_changes` of the window's samples and divides by the window's duration
    (last minus first sample time in the window).  A square wave of frequency f gives 2 f.
    """
    t = _as_1d("t", t)
    w = _as_1d("omega", omega)
    _same_length(t, omega=w)
    m = evaluation_mask(t, window)
    return sign_changes(w[m]) / _window_duration(t, m)


def omega_tv_rate(t, omega, window: tuple[float, float] | None = None) -> float:
    """Total variation of omega per second in the evaluation window (docs/design.md, "Metrics"):
    sum of |omega[i+1] - omega[i]| over the window's samples divided by its duration."""
    t = _as_1d("t", t)
    w = _as_1d("omega", omega)
    _same_length(t, omega=w)
    m = evaluation_mask(t, window)
    return float(np.sum(np.abs(np.diff(w[m])))) / _window_duration(t, m)


def fit_exponent(h_values: Sequence[float], metric_values: Sequence[float]) -> float:
    """Least-squares slope of log(metric) against log(h) (docs/design.md, "Metrics").

    A metric that behaves like C * h**a gives a.  All values must be finite and > 0 (a zero
    bound or rate has no logarithm; drop such points explicitly rather than have them vanish),
    and at least two distinct h are needed.
    """
    h = np.asarray(h_values, dtype=float).ravel()
    m = np.asarray(metric_values, dtype=float).ravel()
    if h.shape != m.shape:
        raise ValueError(f"h_values and metric_values differ in length ({h.size} vs {m.size})")
    bad = ~(np.isfinite(h) & np.isfinite(m) & (h > 0) & (m > 0))
    if bad.any():
        raise ValueError(
            "fit_exponent needs finite, positive h and metric values; offending pairs (h, metric): "
            + ", ".join(f"({a!r}, {b!r})" for a, b in zip(h[bad], m[bad]))
        )
    if np.unique(h).size < 2:
        raise ValueError("fit_exponent needs at least two distinct h values")
    slope, _intercept = np.polyfit(np.log(h), np.log(m), 1)
    return float(slope)


def summarize(result, window: tuple[float, float] | None = None,
              y_tol: float = Y_TOL, theta_tol: float = THETA_TOL) -> dict:
    """The metrics of docs/design.md, "Metrics" of one :class:`cosim.engine.master.CosimResult`.

    Keys: settling_time [s], y_tilde_bound [m], theta_tilde_bound [rad], switching_rate [1/s],
    omega_tv_rate [rad/s^2], t_final [s], path_done (at the last sample), in_S_always (every
    recorded sample inside the invariant set S, eqs. (11)-(12), as the controller FMU's
    ``in_S`` output reports it).
    """
    if result.meta.get("record_every", 1) != 1:
        warnings.warn(
            f"summarize: the run recorded every {result.meta['record_every']}th step only; "
            "switching_rate and omega_tv_rate undercount (use record_every=1)",
            stacklevel=2,
        )
    t = result["time"]
    y = result["controller.y_tilde"]
    th = result["controller.theta_tilde"]
    omega = result["controller.omega"]
    y_bound, th_bound = ultimate_bounds(t, y, th, window)
    return {
        "settling_time": settling_time(t, y, th, y_tol, theta_tol),
        "y_tilde_bound": y_bound,
        "theta_tilde_bound": th_bound,
        "switching_rate": switching_rate(t, omega, window),
        "omega_tv_rate": omega_tv_rate(t, omega, window),
        "t_final": float(t[-1]),
        "path_done": bool(result["controller.path_done"][-1]),
        "in_S_always": bool(np.all(result["controller.in_S"])),
    }


def frenet_trajectory(result, path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(y_tilde, theta_tilde, s_hat) of every recorded plant pose (eq. 4), with the same
    projection rules as the FMUs (:class:`ism_controller.paths.PathTracker`: global at the
    first pose, then the window around the last nearest point, so a path that comes back near
    itself is measured along the branch the vehicle is on), so that controllers that report
    other errors (or none) are measured by one rule."""
    from ism_controller.paths import PathTracker

    tracker = PathTracker(path)
    x, y, th = result["plant.x"], result["plant.y"], result["plant.theta"]
    errors = np.empty((len(x), 3))
    for i, (a, b, c) in enumerate(zip(x, y, th)):
        pr = tracker.project(a, b)
        errors[i] = tracker.errors_at(pr, a, b, c)[:3]
        tracker.commit(pr)
    return errors[:, 0], errors[:, 1], errors[:, 2]
