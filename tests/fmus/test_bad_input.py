"""Bad input is refused with an FMI error status and a log message that says why, never
clamped; whatever is accepted gives, with status OK, a correct finite output: non-finite,
huge and out-of-range values, parameters outside their physical range or at its ends, designs
outside Theorems 1-2, multi-value sets that fail half-way (nothing applied), steps beyond the
sub-step bound, far times and the highest disturbance rates.
"""
from __future__ import annotations

import ctypes
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from fmpy.fmi1 import FMICallException

import fuzz_fmi
from conftest import FMI_VERSIONS, MODELS, fmu_path
from cosim.engine.fmus import Fmu, FmuError
from fmu_calls import PAIRS, get_real, messages, set_real


@pytest.mark.parametrize("model,version", PAIRS)
def test_non_finite_and_out_of_range_values_are_rejected_not_clamped(fmu_dir, model, version):
    with Fmu(fmu_path(fmu_dir, model, version)) as fmu:
        fmu.setup()
        name = fmu.input_names[0]
        before = get_real(fmu, name)
        for bad in (math.nan, math.inf, -math.inf):
            with pytest.raises(FMICallException):
                set_real(fmu, name, bad)
            assert get_real(fmu, name) == before  # the rejected value was not applied
        assert "is not a finite number; the value was rejected" in messages(fmu)
        with pytest.raises(FMICallException):
            set_real(fmu, "R", -1.0)
        assert "R = -1 is below its minimum" in messages(fmu)
        assert get_real(fmu, "R") == 0.8
        # strings of any length are held (a long path document), not refused or cut
        string_name = "disturbance" if model == "DubinsPlant" else "path"
        long_text = "x" * 3000
        fmu.set(**{string_name: long_text})
        assert fmu.get(string_name) == long_text
        with pytest.raises(FMICallException):
            fmu._slave.doStep(0.0, -1e-3)


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("params,condition", [
    ({"p": 0.1}, "eq. (13) p range violated: p = 0.1, admissible 0.181818 <= p < 1"),
    ({"p": 1.0}, "eq. (13) p range"),
    ({"q": 0.9}, "eq. (18) q range violated: q = 0.9, admissible 0.181818 <= q <= 0.818182"),
    ({"q": 0.1}, "eq. (18) q range"),
    ({"d1_bar": 0.2, "d2_bar": 0.5}, "eq. (19) admissible disturbances violated"),
    ({"R": 2.0}, "eq. (10) minimum path radius violated"),
    ({"path": "nowhere"}, "unknown path 'nowhere'; known paths: paper"),
])
def test_inadmissible_controller_parameters_are_refused_with_the_condition(
        fmu_dir, version, params, condition):
    with Fmu(fmu_path(fmu_dir, "IsmController", version)) as fmu:
        fmu.setup()
        fmu.set(**params)
        with pytest.raises(FmuError) as info:
            fmu.exit_init()
        assert condition in str(info.value)


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_admissible_bounds_are_accepted(fmu_dir, version):
    """Remark 1: p exactly at its minimum (computed in Python) is admissible."""
    from ism_controller.design import p_min

    with Fmu(fmu_path(fmu_dir, "IsmController", version)) as fmu:
        fmu.setup()
        fmu.set(p=p_min(0.1, 0.1), q=p_min(0.1, 0.1))
        fmu.exit_init()
        assert fmu.state == "step"


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_unknown_disturbance_is_refused(fmu_dir, version):
    with Fmu(fmu_path(fmu_dir, "DubinsPlant", version)) as fmu:
        fmu.setup()
        fmu.set(disturbance="gusty")
        with pytest.raises(FmuError, match="Unknown disturbance 'gusty'; known profiles: none, constant"):
            fmu.exit_init()


CONTROLLERS = tuple(m for m in MODELS if m != "DubinsPlant")


DBL_MAX = sys.float_info.max


