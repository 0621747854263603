"""The geometric path-tracking laws an engineer picks instead of the iSM (docs/rivals.md):
pure pursuit (Coulter 1992), Stanley (Hoffmann et al. 2007) and rear-wheel feedback (Samson
1992), and the outputs of their FMUs.  The Python reference of fmu_src/lib/geometric_laws.c;
the operation order follows the C so the two agree to rounding.

Every law works on the unsigned path-frame errors at the nearest point of eq. (4):
``e_y = sgn y_tilde`` (positive to the left of the path), ``e_psi = sgn theta_tilde`` and the
signed curvature ``kappa = 1/Rhat``.  Each gives an unlimited turn rate ``omega_law``; the FMU
outputs ``omega = clamp(omega_law, -v/R, v/R)`` (eq. 2, :func:`plant_models.dubins.saturate`)
and ``saturated`` when the two differ.  None of these laws has a guarantee under the turn-rate
limit or the disturbances d1, d2 of eq. (1); rear-wheel feedback is Lyapunov-stable without
them.
"""

from __future__ import annotations

import math

from plant_models.dubins import saturate

from .paths import Path, PathTracker, frenet_state

__all__ = ["PURE_PURSUIT_MIN_D2", "REAR_WHEEL_MIN_DENOMINATOR", "path_frame_error",
           "pure_pursuit_omega", "stanley_delta", "rear_wheel_omega", "pure_pursuit_outputs",
           "stanley_outputs", "rear_wheel_outputs", "limited_outputs", "path_outputs"]

#: Below this squared distance [m^2] the target is at the vehicle: the law steers straight.
PURE_PURSUIT_MIN_D2 = 1e-18
#: Smallest 1 - kappa e_y of the rear-wheel feed-forward (singular at the centre of curvature).
REAR_WHEEL_MIN_DENOMINATOR = 1e-3


def _geometry(path) -> Path:
    return path.path if isinstance(path, PathTracker) else path


def path_frame_error(f) -> tuple[float, float, float]:
    """(e_y, e_psi, kappa) of a :class:`~ism_controller.path_follower.FrenetState`."""
    return f.sgn * f.y_tilde, f.sgn * f.theta_tilde, f.projection.kappa


def pure_pursuit_omega(path: Path, s_hat, x, y, theta, v, distance):
    """omega = v 2 y_b/d^2 towards the path point at s_hat + distance; returns
    (omega, target_x, target_y)."""
    tx, ty, _, _ = path.evaluate(s_hat + distance)
    dx = tx - x
    dy = ty - y
    y_b = -math.sin(theta) * dx + math.cos(theta) * dy
    d2 = dx * dx + dy * dy
    curvature = 2.0 * y_b / d2 if d2 > PURE_PURSUIT_MIN_D2 else 0.0
    return v * curvature, tx, ty


def stanley_delta(e_y, e_psi, v, k, k_soft):
    """Stanley's steering angle delta = -(e_psi + atan2(k e_y, k_soft + v))."""
    return -(e_psi + math.atan2(k * e_y, k_soft + v))


def rear_wheel_omega(e_y, e_psi, kappa, v, k_e, k_psi):
    """omega = v kappa cos(e_psi)/(1 - kappa e_y) - k_psi |v| e_psi - k_e v (sin e_psi/e_psi) e_y."""
    denominator = max(1.0 - kappa * e_y, REAR_WHEEL_MIN_DENOMINATOR)
    sinc = 1.0 if e_psi == 0.0 else math.sin(e_psi) / e_psi
    return v * kappa * math.cos(e_psi) / denominator - k_psi * abs(v) * e_psi - k_e * v * sinc * e_y


def path_outputs(f) -> dict:
    """The path outputs every path-following controller FMU shares."""
    return {"y_tilde": f.y_tilde, "theta_tilde": f.theta_tilde, "s": f.s,
            "path_done": f.path_done, "path_length": float(f.path.length), "laps": int(f.laps)}


def limited_outputs(omega_law, v, R) -> dict:
    """omega_law limited as the plant limits it (eq. 2), with the flag ``saturated``."""
    omega, v_cmd = saturate(omega_law, v, R, v)
    return {"omega": omega, "v_cmd": v_cmd, "omega_law": omega_law,
            "saturated": omega != omega_law}


def pure_pursuit_outputs(x, y, theta, path, R=0.8, v=0.8, lookahead=0.6,
                         lookahead_gain=0.0) -> dict:
    """PurePursuitController: L_d = lookahead + lookahead_gain v along the path from s_hat."""
    f = frenet_state(path, x, y, theta)
    distance = lookahead + lookahead_gain * v
    omega_law, tx, ty = pure_pursuit_omega(_geometry(path), f.s, x, y, theta, v, distance)
    return {**limited_outputs(omega_law, v, R), "lookahead_distance": distance,
            "target_x": tx, "target_y": ty, **path_outputs(f)}


def stanley_outputs(x, y, theta, path, R=0.8, v=0.8, k=2.0, k_soft=0.1, wheelbase=0.5) -> dict:
    """StanleyController: delta limited to atan(L/R), omega = v tan(delta)/L."""
    f = frenet_state(path, x, y, theta)
    e_y, e_psi, _ = path_frame_error(f)
    delta_law = stanley_delta(e_y, e_psi, v, k, k_soft)
    delta_max = math.atan(wheelbase / R)
    delta = min(max(delta_law, -delta_max), delta_max)
    if abs(delta_law) < 0.5 * math.pi - 1e-9:
        omega_law = v * math.tan(delta_law) / wheelbase
    else:
        omega_law = math.copysign(1.0, delta_law) * v / R
    return {"omega": v * math.tan(delta) / wheelbase, "v_cmd": float(v), "omega_law": omega_law,
            "saturated": delta != delta_law, "delta_law": delta_law, **path_outputs(f)}


def rear_wheel_outputs(x, y, theta, path, R=0.8, v=0.8, k_e=3.5, k_psi=3.4) -> dict:
    """RearWheelFeedbackController."""
    f = frenet_state(path, x, y, theta)
    e_y, e_psi, kappa = path_frame_error(f)
    return {**limited_outputs(rear_wheel_omega(e_y, e_psi, kappa, v, k_e, k_psi), v, R),
            **path_outputs(f)}
