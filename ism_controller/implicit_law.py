"""The implicit (Acary-Brogliato) sampled iSM law: the set-valued sign of eq. (8) evaluated at
the next sample through a one-step model of the loop (docs/implicit-law.md).

This is the Python reference of fmu_src/lib/implicit_law.c, which the IsmController FMU runs
with ``law = "implicit"``; it follows the C operation by operation (the same libm calls through
:mod:`math`, the same bisection), so the two agree to rounding.  The one-dimensional root-find
is written out rather than taken from scipy because it is the C's: a bracketing solver with
other iteration rules would stop at another point of the bracket.
"""

from __future__ import annotations

import math

from .control_law import _sign
from .paths import Path, frenet_state, wrap_angle

#: the C's IMPLICIT_MAX_ITERATIONS: bisection steps of the one-step inclusion at most
MAX_ITERATIONS = 64


class ImplicitLawError(ValueError):
    """The one-step prediction is not a finite number (the FMU's error status)."""


def _sinc(a: float) -> float:
    return 1.0 - a * a / 6.0 if abs(a) < 1e-8 else math.sin(a) / a


def sigma_next(y_tilde, theta_tilde, k, u, v, h, R, q) -> float:
    """sigma of eq. (9) one sample h ahead in the nominal model (d1 = d2 = 0 in eq. 1, the
    turn rate u = sgn omega held over h), in the Frenet frame of the current segment: a line
    (k = 0) or a circle of curvature k = 1/|R_hat| turning towards the inside (y_tilde > 0).
    docs/implicit-law.md, eq. (implicit-prediction)."""
    a = 0.5 * u * h
    chord = v * h * _sinc(a)
    x1 = chord * math.cos(theta_tilde + a)
    y1 = y_tilde + chord * math.sin(theta_tilde + a)
    heading = theta_tilde + u * h
    if k == 0.0:
        y_next = y1
        theta_next = wrap_angle(heading)
    else:
        rho = 1.0 / k
        dy = y1 - rho
        y_next = rho - math.hypot(x1, dy)
        theta_next = wrap_angle(heading - (math.atan2(dy, x1) + 0.5 * math.pi))
    return -y_next * (1.0 - q) / R - _sign(theta_next) * (1.0 - math.cos(theta_next))


def implicit_omega(y_tilde, theta_tilde, kappa, sgn, R, v, q, h) -> float:
    """The turn rate of the one-step inclusion u in (v/R) Sgn(sigma_next(u)), omega = sgn u
    (docs/implicit-law.md, eq. (implicit-inclusion)): +-v/R where sigma_next cannot reach 0
    within the bounds, else its root.  Raises :class:`ImplicitLawError` where the prediction
    is not finite."""
    u_max = v / R
    k = abs(kappa)
    f_hi = sigma_next(y_tilde, theta_tilde, k, u_max, v, h, R, q)
    f_lo = sigma_next(y_tilde, theta_tilde, k, -u_max, v, h, R, q)
    if not (math.isfinite(f_hi) and math.isfinite(f_lo)):
        raise ImplicitLawError(
            f"the one-step prediction of sigma is not finite (y_tilde = {y_tilde:g}, "
            f"theta_tilde = {theta_tilde:g}, kappa = {kappa:g}, h = {h:g})")
    if f_hi >= 0.0:
        u = u_max
    elif f_lo <= 0.0:
        u = -u_max
    else:
        lo, hi = -u_max, u_max
        for _ in range(MAX_ITERATIONS):
            mid = 0.5 * (lo + hi)
            if mid <= lo or mid >= hi:
                break
            f = sigma_next(y_tilde, theta_tilde, k, mid, v, h, R, q)
            if not math.isfinite(f):
                raise ImplicitLawError(
                    f"the one-step prediction of sigma is not finite at omega = {sgn * mid:g}")
            if f > 0.0:
                lo = mid
            elif f < 0.0:
                hi = mid
            else:
                lo = hi = mid
                break
        u = 0.5 * (lo + hi)
    return sgn * u


def implicit_outputs(x, y, theta, path: Path, R, v, q, p, d1_bar, d2_bar, y_R_d=1.0,
                     h_law=1e-3) -> dict:
    """One evaluation of the IsmController FMU with ``law = "implicit"``: the outputs of
    :func:`ism_controller.control_law.ism_outputs` with omega from :func:`implicit_omega`."""
    from .control_law import ism_outputs

    out = ism_outputs(x, y, theta, path, R, v, q, 0.0, p, d1_bar, d2_bar, y_R_d)
    f = frenet_state(path, x, y, theta)
    out["omega"] = float(implicit_omega(f.y_tilde, f.theta_tilde, f.projection.kappa, f.sgn, R, v, q,
                                            h_law))
    return out