def _set_reals(fmu: Fmu, names, values) -> None:
    """One multi-value set call straight to the C (fmpy's slave, no wrapper checks)."""
    vrs = [fmu.variables[n].valueReference for n in names]
    (fmu._slave.setReal if fmu.fmi_major == 2 else fmu._slave.setFloat64)(vrs, list(values))


def _get_reals(fmu: Fmu, names):
    vrs = [fmu.variables[n].valueReference for n in names]
    return (fmu._slave.getReal if fmu.fmi_major == 2 else fmu._slave.getFloat64)(vrs)


def _real_outputs(fmu: Fmu):
    return [n for n in fmu.output_names if fmu.variables[n].type in ("Real", "Float64")]


@pytest.mark.parametrize("model", CONTROLLERS)
def test_huge_inputs_are_refused_and_the_extremes_give_equal_finite_outputs(fmu_dir, model):
    """x = 1e200, y = -1e200, theta = 1e300 gave s = 4.9e-324 with OK (uninitialised memory) and
    a y_tilde whose sign differed between FMI 2 and 3. Now they are refused by the declared
    range, and at the range's corners both versions return the same finite outputs."""
    results = {}
    for version in FMI_VERSIONS:
        with Fmu(fmu_path(fmu_dir, model, version)) as fmu:
            fmu.setup()
            fmu.exit_init()
            for name, bad in (("x", 1e200), ("y", -1e200), ("theta", 1e300)):
                before = _get_reals(fmu, [name])
                with pytest.raises(FMICallException):
                    _set_reals(fmu, [name], [bad])
                assert f"{name} = {bad:.17g}" in messages(fmu)
                assert "the value was rejected" in messages(fmu)
                assert _get_reals(fmu, [name]) == before
            corners = []
            for x, y, theta in ((1e7, -1e7, 1e7), (-1e7, 1e7, -1e7), (1e7, 1e7, 0.0), (0.0, 0.0, 1e7)):
                fmu.set(x=x, y=y, theta=theta)
                outputs = fmu.get(list(fmu.output_names))
                for name in _real_outputs(fmu):
                    assert math.isfinite(outputs[name]), (model, version, name, outputs[name])
                assert abs(outputs["theta_tilde"]) <= math.pi
                assert 0.0 <= outputs["s"] <= 20.0  # nearest point on the path (paper path: 16.6 m)
                corners.append(outputs)
            results[version] = corners
    assert results[2] == results[3]


def test_ism_outputs_at_the_input_range_corners_match_the_reference(fmu_dir):
    from ism_controller.control_law import ism_outputs
    from ism_controller.paths import named_path

    design = dict(R=0.8, v=0.8, q=0.59, phi=0.0, p=0.182, d1_bar=0.1, d2_bar=0.1, y_R_d=1.0)
    path = named_path("paper")
    with Fmu(fmu_path(fmu_dir, "IsmController", 2)) as fmu:
        fmu.setup()
        fmu.exit_init()
        for x, y, theta in ((1e7, -1e7, 1e7), (-1e7, 1e7, -1e7), (3.0, -2.0, 1e7)):
            fmu.set(x=x, y=y, theta=theta)
            got = fmu.get(["omega", "sigma", "y_tilde", "theta_tilde", "s"])
            want = ism_outputs(x, y, theta, path, **design)
            for name, value in got.items():
                assert value == pytest.approx(want[name], rel=1e-9, abs=1e-9), (name, x, y, theta)


