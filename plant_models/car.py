"""Reference of the car-like plants, fmu_src/lib/car.c: the kinematic single-track (CommonRoad
KS, the BicyclePlant FMU) and the dynamic single-track (CommonRoad ST, the SingleTrackPlant FMU)
behind the Dubins command interface (turn rate omega, speed v), with the steering adapter
delta = atan(L omega / v), the steering chain (limit, dead time, first-order lag, rate limit)
and the first-order speed lag (docs/manual/your-vehicle.md).

The state is ``(x, y, psi, delta, v, yaw_rate, beta)`` (:data:`STATE`); the kinematic model keeps
the last two at 0. :func:`body_rhs` is the vehicle in CommonRoad's own form, driven by the
steering rate and the longitudinal acceleration (tests/plant_models/test_car.py checks it
against the ``commonroad-vehicle-models`` package); :func:`rhs` closes it with the steering
chain and the speed lag; :func:`step_reference` integrates one communication step with DOP853
at tight tolerances, the yardstick of the FMUs' RK4.

The disturbances of eq. (1) enter as on a car: d1 is a relative error of the ground speed in the
position equations, ``x' = (1 + d1) v cos(theta)``; d2 a relative error of the steering's
curvature, ``tan(delta_eff) = (1 + d2) tan(delta)``. On the kinematic model both are exactly
those of eq. (1), with the Dubins turn rate ``omega = v tan(delta)/L``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from .dubins import _integrate

__all__ = ["STATE", "CarParams", "steering_command", "steering_rate", "acceleration", "body_rhs",
           "rhs", "course", "turn_rate", "step_reference", "CarStepper"]

#: The state vector's components, in the C's order (CAR_X ... CAR_BETA in car.h).
STATE = ("x", "y", "psi", "delta", "v", "yaw_rate", "beta")
X, Y, PSI, DELTA, V, YAW_RATE, BETA = range(7)

#: CommonRoad's ST switches to its kinematic model below this speed [m/s].
ST_SWITCH_SPEED = 0.1
#: The gravity of CommonRoad's ST [m/s^2].
GRAVITY = 9.81


@dataclass(frozen=True)
class CarParams:
    """The vehicle's parameters, named as the FMUs' variables. The kinematic model uses the
    wheelbase ``lf + lr`` only (the BicyclePlant's ``L`` is ``lr``, with ``lf = 0``)."""

    dynamic: bool
    lf: float
    lr: float
    delta_max: float
    v_max: float
    m: float = 0.0
    I_z: float = 0.0
    h_s: float = 0.0
    C_Sf: float = 0.0
    C_Sr: float = 0.0
    mu: float = 0.0
    delta_rate_max: float = 0.0
    tau_delta: float = 0.0
    tau_v: float = 0.0

    @property
    def wheelbase(self) -> float:
        return self.lf + self.lr

    @classmethod
    def from_fmu(cls, model: str, params: dict) -> CarParams:
        """The parameters of the ``model`` FMU ("BicyclePlant" or "SingleTrackPlant") set to
        ``params`` (its variable names; the rest at the FMU's start values)."""
        import tomllib
        from pathlib import Path

        # the variable table (in the source tree) is the source of the defaults
        table = Path(__file__).resolve().parent.parent / "fmu_src" / "models" / model / "variables.toml"
        start = {v["name"]: v.get("start") for v in tomllib.loads(table.read_text())["variable"]
                 if v["causality"] == "parameter"}
        start.update(params)
        names = {f for f in cls.__dataclass_fields__ if f not in ("dynamic", "lf", "lr")}
        kw = {k: float(start[k]) for k in names if k in start}
        if model == "BicyclePlant":
            return cls(dynamic=False, lf=0.0, lr=float(start["L"]), **kw)
        return cls(dynamic=True, lf=float(start["lf"]), lr=float(start["lr"]), **kw)

    def with_(self, **changes) -> CarParams:
        return replace(self, **changes)


def steering_command(omega: float, v: float, L: float, delta_max: float) -> float:
    """The steering adapter: atan(L omega / v) at the commanded speed v >= 0 (atan2, so full
    lock for a turn command at v = 0), limited to |delta| <= delta_max."""
    return min(max(math.atan2(L * omega, v), -delta_max), delta_max)


def steering_rate(p: CarParams, delta: float, delta_ref: float) -> float:
    """(delta_ref - delta)/tau_delta limited to delta_rate_max (0: none); 0 without a lag."""
    if p.tau_delta == 0.0:
        return 0.0
    rate = (delta_ref - delta) / p.tau_delta
    return min(max(rate, -p.delta_rate_max), p.delta_rate_max) if p.delta_rate_max > 0 else rate


def acceleration(p: CarParams, v: float, v_ref: float) -> float:
    """The speed lag's (v_ref - v)/tau_v; 0 without a lag."""
    return 0.0 if p.tau_v == 0.0 else (v_ref - v) / p.tau_v


def body_rhs(p: CarParams, s: Sequence[float], delta_rate: float, accel: float, d1: float = 0.0,
             d2: float = 0.0) -> np.ndarray:
    """CommonRoad's KS (reference point the rear axle) or ST (the centre of gravity, its
    kinematic branch below :data:`ST_SWITCH_SPEED` included), with CommonRoad's inputs u1 (the
    steering rate) and u2 (the acceleration) and the disturbances d1, d2 of the module
    docstring."""
    x = np.asarray(s, dtype=float)
    ds = np.zeros(7)
    v, psi = x[V], x[PSI]
    tan_eff = (1.0 + d2) * math.tan(x[DELTA])
    L = p.wheelbase
    if not p.dynamic:
        ds[X] = (1.0 + d1) * v * math.cos(psi)
        ds[Y] = (1.0 + d1) * v * math.sin(psi)
        ds[PSI] = v / L * tan_eff
    else:
        delta = x[DELTA] if d2 == 0.0 else math.atan(tan_eff)
        lf, lr, m, inertia, h, mu, g = p.lf, p.lr, p.m, p.I_z, p.h_s, p.mu, GRAVITY
        r, beta, u0, u1 = x[YAW_RATE], x[BETA], delta_rate, accel
        if abs(v) < ST_SWITCH_SPEED:
            tan_d, cos_d = math.tan(delta), math.cos(delta)
            beta_ks = math.atan(tan_d * lr / L)
            ds[X] = (1.0 + d1) * v * math.cos(beta_ks + psi)
            ds[Y] = (1.0 + d1) * v * math.sin(beta_ks + psi)
            ds[PSI] = v * math.cos(beta_ks) * tan_d / L
            k = tan_d * tan_d * lr / L
            d_beta = (lr * u0) / (L * cos_d * cos_d * (1.0 + k * k))
            ds[YAW_RATE] = 1.0 / L * (u1 * math.cos(beta) * tan_d - v * math.sin(beta) * d_beta * tan_d
                                      + v * math.cos(beta) * u0 / (cos_d * cos_d))
            ds[BETA] = d_beta
        else:
            front, rear = g * lr - u1 * h, g * lf + u1 * h
            ds[X] = (1.0 + d1) * v * math.cos(beta + psi)
            ds[Y] = (1.0 + d1) * v * math.sin(beta + psi)
            ds[PSI] = r
            ds[YAW_RATE] = (-mu * m / (v * inertia * L) * (lf * lf * p.C_Sf * front + lr * lr * p.C_Sr * rear) * r
                            + mu * m / (inertia * L) * (lr * p.C_Sr * rear - lf * p.C_Sf * front) * beta
                            + mu * m / (inertia * L) * lf * p.C_Sf * front * delta)
            ds[BETA] = ((mu / (v * v * L) * (p.C_Sr * rear * lr - p.C_Sf * front * lf) - 1.0) * r
                        - mu / (v * L) * (p.C_Sr * rear + p.C_Sf * front) * beta
                        + mu / (v * L) * p.C_Sf * front * delta)
    ds[DELTA] = delta_rate
    ds[V] = accel
    return ds


def rhs(p: CarParams, s: Sequence[float], delta_ref: float, v_ref: float, d1: float = 0.0,
        d2: float = 0.0) -> np.ndarray:
    """The plant's derivative: the steering chain and the speed lag drive :func:`body_rhs`."""
    return body_rhs(p, s, steering_rate(p, s[DELTA], delta_ref), acceleration(p, s[V], v_ref),
                    d1, d2)


def course(p: CarParams, s: Sequence[float]) -> float:
    """The heading theta the controller reads: psi (KS), psi + beta (ST)."""
    return s[PSI] + s[BETA] if p.dynamic else s[PSI]


def turn_rate(p: CarParams, ds: Sequence[float]) -> float:
    """theta', the FMUs' omega_applied."""
    return ds[PSI] + ds[BETA] if p.dynamic else ds[PSI]


def _follow(p: CarParams, s: np.ndarray, delta_ref: float, v_ref: float) -> None:
    if p.tau_delta == 0.0:
        s[DELTA] = delta_ref
    if p.tau_v == 0.0:
        s[V] = v_ref


def step_reference(p: CarParams, state: Sequence[float], t: float, h: float,
                   delta_pieces: Sequence[tuple[float, float, float]], v_cmd: float,
                   disturbance=None, rtol: float = 1e-12, atol: float = 1e-12) -> np.ndarray:
    """Integrate the plant over [t, t+h] with DOP853, the speed command ``v_cmd`` (limited)
    held and the steering reference given as pieces (a, b, delta_ref) covering the step (the
    dead time's, :meth:`plant_models.actuator.DelayLine.pieces`), restarted at every piece and
    disturbance discontinuity (a piecewise-constant profile held at each piece's midpoint, as
    the FMUs do). An angle or speed without lag is its reference on each piece."""
    y = np.asarray(state, dtype=float).copy()
    if y.shape != (7,):
        raise ValueError(f"state must be {STATE}")
    v_ref = min(max(float(v_cmd), 0.0), p.v_max)
    for a, b, delta_ref in delta_pieces:
        _follow(p, y, delta_ref, v_ref)
        if b > a:
            y = _integrate(_rhs_for_ivp, y, a, b, (p, delta_ref, v_ref), disturbance, rtol, atol)
    _follow(p, y, delta_pieces[-1][2], v_ref)
    return y


def _rhs_for_ivp(t, s, p, delta_ref, v_ref, disturbance):
    d1, d2 = (0.0, 0.0) if disturbance is None else disturbance.value(t)
    return rhs(p, s, delta_ref, v_ref, d1, d2)


class CarStepper:
    """The reference plant stepped like the FMU: the adapter, the dead time ``delay_delta``
    (:class:`plant_models.actuator.DelayLine`) and :func:`step_reference`, from the start pose
    at rest with the wheels straight."""

    def __init__(self, p: CarParams, x0: float = 0.0, y0: float = 0.0, theta0: float = 0.0,
                 delay_delta: float = 0.0, disturbance=None):
        from .actuator import DelayLine

        self.p, self.disturbance = p, disturbance
        self.line = DelayLine(delay_delta)
        self.state = np.array([x0, y0, theta0, 0.0, 0.0, 0.0, 0.0])

    def step(self, t: float, h: float, omega: float, v: float) -> np.ndarray:
        v_cmd = min(max(float(v), 0.0), self.p.v_max)
        delta_cmd = steering_command(omega, v_cmd, self.p.wheelbase, self.p.delta_max)
        pieces = self.line.pieces(t, h, delta_cmd)
        self.state = step_reference(self.p, self.state, t, h, pieces, v_cmd, self.disturbance)
        return self.state
