"""LQR on the path-frame error model (docs/rivals.md, "LQR"), the Python reference of
fmu_src/lib/lqr_law.c and of the LqrController FMU.

The errors x = (e_y, e_psi) (:mod:`ism_controller.geometric_laws`) linearised at the nearest
point's curvature kappa:

    e_y'   = v e_psi
    e_psi' = u - v kappa^2 e_y,        omega = v kappa(s_hat + v t_preview) + u,

A = [[0, v], [-v kappa^2, 0]], B = [0, 1]^T, cost int x' diag(q_y, q_psi) x + r_u u^2 dt.  The
FMU solves the Riccati equation in closed form (:func:`lqr_gains`) for every segment's
curvature, so it needs neither a solver nor Python where it is imported; :func:`lqr_gains_control`
is the same design by ``control.lqr``, which the tests hold the closed form to.  LQR is optimal
for the linear model: nothing is guaranteed once |omega| <= v/R limits u or d1, d2 act.
"""

from __future__ import annotations

import math

import numpy as np

from .geometric_laws import limited_outputs, path_frame_error, path_outputs
from .paths import PathTracker, frenet_state

__all__ = ["error_model", "lqr_gains", "lqr_gains_control", "lqr_outputs"]


def error_model(v: float, kappa: float) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the path-frame error model at speed v and curvature kappa."""
    return np.array([[0.0, v], [-v * kappa * kappa, 0.0]]), np.array([[0.0], [1.0]])


def lqr_gains(v, kappa, q_y, q_psi, r_u) -> tuple[float, float]:
    """(k_y, k_psi) from the closed form of fmu_src/lib/lqr_law.h, in the C's operation order."""
    a = r_u * v * kappa * kappa
    p2 = r_u * q_y / (a + math.sqrt(a * a + r_u * q_y))
    p3 = math.sqrt(r_u * (q_psi + 2.0 * v * p2))
    return p2 / r_u, p3 / r_u


def lqr_gains_control(v, kappa, q_y, q_psi, r_u) -> tuple[float, float]:
    """(k_y, k_psi) by python-control's ``lqr`` (SciPy's Riccati solver)."""
    import control

    A, B = error_model(v, kappa)
    K, _, _ = control.lqr(A, B, np.diag([q_y, q_psi]), np.array([[r_u]]))
    return float(K[0, 0]), float(K[0, 1])


def lqr_outputs(x, y, theta, path, R=0.8, v=0.8, q_y=2500.0, q_psi=820.7011375,
                r_u=2.7777777777777777, t_preview=0.0) -> dict:
    """LqrController: every output of the FMU."""
    f = frenet_state(path, x, y, theta)
    e_y, e_psi, kappa = path_frame_error(f)
    k_y, k_psi = lqr_gains(v, kappa, q_y, q_psi, r_u)
    geometry = path.path if isinstance(path, PathTracker) else path
    omega_ff = v * geometry.evaluate(f.s + v * t_preview)[3]
    omega_law = omega_ff - (k_y * e_y + k_psi * e_psi)
    return {**limited_outputs(omega_law, v, R), "k_y": k_y, "k_psi": k_psi, "omega_ff": omega_ff,
            **path_outputs(f)}