def _compile_test_model(tmp_path: Path, version: int) -> Path:
    """A one-line model, y = u * u, built with the framework: u = 1e200 makes y overflow, which
    no declared range of the project's FMUs lets happen, so the framework's own check shows."""
    from fmu_build import codegen, package
    from cosim.engine.variables import load_model

    model_dir = tmp_path / "Square"
    model_dir.mkdir()
    (model_dir / "variables.toml").write_text(textwrap.dedent("""
        [model]
        name = "Square"
        description = "y = u * u"
        [[variable]]
        name = "u"
        causality = "input"
        type = "Real"
        start = 0.0
        min = -1e300
        max = 1e300
        description = "input"
        [[variable]]
        name = "y"
        causality = "output"
        type = "Real"
        depends = ["u"]
        description = "u squared"
        """))
    # Memoryless: no ModelState, no model_do_step (the framework's defaults, fmu_core.h).
    (model_dir / "model.h").write_text("/* no MODEL_* options */\n")
    (model_dir / "model.c").write_text(textwrap.dedent("""
        #include "fmu_core.h"
        Status model_setup(ModelInstance *inst) { (void)inst; return ST_OK; }
        Status model_calculate_values(ModelInstance *inst) {
            inst->data.y = inst->data.u * inst->data.u;
            return ST_OK;
        }
        """))
    model = load_model(model_dir)
    (model_dir / "model_vars.h").write_text(codegen.model_vars_h(model))
    (model_dir / "model_vars.c").write_text(codegen.model_vars_c(model))
    import fmpy

    so = tmp_path / f"Square{version}.so"
    cmd = [os.environ.get("CC", "cc"), "-std=c99", "-shared", "-fPIC", "-Wall", "-Werror",
           f"-I{package.FRAMEWORK}", f"-I{model_dir}", f"-I{Path(fmpy.__file__).parent / 'c-code'}",
           "-o", str(so), str(package.FRAMEWORK / "fmu_core.c"),
           str(package.FRAMEWORK / package.SHIMS[version]), str(model_dir / "model_vars.c"),
           str(model_dir / "model.c"), "-lm"]
    subprocess.run(cmd, check=True, capture_output=True)
    return so, model.instantiation_token


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_a_non_finite_output_is_an_error_naming_it(tmp_path, version):
    so, token = _compile_test_model(tmp_path, version)
    lib = ctypes.CDLL(str(so))
    fuzz_fmi.bind(lib, version)
    messages = []
    vr_u, vr_y = (ctypes.c_uint32 * 1)(1), (ctypes.c_uint32 * 1)(2)
    value = (ctypes.c_double * 1)()
    if version == 2:
        logger = fuzz_fmi.FMI2_LOGGER(lambda env, name, st, cat, fmt, msg: messages.append(msg.decode()))
        cb = fuzz_fmi.Fmi2Callbacks(logger, fuzz_fmi.FMI2_ALLOC(0), fuzz_fmi.FMI2_FREE(0),
                                    fuzz_fmi.FMI2_STEP_FINISHED(0), None)
        c = lib.fmi2Instantiate(b"sq", 1, token.encode(), b"", ctypes.byref(cb), 0, 0)
        assert lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) == 0
        assert lib.fmi2EnterInitializationMode(c) == 0
        assert lib.fmi2ExitInitializationMode(c) == 0
        get = lambda: lib.fmi2GetReal(c, vr_y, 1, value)  # noqa: E731
        set_u = lambda u: lib.fmi2SetReal(c, vr_u, 1, (ctypes.c_double * 1)(u))  # noqa: E731
        step = lambda: lib.fmi2DoStep(c, 0.0, 1e-3, 1)  # noqa: E731
    else:
        logger = fuzz_fmi.FMI3_LOG(lambda env, st, cat, msg: messages.append(msg.decode()))
        c = lib.fmi3InstantiateCoSimulation(b"sq", token.encode(), b"", False, False, False, False,
                                            None, 0, None, logger, fuzz_fmi.FMI3_INTERMEDIATE(0))
        assert lib.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0) == 0
        assert lib.fmi3ExitInitializationMode(c) == 0
        get = lambda: lib.fmi3GetFloat64(c, vr_y, 1, value, 1)  # noqa: E731
        set_u = lambda u: lib.fmi3SetFloat64(c, vr_u, 1, (ctypes.c_double * 1)(u), 1)  # noqa: E731
        flags = [ctypes.c_bool() for _ in range(3)]
        last = ctypes.c_double()
        step = lambda: lib.fmi3DoStep(c, 0.0, 1e-3, True, *map(ctypes.byref, flags), ctypes.byref(last))  # noqa: E731
    try:
        assert set_u(3.0) == 0 and get() == 0 and value[0] == 9.0
        assert set_u(1e200) == 0
        value[0] = 12345.0
        assert get() == 3
        assert value[0] == 12345.0  # nothing written
        assert any("The output y = inf is not finite" in m for m in messages), messages
        assert step() == 3  # the step needs the outputs too
        assert get() == 3  # in the Error state the failed value is not handed out either
    finally:
        (lib.fmi2FreeInstance if version == 2 else lib.fmi3FreeInstance)(c)


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("start,freq,h", [(1e8, 5.0, 0.05), (1e9 - 10.0, 0.5, 0.5), (0.0, 1e3, 0.25),
                                          (-3.0, 2.0, 0.1)])
