"""The car-like plants' Python reference (plant_models/car.py) against the library made for it,
``commonroad-vehicle-models`` (CommonRoad's KS and ST), and the reference's own steering chain.

Both sides are driven open loop by the same smooth steering-rate and acceleration inputs
(CommonRoad's u1, u2, inside its steering and acceleration constraints, so those clip nothing)
and integrated by scipy's DOP853 at rtol 1e-10: what is left of their difference is the
integrators' error, far below the 1e-6 relative agreement asserted."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import importer
from plant_models import car
from plant_models.vehicle_parameters import PARAMETER_SETS, fmu_parameters

RTOL, ATOL = 1e-10, 1e-12
#: The agreement the references must reach, relative to each component's largest magnitude.
AGREEMENT = 1e-6


def _commonroad(vehicle_id: int):
    importer("vehiclemodels", "commonroad-vehicle-models")
    from vehiclemodels.vehicle_parameters import setup_vehicle_parameters

    return setup_vehicle_parameters(vehicle_id=vehicle_id)


def _ours(cr, dynamic: bool) -> car.CarParams:
    """CommonRoad's parameters as ours: its ST derives mu and the cornering stiffnesses from the
    tyre (vehicle_dynamics_st)."""
    mu, c_s = cr.tire.p_dy1, -cr.tire.p_ky1 / cr.tire.p_dy1
    if not dynamic:  # KS: the rear axle, the wheelbase a + b
        return car.CarParams(dynamic=False, lf=0.0, lr=cr.a + cr.b, delta_max=cr.steering.max,
                             v_max=cr.longitudinal.v_max)
    return car.CarParams(dynamic=True, lf=cr.a, lr=cr.b, m=cr.m, I_z=cr.I_z, h_s=cr.h_s, C_Sf=c_s,
                         C_Sr=c_s, mu=mu, delta_max=cr.steering.max, v_max=cr.longitudinal.v_max)


def _inputs(t, rate_amplitude, accel_amplitude):
    """Steering rate and acceleration: two incommensurate sines each."""
    u0 = rate_amplitude * (0.7 * math.sin(1.3 * t) + 0.3 * math.cos(2.9 * t))
    u1 = accel_amplitude * (0.6 * math.sin(0.8 * t + 0.4) + 0.4 * math.sin(2.1 * t))
    return u0, u1


#: Our index of each component of CommonRoad's state (x, y, delta, v, psi[, yaw rate, beta]).
_KS_ORDER = (car.X, car.Y, car.DELTA, car.V, car.PSI)
_ST_ORDER = (*_KS_ORDER, car.YAW_RATE, car.BETA)


def _max_relative_error(dynamic, cr, v0, rate_amplitude, accel_amplitude, t_end):
    from vehiclemodels.vehicle_dynamics_ks import vehicle_dynamics_ks
    from vehiclemodels.vehicle_dynamics_st import vehicle_dynamics_st

    p = _ours(cr, dynamic)
    order = _ST_ORDER if dynamic else _KS_ORDER
    f_cr = vehicle_dynamics_st if dynamic else vehicle_dynamics_ks
    ours0 = np.array([1.0, -2.0, 0.3, 0.02, v0, 0.0, 0.0])
    cr0 = np.zeros(len(order))
    for i_cr, i_ours in enumerate(order):
        cr0[i_cr] = ours0[i_ours]
    times = np.linspace(0.0, t_end, 201)

    def theirs(t, x):
        return f_cr(list(x), list(_inputs(t, rate_amplitude, accel_amplitude)), cr)

    def mine(t, s):
        return car.body_rhs(p, s, *_inputs(t, rate_amplitude, accel_amplitude))

    a = solve_ivp(theirs, (0.0, t_end), cr0, method="DOP853", rtol=RTOL, atol=ATOL, t_eval=times)
    b = solve_ivp(mine, (0.0, t_end), ours0, method="DOP853", rtol=RTOL, atol=ATOL, t_eval=times)
    assert a.success and b.success
    errors = []
    for i_cr, i_ours in enumerate(order):
        scale = np.max(np.abs(a.y[i_cr]))
        errors.append(np.max(np.abs(b.y[i_ours] - a.y[i_cr])) / scale)
    # the inputs stayed inside CommonRoad's constraints, so that they clipped nothing
    assert np.all(np.abs(b.y[car.DELTA]) < cr.steering.max)
    assert np.all(b.y[car.V] > 0.0)
    print(f"{'ST' if dynamic else 'KS'}, v0 = {v0} m/s: max relative error {max(errors):.2e}")
    return max(errors), b.y


@pytest.mark.parametrize("vehicle_id", [1, 2, 3])
def test_kinematic_reference_matches_commonroad_ks(vehicle_id):
    worst, _ = _max_relative_error(False, _commonroad(vehicle_id), v0=8.0, rate_amplitude=0.3,
                                   accel_amplitude=2.0, t_end=10.0)
    assert worst < AGREEMENT


@pytest.mark.parametrize("vehicle_id", [1, 2, 3])
def test_dynamic_reference_matches_commonroad_st(vehicle_id):
    worst, y = _max_relative_error(True, _commonroad(vehicle_id), v0=12.0, rate_amplitude=0.3,
                                   accel_amplitude=2.0, t_end=10.0)
    assert worst < AGREEMENT
    assert np.max(np.abs(y[car.BETA])) > 1e-3  # the run exercised the tyres' slip


def test_dynamic_reference_matches_commonroad_st_below_its_switch_speed():
    """Below 0.1 m/s CommonRoad's ST runs its kinematic model about the centre of gravity."""
    worst, y = _max_relative_error(True, _commonroad(2), v0=0.05, rate_amplitude=0.3,
                                   accel_amplitude=0.01, t_end=3.0)
    assert np.all(y[car.V] < car.ST_SWITCH_SPEED)
    assert worst < AGREEMENT


