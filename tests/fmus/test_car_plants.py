"""The car-like plant FMUs (BicyclePlant, SingleTrackPlant) under the contracts every plant keeps:
fmpy validate, one binary for co-simulation and Model Exchange, agreement with the Python
reference (plant_models/car.py), FMU state, refusals with a message; and the Dubins command
interface, which lets a controller drive them unchanged.

These FMUs are not in conftest.MODELS, whose contract tests assume the Dubins parameters (R):
the checks here are the car plants' own, each over both models and FMI versions where the
difference could show (the version shims), over one where it could not, so that the two models
add about 20 s to the suite."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from conftest import FMI_VERSIONS, fmu_path
from cosim.engine.fmus import Fmu, FmuError
from fmu_calls import messages, replay_after_restore, set_real
from plant_models.car import CarParams, CarStepper, course
from plant_models.disturbances import make_disturbance
from plant_models.vehicle_parameters import fmu_parameters

CAR_PLANTS = ("BicyclePlant", "SingleTrackPlant")
N_STATES = {"BicyclePlant": 5, "SingleTrackPlant": 7}
POSE = ("x", "y", "theta", "delta", "v_applied")


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("model", CAR_PLANTS)
def test_fmpy_validate_and_one_binary_for_both_interfaces(fmu_dir, model, version):
    path = str(fmu_path(fmu_dir, model, version))
    assert validate_fmu(path) == []
    md = read_model_description(path)
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier == model
    assert md.numberOfContinuousStates == N_STATES[model]
    names = {v.name for v in md.modelVariables}
    # the Dubins plant's interface, which the master connects (cosim.engine.master)
    assert {"omega", "v", "x", "y", "theta", "omega_applied", "v_applied"} <= names


def _commands(rng, n, every, v_max):
    """Random commands held for ``every`` steps: turn rates beyond the steering limit included."""
    out = []
    for k in range(n):
        if k % every == 0:
            held = (rng.uniform(-2.0, 2.0), rng.uniform(0.2, v_max))
        out.append(held)
    return out


def _against_reference(fmu_dir, model, version, params, disturbance=None, t_end=3.0, h=0.02,
                       seed=0):
    """The largest difference over the run of the pose, the steering angle and the speed
    between the FMU and the DOP853 reference under the same held commands."""
    p = CarParams.from_fmu(model, params)
    dist = None
    if disturbance:
        dist = make_disturbance(disturbance, params["d1_bar"], params["d2_bar"],
                                params.get("d1_freq", 0.5), params.get("d2_freq", 0.7),
                                params.get("seed", 0))
    ref = CarStepper(p, params.get("x0", 0.0), params.get("y0", 0.0), params.get("theta0", 0.0),
                     params.get("delay_delta", 0.0), dist)
    worst = 0.0
    rng = np.random.default_rng(seed)
    with Fmu(fmu_path(fmu_dir, model, version)) as fmu:
        fmu.setup()
        fmu.set(**params, **({"disturbance": disturbance} if disturbance else {}))
        fmu.exit_init()
        for k, (omega, v) in enumerate(_commands(rng, round(t_end / h), 10, p.v_max)):
            fmu.set(omega=omega, v=v)
            fmu.do_step(k * h, h)
            s = ref.step(k * h, h, omega, v)
            got = [fmu.get(n) for n in POSE]
            want = [s[0], s[1], course(p, s), s[3], s[4]]
            worst = max(worst, max(abs(a - b) for a, b in zip(got, want)))
            if model == "SingleTrackPlant":
                assert fmu.get("psi") == pytest.approx(s[2], abs=1e-4)
                assert fmu.get("beta") == pytest.approx(s[6], abs=1e-4)
    return worst


CHAIN = {"tau_delta": 0.1, "delay_delta": 0.05, "tau_v": 0.3}


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_ideal_bicycle_matches_its_reference_to_rk4_rounding(fmu_dir, version):
    """Without lags the angle and the speed are piecewise constant and the pose is smooth:
    RK4 at max_step = 1e-3 is at rounding against DOP853 at 1e-12."""
    assert _against_reference(fmu_dir, "BicyclePlant", version, {}) < 1e-10


@pytest.mark.parametrize("model,params,disturbance,tolerance", [
    # the rate limit's kinks (where |delta_ref - delta| = tau_delta delta_rate_max) are not split
    # at, so RK4 is second order across them: 1e-6 m and rad over the run
    ("BicyclePlant", {**CHAIN, "delta_rate_max": 2.0}, None, 1e-6),
    ("BicyclePlant", {**CHAIN, "d1_bar": 0.1, "d2_bar": 0.2}, "sine", 1e-6),
    # the tyres' eigenvalues reach -400 1/s at a few m/s: RK4's error at max_step = 1e-3 after a
    # steering jump is about (h lambda)^5 of a step's slip, 1e-5 m over the run
    ("SingleTrackPlant", {**fmu_parameters("f1tenth", "SingleTrackPlant"), "v_max": 6.0},
     None, 5e-5),
    ("SingleTrackPlant", {**fmu_parameters("passenger_car", "SingleTrackPlant"), **CHAIN,
                          "delta_rate_max": 0.4, "v_max": 15.0, "d1_bar": 0.1, "d2_bar": 0.1},
     "telegraph", 5e-5),
])
def test_fmu_matches_its_reference_with_the_steering_chain(fmu_dir, model, params, disturbance,
                                                           tolerance):
    assert _against_reference(fmu_dir, model, 3, params, disturbance) < tolerance


@pytest.mark.parametrize("model", CAR_PLANTS)
def test_model_exchange_agrees_with_co_simulation(fmu_dir, model):
    """CVode on the Model Exchange interface against the co-simulation RK4 (lags on, no dead
    time), constant commands: the same trajectory to the integrators' accuracy."""
    params = {"tau_delta": 0.15, "tau_v": 0.4, "omega": 0.5, "v": 0.7}
    if model == "SingleTrackPlant":
        params.update(fmu_parameters("f1tenth", "SingleTrackPlant"), v=3.0, v_max=5.0)
    path = str(fmu_path(fmu_dir, model, 3))
    out = ["x", "y", "theta", "delta", "v_applied"]
    kw = dict(stop_time=4.0, output_interval=0.05, start_values=params, output=out)
    me = simulate_fmu(path, fmi_type="ModelExchange", relative_tolerance=1e-10, **kw)
    cs = simulate_fmu(path, fmi_type="CoSimulation", **kw)
    assert me["v_applied"][-1] > 0.9 * params["v"]  # the lag has let the speed up
    for name in out:
        np.testing.assert_allclose(me[name], cs[name], rtol=0, atol=1e-6, err_msg=name)