def test_telegraph_far_in_time_and_at_the_highest_rate_matches_the_reference(fmu_dir, version, start,
                                                                             freq, h):
    """startTime 1e8 took over a second (every switch since t = 0 was walked); now the state at
    any t is computed from its window, in C exactly as in plant_models/disturbances.py."""
    from plant_models.disturbances import make_disturbance
    from plant_models.dubins import step_reference

    import numpy as np

    params = dict(x0=1.0, y0=-2.0, theta0=0.3, R=0.8, v_max=0.8, disturbance="telegraph",
                  d1_bar=0.1, d2_bar=-0.2, d1_freq=freq, d2_freq=freq / 1.7, seed=12, max_step=1e-3)
    dist = make_disturbance("telegraph", 0.1, -0.2, d1_freq=freq, d2_freq=freq / 1.7, seed=12)
    with Fmu(fmu_path(fmu_dir, "DubinsPlant", version)) as fmu:
        fmu.setup(start_time=start)
        fmu.set(**params)
        fmu.exit_init()
        state, switches = np.array([1.0, -2.0, 0.3]), 0
        for k in range(8):
            t = start + k * h
            fmu.set(omega=0.7, v=0.8)
            d = fmu.get(["d1", "d2"])
            assert (d["d1"], d["d2"]) == dist.value(t)
            switches += len(dist.discontinuities(t, t + h))
            fmu.do_step(t, h)
            state = step_reference(state, t, h, 0.7, 0.8, 0.8, 0.8, dist)
            pose = fmu.get(["x", "y", "theta"])
            # far from t = 0 the time itself carries ulp(1e9) = 1.2e-7 s of rounding
            assert list(pose.values()) == pytest.approx(list(state), abs=1e-9 if start < 1e8 else 1e-6)
    assert switches > 0


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_unbounded_switching_rate_is_refused(fmu_dir, version):
    with Fmu(fmu_path(fmu_dir, "DubinsPlant", version)) as fmu:
        fmu.setup()
        with pytest.raises(FmuError, match="d1_freq = 1.0000000000000001e\\+300 is above its maximum 1000"):
            fmu.set(disturbance="telegraph", d1_freq=1e300)


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_a_step_beyond_the_sub_step_bound_is_refused_with_h_max_step_and_the_bound(fmu_dir, version):
    """doStep with h = 1e6 at max_step = 1e-3 ran 1e9 RK4 sub-steps (about 50 s)."""
    with Fmu(fmu_path(fmu_dir, "DubinsPlant", version)) as fmu:
        fmu.setup()
        fmu.set(max_step=1e-3)
        fmu.exit_init()
        with pytest.raises(FmuError) as info:
            fmu.do_step(0.0, 1e6)
        message = str(info.value)
        assert "h = 1e+06 needs 1000000000 RK4 sub-steps of max_step = 0.001" in message
        assert "beyond the bound of 100000 RK4 steps per doStep" in message


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_the_bound_counts_telegraph_splits_and_admits_steps_below_it(fmu_dir, version):
    with Fmu(fmu_path(fmu_dir, "DubinsPlant", version)) as fmu:
        fmu.setup()
        fmu.set(max_step=1e-3, disturbance="telegraph", d1_freq=1e3, d2_freq=1e3)
        fmu.exit_init()
        # M = 8 switches per window of W = 8.5/f: 9 (floor(h/W) + 2) splits per channel at most
        splits = 2 * 9 * (math.floor(90.0 / (8.5 / 1e3)) + 2)
        with pytest.raises(FmuError, match=rf"needs 90000 RK4 sub-steps of max_step = 0.001 \(plus "
                                           rf"up to {splits} splits at telegraph and delayed-command "
                                           rf"switches\)"):
            fmu.do_step(0.0, 90.0)
    with Fmu(fmu_path(fmu_dir, "DubinsPlant", version)) as fmu:
        fmu.setup()
        fmu.set(max_step=1e-3, disturbance="none")
        fmu.exit_init()
        fmu.set(v=0.5)
        fmu.do_step(0.0, 90.0)  # 90000 sub-steps: within the bound
        assert fmu.get("x") == pytest.approx(45.0, rel=1e-12)


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("model,name,value,message", [
    ("IsmController", "v", 1.7e308, "is above its maximum 1000; the value was rejected"),
    ("SosmController", "lambda_v", DBL_MAX, "is above its maximum 1000000; the value was rejected"),
    ("FosmController", "rho1", 1e300, "is above its maximum 1000; the value was rejected"),
    ("LqdgController", "k_y", -1.0, "is below its minimum 0; the value was rejected"),
    ("BalluchiController", "R", 1e-9, "is below its minimum 0.001; the value was rejected"),
])
def test_parameters_outside_their_physical_range_are_refused(fmu_dir, version, model, name, value,
                                                             message):
    """IsmController v = 1.7e308 gave omega = inf with OK, SosmController lambda_v = DBL_MAX
    v_law = -inf: every parameter has a physical range, declared and enforced."""
    with Fmu(fmu_path(fmu_dir, model, version)) as fmu:
        fmu.setup()
        with pytest.raises(FmuError) as info:
            fmu.set(**{name: value})
        assert f"{name} = {value:.17g} {message}" in str(info.value)


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_fosm_near_the_time_horizon(fmu_dir, version):
    """FosmController near t = 1e300 gave NaN: the time horizon refuses such times, and at the
    horizon itself the outputs are finite."""
    with Fmu(fmu_path(fmu_dir, "FosmController", version)) as fmu:
        with pytest.raises(FmuError, match="outside the time horizon"):
            fmu.setup(start_time=1e300)
    with Fmu(fmu_path(fmu_dir, "FosmController", version)) as fmu:
        fmu.setup(start_time=-1e9)
        fmu.set(vd=1e3)
        fmu.exit_init()
        fmu.do_step(-1e9, 1e9)   # the reference point runs 1e12 m beyond the path end
        fmu.do_step(0.0, 1e9)
        outputs = fmu.get(_real_outputs(fmu))
        assert all(math.isfinite(v) for v in outputs.values()), outputs
        assert outputs["s_ref"] == pytest.approx(2e12)
        with pytest.raises(FmuError, match="would end beyond the time horizon 1e\\+09 s"):
            fmu.do_step(1e9, 1e-3)


