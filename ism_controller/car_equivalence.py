"""The matched disturbance a car-like vehicle presents to the iSM design: the bounds
(d1_bar, d2_bar) of eq. (1) that the BicyclePlant (CommonRoad KS) or the SingleTrackPlant
(CommonRoad ST) behind the steering adapter delta = atan(L omega / v) satisfies, and the
conditions under which it does (docs/manual/your-vehicle.md, "The equivalent disturbance";
``ism-cosim design --vehicle bicycle``).

The controller reads the course theta (the direction the reference point moves in) and
commands omega, v. The vehicle moves as eq. (1) with

    1 + d1_eq = (1 + d1) v_applied / v,        1 + d2_eq = theta' / omega,

where d1, d2 are the plant's own disturbances (a ground-speed and a steering-curvature error).
Quasi-statically, at the steady state of the steering, the speed and (ST) the tyres:

- kinematic: theta' = (1 + d2) v_applied tan(delta)/L and the adapter inverts the last factor,
  so 1 + d2_eq = (1 + d2) v_applied / v exactly;
- dynamic: theta' = r, the steady yaw rate of the linear single-track at the effective angle
  delta_eff = atan((1 + d2) tan delta), r = k(v) delta_eff; 1 + d2_eq is the ratio of that to
  omega = v tan(delta)/L over the design's |omega| <= v/R (the understeer gradient
  (1/C_Sf - 1/C_Sr)/(mu g) and delta/tan(delta) make it differ from 1).

Both hold only under conditions the function reports: the steering reaches the design's radius
(L/tan(delta_max) <= R), the speed has settled to within ``speed_tolerance`` of v (after the
start, about tau_v ln(1/speed_tolerance)), the steering and the tyres are fast against the loop
(the lag, dead time and rate limit are dynamics no bounded multiplicative d2 describes: they are
the Dubins actuator's tau_omega, delay_omega, for which ``ism-cosim design --tau-omega
--delay-omega`` designs the boundary layer), the ST above its 0.1 m/s switch speed, and the
lateral acceleration v^2/R below mu g (where a real tyre saturates; the ST's linear tyre does not).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Condition", "CarEquivalence", "equivalent_bounds", "steady_yaw_gain",
           "understeer_gradient", "VEHICLES"]

#: The ``--vehicle`` names of the car-like plants and their FMUs.
VEHICLES = {"bicycle": "BicyclePlant", "single_track": "SingleTrackPlant"}
GRAVITY = 9.81  # as CommonRoad's ST
ST_SWITCH_SPEED = 0.1


@dataclass(frozen=True)
class Condition:
    name: str
    holds: bool
    detail: str


@dataclass(frozen=True)
class CarEquivalence:
    """The equivalent bounds and what they assume."""

    vehicle: str
    d1_bar: float
    d2_bar: float
    conditions: tuple[Condition, ...]
    #: the steering chain as the Dubins actuator's lag and dead time (for the boundary layer)
    tau_omega: float
    delay_omega: float
    #: the slowest time constant of the tyres' yaw and slip at v (ST; 0 for the kinematic model)
    tyre_time_constant: float = 0.0
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def holds(self) -> bool:
        return all(c.holds for c in self.conditions)

    def format(self) -> str:
        lines = [f"Equivalent matched disturbance of the {self.vehicle} vehicle (eq. 1):",
                 f"  d1_bar = {self.d1_bar:.6g}   d2_bar = {self.d2_bar:.6g}",
                 f"  steering chain as the Dubins actuator: tau_omega = {self.tau_omega:g} s, "
                 f"delay_omega = {self.delay_omega:g} s"]
        if self.tyre_time_constant:
            lines.append(f"  slowest tyre time constant at v: {self.tyre_time_constant:.3g} s")
        lines.append("  conditions:")
        for c in self.conditions:
            lines.append(f"    [{'holds' if c.holds else 'FAILS'}] {c.name}: {c.detail}")
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)


def _wheelbase(params: dict) -> float:
    return float(params["L"]) if "L" in params else float(params["lf"]) + float(params["lr"])


def _tyre_matrix(params: dict, v: float) -> tuple[np.ndarray, np.ndarray]:
    """The linear single-track's (yaw rate, slip) dynamics at speed v and no acceleration, the
    high-speed branch of CommonRoad's ST: d/dt (r, beta) = A (r, beta) + b delta."""
    lf, lr, m, inertia, mu = (float(params[k]) for k in ("lf", "lr", "m", "I_z", "mu"))
    c_f, c_r, g, L = float(params["C_Sf"]), float(params["C_Sr"]), GRAVITY, lf + lr
    a = np.array([
        [-mu * m / (v * inertia * L) * (lf**2 * c_f * g * lr + lr**2 * c_r * g * lf),
         mu * m / (inertia * L) * (lr * c_r * g * lf - lf * c_f * g * lr)],
        [mu / (v**2 * L) * (c_r * g * lf * lr - c_f * g * lr * lf) - 1.0,
         -mu / (v * L) * (c_r * g * lf + c_f * g * lr)]])
    b = np.array([mu * m / (inertia * L) * lf * c_f * g * lr, mu / (v * L) * c_f * g * lr])
    return a, b


def steady_yaw_gain(params: dict, v: float) -> float:
    """k(v) = r/delta at the steady state of the linear single-track at speed v [1/s]."""
    a, b = _tyre_matrix(params, v)
    return float(-np.linalg.solve(a, b)[0])


