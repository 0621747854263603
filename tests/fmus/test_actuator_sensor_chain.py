"""The actuator and sensor chain of every plant (DubinsPlant, BicyclePlant, SingleTrackPlant):
the command's quantisation and discrete slew-rate limit (fmu_src/lib/actuator.c) and the pose
sensor's delay and seeded noise (fmu_src/lib/sensor.c). Off by default, with the readings
x_meas, y_meas, theta_meas the pose itself; on, the FMU agrees bit for bit with the Python
references (plant_models/actuator.py, plant_models/sensor.py), which run the same arithmetic on
the same libm; FMU state carries the chain; co-simulation only where it needs steps."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException

from conftest import FMI_VERSIONS, fmu_path
from cosim.engine.fmus import Fmu, FmuError
from fmu_calls import messages, replay_after_restore, set_real
from plant_models.actuator import command_quantise, command_slew
from plant_models.sensor import PoseSensor, sensor_normal
from plant_models.vehicle_parameters import fmu_parameters

PLANTS = ("DubinsPlant", "BicyclePlant", "SingleTrackPlant")
POSE = ("x", "y", "theta")
H = 0.02
#: the command name of each plant's chain: the turn rate, or the adapter's steering angle
COMMAND = {"DubinsPlant": "omega", "BicyclePlant": "delta", "SingleTrackPlant": "delta"}


def _base(model):
    if model == "SingleTrackPlant":
        return {**fmu_parameters("f1tenth", "SingleTrackPlant"), "v_max": 4.0}
    return {}


def _commands(k):
    return 1.7 * math.sin(0.07 * k) + 0.4 * math.sin(0.31 * k), 1.0 + 0.5 * math.cos(0.03 * k)


def _run(model, version, fmu_dir, params, n=150, commands=_commands):
    """The outputs at the start and after each of n steps of H under the commands."""
    rows = []
    with Fmu(fmu_path(fmu_dir, model, version)) as f:
        f.setup()
        f.set(**_base(model), **params)
        f.exit_init()
        rows.append(f.get(f.output_names))
        for k in range(n):
            omega, v = commands(k)
            f.set(omega=omega, v=v)
            f.do_step(k * H, H)
            rows.append(f.get(f.output_names))
    return rows


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("model", PLANTS)
def test_off_by_default_the_readings_are_the_pose(fmu_dir, model, version):
    for row in _run(model, version, fmu_dir, {"disturbance": "sine", "d1_bar": 0.1,
                                                 "d2_bar": 0.1}):
        for name in POSE:
            assert row[name + "_meas"] == row[name]


def _adapter(defaults, params, omega, v):
    """The steering adapter of fmu_src/lib/car.c, delta = atan(L omega / v) within delta_max."""
    p = {**defaults, **params}
    L = p["L"] if "L" in p else p["lf"] + p["lr"]
    v_cmd = min(max(v, 0.0), p["v_max"])
    return min(max(math.atan2(L * omega, v_cmd), -p["delta_max"]), p["delta_max"])


def _defaults(fmu_dir, model):
    with Fmu(fmu_path(fmu_dir, model, 3)) as f:
        return {n: float(f.variables[n].start) for n in ("L", "lf", "lr", "delta_max", "v_max")
                if n in f.variables}


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("model", PLANTS)
@pytest.mark.parametrize("chain", [{"quant": 0.05}, {"quant": 0.02, "slew": 1.5}])
def test_quantised_slew_limited_command_is_the_references(fmu_dir, model, version, chain):
    """Without lag and dead time the command in force is the chain's output itself (omega_lag
    of the DubinsPlant, delta of a car): equal at every point to command_slew(command_quantise)."""
    cmd = COMMAND[model]
    params = {f"quant_{cmd}": chain["quant"], f"slew_{cmd}": chain.get("slew", 0.0)}
    rows = _run(model, version, fmu_dir, params)
    defaults = {**_defaults(fmu_dir, model), **_base(model)} if model != "DubinsPlant" else {}
    held = 0.0
    quantised_seen = set()
    for k, row in enumerate(rows[1:]):
        omega, v = _commands(k)
        u = omega if model == "DubinsPlant" else _adapter(defaults, params, omega, v)
        held = command_slew(held, command_quantise(u, chain["quant"]), chain.get("slew", 0.0), H)
        got = row["omega_lag"] if model == "DubinsPlant" else row["delta"]
        assert got == held, k
        quantised_seen.add(held)
    if "slew" not in chain:  # the command takes only multiples of the resolution
        assert all(abs(u / chain["quant"] - round(u / chain["quant"])) < 1e-9
                   for u in quantised_seen)


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_dubins_chain_is_the_plant_driven_by_the_chained_command(fmu_dir, version):
    """The whole trajectory with quantisation and slew limit (lag and delay on) equals, bit for
    bit, that of the plant without them driven by the reference's chained command."""
    actuated = {"tau_omega": 0.05, "delay_omega": 0.03}
    chained = [0.0]

    def chained_commands(k):
        omega, v = _commands(k)
        chained[0] = command_slew(chained[0], command_quantise(omega, 0.05), 2.0, H)
        return chained[0], v

    on = _run("DubinsPlant", version, fmu_dir, {**actuated, "quant_omega": 0.05,
                                                 "slew_omega": 2.0})
    off = _run("DubinsPlant", version, fmu_dir, actuated, commands=chained_commands)
    for a, b in zip(on[1:], off[1:]):
        for name in (*POSE, "omega_lag", "omega_applied"):
            assert a[name] == b[name], name