def _corner_parameters(fmu: Fmu, corner: str) -> dict:
    out = {}
    for name in fmu.parameter_names:
        v = fmu.variables[name]
        if v.type in ("Real", "Float64") and v.min is not None and v.max is not None:
            out[name] = float(v.max if corner == "max" else v.min)
    return out


@pytest.mark.parametrize("model,version", PAIRS)
@pytest.mark.parametrize("corner", ["max", "min"])
def test_every_parameter_at_its_range_end_gives_finite_outputs_or_an_error(fmu_dir, model, version,
                                                                           corner):
    """All parameters at their declared max (or min), inputs at their extremes, steps to the time
    horizon: each call either fails with a message or returns finite values."""
    with Fmu(fmu_path(fmu_dir, model, version)) as fmu:
        fmu.setup(start_time=1e9 - 2.0)
        fmu.set(**_corner_parameters(fmu, corner))
        try:
            fmu.exit_init()
        except FmuError as e:  # an inadmissible design (Theorems 1-2) is refused, with its reason
            assert "Inadmissible" in str(e) or "needs a path" in str(e), str(e)
            return
        for k, extreme in enumerate((1.0, -1.0)):
            inputs = {n: extreme * float(fmu.variables[n].max) for n in fmu.input_names}
            fmu.set(**inputs)
            outputs = fmu.get(_real_outputs(fmu))
            assert all(math.isfinite(v) for v in outputs.values()), outputs
            try:
                fmu.do_step(1e9 - 2.0 + k, 1.0)
            except FmuError as e:  # the plant's step bound at max_step = min
                assert "RK4 steps per doStep" in str(e)
                return
            outputs = fmu.get(_real_outputs(fmu))
            assert all(math.isfinite(v) for v in outputs.values()), outputs