def understeer_gradient(params: dict) -> float:
    """K = (1/C_Sf - 1/C_Sr)/(mu g) [rad s^2/m] with CommonRoad's load-normalised stiffnesses:
    the steady state delta = (L + K v^2) r / v; 0 is neutral steer."""
    return (1.0 / float(params["C_Sf"]) - 1.0 / float(params["C_Sr"])) / (float(params["mu"]) * GRAVITY)


def equivalent_bounds(vehicle: str, params: dict, R: float, v: float, d1_bar: float = 0.0,
                      d2_bar: float = 0.0, speed_tolerance: float = 0.0,
                      samples: int = 200) -> CarEquivalence:
    """The bounds (d1_bar, d2_bar) of eq. (1) that ``vehicle`` ("bicycle" or "single_track")
    with the FMU parameters ``params`` presents to an iSM designed for the turning radius R and
    the speed v, its own disturbances bounded by d1_bar, d2_bar, its speed within
    ``speed_tolerance`` (relative) of v; with the conditions of the module docstring."""
    if vehicle not in VEHICLES:
        raise ValueError(f"unknown vehicle {vehicle!r}; car-like vehicles: {', '.join(VEHICLES)}")
    if not (R > 0 and v > 0):
        raise ValueError(f"R = {R!r} and v = {v!r} must be > 0")
    eps = float(speed_tolerance)
    if not 0.0 <= eps < 1.0:
        raise ValueError(f"speed_tolerance = {eps!r} must lie in [0, 1)")
    L, delta_max = _wheelbase(params), float(params["delta_max"])
    delta_R = math.atan(L / R)  # the steering angle of the design's tightest turn
    tau_delta = float(params.get("tau_delta", 0.0))
    delay_delta = float(params.get("delay_delta", 0.0))
    tau_v = float(params.get("tau_v", 0.0))
    rate = float(params.get("delta_rate_max", 0.0))
    reversal = 2.0 * delta_R / rate if rate > 0 else 0.0
    conditions = [
        Condition("steering reach", delta_R <= delta_max,
                  f"the design's radius R = {R:g} m needs delta = atan(L/R) = {delta_R:.4g} rad "
                  f"<= delta_max = {delta_max:.4g} rad (the car's smallest radius "
                  f"L/tan(delta_max) = {L / math.tan(delta_max):.4g} m)"),
        Condition("settled speed", True if tau_v == 0 or eps > 0 else False,
                  "the speed follows its command at once (tau_v = 0)" if tau_v == 0 else
                  (f"|v_applied - v| <= {eps:g} v from about tau_v ln(1/{eps:g}) = "
                   f"{tau_v * math.log(1.0 / eps):.3g} s on" if eps > 0 else
                   f"tau_v = {tau_v:g} s: give the speed tolerance the bounds allow for")),
        Condition("fast steering", tau_delta == 0 and delay_delta == 0 and rate == 0,
                  "no steering lag, dead time or rate limit" if tau_delta == delay_delta == rate == 0
                  else f"lag tau_delta = {tau_delta:g} s, dead time {delay_delta:g} s, "
                       + (f"a full reversal +-atan(L/R) at the rate limit {reversal:.3g} s"
                          if rate > 0 else "no rate limit")
                       + ": dynamics, not a bounded d2; design phi for them (--tau-omega, "
                       "--delay-omega) and measure"),
    ]
    speeds = np.array([1.0 - eps, 1.0, 1.0 + eps]) * v
    deltas = np.linspace(delta_R / samples, delta_R, samples)  # omega in (0, v/R]
    tyre_tc = 0.0
    notes = []
    if vehicle == "bicycle":
        ratio = np.outer(1.0 + np.array([-d2_bar, 0.0, d2_bar]), speeds / v)
    else:
        ratios = []
        for va in speeds:
            k = steady_yaw_gain(params, va)
            for d2 in (-d2_bar, 0.0, d2_bar):
                eff = np.arctan((1.0 + d2) * np.tan(deltas))
                ratios.append(k * eff * L / (v * np.tan(deltas)))
        ratio = np.array(ratios)
        a, _ = _tyre_matrix(params, v)
        tyre_tc = float(1.0 / np.min(np.abs(np.linalg.eigvals(a).real)))
        mu = float(params["mu"])
        conditions += [
            Condition("above the ST switch speed", v * (1 - eps) >= ST_SWITCH_SPEED,
                      f"v = {v:g} m/s >= {ST_SWITCH_SPEED} m/s (below it CommonRoad's ST is "
                      "kinematic)"),
            Condition("tyres in their linear range", v * v / R <= mu * GRAVITY,
                      f"lateral acceleration v^2/R = {v * v / R:.3g} m/s^2 <= mu g = "
                      f"{mu * GRAVITY:.3g} m/s^2 (beyond it a real tyre saturates; the ST's "
                      "linear tyre does not)"),
        ]
        notes.append(f"understeer gradient K = {understeer_gradient(params):.4g} rad s^2/m; "
                     f"steady yaw gain k(v) = {steady_yaw_gain(params, v):.4g} 1/s against the "
                     f"kinematic v/L = {v / L:.4g} 1/s; the bounds hold once the yaw and slip have "
                     f"settled, over a few {tyre_tc:.3g} s")
    d2_eq = float(np.max(np.abs(ratio - 1.0)))
    d1_eq = float(max(abs((1 + d1_bar) * (1 + eps) - 1), abs((1 - d1_bar) * (1 - eps) - 1)))
    return CarEquivalence(vehicle=vehicle, d1_bar=d1_eq, d2_bar=d2_eq,
                          conditions=tuple(conditions), tau_omega=tau_delta,
                          delay_omega=delay_delta, tyre_time_constant=tyre_tc, notes=tuple(notes))
