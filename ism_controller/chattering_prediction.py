"""The limit cycle of the sign law (eq. 8-9) with actuator lag, transport delay and sampling,
predicted (:func:`predict_limit_cycle`); the measurement is
:func:`cosim.experiments.chattering.measure_limit_cycle`.

The derivation, its formulas (each labelled exact or approximate) and their ranges of validity
are in docs/chattering.md; this module computes them.

Interface
---------
``predict_limit_cycle(design, *, v, R, tau_omega, delay_omega, h, ordering) -> LimitCycle``

- ``design``: :class:`ism_controller.design.DesignParameters`; the prediction uses its q
  (eq. 9) and checks the cycle against S through its (y/R)_d.
- ``v`` [m/s], ``R`` [m]: the vehicle's speed and minimum turning radius as the loop runs them
  (the relay amplitude v/R of eq. 8 and the R of eq. 9); ``design.v``, ``design.R`` are not
  used, so one design can be predicted on several vehicles.
- ``tau_omega`` [s]: the plant's first-order lag on the applied turn rate (0: none).
- ``delay_omega`` [s]: the plant's transport delay on the held turn-rate command (0: none).
- ``h`` [s]: the communication step, the controller's sampling period (0: continuous time).
- ``ordering``: ``"gauss-seidel"`` or ``"jacobi"`` (:data:`ORDERINGS`, the spelling of
  :mod:`cosim.engine.master`), the master's ordering (Jacobi adds one step of delay).

The prediction is for a straight segment with d1 = d2 = 0 (the plant's ``disturbance = none``),
the regime of docs/chattering.md, "Validity".  :class:`LimitCycle` fields:

- ``period`` [s]: the period T of the cycle of sigma (and of theta_tilde, y_tilde, u);
- ``switching_rate`` [1/s]: sign changes of the applied control per second, 2/T (two per
  period: the cycle is symmetric);
- ``amplitude_theta_tilde`` [rad], ``amplitude_y_tilde`` [m], ``amplitude_sigma`` [1]: half the
  peak-to-peak of theta_tilde, y_tilde (eq. 4) and sigma (eq. 9) over a period;
- ``method``: how they were computed (``"exact (Tsypkin)"``: the exact periodic solution of
  the relay loop; ``"exact (Tsypkin), sampling delay h/2"``: the same with the sampling's
  mean switching delay; ``"ideal sliding"``: tau = Delta = h = 0, no cycle);
- ``exact``: True when the numbers are the exact periodic solution of the loop (continuous
  time, h = 0), False when they are an approximation (h > 0: the sampling delay is replaced
  by its mean);
- ``valid``: True inside the stated validity range; ``reason``: why not, when not valid
  (empty when valid);
- ``tolerance``: the relative error the derivation claims for period, switching rate and the
  three amplitudes against a measurement by
  :func:`cosim.experiments.chattering.measure_limit_cycle` (docs/chattering.md, "Sampling");
  ``period_range`` [s]: the periods of the exact bracket that the sampling leaves, and
  ``sampled_periods`` the periods 2 n h inside it (the cycles that can coexist); the tolerance
  is normalised to the bracket's ends, so that a measurement inside the bracket never exceeds it;
  ``effective_delay`` [s]: the total switching delay the prediction used.

The measurement of the same quantities on recorded samples is
:func:`cosim.experiments.chattering.measure_limit_cycle` (and ``measure_result`` for a whole
co-simulation result): the definitions that the study and the tests share, kept with the other
measurements of a co-simulation, which this design library does not import.

Beside them: :func:`predict_limit_cycle_df`, the describing-function estimate with the same
arguments (for comparison); :func:`relay_cycle`, the continuous-time cycle for any total delay
and constant disturbances; :func:`predict_layer_cycle`, the oscillation that remains inside a
boundary layer phi (eq. 15-16), which :mod:`ism_controller.vehicle_layer` designs phi from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .design import DesignParameters
from .sampling import ORDERINGS

__all__ = ["LimitCycle", "ContinuousCycle", "predict_limit_cycle",
           "predict_limit_cycle_df", "relay_cycle",
           "describing_function_cycle", "sampling_delay_range", "LayerCycle",
           "predict_layer_cycle", "LAYER_TOLERANCE", "ORDERINGS",
           "EXACT", "EXACT_SAMPLED", "IDEAL", "DESCRIBING_FUNCTION"]

EXACT = "exact (Tsypkin)"
EXACT_SAMPLED = "exact (Tsypkin), sampling delay h/2"
IDEAL = "ideal sliding"
DESCRIBING_FUNCTION = "describing function"

#: sampled predictions whose exact bracket is wider than this (relative) are reported as
#: outside the validity range: the sampling, not the actuator, sets the cycle there
MAX_SAMPLING_TOLERANCE = 0.25

#: the accuracy the cycle is solved to (the half period by brentq, the amplitudes on the
#: dense grid): far below every tolerance the derivation claims
_SOLVE_RTOL = 1e-10
_GRID = 2001
_GAUSS = np.polynomial.legendre.leggauss(12)


@dataclass(frozen=True)
class LimitCycle:
    """The predicted cycle (module docstring, "Interface"): units s, 1/s, rad, m, 1."""

    period: float
    switching_rate: float
    amplitude_theta_tilde: float
    amplitude_y_tilde: float
    amplitude_sigma: float
    method: str
    exact: bool
    valid: bool
    reason: str = ""
    tolerance: float = 0.0
    period_range: tuple[float, float] = (math.nan, math.nan)
    effective_delay: float = 0.0
    #: the periods 2 n h in ``period_range`` (:func:`sampled_periods`): the candidate cycles
    sampled_periods: tuple[float, ...] = ()


def sampling_delay_range(h: float, ordering: str) -> tuple[float, float]:
    """The delay [s] from sigma's zero crossing to the sampled relay's switch: in [0, h) for
    Gauss-Seidel (the first sample after the crossing), [h, 2h) for Jacobi (one more step)."""
    if ordering not in ORDERINGS:
        raise ValueError(f"unknown ordering {ordering!r}; choose one of {', '.join(ORDERINGS)}")
    return (0.0, h) if ordering == "gauss-seidel" else (h, 2.0 * h)


# --- the exact periodic solution (docs/chattering.md, "The exact cycle") ----------------------
class _Cycle:
    """The symmetric cycle of half period P under the lag input u = +M on [0, P), -M on
    [P, 2P): theta, y and sigma on [0, P] (docs/chattering.md, eq. C1-C4); antiperiodic."""

    def __init__(self, P, tau, M, k, v, b1, b2):
        self.P, self.tau, self.M, self.k, self.v, self.b1, self.b2 = P, tau, M, k, v, b1, b2
        if tau > 0:
            self.A = M * math.tanh(P / (2.0 * tau))
            self.theta0 = -0.5 * b2 * (M * P - (M + self.A) * tau * -math.expm1(-P / tau))
        else:
            self.A = M
            self.theta0 = -0.5 * b2 * M * P
        self.y0 = -0.5 * self._int_sin(0.0, P)

    def theta(self, t):
        t = np.asarray(t, dtype=float)
        if self.tau > 0:
            return self.theta0 + self.b2 * (self.M * t - (self.M + self.A) * self.tau
                                            * -np.expm1(-t / self.tau))
        return self.theta0 + self.b2 * self.M * t

    def _int_sin(self, a, b) -> float:
        # b1 v times the integral of sin(theta) over [a, b]: Gauss-Legendre, exact to rounding
        # for this analytic integrand over a half period
        x, w = _GAUSS
        s = 0.5 * (b - a) * x + 0.5 * (a + b)
        return self.b1 * self.v * 0.5 * (b - a) * float(np.dot(w, np.sin(self.theta(s))))

    def y(self, t: float) -> float:
        return self.y0 + self._int_sin(0.0, t)

    def sigma(self, t: float) -> float:
        th = float(self.theta(t))
        return -self.k * self.y(t) - math.copysign(1.0, th) * (1.0 - math.cos(th)) if th else \
            -self.k * self.y(t)

    def dense(self, n: int = _GRID):
        """theta, y, sigma on n points of [0, P] (y by Gauss-Legendre per sub-interval)."""
        t = np.linspace(0.0, self.P, n)
        x, w = _GAUSS
        a, b = t[:-1, None], t[1:, None]
        s = 0.5 * (b - a) * x[None, :] + 0.5 * (a + b)
        pieces = self.b1 * self.v * 0.5 * (b[:, 0] - a[:, 0]) * (np.sin(self.theta(s)) @ w)
        y = self.y0 + np.concatenate(([0.0], np.cumsum(pieces)))
        th = self.theta(t)
        sig = -self.k * y - np.sign(th) * (1.0 - np.cos(th))
        return t, th, y, sig


@dataclass(frozen=True)
class ContinuousCycle:
    """One periodic solution of the continuous-time loop: period [s] and the half
    peak-to-peak amplitudes of theta_tilde [rad], y_tilde [m] and sigma."""

    period: float
    theta: float
    y: float
    sigma: float


def relay_cycle(q: float, v: float, R: float, tau: float, delay: float, b1: float = 1.0,
                b2: float = 1.0) -> ContinuousCycle | None:
    """The exact symmetric periodic solution of the continuous-time sign law (eq. 8-9) on a
    line, with lag ``tau`` and total switching delay ``delay`` (docs/chattering.md, "The exact
    cycle"), under constant disturbances b1 = 1 + d1, b2 = 1 + d2; None if there is none.

    The half period P solves sigma(P - delay) = 0 (the relay switched at -delay, the lag input
    at 0); a root counts when the relay is consistent with it, sigma > 0 on [0, P - delay) and
    sigma < 0 on (P - delay, P).  Of several, the longest is returned (the others, if any, were
    never seen consistent in docs/chattering.md's checks)."""
    M, k = v / R, (1.0 - q) / R
    scale = tau + delay
    if not scale > 0:
        return None

    def F(P):
        return _Cycle(P, tau, M, k, v, b1, b2).sigma(P - delay)

    # the cycle scales with tau + delay (docs/chattering.md, "Scaling"): T/(tau + delay) lies
    # between 6 and 9 where the angles are small; the scan covers far more
    grid = np.geomspace(max(delay, 1e-3 * scale) * (1 + 1e-9), 60.0 * scale, 240)
    vals = [F(P) for P in grid]
    found = None
    for i in range(len(grid) - 2, -1, -1):
        if not (vals[i] < 0) == (vals[i + 1] < 0):
            P = brentq(F, grid[i], grid[i + 1], xtol=1e-15, rtol=_SOLVE_RTOL)
            c = _Cycle(P, tau, M, k, v, b1, b2)
            t, th, y, sig = c.dense()
            ts = P - delay
            # the zeros of sigma at ts and at ts - P (= 0 when delay = 0) are left out
            away = (np.abs(t - ts) > 1e-6 * P) & (np.abs(t - ts + P) > 1e-6 * P)
            before, after = sig[away & (t < ts)], sig[away & (t > ts)]
            consistent = bool(np.all(before > 0) and np.all(after < 0))
            if consistent:
                found = ContinuousCycle(2 * P, float(np.max(np.abs(th))), float(np.max(np.abs(y))),
                                float(np.max(np.abs(sig))))
                break
    return found


def describing_function_cycle(q: float, v: float, R: float, tau: float, delay: float,
                              b1: float = 1.0, b2: float = 1.0) -> ContinuousCycle | None:
    """The describing-function estimate of the same cycle (docs/chattering.md, "Describing
    function"): harmonic balance with the (1 - cos) term of eq. (9) replaced by its
    describing function (4/(3 pi)) Theta theta.  Approximate; None when tau = delay = 0."""
    if not tau + delay > 0:
        return None
    M = v / R
    a = (1.0 - q) * (b1 / b2) * 3.0 * math.pi ** 2 / 16.0

    def phase(w):
        return delay * w + math.atan(tau * w) + math.atan(a * math.hypot(1.0, tau * w)) \
            - 0.5 * math.pi

    hi = 1.0 / (tau + delay)
    while phase(hi) < 0:
        hi *= 2.0
    w = brentq(phase, 1e-12, hi, xtol=1e-14, rtol=_SOLVE_RTOL)
    theta = 4.0 * b2 * M / (math.pi * w * math.hypot(1.0, tau * w))
    y = b1 * v * theta / w
    c = 4.0 / (3.0 * math.pi)
    sigma = theta * math.hypot((1.0 - q) * b1 * v / (R * w), c * theta)
    return ContinuousCycle(2.0 * math.pi / w, theta, y, sigma)


def _checked_inputs(design, v, R, tau_omega, delay_omega, h, ordering):
    if not isinstance(design, DesignParameters):
        raise TypeError(f"design must be a DesignParameters, got {type(design).__name__}")
    for name, x, positive in (("v", v, True), ("R", R, True), ("tau_omega", tau_omega, False),
                              ("delay_omega", delay_omega, False), ("h", h, False)):
        x = float(x)
        if not (math.isfinite(x) and (x > 0 if positive else x >= 0)):
            raise ValueError(f"{name} = {x!r} must be a finite number "
                             + ("> 0" if positive else ">= 0"))
    if ordering not in ORDERINGS:
        raise ValueError(f"unknown ordering {ordering!r}; choose one of {', '.join(ORDERINGS)}")
    if not 0.0 <= design.q < 1.0:
        raise ValueError(f"q = {design.q!r} must lie in [0, 1) for eq. (9)'s y_tilde term")


def _invalid(reason: str, method: str = EXACT, exact: bool = False) -> LimitCycle:
    nan = math.nan
    return LimitCycle(nan, nan, nan, nan, nan, method, exact, False, reason, nan, (nan, nan), nan)


def predict_limit_cycle(design: DesignParameters, *, v: float, R: float, tau_omega: float,
                        delay_omega: float, h: float, ordering: str) -> LimitCycle:
    """The limit cycle of the sign law (eq. 8-9) on a line with the plant's lag ``tau_omega``,
    delay ``delay_omega`` and the sampling step ``h`` under ``ordering`` (module docstring,
    "Interface"; docs/chattering.md)."""
    _checked_inputs(design, v, R, tau_omega, delay_omega, h, ordering)
    tau, delay, h = float(tau_omega), float(delay_omega), float(h)
    q = design.q
    if tau == 0.0 and delay == 0.0 and h == 0.0:
        return LimitCycle(0.0, math.inf, 0.0, 0.0, 0.0, IDEAL, True, True, "", 0.0, (0.0, 0.0),
                          0.0)
    lo, hi = sampling_delay_range(h, ordering) if h > 0 else (0.0, 0.0)
    mid = delay + 0.5 * (lo + hi)
    point = relay_cycle(q, v, R, tau, mid)
    method, exact = (EXACT, True) if h == 0.0 else (EXACT_SAMPLED, False)
    if point is None:
        return _invalid("no symmetric cycle of the relay loop found (docs/chattering.md, "
                        "\"Validity\")", method, exact)
    tol = 0.0
    prange = (point.period, point.period)
    if h > 0:
        ends = [relay_cycle(q, v, R, tau, delay + d) if delay + d > 0 or tau > 0 else None
                for d in (lo, hi)]
        lower = ends[0] or ContinuousCycle(0.0, 0.0, 0.0, 0.0)
        upper = ends[1]
        if upper is None:
            return _invalid("no symmetric cycle at the largest sampling delay", method, exact)
        prange = (lower.period, upper.period)
        # the bracket's width relative to the prediction decides validity; the tolerance is
        # the largest error a measurement inside it can have (relative to the measurement)
        width = max(max(abs(getattr(e, f) - getattr(point, f)) for e in (lower, upper))
                    / getattr(point, f) for f in ("period", "theta", "y", "sigma"))
        tol = _bracket_tolerance(point, (lower, upper))
    reasons = []
    if point.theta >= 0.5 * math.pi:
        reasons.append(f"the heading amplitude {point.theta:.3g} rad reaches pi/2: the cycle "
                       "leaves the invariant set S")
    if point.y > design.y_R_d * R:
        reasons.append(f"the lateral amplitude {point.y:.3g} m exceeds (y/R)_d R = "
                       f"{design.y_R_d * R:.3g} m: the cycle leaves S")
    if h > 0 and width > MAX_SAMPLING_TOLERANCE:
        reasons.append(f"sampling-dominated: the sampled relay's period is only bracketed in "
                       f"[{prange[0]:.3g}, {prange[1]:.3g}] s (relative width {width:.2g} > "
                       f"{MAX_SAMPLING_TOLERANCE:g}); the sampling, not the actuator, sets the "
                       "cycle")
    return LimitCycle(period=point.period, switching_rate=2.0 / point.period,
                      amplitude_theta_tilde=point.theta, amplitude_y_tilde=point.y,
                      amplitude_sigma=point.sigma, method=method, exact=exact,
                      valid=not reasons, reason="; ".join(reasons), tolerance=tol,
                      period_range=prange, effective_delay=mid,
                      sampled_periods=sampled_periods(prange, h))


def _bracket_tolerance(point, ends) -> float:
    """The largest relative error a measurement inside the bracket can have against the
    prediction ``point``, each quantity taken relative to the measurement, as the study
    compares: an amplitude a_m between the ends gives |a_p - a_m|/a_m <= max over the ends e
    of |a_p - a_e|/a_e (the error is largest at an end, the smallest end dividing); the
    switching rate 2/T gives |T_m - T_p|/T_p, largest at an end.  An end at 0 (no cycle at
    zero delay) leaves no finite bound: inf."""
    worst = max(abs(e.period - point.period) / point.period for e in ends)
    for f in ("theta", "y", "sigma"):
        for e in ends:
            a_e = getattr(e, f)
            if a_e <= 0.0:
                return math.inf
            worst = max(worst, abs(getattr(point, f) - a_e) / a_e)
    return worst


def sampled_periods(period_range: tuple[float, float], h: float) -> tuple[float, ...]:
    """The periods 2 n h inside the bracket ``period_range``: the sampled relay switches at
    communication points, so a symmetric cycle of it has a period of 2 n h, and the cycles
    that can coexist (the initial error picks one) are among these.  Which of them exist and
    are stable is not determined here (docs/chattering.md, "Sampling")."""
    lo, hi = period_range
    if not (h > 0 and math.isfinite(lo) and math.isfinite(hi)):
        return ()
    n0 = max(1, math.ceil(lo / (2 * h) - 1e-9))
    n1 = math.floor(hi / (2 * h) + 1e-9)
    return tuple(2 * n * h for n in range(n0, n1 + 1))


def predict_limit_cycle_df(design: DesignParameters, *, v: float, R: float, tau_omega: float,
                           delay_omega: float, h: float, ordering: str) -> LimitCycle:
    """The describing-function estimate of :func:`predict_limit_cycle`'s cycle (same
    arguments), with the sampling's mean delay (h/2, Jacobi 3h/2) added to the transport delay;
    approximate, for comparison (docs/chattering.md, "Describing function")."""
    _checked_inputs(design, v, R, tau_omega, delay_omega, h, ordering)
    lo, hi = sampling_delay_range(float(h), ordering) if h > 0 else (0.0, 0.0)
    mid = float(delay_omega) + 0.5 * (lo + hi)
    c = describing_function_cycle(design.q, float(v), float(R), float(tau_omega), mid)
    if c is None:
        return LimitCycle(0.0, math.inf, 0.0, 0.0, 0.0, IDEAL, True, True, "", 0.0, (0.0, 0.0),
                          0.0)
    return LimitCycle(c.period, 2.0 / c.period, c.theta, c.y, c.sigma, DESCRIBING_FUNCTION,
                      False, True, "", math.nan, (c.period, c.period), mid)


# --- inside the boundary layer (docs/chattering.md, "Inside the boundary layer") -------------
@dataclass(frozen=True)
class LayerCycle:
    """The cycle of the boundary-layer law (eq. 15-16) inside the layer with lag, delay and
    sampling, by harmonic balance (approximate): ``frequency`` [rad/s], ``switching_rate``
    [1/s] (sign changes of omega on a line, frequency/pi), the half peak-to-peak amplitudes
    ``amplitude_theta_tilde`` [rad], ``amplitude_y_tilde`` [m], ``amplitude_sigma``, and
    ``sigma_peak`` = sigma_offset + amplitude_sigma, where ``sigma_offset`` is the equilibrium
    of the layer on the arc considered (0 on a line).  ``holds``: sigma_peak < phi, the
    oscillation stays inside the layer (omega never saturates).  ``valid`` False with
    ``reason`` where the balance has no solution (the layer loop cannot settle inside)."""

    phi: float
    frequency: float
    switching_rate: float
    amplitude_theta_tilde: float
    amplitude_y_tilde: float
    amplitude_sigma: float
    sigma_offset: float
    sigma_peak: float
    holds: bool
    valid: bool
    reason: str = ""
    effective_delay: float = 0.0


#: describing-function gain of theta|theta|/2 for theta = Theta sin: (4/(3 pi)) Theta
_C_QUADRATIC = 4.0 / (3.0 * math.pi)

#: the relative error docs/chattering.md, "Inside the boundary layer" claims for (L1) inside
#: its validity range (Omega h << 1, the oscillation nearly sinusoidal)
LAYER_TOLERANCE = 0.05


def _sigma_peak_of_harmonics(k_y: float, theta: float) -> float:
    # max over a period of k_y cos(p) - (Theta^2/2) sin(p)|sin(p)|: the in-layer sigma with
    # y_tilde a quarter period behind theta_tilde (sigma = -(1-q) y/R - sign(theta)(1 - cos))
    p = np.linspace(0.0, 2.0 * math.pi, 4097)
    return float(np.max(np.abs(k_y * np.cos(p) - 0.5 * theta ** 2 * np.sin(p) * np.abs(np.sin(p)))))


def predict_layer_cycle(design: DesignParameters, *, v: float, R: float, tau_omega: float,
                        delay_omega: float, h: float, ordering: str, phi: float,
                        R_hat: float = math.inf, d1: float = 0.0, d2: float = 0.0) -> LayerCycle:
    """The cycle of the boundary-layer law inside the layer (docs/chattering.md, "Inside the
    boundary layer"): the layer loop linearised about its equilibrium is unstable with any lag
    or delay, and the (1 - cos) term of eq. (9), of describing-function gain (4/(3 pi)) Theta,
    damps it; harmonic balance gives frequency Omega and heading amplitude Theta from

        Omega^2 sqrt(1 + (tau Omega)^2) cos(psi) = omega_n^2,   psi = Omega D + atan(tau Omega),
        Theta = (1 + d1)(1 - q)(v/R) tan(psi) / ((4/(3 pi)) Omega),
        omega_n^2 = (1 + d1)(1 + d2)(1 - q)(v/R)^2/phi,

    with D the transport delay plus the sampling's mean delay (h/2 Gauss-Seidel, 3h/2 Jacobi).
    ``R_hat``, ``d1``, ``d2`` place the equilibrium (sigma_offset, :func:`sampling.layer_loop`);
    the oscillation itself is that of a line."""
    _checked_inputs(design, v, R, tau_omega, delay_omega, h, ordering)
    phi = float(phi)
    if not (math.isfinite(phi) and phi > 0):
        raise ValueError(f"phi = {phi!r} must be a finite number > 0 (eq. 16)")
    from .sampling import layer_loop

    tau = float(tau_omega)
    lo, hi = sampling_delay_range(float(h), ordering) if h > 0 else (0.0, 0.0)
    delay = float(delay_omega) + 0.5 * (lo + hi)
    M, one_q = v / R, 1.0 - design.q
    wn2 = (1.0 + d1) * (1.0 + d2) * one_q * M * M / phi
    try:
        offset = layer_loop(phi, replace_vehicle(design, v, R), R_hat, d1, d2).sigma_eq
    except ValueError as e:
        return LayerCycle(phi, *(math.nan,) * 5, math.nan, math.nan, False, False, str(e), delay)
    nan = math.nan
    if tau == 0.0 and delay == 0.0:  # no lag, no delay: the layer loop settles (no cycle)
        return LayerCycle(phi, 0.0, 0.0, 0.0, 0.0, 0.0, offset, offset, offset < phi, True, "",
                          0.0)

    def psi(w):
        return w * delay + math.atan(tau * w)

    def g(w):
        return w * w * math.hypot(1.0, tau * w) * math.cos(psi(w)) - wn2

    # psi rises from 0 to pi/2 at w_max; g(0) = g(w_max) = -omega_n^2 and the stable balance is
    # the lower root, below the maximum of g
    w_max = brentq(lambda w: psi(w) - 0.5 * math.pi, 0.0, 1e6 / (tau + delay) + 1.0,
                   xtol=1e-14, rtol=_SOLVE_RTOL)
    ws = np.linspace(0.0, w_max, 4001)[1:-1]
    gs = np.array([g(w) for w in ws])
    top = int(np.argmax(gs))
    if not gs[top] > 0:
        return LayerCycle(phi, nan, nan, nan, nan, nan, offset, nan, False, False,
                          "no harmonic balance inside the layer: the lag and delay leave the "
                          "layer loop no stable oscillation (the layer is left)", delay)
    w = brentq(g, 1e-12, ws[top], xtol=1e-14, rtol=_SOLVE_RTOL)
    theta = (1.0 + d1) * one_q * M * math.tan(psi(w)) / (_C_QUADRATIC * w)
    y = (1.0 + d1) * v * theta / w
    amp = _sigma_peak_of_harmonics(one_q * y / R, theta)
    peak = offset + amp
    reasons = []
    if not theta < 0.5 * math.pi:
        reasons.append(f"heading amplitude {theta:.3g} rad reaches pi/2")
    if lo < hi and w * hi > 1.0:
        reasons.append(f"Omega h = {w * h:.2g}: the sampling's mean delay h/2 is a "
                       "describing-function approximation only for Omega h << 1")
    return LayerCycle(phi, w, w / math.pi, theta, y, amp, offset, peak, peak < phi,
                      not reasons, "; ".join(reasons), delay)


def replace_vehicle(design: DesignParameters, v: float, R: float) -> DesignParameters:
    """``design`` on the vehicle (v, R) the prediction is for."""
    from dataclasses import replace

    return replace(design, v=float(v), R=float(R))