@pytest.mark.parametrize("model,version", PAIRS)
def test_a_failing_multi_value_set_applies_nothing(fmu_dir, model, version):
    with Fmu(fmu_path(fmu_dir, model, version)) as fmu:
        fmu.setup()
        first, second = fmu.input_names[:2]
        before = _get_reals(fmu, [first, second, "R"])
        for values in ([1.5, math.nan], [1.5, 1e300], [1.5, -1e300]):
            with pytest.raises(FMICallException):
                _set_reals(fmu, [first, second], values)
            assert _get_reals(fmu, [first, second, "R"]) == before
        # an unknown value reference after a valid one
        slave = fmu._slave
        vr = [fmu.variables[first].valueReference, 10**6]
        with pytest.raises(FMICallException):
            (slave.setReal if version == 2 else slave.setFloat64)(vr, [2.5, 1.0])
        assert _get_reals(fmu, [first]) == before[:1]
        # parameters: R valid, then the output that cannot be set
        vr = [fmu.variables["R"].valueReference, fmu.variables[_real_outputs(fmu)[0]].valueReference]
        with pytest.raises(FMICallException):
            (slave.setReal if version == 2 else slave.setFloat64)(vr, [1.0, 1.0])
        assert _get_reals(fmu, ["R"]) == before[2:]
        # strings: a valid value, then NULL (straight through ctypes: fmpy cannot pass NULL)
        name = "disturbance" if model == "DubinsPlant" else "path"
        other = "sine" if model == "DubinsPlant" else "circle"
        svr = fmu.variables[name].valueReference
        vrs = (ctypes.c_uint32 * 2)(svr, svr)
        vals = (ctypes.c_char_p * 2)(other.encode(), None)
        raw = ctypes.CDLL(slave.dll._name)  # the same library, with our own prototypes
        fuzz_fmi.bind(raw, version)
        if version == 2:
            status = raw.fmi2SetString(slave.component, vrs, 2, vals)
        else:
            status = raw.fmi3SetString(slave.component, vrs, 2, vals, 2)
        assert status == 3
        assert "must not be NULL" in messages(fmu)
        assert fmu.get(name) == ("none" if model == "DubinsPlant" else "paper")
        if model == "DubinsPlant":  # Integer: a valid seed, then one below its minimum
            ivr = fmu.variables["seed"].valueReference
            with pytest.raises(FMICallException):
                (slave.setInteger if version == 2 else slave.setInt32)([ivr, ivr], [5, -1])
            assert fmu.get("seed") == 0
