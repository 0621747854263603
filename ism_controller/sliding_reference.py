"""The sign law eq. (8)-(9) in continuous time on a straight line, as a Filippov solution, and
the counterexample to Theorem 1 as the paper states it (docs/design.md, "Theorem 1: the
missing condition q >= p").

On a straight line the Frenet errors of eq. (4) are the plant's own lateral offset and heading,
and eq. (1) with a constant disturbance (d1, d2) reads

    y_tilde' = v (1 + d1) sin(theta_tilde),    theta_tilde' = (1 + d2) omega,

with omega = sign(sigma) v/R of eq. (8).  Off sigma = 0 the law is a constant turn rate, so
the solution is classical; on sigma = 0 both neighbouring fields point into the surface for
every design of eq. (18) (sigma' has the sign of -sigma on either side when
(1 - q)(1 + d1) < 1 + d2), and Filippov's solution slides along it with the equivalent
control, the turn rate that keeps sigma' = 0:

    omega_eq = -sign(theta_tilde) (1 - q)(1 + d1)/(1 + d2) v/R,

which reaches the origin in finite time.  This is the reference in which the counterexample
is shown, so that nobody mistakes an exit from S for a sampling effect.  It is written here
with scipy's event-locating integrator because no library integrates a Filippov system; the
boundary-layer law, which has classical solutions, has its reference in cosim.experiments.reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.integrate import solve_ivp

from .control_law import sigma as sigma_law
from .design import DesignParameters
from .invariant_set import gamma2, in_S

__all__ = ["SignLawRun", "sign_law_on_a_line", "corner_start", "DISTURBANCE_CORNERS",
           "counterexample_runs", "COUNTEREXAMPLE"]

#: the counterexample's design: the paper's vehicle and bounds with p = 0.5 > q = 0.3
COUNTEREXAMPLE = DesignParameters(p=0.5, q=0.3, allow_q_below_p=True)

RTOL = 1e-11
ATOL = 1e-13


@dataclass
class SignLawRun:
    """One Filippov solution: the errors on a time grid and the instants the phases began."""

    time: np.ndarray
    y_tilde: np.ndarray
    theta_tilde: np.ndarray
    d: tuple[float, float]
    #: "reaching" (omega = +-v/R), "sliding" (omega_eq on sigma = 0), "origin" (at rest)
    phases: list[tuple[float, str]]

    def in_S(self, design: DesignParameters) -> np.ndarray:
        return np.asarray(in_S(self.y_tilde, self.theta_tilde, design.R, design.p, design.y_R_d))

    def gamma2(self, design: DesignParameters) -> np.ndarray:
        return np.asarray(gamma2(self.y_tilde, self.theta_tilde, design.R, design.p, design.y_R_d))


def _sigma(state, design: DesignParameters) -> float:
    return float(sigma_law(state[0], state[1], design.R, design.q))


def sign_law_on_a_line(y_tilde0: float, theta_tilde0: float, design: DesignParameters,
                       d: tuple[float, float] = (0.0, 0.0), t_end: float = 10.0,
                       n_points: int = 2001) -> SignLawRun:
    """The Filippov solution of the sign law from (y_tilde0, theta_tilde0) on a straight line
    under the constant disturbance ``d`` = (d1, d2), sampled on ``n_points`` instants of
    [0, t_end] (module docstring)."""
    d1, d2 = map(float, d)
    if not (abs(d1) < 1 and abs(d2) < 1):
        raise ValueError(f"d = {d!r}: each |d_i| must be < 1 (eq. 1)")
    R, v, q = design.R, design.v, design.q
    if not (1 - q) * (1 + d1) < 1 + d2:
        raise ValueError("(1 - q)(1 + d1) >= 1 + d2: no sliding motion on sigma = 0 "
                         "(q below eq. 18's range for this disturbance)")
    grid = np.linspace(0.0, t_end, n_points)
    y = np.full(n_points, math.nan)
    th = np.full(n_points, math.nan)
    t, state, phases = 0.0, np.array([y_tilde0, theta_tilde0], dtype=float), []
    phase = "origin" if not state.any() else ("sliding" if _sigma(state, design) == 0 else "reaching")
    while t < t_end:
        phases.append((t, phase))
        if phase == "origin":
            y[grid >= t], th[grid >= t] = 0.0, 0.0
            break
        if phase == "reaching":
            omega = math.copysign(v / R, _sigma(state, design))

            def rhs(t_, x, omega=omega):
                return np.array([v * (1 + d1) * math.sin(x[1]), (1 + d2) * omega])

            def event(t_, x):
                return _sigma(x, design)
        else:
            gain = (1 - q) * (1 + d1) / (1 + d2) * v / R

            def rhs(t_, x, gain=gain):
                return np.array([v * (1 + d1) * math.sin(x[1]), -(1 + d2) * math.copysign(gain, x[1])])

            def event(t_, x):
                return x[1]
        event.terminal = True
        sol = solve_ivp(rhs, (t, t_end), state, method="DOP853", rtol=RTOL, atol=ATOL,
                        events=(event,), dense_output=True)
        if not sol.success:  # pragma: no cover - a smooth ODE on each piece
            raise RuntimeError(f"sign-law reference failed at t = {t}: {sol.message}")
        t_next = float(sol.t[-1])
        sel = (grid >= t) & (grid <= t_next)
        if sel.any():
            y[sel], th[sel] = sol.sol(grid[sel])
        state = sol.y[:, -1].copy()
        if phase == "reaching":
            # sigma = 0 located to the integrator's tolerance: put the state on the surface,
            # y_tilde from eq. (9); the sliding phase keeps sigma' = 0 exactly
            state[0] = -R * math.copysign(1.0 - math.cos(state[1]), state[1]) / (1 - q)
            phase = "sliding"
        else:
            state, phase = np.zeros(2), "origin"  # theta_tilde = 0 on sigma = 0 is the origin
        t = t_next
    return SignLawRun(time=grid, y_tilde=y, theta_tilde=th, d=(d1, d2), phases=phases)


#: the four constant disturbances at the corners of the box |d1| <= d1_bar, |d2| <= d2_bar
DISTURBANCE_CORNERS = ((1, 1), (1, -1), (-1, 1), (-1, -1))


def corner_start(design: DesignParameters, inset_y: float = 0.02,
                 inset_gamma: float = 0.002) -> tuple[float, float]:
    """A start inside S next to the corner of Boundary 4 (Gamma2 = 0, theta_tilde < 0) with
    L2 = 0: y_tilde/R = (y/R)_d - inset_y and Gamma2 = inset_gamma."""
    u = design.y_R_d - inset_y
    c = 1.0 - 0.5 * ((1 - design.p) * (design.y_R_d + u) - inset_gamma)
    return u * design.R, -math.acos(c)


def counterexample_runs(design: DesignParameters, t_end: float = 10.0
                        ) -> dict[str, dict[tuple[float, float], SignLawRun]]:
    """From :func:`corner_start`, the sign law with the design's q and with q = p, under no
    disturbance and under each corner of the design's disturbance box: ``{"q": {d: run},
    "q = p": {d: run}}``."""
    y0, th0 = corner_start(design)
    ds = [(0.0, 0.0)] + [(a * design.d1_bar, b * design.d2_bar) for a, b in DISTURBANCE_CORNERS]
    out = {}
    for label, dq in (("q", design), ("q = p", replace(design, q=design.p))):
        out[label] = {d: sign_law_on_a_line(y0, th0, dq, d, t_end) for d in ds}
    return out