def test_model_exchange_refuses_a_dead_time_with_its_reason(fmu_dir):
    path = str(fmu_path(fmu_dir, "BicyclePlant", 2))
    logged = []
    with pytest.raises(FMICallException, match="ExitInitializationMode"):
        simulate_fmu(path, fmi_type="ModelExchange", stop_time=1.0,
                     start_values={"delay_delta": 0.1}, logger=lambda *a: logged.append(a[4]))
    assert any(b"the Model Exchange interface has no dead time" in m for m in logged)


def test_without_its_limits_the_bicycle_is_the_dubins_plant(fmu_dir):
    """Inside the steering limit the adapter inverts the kinematics, psi' = v tan(delta)/L =
    omega: the bicycle drives as the DubinsPlant of the same turning radius, so a controller
    designed for the Dubins vehicle drives it unchanged."""
    rng = np.random.default_rng(5)
    with Fmu(fmu_path(fmu_dir, "BicyclePlant", 3)) as car, \
            Fmu(fmu_path(fmu_dir, "DubinsPlant", 3)) as dubins:
        for f in (car, dubins):
            f.setup()
            f.set(x0=0.5, theta0=0.3, v_max=0.8)
            f.exit_init()
        for k in range(200):
            cmd = dict(omega=rng.uniform(-0.9, 0.9), v=rng.uniform(0.3, 0.8))  # |omega| < v/R
            for f in (car, dubins):
                f.set(**cmd)
                f.do_step(k * 0.01, 0.01)
            for n in ("x", "y", "theta", "omega_applied", "v_applied"):
                assert car.get(n) == pytest.approx(dubins.get(n), abs=1e-12), n


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("model", CAR_PLANTS)
def test_a_restored_state_replays_bit_for_bit(fmu_dir, model, version):
    """Mid-run state (lags, dead time's line, telegraph) serialised and restored into a fresh
    instance continues exactly as the uninterrupted run."""
    params = {**CHAIN, "disturbance": "telegraph", "seed": 3}
    if model == "SingleTrackPlant":
        params.update(fmu_parameters("f1tenth", "SingleTrackPlant"), v_max=4.0)

    def drive(f, k0, k1, rows):
        for k in range(k0, k1):
            f.set(omega=math.sin(0.05 * k), v=1.0 + 0.5 * math.cos(0.03 * k))
            f.do_step(k * 0.02, 0.02)
            rows.append(tuple(f.get(f.output_names).values()))

    full, resumed = replay_after_restore(fmu_path(fmu_dir, model, version), params, drive,
                                         50, 100)
    assert resumed == full


