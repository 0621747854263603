"""Reference implementations of the baseline controllers the paper compares iSM with
(docs/design.md, "Baselines"), one function (or class) per FMU, returning exactly the FMU's outputs.

They exist to check the C inside the FMUs (``tests/ism_controller/test_baselines.py``); the operation order
follows the C so the two agree to rounding.

- Balluchi et al. (1996): the iSM law of eq. (8)-(9) with q = 0 (:func:`balluchi_outputs`).
- FOSM (Mera, Rios and Martinez 2020, trajectory tracking, rebuilt from public
  implementations): a reference point moves along the path at vd; in the vehicle frame
  e1 = cos(th)(xd-x) + sin(th)(yd-y), e2 = -sin(th)(xd-x) + cos(th)(yd-y), e3 = wrap(thd-th);
  s1 = e1, s2 = e3 - asin(f(e2)), f(e2) = -min(delta1/|e2|, delta2) e2;
  v = vd cos e3 + rho1 sign(s1), omega = wd + rho2 sign(s2), wd = vd/Rhat(s_ref)
  (:func:`fosm_outputs`; the reference point and the errors: :mod:`ism_controller.tracking`).
  Why the surfaces work: with the error kinematics
  e1' = w e2 + vd cos e3 - v, e2' = -w e1 + vd sin e3, e3' = wd - w, on s1 = s2 = 0 one has
  sin e3 = f(e2) and e2' = vd f(e2) = -vd min(delta1, delta2 |e2|) sign(e2): e2 decays, at
  most at the approach angle asin(delta1), exponentially (rate vd delta2) near 0.
- SOSM: a SUBSTITUTE (the second-order design of the same group was not available): the
  super-twisting algorithm on the same s1, s2 (:class:`SosmReference`, which has the FMU's
  integral states).
- LQDG: a SUBSTITUTE for Jha et al. (2019): the saddle-point feedback of an LQ game on the
  linearised transverse model plus curvature feed-forward (:func:`lqdg_outputs`; gains from
  :mod:`ism_controller.lqdg`).

Every controller limits its commands as the plant does (eq. 2: 0 <= v <= v_max,
|omega| <= v/R; :func:`plant_models.dubins.saturate`), except the iSM-type laws, whose
|omega| = v/R at most by construction.
"""

from __future__ import annotations

import math

from plant_models.dubins import saturate

from .control_law import omega as _ism_omega
from .control_law import sigma as _ism_sigma
from .paths import Path, PathTracker, frenet_state
from .tracking import reference_arc_length, tracking_errors, tracking_reference

__all__ = [
    "balluchi_outputs",
    "fosm_outputs",
    "fosm_gain_bounds",
    "SosmReference",
    "super_twisting_gains",
    "lqdg_outputs",
]


def _sign(x: float) -> float:
    return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)


