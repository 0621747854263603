"""The invariant sliding-mode (iSM) path-tracking law, eq. (8)-(9), with the
optional boundary layer of eq. (15)-(16).

This is the Python reference of fmu_src/lib/control_law.c, which the IsmController and
BalluchiController FMUs run: the operation order of each formula follows docs/design.md,
"Sliding variable and law".  Balluchi et al. (1996) is
the special case q = 0.
"""

from __future__ import annotations

import math

import numpy as np

from .invariant_set import in_S as _in_S
from .paths import Path, frenet_state


def _sign(x):
    if np.ndim(x) == 0:
        x = float(x)
        return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)
    return np.sign(np.asarray(x, dtype=float))


def sigma(y_tilde, theta_tilde, R, q):
    """Sliding variable, eq. (9):
    sigma = -y_tilde (1-q)/R - sign(theta_tilde)(1 - cos theta_tilde)."""
    if np.ndim(y_tilde) == 0 and np.ndim(theta_tilde) == 0:
        y = float(y_tilde)
        th = float(theta_tilde)
        return -y * (1 - q) / R - _sign(th) * (1 - math.cos(th))
    y = np.asarray(y_tilde, dtype=float)
    th = np.asarray(theta_tilde, dtype=float)
    return -y * (1 - q) / R - np.sign(th) * (1 - np.cos(th))


def omega(sigma, sgn, v, R, phi=0.0):
    """Turn-rate command.

    phi == 0: eq. (8),  omega = sgn sign(sigma) v/R;
    phi > 0:  eq. (15)-(16), omega = sgn sat(sigma/phi) v/R, sat(z) = clamp(z, -1, 1).
    ``sgn`` is sign(R_hat(s_hat)) (+1 on straight segments).  The magnitude
    never exceeds v/R, so the curvature constraint (2) holds by construction.
    """
    if phi < 0:
        raise ValueError(f"boundary layer phi = {phi!r} must be >= 0 (eq. 16)")
    if phi == 0:
        return sgn * _sign(sigma) * v / R
    if np.ndim(sigma) == 0:
        z = float(sigma) / phi
        sat = -1.0 if z < -1.0 else (1.0 if z > 1.0 else z)
    else:
        sat = np.clip(np.asarray(sigma, dtype=float) / phi, -1.0, 1.0)
    return sgn * sat * v / R


def ism_outputs(x, y, theta, path: Path, R, v, q, phi, p, d1_bar, d2_bar, y_R_d=1.0) -> dict:
    """One evaluation of the IsmController FMU: the pose is projected on the path
    (eq. 5), the Frenet errors of eq. (4) feed eq. (9) and eq. (8)/(15-16).

    ``path`` is a :class:`~ism_controller.paths.Path` (the global nearest point, as the FMU
    before its first step) or a :class:`~ism_controller.paths.PathTracker` (the FMU's
    windowed projection from its committed state; commit ``tracker.project(x, y)`` after
    each step as the FMU does).

    Returns a dict with exactly the FMU's output names: omega, v_cmd, sigma,
    y_tilde, theta_tilde, s, in_S (appendix reading of eq. 11-12, with the given
    p and (y/R)_d), path_done (s_hat >= path length, never on a closed path),
    path_length and laps.

    ``d1_bar``/``d2_bar`` do not enter the law itself (it needs no disturbance
    knowledge); they are accepted because they are FMU parameters used by the
    design check (Theorems 1-2, see :mod:`ism_controller.design`).
    """
    del d1_bar, d2_bar  # the law is disturbance-agnostic; see docstring
    f = frenet_state(path, x, y, theta)
    y_t, th_t, s, sgn = f.y_tilde, f.theta_tilde, f.s, f.sgn
    sig = sigma(y_t, th_t, R, q)
    w = omega(sig, sgn, v, R, phi)
    return {
        "omega": float(w),
        "v_cmd": float(v),
        "sigma": float(sig),
        "y_tilde": float(y_t),
        "theta_tilde": float(th_t),
        "s": float(s),
        "in_S": bool(_in_S(y_t, th_t, R, p, y_R_d, reading="appendix")),
        "path_done": f.path_done,
        "path_length": float(f.path.length),
        "laps": int(f.laps),
    }