SENSOR = {"sensor_delay": 0.05, "sigma_xy": 0.01, "sigma_theta": 0.005, "sensor_seed": 7}


@pytest.mark.parametrize("model,version", [(m, v) for m in PLANTS for v in FMI_VERSIONS
                                           if m == "DubinsPlant" or v == 3])
def test_sensor_readings_are_the_references_and_leave_the_vehicle_alone(fmu_dir, model, version):
    """The readings are the reference's delayed, noisy pose of the FMU's own trajectory, bit
    for bit; the vehicle itself moves as without the sensor."""
    rows = _run(model, version, fmu_dir, SENSOR)
    plain = _run(model, version, fmu_dir, {})
    sensor = PoseSensor(SENSOR["sensor_delay"], (0.01, 0.01, 0.005), 7,
                        tuple(float(rows[0][n]) for n in POSE))
    for k, (row, bare) in enumerate(zip(rows, plain)):
        pose = [row[n] for n in POSE]
        assert pose == [bare[n] for n in POSE]
        assert [row[n + "_meas"] for n in POSE] == sensor.read(k * H, pose), k
        sensor.step(k * H, pose)
    # the delay shows: after 0.05 s the reading is the pose of three steps (0.06 s) before, up
    # to the noise
    assert abs(rows[100]["x_meas"] - rows[97]["x"]) < 5 * 0.01
    assert abs(rows[100]["x_meas"] - rows[100]["x"]) > abs(rows[100]["x"] - rows[97]["x"]) / 4


def test_noise_stream_is_standard_normal_and_independent_per_channel_and_seed():
    """20000 draws: mean and variance of N(0, 1) within 5 standard errors; the channels and the
    seeds are different streams (correlation within 5 standard errors of 0)."""
    n = 20000
    z = np.array([[sensor_normal(s, c, k) for k in range(n)] for s, c in ((0, 0), (0, 1), (1, 0))])
    se = 1.0 / math.sqrt(n)
    assert abs(z[0].mean()) < 5 * se
    assert abs(z[0].var() - 1.0) < 5 * math.sqrt(2.0) * se
    assert abs(np.corrcoef(z[0], z[1])[0, 1]) < 5 * se
    assert abs(np.corrcoef(z[0], z[2])[0, 1]) < 5 * se