def _clamp(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else (hi if x > hi else x)


def _geometry(path) -> Path:
    """The Path of a Path or a PathTracker (every reference takes either: a Path projects
    globally, as an FMU before its first step; a PathTracker as the FMU in Step Mode)."""
    return path.path if isinstance(path, PathTracker) else path


def _path_outputs(f) -> dict:
    return {"path_done": f.path_done, "path_length": float(f.path.length), "laps": int(f.laps)}


# --- Balluchi 1996 ---------------------------------------------------------------------------
def balluchi_outputs(x, y, theta, path: Path, R, v, phi=0.0) -> dict:
    """BalluchiController: eq. (9) with q = 0, eq. (8) (or (15)-(16) for phi > 0)."""
    f = frenet_state(path, x, y, theta)
    sig = _ism_sigma(f.y_tilde, f.theta_tilde, R, 0.0)
    return {"omega": float(_ism_omega(sig, f.sgn, v, R, phi)), "v_cmd": float(v),
            "sigma": float(sig), "y_tilde": f.y_tilde, "theta_tilde": f.theta_tilde, "s": f.s,
            **_path_outputs(f)}


# --- trajectory tracking (FOSM, SOSM; the reference point and errors in .tracking) ----------
def _tracking_outputs(path, x, y, theta, s_ref, ref, err, v_law, omega_law, R, v_max) -> dict:
    omega, v_cmd = saturate(omega_law, v_law, R, v_max)
    f = frenet_state(path, x, y, theta)
    return {"omega": omega, "v_cmd": v_cmd, **_path_outputs(f), **err,
            "s_ref": s_ref, "y_tilde": f.y_tilde, "theta_tilde": f.theta_tilde, "s": f.s,
            "v_law": v_law, "omega_law": omega_law}


def fosm_outputs(x, y, theta, t, path: Path, R=0.8, v_max=0.8, vd=0.75, rho1=1.4, rho2=1.6,
                 delta1=0.5, delta2=1.0) -> dict:
    """FosmController at time ``t`` after the start (the reference is at s_ref = vd t)."""
    s_ref = reference_arc_length(_geometry(path), t, vd)
    ref = tracking_reference(_geometry(path), s_ref, vd)
    err = tracking_errors(ref, x, y, theta, delta1, delta2)
    v_law = vd * math.cos(err["e3"]) + rho1 * _sign(err["s1"])
    omega_law = ref[4] + rho2 * _sign(err["s2"])
    return _tracking_outputs(path, x, y, theta, s_ref, ref, err, v_law, omega_law, R, v_max)


def fosm_gain_bounds(vd=0.75, omega_d_max=0.375, d1_bar=0.1, d2_bar=0.1, delta1=0.5, delta2=1.0,
                     rho2=None) -> tuple[float, float]:
    """Lower bounds (rho1_min, rho2_min) of the FOSM switching gains.

    rho2 > (d2 wd_max sqrt(1-delta1^2) + delta2 vd + delta1 vd) / ((1-d2) sqrt(1-delta1^2)) is the
    reaching condition of Mera et al. (2020) as a public implementation evaluates it (with the
    reference speed bounds both vd); rho1 > ((1+d2)(wd_max + rho2) delta1/delta2 + d1 vd)/(1-d1)
    follows from s1' = (1+d2) w e2 - d1 vd cos e3 - (1+d1) rho1 sign(s1) with |w| <= wd_max + rho2
    and |e2| <= delta1/delta2.  ``rho2`` is the gain actually used (default: the bound).  The
    FMU's defaults (rho1 = 1.4, rho2 = 1.6) are these bounds plus 0.1, rounded up.
    """
    root = math.sqrt(1.0 - delta1**2)
    rho2_min = (d2_bar * omega_d_max * root + delta2 * vd + delta1 * vd) / ((1.0 - d2_bar) * root)
    rho2 = rho2_min if rho2 is None else rho2
    rho1_min = ((1.0 + d2_bar) * (omega_d_max + rho2) * delta1 / delta2 + d1_bar * vd) / (1.0 - d1_bar)
    return rho1_min, rho2_min


def super_twisting_gains(C: float) -> tuple[float, float]:
    """(lambda, alpha) = (1.5 sqrt(C), 1.1 C): Levant's classical super-twisting gains for
    s' = -u + Delta with |Delta'| <= C.  The SosmController defaults round these for
    C_v = 0.5 m/s^2 (speed channel) and C_w = 1 rad/s^2 (turn channel)."""
    return 1.5 * math.sqrt(C), 1.1 * C


class SosmReference:
    """SosmController with its integral states z_v, z_w (zero at the start).

    ``outputs(x, y, theta, t)`` gives the FMU outputs at time t after the start; ``step(h)``
    then advances the integrals over [t, t+h) with sign(s1), sign(s2) of those outputs held
    (with the FMU's anti-windup, see :meth:`step`).
    """

    def __init__(self, path: Path, R=0.8, v_max=0.8, vd=0.72, lambda_v=1.06, alpha_v=0.55,
                 lambda_w=1.5, alpha_w=1.1, delta1=0.5, delta2=1.0):
        self.path = path
        self.R, self.v_max, self.vd = R, v_max, vd
        self.lambda_v, self.alpha_v, self.lambda_w, self.alpha_w = lambda_v, alpha_v, lambda_w, alpha_w
        self.delta1, self.delta2 = delta1, delta2
        self.z_v = 0.0
        self.z_w = 0.0
        self._last = None

    def outputs(self, x, y, theta, t) -> dict:
        s_ref = reference_arc_length(_geometry(self.path), t, self.vd)
        ref = tracking_reference(_geometry(self.path), s_ref, self.vd)
        err = tracking_errors(ref, x, y, theta, self.delta1, self.delta2)
        s1, s2 = err["s1"], err["s2"]
        v_law = self.vd * math.cos(err["e3"]) + self.lambda_v * math.sqrt(abs(s1)) * _sign(s1) + self.z_v
        omega_law = ref[4] + self.lambda_w * math.sqrt(abs(s2)) * _sign(s2) + self.z_w
        out = _tracking_outputs(self.path, x, y, theta, s_ref, ref, err, v_law, omega_law,
                                self.R, self.v_max)
        out.update(z_v=self.z_v, z_w=self.z_w)
        self._last = out
        return out

    def step(self, h: float) -> None:
        """Advance z_v, z_w over one step with the last outputs' sign(s1), sign(s2) held.

        Anti-windup by conditional integration: an integral is frozen while its command is
        limited and integrating would push it further into the limit; the bounds |z_v| <= v_max,
        |z_w| <= v_max/R keep it within the actuator range."""
        if self._last is None:
            raise RuntimeError("call outputs() before step(): the integrals use its s1, s2")
        o = self._last
        sv, sw = _sign(o["s1"]), _sign(o["s2"])
        if not ((o["v_law"] > o["v_cmd"] and sv > 0) or (o["v_law"] < o["v_cmd"] and sv < 0)):
            self.z_v = _clamp(self.z_v + h * self.alpha_v * sv, -self.v_max, self.v_max)
        z_w_max = self.v_max / self.R
        if not ((o["omega_law"] > o["omega"] and sw > 0) or (o["omega_law"] < o["omega"] and sw < 0)):
            self.z_w = _clamp(self.z_w + h * self.alpha_w * sw, -z_w_max, z_w_max)


# --- LQDG -------------------------------------------------------------------------------------
def lqdg_outputs(x, y, theta, path: Path, R=0.8, v=0.8, k_y=34.64101615137749,
                 k_psi=21.629553773891907) -> dict:
    """LqdgController: u = -(k_y e_y + k_psi e_psi) on the unsigned errors e_y = sgn y_tilde,
    e_psi = sgn theta_tilde, omega = v kappa(s_hat) + u limited to |omega| <= v/R."""
    f = frenet_state(path, x, y, theta)
    y_t, th_t, s, sgn = f.y_tilde, f.theta_tilde, f.s, f.sgn
    u = -(k_y * (sgn * y_t) + k_psi * (sgn * th_t))
    omega_ff = v * f.projection.kappa
    w_max = v / R
    return {"omega": min(max(omega_ff + u, -w_max), w_max), "v_cmd": float(v),
            **_path_outputs(f), "y_tilde": y_t, "theta_tilde": th_t, "s": s,
            "u": u, "omega_ff": omega_ff}
