"""The boundary-layer loop (eq. 15-16) linearised inside the layer and sampled at h.

This is the design-side answer to "which communication step h does a boundary layer phi
tolerate?" (docs/design.md, "Studies: onset prediction").  It is linear analysis with
python-control; the co-simulation studies (:mod:`cosim.studies`) measure the same onset on the FMUs.

Linearisation (derived from eq. (6), (9), (15)-(16))
----------------------------------------------------
Inside the layer, |sigma| < phi, the law is ``sgn*omega = (v/(R phi)) sigma`` with
eq. (9) ``sigma = -(1-q) y_tilde/R - sign(theta_tilde)(1 - cos theta_tilde)``.  About the
equilibrium (y_eq, theta = 0) of a path segment of radius |R_hat| (R_hat = inf on lines):

- ``sign(theta)(1 - cos theta) ~ theta |theta| / 2`` is of **second order**: its derivative
  ``sin|theta|`` vanishes at theta = 0.  It does not enter the linear loop at all.
- what remains is ``sigma ~ -(1-q) y/R`` and, with u = sgn*omega and eq. (6),

      y'     = v (1+d1) theta
      theta' = -(1+d1) v / (|R_hat| - y_eq)^2 * y + (1+d2) u,      u = -K y,
      K      = v (1-q) / (R^2 phi),

  an **undamped oscillator**: poles +-j omega_n with
  ``omega_n^2 = v(1+d1) [(1+d1) v/(|R_hat| - y_eq)^2 + (1+d2) K]``.  The continuous-time
  linear loop is only marginally stable; all the damping inside the layer comes from the
  second-order term ``-(1+d2)(v/(R phi)) theta|theta|/2``, a quadratic damper.
- sampled with a zero-order hold at h, the loop is **unstable for every h > 0**: for the
  Gauss-Seidel ordering (no delay) on a line the closed-loop matrix has determinant
  ``1 + (omega_n h)^2 / 2 > 1``; Jacobi (one step of delay) is worse.  So no h "keeps the
  poles inside the unit circle"; the sampled loop settles on a limit cycle instead.

Limit cycle and onset
---------------------
Averaging over one oscillation (amplitude Theta in theta_tilde): the sampled linear loop grows
at ``alpha = ln|z_max| / h`` (z_max the dominant discrete pole); the quadratic damper removes
``dTheta/dt = -(4/(3 pi)) c Theta^2`` with ``c = (1+d2) v/(2 R phi)`` (the mean of |sin|^3 is
4/(3 pi)).  The balance gives the ultimate amplitude

    Theta* = 3 pi alpha / (4 c),    Y* = v (1+d1) Theta* / omega_d,
    sigma amplitude = (1-q) Y*/R + Theta*^2/2,

with omega_d = arg(z_max)/h.  For small h (Gauss-Seidel, alpha ~ omega_n^2 h/4) this is
``Theta* ~ (3 pi/8)(1-q)(v/R) h``, independent of phi.  On an arc the loop oscillates about
``sigma_eq = phi R (1+d1) / ((1+d2)(|R_hat| - y_eq))`` (the turn rate the arc needs), so the
sampled loop **cannot settle inside the layer** once ``sigma_eq + sigma amplitude >= phi``:
the predicted onset of sampling-induced chattering, :func:`predicted_onset_step`.  The worst
case takes the tightest arc of the path and the worst constant disturbance
d1 = +d1_bar, d2 = -d2_bar (largest offset).  Transients (e.g. at curvature jumps) are not
part of this prediction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import brentq

from .design import DesignParameters

__all__ = [
    "LayerLoop",
    "layer_loop",
    "sampled_layer_loop",
    "discrete_poles",
    "limit_cycle",
    "LimitCycle",
    "predicted_onset_step",
    "ORDERINGS",
]

ORDERINGS = ("gauss-seidel", "jacobi")

_MAX_ONSET_SEARCH = 1e6  # s: an onset beyond this is reported as inf ("never")


@dataclass(frozen=True)
class LayerLoop:
    """The boundary-layer loop linearised about its equilibrium on one path segment.

    ``plant`` is the transverse dynamics eq. (6) linearised about (y_eq, 0): states
    (y_tilde, theta_tilde), input u = sgn*omega [rad/s], outputs both states.  ``K`` is the
    1x2 state-feedback gain of the linearised law (u = -K x; its theta entry is 0 because the
    (1 - cos) term of eq. (9) is of second order).  ``sigma_eq`` is the sliding variable at
    the equilibrium (0 on lines), ``y_eq`` the lateral offset there.
    """

    plant: control.StateSpace
    K: np.ndarray
    omega_n: float
    sigma_eq: float
    y_eq: float
    damping_c: float
    phi: float
    design: DesignParameters
    R_hat: float
    d1: float
    d2: float

    @property
    def closed_loop(self) -> control.StateSpace:
        """Continuous-time linear closed loop (poles +-j omega_n: undamped)."""
        return control.feedback(self.plant, self.K)


def _equilibrium_sigma(phi: float, R: float, q: float, R_hat: float, d1: float, d2: float) -> float:
    """sigma_eq > 0 solving sat = sigma/phi: (1+d2)(v/R)(sigma/phi) = (1+d1) v/(|R_hat| - y_eq),
    y_eq = -R sigma/(1-q) (a quadratic in sigma; positive root)."""
    if math.isinf(R_hat):
        return 0.0
    a = (1 + d2) * R / (1 - q)
    b = (1 + d2) * R_hat
    c = -phi * R * (1 + d1)
    return (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)


def layer_loop(phi: float, design: DesignParameters | None = None, R_hat: float = math.inf,
               d1: float = 0.0, d2: float = 0.0) -> LayerLoop:
    """Linearise the boundary-layer loop (eq. 6, 9, 15-16) inside the layer on a segment of
    radius |R_hat| (``math.inf`` for a line) under constant disturbances d1, d2 (eq. 1).

    Raises ValueError for phi <= 0 (the sign law has no linearisation) or when the arc needs
    a turn rate the layer cannot give (sigma_eq >= phi).
    """
    d = design or DesignParameters()
    phi = float(phi)
    if not (math.isfinite(phi) and phi > 0):
        raise ValueError(f"the layer linearisation needs a boundary layer phi > 0, got {phi!r}")
    if not abs(d1) < 1 or not abs(d2) < 1:
        raise ValueError(f"disturbances must satisfy |d1|, |d2| < 1 (eq. 1), got {d1!r}, {d2!r}")
    R_hat = abs(float(R_hat))
    R, v, q = d.R, d.v, d.q
    sigma_eq = _equilibrium_sigma(phi, R, q, R_hat, d1, d2)
    if not sigma_eq < phi:
        raise ValueError(
            f"no equilibrium inside the layer: an arc of radius {R_hat:g} m needs "
            f"sigma = {sigma_eq:.4g} >= phi = {phi:g} (the turn rate exceeds (1+d2) v/R)")
    y_eq = -R * sigma_eq / (1 - q)
    a = v * (1 + d1)
    b_curv = 0.0 if math.isinf(R_hat) else (1 + d1) * v / (R_hat - y_eq) ** 2
    plant = control.ss([[0.0, a], [-b_curv, 0.0]], [[0.0], [1.0 + d2]], np.eye(2),
                       np.zeros((2, 1)), inputs=["u"], outputs=["y_tilde", "theta_tilde"],
                       states=["y_tilde", "theta_tilde"], name="transverse")
    K = np.array([[v * (1 - q) / (R * R * phi), 0.0]])
    omega_n = math.sqrt(a * (b_curv + (1 + d2) * K[0, 0]))
    return LayerLoop(plant=plant, K=K, omega_n=omega_n, sigma_eq=sigma_eq, y_eq=y_eq,
                     damping_c=(1 + d2) * v / (2 * R * phi), phi=phi, design=d, R_hat=R_hat,
                     d1=d1, d2=d2)


def sampled_layer_loop(loop: LayerLoop, h: float, ordering: str = "gauss-seidel") -> control.StateSpace:
    """The linear layer loop with the plant discretised by a zero-order hold at h
    (``control.c2d``) and the controller sampled at the communication points.

    Gauss-Seidel: u_k = -K x_k (no delay).  Jacobi: u_k = -K x_(k-1) (one step of delay,
    a discrete controller state holding the previous sample), as in :mod:`cosim.engine.master`.
    """
    h = float(h)
    if not (math.isfinite(h) and h > 0):
        raise ValueError(f"h must be a finite number > 0, got {h!r}")
    plant_d = control.c2d(loop.plant, h, "zoh")
    if ordering == "gauss-seidel":
        return control.feedback(plant_d, loop.K)
    if ordering == "jacobi":
        delayed_gain = control.ss([[0.0]], loop.K, [[1.0]], [[0.0, 0.0]], h)
        return control.feedback(plant_d, delayed_gain)
    raise ValueError(f"unknown ordering {ordering!r}; choose one of {', '.join(ORDERINGS)}")


def discrete_poles(loop: LayerLoop, h: float, ordering: str = "gauss-seidel") -> np.ndarray:
    """Poles of :func:`sampled_layer_loop`; their largest modulus exceeds 1 for every h > 0."""
    return np.asarray(sampled_layer_loop(loop, h, ordering).poles())


@dataclass(frozen=True)
class LimitCycle:
    """Averaged limit cycle of the sampled layer loop at step h (module docstring)."""

    h: float
    growth_rate: float      # alpha = ln|z_max|/h [1/s]
    omega_d: float          # arg(z_max)/h [rad/s]
    theta_amplitude: float  # Theta* [rad]
    y_amplitude: float      # Y* [m]
    sigma_amplitude: float
    sigma_peak: float       # sigma_eq + sigma_amplitude


def limit_cycle(loop: LayerLoop, h: float, ordering: str = "gauss-seidel") -> LimitCycle:
    """Balance of the sampled loop's growth (discrete poles) against the quadratic damping of
    the (1 - cos) term: Theta* = 3 pi alpha / (4 c) and the resulting sigma peak."""
    z = discrete_poles(loop, h, ordering)
    zmax = z[np.argmax(np.abs(z))]
    alpha = math.log(abs(zmax)) / h
    omega_d = abs(math.atan2(zmax.imag, zmax.real)) / h
    theta_amp = 3 * math.pi * max(alpha, 0.0) / (4 * loop.damping_c)
    d = loop.design
    y_amp = d.v * (1 + loop.d1) * theta_amp / omega_d if omega_d > 0 else math.inf
    sigma_amp = (1 - d.q) * y_amp / d.R + 0.5 * theta_amp ** 2
    return LimitCycle(h=float(h), growth_rate=alpha, omega_d=omega_d, theta_amplitude=theta_amp,
                      y_amplitude=y_amp, sigma_amplitude=sigma_amp,
                      sigma_peak=loop.sigma_eq + sigma_amp)


def predicted_onset_step(phi: float, design: DesignParameters | None = None,
                         ordering: str = "gauss-seidel", R_hat: float = math.inf,
                         d1: float | None = None, d2: float | None = None) -> float:
    """Step size h above which the sampled boundary-layer loop cannot settle inside the
    layer: the h where sigma_eq + sigma amplitude of :func:`limit_cycle` reaches phi.

    Defaults are the worst case of Theorem 1's disturbance class for the offset, the constant
    d1 = +d1_bar, d2 = -d2_bar; pass ``R_hat`` = the path's smallest radius (``Path.min_radius``,
    inf for a straight path).
    """
    d = design or DesignParameters()
    d1 = d.d1_bar if d1 is None else float(d1)
    d2 = -d.d2_bar if d2 is None else float(d2)
    loop = layer_loop(phi, d, R_hat, d1, d2)

    def excess(log_h: float) -> float:
        return limit_cycle(loop, math.exp(log_h), ordering).sigma_peak - loop.phi

    # Bracket from a step far below the loop's time constant upwards.
    lo = math.log(1e-6 / loop.omega_n)
    hi = math.log(1.0 / loop.omega_n)
    while excess(hi) < 0:
        lo, hi = hi, hi + math.log(2.0)
        if hi > math.log(_MAX_ONSET_SEARCH):
            return math.inf
    if excess(lo) >= 0:  # cannot happen with sigma_eq < phi, kept as a guard
        return math.exp(lo)
    # xtol on log h: h to a relative 1e-6, far below the analysis' own accuracy
    return math.exp(brentq(excess, lo, hi, xtol=1e-6))
