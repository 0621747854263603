"""Reference model of the uncertain Dubins vehicle, eq. (1), with the actuator
limits of the DubinsPlant FMU (forward speed 0 <= v <= v_max, curvature limit
|omega| <= v/R of eq. 2) and its actuator dynamics (a transport delay and a
first-order lag on the turn rate, in front of the limit).

``step_reference`` is the high-accuracy yardstick for the FMU's fixed-step RK4:
it integrates one communication step with scipy's DOP853 at tight tolerances,
restarting at every disturbance discontinuity so the integrator never steps
across a jump.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.integrate import solve_ivp



def saturate(omega: float, v: float, R: float, v_max: float) -> tuple[float, float]:
    """Actuator limits: v_applied = clamp(v, 0, v_max), then
    omega_applied = clamp(omega, -v_applied/R, v_applied/R) (eq. 2).

    Returns ``(omega_applied, v_applied)``.
    """
    v_a = min(max(float(v), 0.0), float(v_max))
    w_max = v_a / R
    w_a = min(max(float(omega), -w_max), w_max)
    return (w_a, v_a)


def rhs(t: float, state: Sequence[float], omega_a: float, v_a: float, disturbance) -> np.ndarray:
    """Right-hand side of eq. (1) for state (x, y, theta) with applied inputs;
    ``disturbance`` has ``value(t) -> (d1, d2)`` or is None (d = 0).

    Parameters
    ----------
    t : float
        Time [s].
    state : sequence of float
        (x, y, theta).
    omega_a, v_a : float
        Applied turn rate [rad/s] and speed [m/s].
    disturbance : Disturbance or None
        The disturbance profile.

    Returns
    -------
    numpy.ndarray
        d(x, y, theta)/dt.
    """
    d1, d2 = (0.0, 0.0) if disturbance is None else disturbance.value(t)
    th = state[2]
    speed = (1.0 + d1) * v_a
    return np.array([math.cos(th) * speed, math.sin(th) * speed, (1.0 + d2) * omega_a])


class _Held:
    """A disturbance frozen at one value over an integration piece."""

    def __init__(self, d: tuple[float, float]):
        self.d = d

    def value(self, t: float) -> tuple[float, float]:
        return self.d


def step_reference(state: Sequence[float], t: float, h: float, omega: float, v: float, R: float,
                   v_max: float, disturbance=None, rtol: float = 1e-12,
                   atol: float = 1e-12) -> np.ndarray:
    """Integrate eq. (1) over [t, t+h] with the inputs held (zero-order hold over
    the communication step) and saturated by :func:`saturate`.

    The interval is split at ``disturbance.discontinuities(t, t+h)``.  For
    piecewise-constant disturbances (telegraph, constant, none) the value is taken
    at each piece's midpoint, so a DOP853 stage evaluated exactly on a switch
    instant cannot pick up the next level; this matches the FMU's rule.
    Returns the new state as a float array (x, y, theta).

    Parameters
    ----------
    state : sequence of float
        (x, y, theta) at ``t``.
    t, h : float
        Start time and communication step [s].
    omega, v : float
        Commanded turn rate [rad/s] and speed [m/s], held over the step.
    R, v_max : float
        The actuator limits of eq. (2).
    disturbance : Disturbance, optional
        The disturbance profile (None: d = 0).
    rtol, atol : float
        DOP853 tolerances.

    Returns
    -------
    numpy.ndarray
        (x, y, theta) at ``t + h``.
    """
    if h < 0:
        raise ValueError(f"step h = {h!r} must be >= 0")
    y0 = np.asarray(state, dtype=float).copy()
    if y0.shape != (3,):
        raise ValueError("state must be (x, y, theta)")
    if h == 0:
        return y0
    w_a, v_a = saturate(omega, v, R, v_max)
    return _integrate(rhs, y0, t, t + h, (w_a, v_a), disturbance, rtol, atol)


def _integrate(fun, y0: np.ndarray, t0: float, t1: float, args: tuple, disturbance,
               rtol: float, atol: float) -> np.ndarray:
    """DOP853 of ``fun(t, y, *args, disturbance)`` over [t0, t1], restarted at every
    discontinuity of the disturbance; a piecewise-constant one is held at each piece's
    midpoint (the FMU's rule, :func:`step_reference`)."""
    cuts = [] if disturbance is None else list(disturbance.discontinuities(t0, t1))
    edges = [t0] + [c for c in cuts if t0 < c < t1] + [t1]
    held = disturbance is not None and getattr(disturbance, "piecewise_constant", False)
    for a, b in zip(edges[:-1], edges[1:]):
        if b <= a:
            continue
        dist = _Held(disturbance.value(0.5 * (a + b))) if held else disturbance
        sol = solve_ivp(fun, (a, b), y0, method="DOP853", rtol=rtol, atol=atol,
                        args=(*args, dist))
        if not sol.success:  # pragma: no cover - DOP853 on a smooth ODE
            raise RuntimeError(f"reference integration failed on [{a}, {b}]: {sol.message}")
        y0 = sol.y[:, -1]
    return y0


def _rhs_lagged(t, state, u, v_a, R, tau, disturbance):
    d1, d2 = (0.0, 0.0) if disturbance is None else disturbance.value(t)
    th, w = state[2], state[3]
    w_max = v_a / R
    speed = (1.0 + d1) * v_a
    return np.array([math.cos(th) * speed, math.sin(th) * speed,
                     (1.0 + d2) * min(max(w, -w_max), w_max), (u - w) / tau])


def step_reference_actuated(state: Sequence[float], t: float, h: float,
                            omega_pieces: Sequence[tuple[float, float, float]], v: float,
                            R: float, v_max: float, tau_omega: float, disturbance=None,
                            rtol: float = 1e-12, atol: float = 1e-12) -> np.ndarray:
    """Integrate eq. (1) over [t, t+h] with the turn rate behind a first-order lag of time
    constant ``tau_omega`` (0: none), the limit of eq. (2) applied to the lag's output:
    theta' = (1 + d2) clamp(w, -v_a/R, v_a/R), w' = (u - w)/tau_omega, u the delayed command
    given as ``omega_pieces`` (a, b, u) covering [t, t+h] (:meth:`plant_models.actuator.DelayLine.pieces`).

    ``state`` is (x, y, theta, w); DOP853 integrates the lag as an ODE (the FMU solves it
    exactly), restarting at each piece and each disturbance discontinuity, which is held at
    its midpoint as in :func:`step_reference`. Returns the new (x, y, theta, w)."""
    y0 = np.asarray(state, dtype=float).copy()
    if y0.shape != (4,):
        raise ValueError("state must be (x, y, theta, omega_lag)")
    _, v_a = saturate(0.0, v, R, v_max)
    for a0, b0, u in omega_pieces:
        if tau_omega == 0.0:
            y0[3] = u
            y0[:3] = step_reference(y0[:3], a0, b0 - a0, u, v, R, v_max, disturbance, rtol=rtol,
                                    atol=atol)
        else:
            y0 = _integrate(_rhs_lagged, y0, a0, b0, (u, v_a, R, tau_omega), disturbance,
                            rtol, atol)
    return y0
