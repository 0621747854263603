"""Documented parameter sets of the car-like plants (the BicyclePlant and SingleTrackPlant FMUs),
by FMU variable name, each with its source.

- ``passenger_car``: CommonRoad's vehicle 2, a BMW 320i (Althoff and Würsching, "CommonRoad:
  Vehicle Models", 2020, as shipped in the ``commonroad-vehicle-models`` package's
  parameters_vehicle2.yaml): axle distances a, b, mass, yaw inertia, height of the centre of
  gravity, steering limit and steering-rate limit, the largest speed; the ST's friction and
  cornering stiffness as its vehicle_dynamics_st derives them from the tyre, mu = p_dy1 and
  C_Sf = C_Sr = -p_ky1/p_dy1.
- ``f1tenth``: the 1:10-scale racing car of f1tenth_gym (its F110Env default ``params``, the
  single-track parameters its CommonRoad ST uses).
- ``indoor_robot``: the project's default Dubins vehicle (R = 0.8 m, v = 0.8 m/s, the paper's
  Section 5) as a car-like robot with the F1TENTH's body: its wheelbase, mass, inertia and tyres,
  the steering limit atan(L/R) that gives the turning radius R, the speed limit 0.8 m/s.

The lags and the dead time are 0 (ideal actuators) in every set: the robustness study sweeps
them (Autoware's delayed-steer vehicle model defaults to a 0.27 s steering lag and a 0.24 s
dead time, a realistic passenger-car setting).
"""

from __future__ import annotations

import math

__all__ = ["PARAMETER_SETS", "SOURCES", "fmu_parameters"]

_F1TENTH_BODY = {"lf": 0.15875, "lr": 0.17145, "m": 3.74, "I_z": 0.04712, "h_s": 0.074,
                 "C_Sf": 4.718, "C_Sr": 5.4562, "mu": 1.0489}

PARAMETER_SETS: dict[str, dict[str, float]] = {
    "passenger_car": {"lf": 1.1561957064, "lr": 1.4227170936, "m": 1093.2952334674046,
                      "I_z": 1791.5995300122856, "h_s": 0.61373004, "C_Sf": 21.92 / 1.0489,
                      "C_Sr": 21.92 / 1.0489, "mu": 1.0489, "delta_max": 1.066,
                      "delta_rate_max": 0.4, "v_max": 50.8},
    "f1tenth": {**_F1TENTH_BODY, "delta_max": 0.4189, "delta_rate_max": 3.2, "v_max": 20.0},
    "indoor_robot": {**_F1TENTH_BODY,
                     "delta_max": math.atan((_F1TENTH_BODY["lf"] + _F1TENTH_BODY["lr"]) / 0.8),
                     "delta_rate_max": 3.2, "v_max": 0.8},
}

SOURCES = {
    "passenger_car": "CommonRoad vehicle 2 (BMW 320i), commonroad-vehicle-models "
                     "parameters_vehicle2.yaml; mu = p_dy1, C_S = -p_ky1/p_dy1",
    "f1tenth": "f1tenth_gym F110Env default params (CommonRoad ST parameters of the F1TENTH car)",
    "indoor_robot": "the project's Dubins vehicle R = 0.8 m, v = 0.8 m/s on the F1TENTH body "
                    "(delta_max = atan(L/R))",
}

#: The parameters of the kinematic model (the rest describe the dynamic one).
_KINEMATIC = ("delta_max", "delta_rate_max", "v_max")


def fmu_parameters(name: str, model: str) -> dict[str, float]:
    """The set ``name`` as parameters of the FMU ``model``: "SingleTrackPlant" takes it all,
    "BicyclePlant" its wheelbase L = lf + lr and the steering and speed limits. The steering-rate
    limit acts on the steering lag's rate, so it is left out here: a caller that sets a lag
    tau_delta > 0 adds ``delta_rate_max`` from the set."""
    if name not in PARAMETER_SETS:
        raise ValueError(f"unknown parameter set {name!r}; sets: {', '.join(PARAMETER_SETS)}")
    p = PARAMETER_SETS[name]
    if model == "SingleTrackPlant":
        out = dict(p)
    elif model == "BicyclePlant":
        out = {"L": p["lf"] + p["lr"], **{k: p[k] for k in _KINEMATIC}}
    else:
        raise ValueError(f"{model!r} is not a car-like plant (BicyclePlant, SingleTrackPlant)")
    out.pop("delta_rate_max")
    return out