def test_the_kinematic_model_is_the_dubins_vehicle_with_turn_rate_v_tan_delta_over_L():
    """KS with d1, d2 is eq. (1) with omega = v tan(delta)/L: d2 scales the turn rate."""
    p = car.CarParams(dynamic=False, lf=0.0, lr=2.5, delta_max=0.6, v_max=30.0)
    s = [0.0, 0.0, 0.4, 0.2, 5.0, 0.0, 0.0]
    ds = car.body_rhs(p, s, 0.0, 0.0, d1=0.1, d2=-0.2)
    assert ds[car.X] == pytest.approx(1.1 * 5.0 * math.cos(0.4), rel=1e-15)
    assert ds[car.PSI] == pytest.approx(0.8 * 5.0 * math.tan(0.2) / 2.5, rel=1e-15)


def test_the_steering_adapter_inverts_the_kinematic_turn_rate_inside_its_limit():
    L, v = 0.3302, 0.8
    for omega in (-0.9, -0.3, 0.0, 0.4, 0.9):  # |omega| < v tan(0.39)/L = 0.995
        delta = car.steering_command(omega, v, L, 0.39)
        assert v * math.tan(delta) / L == pytest.approx(omega, abs=1e-14)
    assert car.steering_command(5.0, v, L, 0.39) == 0.39  # beyond the limit: full lock
    assert car.steering_command(0.1, 0.0, L, 0.39) == 0.39  # at rest a turn is full lock
    assert car.steering_command(0.0, 0.0, L, 0.39) == 0.0


def test_the_steering_chain_limits_the_rate_and_lags():
    p = car.CarParams(dynamic=False, lf=0.0, lr=2.5, delta_max=0.6, v_max=30.0, tau_delta=0.2,
                      delta_rate_max=0.4)
    assert car.steering_rate(p, 0.0, 0.5) == 0.4  # (0.5 - 0)/0.2 = 2.5, limited
    assert car.steering_rate(p, 0.45, 0.5) == pytest.approx(0.25)  # below the limit: the lag
    assert car.steering_rate(p.with_(tau_delta=0.0, delta_rate_max=0.0), 0.0, 0.5) == 0.0


@pytest.mark.parametrize("name", sorted(PARAMETER_SETS))
def test_parameter_sets_are_complete_for_both_plants(name):
    st = fmu_parameters(name, "SingleTrackPlant")
    ks = fmu_parameters(name, "BicyclePlant")
    assert ks["L"] == pytest.approx(st["lf"] + st["lr"])
    for params, model in ((ks, "BicyclePlant"), (st, "SingleTrackPlant")):
        p = car.CarParams.from_fmu(model, params)
        assert p.wheelbase == pytest.approx(ks["L"]) and p.delta_max == st["delta_max"]
    with pytest.raises(ValueError, match="unknown parameter set"):
        fmu_parameters("tractor", "BicyclePlant")