@pytest.mark.parametrize("model,version", [("DubinsPlant", 2), ("DubinsPlant", 3),
                                           ("BicyclePlant", 2), ("SingleTrackPlant", 3)])
def test_a_restored_state_carries_the_chain(fmu_dir, model, version):
    """Mid-run state (the slew limiter's held command, the sensor's samples and its noise
    counter) serialised and restored into a fresh instance continues exactly."""
    cmd = COMMAND[model]
    params = {**_base(model), **SENSOR, f"quant_{cmd}": 0.01, f"slew_{cmd}": 1.0}

    def drive(f, k0, k1, rows):
        for k in range(k0, k1):
            omega, v = _commands(k)
            f.set(omega=omega, v=v)
            f.do_step(k * H, H)
            rows.append(tuple(f.get(f.output_names).values()))

    full, resumed = replay_after_restore(fmu_path(fmu_dir, model, version), params, drive,
                                         40, 80)
    assert resumed == full


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("model,name", [("DubinsPlant", "slew_omega"),
                                        ("DubinsPlant", "sensor_delay"),
                                        ("BicyclePlant", "sigma_xy"),
                                        ("SingleTrackPlant", "slew_delta")])
def test_model_exchange_refuses_what_needs_communication_steps(fmu_dir, model, name, version):
    logged = []
    with pytest.raises(FMICallException, match="ExitInitializationMode"):
        simulate_fmu(str(fmu_path(fmu_dir, model, version)), fmi_type="ModelExchange",
                     stop_time=0.1, start_values={**_base(model), name: 0.1},
                     logger=lambda *a: logged.append(a[-1]))
    text = b" ".join(m if isinstance(m, bytes) else str(m).encode() for m in logged)
    assert f"{name} = 0.1: the Model Exchange interface has no communication steps".encode() in text


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_model_exchange_takes_the_quantisation(fmu_dir, version):
    """Quantisation is algebraic: Model Exchange applies it (turn rate 0.33 -> 0.3 at 0.1)."""
    res = simulate_fmu(str(fmu_path(fmu_dir, "DubinsPlant", version)), fmi_type="ModelExchange",
                       stop_time=1.0, output=["theta", "omega_lag"],
                       start_values={"quant_omega": 0.1, "omega": 0.33, "v": 0.5, "R": 0.1,
                                     "v_max": 1.0})
    assert res["omega_lag"][-1] == pytest.approx(0.3, abs=1e-12)
    assert res["theta"][-1] == pytest.approx(0.3, rel=1e-6)


@pytest.mark.parametrize("model", PLANTS)
@pytest.mark.parametrize("name", ["quant_omega", "slew_omega", "sensor_delay", "sigma_xy",
                                  "sigma_theta"])
def test_negative_and_non_finite_chain_parameters_are_refused(fmu_dir, model, name):
    name = name.replace("omega", COMMAND[model])
    with Fmu(fmu_path(fmu_dir, model, 3)) as fmu:
        fmu.setup()
        with pytest.raises(FMICallException):
            set_real(fmu, name, -0.5)
        assert f"{name} = -0.5 is below its minimum" in messages(fmu)
        with pytest.raises(FMICallException):
            set_real(fmu, name, math.nan)
        assert "is not a finite number; the value was rejected" in messages(fmu)
        assert fmu.get(name) == 0.0


def test_a_sensor_delay_beyond_the_samples_is_refused_at_the_step(fmu_dir):
    with Fmu(fmu_path(fmu_dir, "DubinsPlant", 2)) as fmu:
        fmu.setup()
        fmu.set(sensor_delay=20.0)
        fmu.exit_init()
        with pytest.raises(FmuError, match="DoStep"):
            for k in range(1100):
                fmu.do_step(k * 0.01, 0.01)
        assert k == 1024
        assert "sensor_delay = 20 s needs more than the 1024 pose samples" in messages(fmu)