@pytest.mark.parametrize("model,params,message", [
    ("BicyclePlant", {"tau_delta": 1e-9}, "tau_delta = 1e-09 s is below 1e-06 s"),
    ("BicyclePlant", {"tau_v": 1e-8}, "tau_v = 1e-08 s is below"),
    ("SingleTrackPlant", {"delta_rate_max": 0.4}, "but tau_delta = 0"),
    ("BicyclePlant", {"disturbance": "gusts"}, "gusts"),
])
def test_inadmissible_parameters_are_refused_with_the_reason(fmu_dir, model, params, message):
    with Fmu(fmu_path(fmu_dir, model, 2)) as fmu:
        fmu.setup()
        fmu.set(**params)
        with pytest.raises(FmuError, match="ExitInitializationMode"):
            fmu.exit_init()
        assert message in messages(fmu)


@pytest.mark.parametrize("model", CAR_PLANTS)
def test_non_finite_and_out_of_range_values_are_rejected_not_clamped(fmu_dir, model):
    with Fmu(fmu_path(fmu_dir, model, 3)) as fmu:
        fmu.setup()
        for bad in (math.nan, math.inf):
            with pytest.raises(FMICallException):
                set_real(fmu, "omega", bad)
        assert fmu.get("omega") == 0.0
        assert "is not a finite number; the value was rejected" in messages(fmu)
        with pytest.raises(FMICallException):
            set_real(fmu, "delta_max", 2.0)
        assert "delta_max = 2 is above its maximum" in messages(fmu)


@pytest.mark.parametrize("model", CAR_PLANTS)
@pytest.mark.parametrize("corner", ["max", "min"])
def test_every_parameter_at_its_range_end_gives_finite_outputs_or_an_error(fmu_dir, model, corner):
    """All Real parameters at their declared max (or min), inputs at their extremes: each step
    either fails with a message or gives finite outputs (the tyres' 1/v terms included)."""
    with Fmu(fmu_path(fmu_dir, model, 3)) as fmu:
        fmu.setup()
        corner_values = {}
        for name in fmu.parameter_names:
            v = fmu.variables[name]
            if v.type == "Real" and name not in ("x0", "y0", "theta0", "max_step"):
                corner_values[name] = float(v.max if corner == "max" else v.min)
        # a rate limit needs a lag: at "min" both are 0, at "max" both are set
        fmu.set(**corner_values)
        fmu.exit_init()
        for k, extreme in enumerate((1.0, -1.0, 0.5)):
            fmu.set(**{n: extreme * float(fmu.variables[n].max) for n in ("omega", "v")})
            try:
                fmu.do_step(k * 0.1, 0.1)
            except FmuError as e:
                assert "not finite" in str(e) or "RK4 steps" in str(e), str(e)
                return
            outputs = [fmu.get(n) for n in fmu.output_names if fmu.variables[n].type == "Real"]
            assert all(math.isfinite(v) for v in outputs), outputs
