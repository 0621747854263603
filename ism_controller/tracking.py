"""The reference point of the trajectory-tracking baselines FOSM and SOSM (docs/design.md,
"Baselines: FOSM", after Mera, Rios and Martinez 2020) and the errors of the vehicle from it:
the Python reference of fmu_src/lib/tracking.c, with its operations in the same order.

A reference point moves along the path at speed vd, s_ref = vd t; in the vehicle frame
e1 = cos(th)(xd-x) + sin(th)(yd-y), e2 = -sin(th)(xd-x) + cos(th)(yd-y), e3 = wrap(thd-th), and
the sliding variables are s1 = e1, s2 = e3 - asin(f(e2)).  The laws on top of them are in
:mod:`ism_controller.baselines`.
"""

from __future__ import annotations

import math

from .path_geometry import Path, wrap_angle

__all__ = ["reference_arc_length", "tracking_reference", "tracking_f", "tracking_errors"]


def _clamp(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else (hi if x > hi else x)


def reference_arc_length(path: Path, t: float, vd: float) -> float:
    """s_ref = vd t, on a closed path wrapped as s - L floor(s/L) (docs/design.md, "Paths:
    closed paths"), as fmu_src/lib/tracking.c does."""
    return path.wrap_s(vd * t)


def tracking_reference(path: Path, s_ref: float, vd: float) -> tuple[float, float, float, float, float]:
    """Reference point (x_d, y_d, theta_d, kappa, w_d) at arc length s_ref, moving at vd;
    w_d = vd kappa = vd/Rhat(s_ref).  Beyond the end of an open path it runs on along the end
    tangent (kappa = 0), so that a vehicle lagging behind still reaches the end, where runs
    stop; on a closed path s_ref wraps modulo the length (in Path.evaluate)."""
    if path.closed or s_ref <= path.length:
        xd, yd, thd, k = path.evaluate(s_ref)
    else:
        xe, ye, the, _ = path.evaluate(path.length)
        run = s_ref - path.length
        xd, yd, thd, k = xe + run * math.cos(the), ye + run * math.sin(the), the, 0.0
    return xd, yd, thd, k, vd * k


def tracking_f(e2: float, delta1: float, delta2: float) -> float:
    """f(e2) = -min(delta1/|e2|, delta2) e2, computed as the equal -clamp(delta2 e2, -delta1,
    delta1) (no division, f(0) = 0); |f| <= delta1 < 1 keeps asin(f) defined."""
    return -_clamp(delta2 * e2, -delta1, delta1)


def tracking_errors(ref, x, y, theta, delta1, delta2) -> dict:
    """e1, e2, e3 of the reference seen from the vehicle and s1 = e1, s2 = e3 - asin(f(e2))."""
    xd, yd, thd = ref[0], ref[1], ref[2]
    dx, dy = xd - x, yd - y
    c, sn = math.cos(theta), math.sin(theta)
    e1 = c * dx + sn * dy
    e2 = -sn * dx + c * dy
    e3 = wrap_angle(thd - theta)
    return {"e1": e1, "e2": e2, "e3": e3, "s1": e1, "s2": e3 - math.asin(tracking_f(e2, delta1, delta2))}
