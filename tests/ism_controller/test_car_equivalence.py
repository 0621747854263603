"""The equivalent matched disturbance of a car-like vehicle (ism_controller/car_equivalence.py)
against the car's reference model at its steady state, and ``ism-cosim design --vehicle``."""
from __future__ import annotations

import subprocess
import sys

import pytest
from scipy.integrate import solve_ivp

from conftest import ROOT
from ism_controller.car_equivalence import equivalent_bounds, steady_yaw_gain, understeer_gradient
from plant_models import car
from plant_models.vehicle_parameters import fmu_parameters


def test_the_kinematic_vehicle_presents_its_own_disturbance_and_its_speed_error():
    params = fmu_parameters("passenger_car", "BicyclePlant")
    eq = equivalent_bounds("bicycle", params, R=8.0, v=8.0, d1_bar=0.1, d2_bar=0.05,
                           speed_tolerance=0.02)
    assert eq.d1_bar == pytest.approx(0.1 + 0.02 + 0.1 * 0.02, rel=1e-12)
    assert eq.d2_bar == pytest.approx(0.05 + 0.02 + 0.05 * 0.02, rel=1e-12)
    assert eq.holds


def _steady_turn_rate(params, v, omega):
    """theta' of the SingleTrackPlant's reference after the yaw and slip have settled, under
    the adapter's steering for omega at speed v."""
    p = car.CarParams.from_fmu("SingleTrackPlant", params)
    delta = car.steering_command(omega, v, p.wheelbase, p.delta_max)
    s0 = [0.0, 0.0, 0.0, delta, v, 0.0, 0.0]
    sol = solve_ivp(lambda t, s: car.rhs(p, s, delta, v), (0.0, 5.0), s0, method="LSODA",
                    rtol=1e-11, atol=1e-12)
    return car.turn_rate(p, car.rhs(p, sol.y[:, -1], delta, v))


@pytest.mark.parametrize("name,R,v", [("f1tenth", 1.0, 3.0), ("passenger_car", 10.0, 9.0),
                                      ("indoor_robot", 0.8, 0.8)])
def test_the_dynamic_bound_is_the_steady_state_of_the_single_track(name, R, v):
    """At the design's tightest turn, omega = v/R, the settled vehicle turns at (1 + d2) omega
    with |d2| the bound (the ratio is monotone in delta, largest at the tightest turn)."""
    params = fmu_parameters(name, "SingleTrackPlant")
    eq = equivalent_bounds("single_track", params, R=R, v=v)
    ratio = _steady_turn_rate(params, v, v / R) / (v / R)
    assert abs(ratio - 1.0) == pytest.approx(eq.d2_bar, rel=1e-6)
    # the small-angle gain is the understeer formula's v/(L + K v^2)
    L = params["lf"] + params["lr"]
    assert steady_yaw_gain(params, v) == pytest.approx(v / (L + understeer_gradient(params) * v**2),
                                                       rel=1e-9)


def test_conditions_fail_where_the_car_cannot_follow_the_design():
    params = fmu_parameters("f1tenth", "SingleTrackPlant")
    eq = equivalent_bounds("single_track", {**params, "tau_delta": 0.1}, R=0.5, v=3.0)
    failed = {c.name for c in eq.conditions if not c.holds}
    # R = 0.5 m < L/tan(delta_max) = 0.74 m; v^2/R = 18 m/s^2 > mu g; a steering lag
    assert failed == {"steering reach", "tyres in their linear range", "fast steering"}
    assert eq.tau_omega == 0.1
    with pytest.raises(ValueError, match="unknown vehicle"):
        equivalent_bounds("tricycle", params, R=1.0, v=1.0)


def test_design_prints_the_car_bounds_and_checks_the_design_with_them():
    out = subprocess.run([sys.executable, "-m", "cosim", "design", "--vehicle", "bicycle",
                          "--parameter-set", "f1tenth", "--R", "1", "--v", "2", "--d1-bar", "0",
                          "--d2-bar", "0.05", "--speed-tolerance", "0.01"],
                         capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    d2 = 0.05 + 0.01 + 0.05 * 0.01
    assert f"d1_bar = 0.01   d2_bar = {d2:.6g}" in out.stdout
    assert f"d1_bar = 0.01, d2_bar = {d2:g}" in out.stdout  # the design is checked with them
    assert "[holds] steering reach" in out.stdout
    assert "result: OK" in out.stdout
