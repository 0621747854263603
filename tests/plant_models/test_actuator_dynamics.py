"""DubinsPlant's actuator dynamics (docs/design.md, "Plant: actuator dynamics"): the transport
delay delay_omega and the first-order lag tau_omega on the turn rate, in front of the limit of
eq. (2). Without them the plant applies the command itself; the lag's step response is
1 - exp(-t/tau); the delay shifts the held command by exactly delay_omega; the co-simulation
plant agrees with the DOP853 reference and with the Model Exchange interface; values outside
the documented ranges are refused with a message."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from conftest import FMI_VERSIONS, fmu_path
from cosim.engine.fmus import Fmu, FmuError
from plant_models.disturbances import make_disturbance
from plant_models.actuator import DelayLine
from plant_models.dubins import saturate, step_reference_actuated

R, V_MAX = 0.8, 0.8
H = 0.01


def _commands(n: int, seed: int = 5) -> np.ndarray:
    """Turn-rate commands beyond the limit v/R = 1 rad/s and inside it, and speeds."""
    rng = np.random.default_rng(seed)
    return np.stack([rng.uniform(-1.6, 1.6, n), rng.uniform(-0.1, 1.0, n)], axis=1)


def _run(path, params: dict, commands: np.ndarray, h: float = H,
         names=("x", "y", "theta", "omega_lag", "omega_applied", "v_applied")) -> np.ndarray:
    """Co-simulation under the held commands (omega_k, v_k) over [k h, (k+1) h): the outputs at
    each communication point after its command is set, and after the last step."""
    rows = []
    with Fmu(path) as f:
        f.set(R=R, v_max=V_MAX, **params)
        f.setup(0.0)
        f.exit_init()
        for k, (omega, v) in enumerate(commands):
            f.set(omega=float(omega), v=float(v))
            rows.append(list(f.get(list(names)).values()))
            f.do_step(k * h, h)
        rows.append(list(f.get(list(names)).values()))
    return np.array(rows)


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_without_lag_and_delay_the_vehicle_turns_at_the_limited_command(fmu_dir, version):
    """tau_omega = delay_omega = 0 (the defaults): the lag's output is the command itself and
    omega_applied is eq. (2) of it, exactly, at every communication point; der(omega_lag) = 0,
    der(theta) = omega_applied with no disturbance. The pose is bit-identical to the plant
    without actuator dynamics (docs/design.md: the same RK4 arithmetic)."""
    path = fmu_path(fmu_dir, "DubinsPlant", version)
    commands = _commands(200)
    names = ("omega_lag", "omega_applied", "v_applied", "der(omega_lag)", "der(theta)")
    rows = _run(path, {}, commands, names=names)[:-1]
    expected = np.array([saturate(w, v, R, V_MAX) for w, v in commands])
    np.testing.assert_array_equal(rows[:, 0], commands[:, 0])
    np.testing.assert_array_equal(rows[:, 1:3], expected)
    np.testing.assert_array_equal(rows[:, 3], 0.0)
    np.testing.assert_array_equal(rows[:, 4], rows[:, 1])
    explicit = _run(path, dict(tau_omega=0.0, delay_omega=0.0), commands)
    np.testing.assert_array_equal(explicit, _run(path, {}, commands))


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("h", [1e-3, 0.01, 0.25])
def test_lag_step_response_is_one_minus_exp(fmu_dir, version, h):
    """A unit-free step u = 0.5 rad/s from rest: omega_lag = u (1 - exp(-t/tau)) and
    theta = u (t - tau (1 - exp(-t/tau))).

    omega_lag: the lag is solved exactly over each sub-step, so only rounding remains, of
    order eps per sub-step (1e-13 covers 1000 sub-steps). theta: RK4 on theta' = w(t) is
    Simpson's rule, whose error is at most dt^4/2880 integral |w''''| = dt^4 u/(2880 tau^3)
    at dt = max_step = 1e-3 (the plant's sub-step), plus rounding."""
    tau, u, max_step = 0.03, 0.5, 1e-3
    n = round(1.0 / h)
    rows = _run(fmu_path(fmu_dir, "DubinsPlant", version), dict(tau_omega=tau, max_step=max_step),
                np.tile([u, 0.8], (n, 1)), h=h, names=("omega_lag", "theta", "omega_applied"))
    t = np.arange(n + 1) * h
    decay = 1.0 - np.exp(-t / tau)
    np.testing.assert_allclose(rows[:, 0], u * decay, rtol=0, atol=1e-13)
    simpson = max_step**4 * u / (2880.0 * tau**3)
    np.testing.assert_allclose(rows[:, 1], u * (t - tau * decay), rtol=0,
                               atol=1.01 * simpson + 1e-14)
    assert np.max(np.abs(rows[:, 1] - u * (t - tau * decay))) > 0.1 * simpson or h == 0.25
    np.testing.assert_array_equal(rows[:, 2], rows[:, 0])  # u < v/R: the limit does not act


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_the_limit_applies_to_the_lagged_rate(fmu_dir, version):
    """A command of 5 rad/s against the limit v/R = 1 rad/s: the lag's output rises towards
    5 rad/s unlimited; the vehicle turns at min(omega_lag, 1) (eq. 2 on the lag's output)."""
    tau = 0.2
    rows = _run(fmu_path(fmu_dir, "DubinsPlant", version), dict(tau_omega=tau),
                np.tile([5.0, 0.8], (100, 1)), names=("omega_lag", "omega_applied"))
    t = np.arange(101) * H
    np.testing.assert_allclose(rows[:, 0], 5.0 * (1.0 - np.exp(-t / tau)), rtol=0, atol=1e-13)
    np.testing.assert_array_equal(rows[:, 1], np.minimum(rows[:, 0], 1.0))
    assert rows[-1, 0] > 4.0 and rows[-1, 1] == 1.0


def _expected_delayed(commands: np.ndarray, delay: float, h: float) -> np.ndarray:
    """The command in force at each communication point k h: the last u_j with
    j h + delay <= k h (0 before the first), computed from indices, not from times."""
    out = []
    for k in range(len(commands) + 1):
        j = math.floor(k - delay / h + 1e-9)
        out.append(commands[j, 0] if j >= 0 else 0.0)
    return np.array(out)


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("delay", [0.05, 0.037, 0.004])
def test_delay_shifts_the_held_command_by_exactly_delay_omega(fmu_dir, version, delay):
    """The command held from t_k is in force from t_k + delay_omega: at every communication
    point the lag's output (no lag: the delayed command) equals the command held at
    t - delay_omega, exactly; for a delay of whole steps the heading is the undelayed heading
    shifted by those steps (no disturbance: the same rates), and for any delay it is the
    reference's (DOP853 on the same delayed pieces) to 1e-12 (theta is piecewise linear in t,
    which RK4 integrates exactly up to rounding)."""
    path = fmu_path(fmu_dir, "DubinsPlant", version)
    commands = _commands(120)
    commands[:, 1] = 0.8  # the limit v/R = 1 rad/s is the same at every step
    delayed = _run(path, dict(delay_omega=delay), commands)
    np.testing.assert_array_equal(delayed[:, 3], _expected_delayed(commands, delay, H))
    np.testing.assert_array_equal(delayed[:, 4], np.clip(delayed[:, 3], -1.0, 1.0))
    m = delay / H
    if abs(m - round(m)) < 1e-9:
        m = round(m)
        plain = _run(path, {}, commands)
        # the same rates m steps later; only the sub-step lengths (b - a at other times a, b)
        # round differently: a few ulps of theta per step
        np.testing.assert_allclose(delayed[m:, 2], plain[:-m, 2], rtol=0, atol=1e-14)
    line, state = DelayLine(delay), np.zeros(4)
    theta = [0.0]
    for k, (omega, v) in enumerate(commands):
        state = step_reference_actuated(state, k * H, H, line.pieces(k * H, H, omega), v, R,
                                        V_MAX, 0.0)
        theta.append(state[2])
    np.testing.assert_allclose(delayed[:, 2], theta, rtol=0, atol=1e-12)


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_the_delay_line_stays_exact_as_its_ring_wraps_around(fmu_dir, version):
    """3000 steps of 1 ms with a delay of 23.7 steps: the ring of 1024 held commands wraps
    around twice; the command in force stays the one held at t - delay_omega, exactly."""
    commands = _commands(3000, seed=8)
    rows = _run(fmu_path(fmu_dir, "DubinsPlant", version), dict(delay_omega=0.0237), commands,
                h=1e-3, names=("omega_lag",))
    np.testing.assert_array_equal(rows[:, 0], _expected_delayed(commands, 0.0237, 1e-3))


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("kind", ["none", "random", "telegraph"])
def test_lag_and_delay_match_the_reference(fmu_dir, version, kind):
    """tau_omega = 30 ms, delay_omega = 25 ms (2.5 steps) under varying commands and each kind
    of profile: the co-simulation plant against DOP853 (rtol = atol = 1e-12) on the same delayed
    pieces. 1e-9: RK4 at max_step = 1e-3 on a lag of 30 ms (the Simpson bound of
    test_lag_step_response_is_one_minus_exp per command change) over 100 steps."""
    tau, delay = 0.03, 0.025
    commands = _commands(100, seed=11)
    params = dict(tau_omega=tau, delay_omega=delay, disturbance=kind, seed=3)
    rows = _run(fmu_path(fmu_dir, "DubinsPlant", version), params, commands)
    dist = make_disturbance(kind, 0.1, 0.1, seed=3)
    line, state = DelayLine(delay), np.zeros(4)
    reference = [state]
    for k, (omega, v) in enumerate(commands):
        state = step_reference_actuated(state, k * H, H, line.pieces(k * H, H, omega), v, R,
                                        V_MAX, tau, dist)
        reference.append(state)
    reference = np.array(reference)
    np.testing.assert_allclose(rows[:, :4], reference, rtol=0, atol=1e-9)
    assert np.ptp(rows[:, 3]) > 1.0  # the lag moved


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("kind", ["none", "random", "telegraph"])
def test_model_exchange_with_lag_agrees_with_co_simulation(fmu_dir, version, kind):
    """The lag as the fourth continuous state under CVode (rtol 1e-12), against the co-simulation
    plant's exact lag and RK4, with a command the limit cuts (3 rad/s > v/R): 2e-9, as the
    Model Exchange tests without lag."""
    path = str(fmu_path(fmu_dir, "DubinsPlant", version))
    start = dict(omega=3.0, v=0.9, x0=1.0, y0=2.0, theta0=0.3, R=R, v_max=V_MAX, tau_omega=0.4,
                 disturbance=kind, seed=3)
    names = ["x", "y", "theta", "omega_lag", "omega_applied"]
    me = simulate_fmu(path, fmi_type="ModelExchange", stop_time=5.0, output_interval=0.1,
                      relative_tolerance=1e-12, record_events=False, start_values=start,
                      output=names)
    cs = simulate_fmu(path, fmi_type="CoSimulation", stop_time=5.0, step_size=1e-3,
                      output_interval=0.1, start_values=start, output=names)
    assert len(me) == len(cs) == 51
    for name in names:
        np.testing.assert_allclose(me[name], cs[name], rtol=0, atol=2e-9, err_msg=name)
    assert cs["omega_lag"][-1] > 2.5 and cs["omega_applied"][-1] == 0.8 / R


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_fmus_with_the_actuator_parameters_pass_fmpy_validate(fmu_dir, version):
    assert validate_fmu(str(fmu_path(fmu_dir, "DubinsPlant", version))) == []


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("name,value,says", [
    ("tau_omega", -0.01, "tau_omega = -0.01 is below its minimum 0; the value was rejected"),
    ("tau_omega", math.nan, "tau_omega = nan is not a finite number"),
    ("tau_omega", math.inf, "tau_omega = inf is not a finite number"),
    ("tau_omega", 2e3, "tau_omega = 2000 is above its maximum 1000; the value was rejected"),
    ("delay_omega", -1e-3, "delay_omega = -0.001 is below its minimum 0; the value was rejected"),
    ("delay_omega", math.nan, "delay_omega = nan is not a finite number"),
    ("delay_omega", 1e4, "delay_omega = 10000 is above its maximum 1000; the value was rejected"),
])
def test_values_outside_the_ranges_are_refused(fmu_dir, version, name, value, says):
    with Fmu(fmu_path(fmu_dir, "DubinsPlant", version)) as f:
        f.setup(0.0)
        with pytest.raises(FmuError) as info:
            f.set(**{name: value})
        assert says in str(info.value)
        f.exit_init()  # the refused value was not applied
        assert f.get(["omega_lag"])["omega_lag"] == 0.0


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_a_lag_too_short_for_an_integrator_is_refused(fmu_dir, version):
    with Fmu(fmu_path(fmu_dir, "DubinsPlant", version)) as f:
        f.setup(0.0)
        f.set(tau_omega=1e-8)
        with pytest.raises(FmuError, match=r"tau_omega = 1e-08 s is below 1e-06 s.*set "
                                           r"tau_omega = 0 for no lag, or at least 1e-06 s"):
            f.exit_init()


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_a_delay_beyond_the_held_commands_is_refused_at_the_step_that_needs_it(fmu_dir, version):
    """2 s at h = 1 ms are 2000 held commands, beyond the 1024 of the delay line: the step that
    would push the 1025th (none has come into force yet) fails with a message naming the fix;
    the steps before it ran. The same delay at h = 2.5 ms (800 steps) runs."""
    path = fmu_path(fmu_dir, "DubinsPlant", version)
    with Fmu(path) as f:
        f.set(delay_omega=2.0, omega=0.5, v=0.8)
        f.setup(0.0)
        f.exit_init()
        for k in range(1024):
            f.do_step(k * 1e-3, 1e-3)
        with pytest.raises(FmuError) as info:
            f.do_step(1024 * 1e-3, 1e-3)
        assert ("delay_omega = 2 s needs more than the 1024 held turn-rate commands of the delay "
                "line at the step h = 0.001 s; take communication steps of at least "
                "delay_omega/1023, or a shorter delay_omega") in str(info.value)
    rows = _run(path, dict(delay_omega=2.0), np.tile([0.5, 0.8], (1000, 1)), h=2.5e-3,
                names=("omega_lag",))
    assert rows[799, 0] == 0.0 and rows[800, 0] == 0.5  # in force from 2 s = 800 steps on

