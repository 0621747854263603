"""DubinsPlant as a Model Exchange FMU (the same binary as its co-simulation interface),
integrated by fmpy's CVode under held inputs: the exact circle, the co-simulation plant and the
DOP853 reference for every disturbance profile, telegraph switches as time events."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from conftest import FMI_VERSIONS, MODELS, fmu_path
from plant_models.disturbances import KINDS, make_disturbance
from plant_models.dubins import saturate, step_reference

R, V_MAX = 0.8, 0.8
T_END, DT = 10.0, 0.1
RTOL = 1e-12  # CVode's relative tolerance (absolute: RTOL times the nominal 1)


def _me(fmu_dir, version, start, record_events=False, names=("x", "y", "theta", "d1", "d2")):
    return simulate_fmu(str(fmu_path(fmu_dir, "DubinsPlant", version)), fmi_type="ModelExchange",
                        stop_time=T_END, output_interval=DT, relative_tolerance=RTOL,
                        record_events=record_events, start_values=start, output=list(names))


def _pose(rows):
    return np.stack([rows["x"], rows["y"], rows["theta"]], axis=1)


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_one_binary_serves_both_interfaces(fmu_dir, version):
    path = fmu_path(fmu_dir, "DubinsPlant", version)
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier == "DubinsPlant"
    assert md.numberOfContinuousStates == 4
    assert [(d.variable.name, d.variable.derivative.name) for d in md.derivatives] == [
        ("der(x)", "x"), ("der(y)", "y"), ("der(theta)", "theta"),
        ("der(omega_lag)", "omega_lag")]
    for model in MODELS:  # the sampled controllers stay co-simulation only
        if model != "DubinsPlant":
            assert read_model_description(str(fmu_path(fmu_dir, model, version))).modelExchange is None


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("omega,v", [(0.5, 0.6), (-0.7, 0.8), (3.0, 0.5), (0.4, 2.0)],
                         ids=["left", "right", "omega-limited", "v-limited"])
def test_constant_inputs_give_the_exact_circle(fmu_dir, version, omega, v):
    """No disturbance: the circle of radius v_a/omega_a through the initial pose, with the
    actuator limits of eq. (2) applied to the held inputs."""
    x0, y0, th0 = 1.0, -2.0, 0.3
    rows = _me(fmu_dir, version, dict(omega=omega, v=v, x0=x0, y0=y0, theta0=th0, R=R,
                                      v_max=V_MAX, disturbance="none"))
    w, u = saturate(omega, v, R, V_MAX)
    t = rows["time"]
    th = th0 + w * t
    exact = np.stack([x0 + u / w * (np.sin(th) - math.sin(th0)),
                      y0 - u / w * (np.cos(th) - math.cos(th0)), th], axis=1)
    assert len(t) == round(T_END / DT) + 1
    np.testing.assert_allclose(_pose(rows), exact, rtol=0, atol=1e-8)


def _reference(kind, start, omega, v):
    dist = make_disturbance(kind, start.get("d1_bar", 0.1), start.get("d2_bar", 0.1),
                            seed=start["seed"])
    if kind == "input":
        dist.set_input(start["d1_in"], start["d2_in"])
    state = np.array([start["x0"], start["y0"], start["theta0"]])
    out = [state]
    for k in range(round(T_END / DT)):
        state = step_reference(state, k * DT, DT, omega, v, R, V_MAX, dist)
        out.append(state)
    return np.array(out), dist


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("kind", KINDS)
def test_every_profile_matches_the_cosimulation_plant_and_dop853(fmu_dir, version, kind):
    omega, v = 0.7, 0.9
    start = dict(omega=omega, v=v, x0=1.0, y0=2.0, theta0=0.3, R=R, v_max=V_MAX,
                 disturbance=kind, seed=3)
    if kind == "constant":
        start.update(d1_bar=0.1, d2_bar=-0.1)  # the worst constant case
    if kind == "input":
        start.update(d1_in=0.3, d2_in=-0.05)  # d1 beyond its bound: the plant applies 0.1
    me = _me(fmu_dir, version, start)
    cs = simulate_fmu(str(fmu_path(fmu_dir, "DubinsPlant", version)), fmi_type="CoSimulation",
                      stop_time=T_END, step_size=1e-3, output_interval=DT, start_values=start,
                      output=["x", "y", "theta", "d1", "d2"])
    reference, dist = _reference(kind, start, omega, v)
    assert len(me) == len(cs) == len(reference)
    np.testing.assert_allclose(_pose(me), reference, rtol=0, atol=2e-9)
    np.testing.assert_allclose(_pose(cs), reference, rtol=0, atol=1e-10)
    np.testing.assert_allclose(_pose(me), _pose(cs), rtol=0, atol=2e-9)
    expected = np.array([dist.value(t) for t in me["time"]])
    np.testing.assert_array_equal(np.stack([me["d1"], me["d2"]], axis=1), expected)
    if kind != "none":
        assert np.ptp(me["theta"] - (0.3 + 0.7 * me["time"])) > 1e-3  # the disturbance acted


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_telegraph_switches_are_time_events(fmu_dir, version):
    """The FMU announces each switch of d1 and d2 (and each window end of the telegraph
    stream, where the sign may jump) as the next time event; fmpy stops CVode there."""
    start = dict(omega=0.7, v=0.9, x0=0.0, y0=0.0, theta0=0.0, disturbance="telegraph", seed=3,
                 d1_freq=2.0, d2_freq=3.0)
    rows = _me(fmu_dir, version, start, record_events=True)
    grid = np.arange(0.0, T_END + DT / 2, DT)
    off_grid = sorted({t for t in rows["time"] if np.min(np.abs(grid - t)) > 1e-9})
    dist = make_disturbance("telegraph", 0.1, 0.1, d1_freq=2.0, d2_freq=3.0, seed=3)
    switches = [t for t in dist.discontinuities(0.0, T_END) if 0.0 < t < T_END
                and np.min(np.abs(grid - t)) > 1e-9]
    assert len(switches) > 40
    assert set(np.round(switches, 12)) <= set(np.round(off_grid, 12))


def _model(fmu_dir, version, messages, start=None):
    """A raw Model Exchange instance of the plant through fmpy, collecting log messages, past
    initialization with the Real and String values ``start`` (name -> value)."""
    from fmpy.fmi2 import FMU2Model
    from fmpy.fmi3 import FMU3Model

    path = fmu_path(fmu_dir, "DubinsPlant", version)
    md = read_model_description(str(path))
    cls = FMU2Model if version == 2 else FMU3Model
    model = cls(guid=md.guid, unzipDirectory=extract(str(path)),
                modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
    if version == 2:
        def logger(env, name, status, category, message):
            messages.append(message.decode())

        import ctypes

        from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
        from fmpy.logging import addLoggerProxy
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        addLoggerProxy(ctypes.byref(callbacks))
        model._test_callbacks = callbacks
        model.instantiate(callbacks=callbacks)
        model.setupExperiment(startTime=0.0)
    else:
        model.instantiate(logMessage=lambda env, status, cat, msg: messages.append(msg.decode()))
    by_name = {v.name: v for v in md.modelVariables}
    for name, value in (start or {}).items():
        v = by_name[name]
        setter = (model.setString if v.type == "String" else
                  model.setReal if version == 2 else model.setFloat64)
        setter([v.valueReference], [value])
    model.enterInitializationMode(**({} if version == 2 else {"startTime": 0.0}))
    model.exitInitializationMode()
    return model


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_model_exchange_misuse_is_refused_with_a_message(fmu_dir, version):
    import ctypes

    from fmpy.fmi1 import FMICallException

    messages = []
    model = _model(fmu_dir, version, messages)
    try:
        update = model.newDiscreteStates if version == 2 else model.updateDiscreteStates
        update()
        model.enterContinuousTimeMode()

        def states():
            x = (ctypes.c_double * 4)()
            model.getContinuousStates(x, 4)
            return list(x)

        assert states() == [0.0, 0.0, 0.0, 0.0]
        # a Model Exchange instance has no doStep (called raw: fmpy's FMU2Model does not bind it)
        b, f = ctypes.c_bool(), ctypes.c_double()
        do_step = getattr(model.dll, f"fmi{version}DoStep")
        do_step.restype = ctypes.c_int
        args = ((ctypes.c_double(0.0), ctypes.c_double(0.1), ctypes.c_int(1)) if version == 2 else
                (ctypes.c_double(0.0), ctypes.c_double(0.1), ctypes.c_bool(True), ctypes.byref(b),
                 ctypes.byref(b), ctypes.byref(b), ctypes.byref(f)))
        assert do_step(ctypes.c_void_p(model.component), *args) == 3  # Error
        assert "Model Exchange, which has no doStep" in messages[-1]
        with pytest.raises(FMICallException):  # non-finite states are refused, none is set
            model.setContinuousStates((ctypes.c_double * 4)(1.0, math.nan, 2.0, 0.0), 4)
        assert "not finite; no state was set" in messages[-1]
        assert states() == [0.0, 0.0, 0.0, 0.0]
        with pytest.raises(FMICallException):  # the plant has four states (the lag's included)
            model.setContinuousStates((ctypes.c_double * 3)(1.0, 2.0, 3.0), 3)
        assert "has 4 continuous states, not 3" in messages[-1]
        with pytest.raises(FMICallException):  # event update only in Event Mode
            update()
        assert "must not be called in Continuous-Time Mode" in messages[-1]
        with pytest.raises(FMICallException):
            model.setTime(2e9)  # beyond the time horizon
        assert "time horizon" in messages[-1]
    finally:
        model.terminate()
        model.freeInstance()


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_model_exchange_refuses_a_transport_delay(fmu_dir, version):
    """delay_omega > 0 is co-simulation only (docs/design.md, "Plant: actuator dynamics"): the
    Model Exchange instance refuses it at the end of initialization, saying what to do."""
    from fmpy.fmi1 import FMICallException

    messages = []
    with pytest.raises(FMICallException):
        _model(fmu_dir, version, messages, start={"delay_omega": 0.03})
    assert ("delay_omega = 0.03 s: the Model Exchange interface has no transport delay"
            in messages[-1])
    assert "set delay_omega = 0, or use the co-simulation interface" in messages[-1]
