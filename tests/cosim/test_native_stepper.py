"""The native stepping path (cosim/engine/native) against the Python master, its reference.

Both engines run the same FMUs (the session fixture ``fmu_dir`` builds them and the native
stepper fresh); every recorded array must be bit-identical (np.array_equal, same dtype), for
both orderings, both FMI versions, record_every 1 and > 1, and the path_done and t_end stops.
"""

import math
import warnings

import numpy as np
import pytest

from cosim.engine import native
from cosim.engine.fmus import FmuError
from cosim.engine.master import run_closed_loop
from cosim.experiments.scenarios import controller_parameters, initial_pose, plant_parameters
from fmu_build import native as native_build

from conftest import fmu_path


def params(y0=-0.5, th0=math.radians(30.0), disturbance="random", **plant):
    pp = plant_parameters(initial_pose(y0, th0), disturbance=disturbance, seed=3)
    pp.update(plant)
    return controller_parameters(), pp


def run(fmu_dir, version, engine, *, h=0.01, t_end=60.0, plant=None, **kw):
    cp, pp = params(**(plant or {}))
    return run_closed_loop(fmu_path(fmu_dir, "IsmController", version),
                           fmu_path(fmu_dir, "DubinsPlant", version), h=h, t_end=t_end,
                           controller_params=cp, plant_params=pp, engine=engine, **kw)


def assert_identical(a, b):
    assert list(a.keys()) == list(b.keys())
    assert np.array_equal(a.step, b.step)
    for key in a.keys():
        assert a[key].dtype == b[key].dtype, key
        assert np.array_equal(a[key], b[key]), key
    for key in ("steps", "t_final", "stopped_by"):
        assert a.meta[key] == b.meta[key], key


def test_the_fixture_uses_the_freshly_built_native_library(fmu_dir):
    assert native.library_path().parent == fmu_dir / "native"
    assert native.unavailable_reason() is None


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("ordering", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("record_every", [1, 7])
def test_native_is_bit_identical_to_python_up_to_path_done(fmu_dir, version, ordering,
                                                           record_every):
    py = run(fmu_dir, version, "python", ordering=ordering, record_every=record_every)
    nat = run(fmu_dir, version, "native", ordering=ordering, record_every=record_every)
    assert py.meta["engine"] == "python" and nat.meta["engine"] == "native"
    assert nat.meta["stopped_by"] == "path_done"
    assert nat["controller.path_done"][-1] and not nat["controller.path_done"][:-1].any()
    if record_every > 1:
        assert np.all(np.diff(nat.step)[:-1] == record_every)  # plus the final sample
    assert_identical(py, nat)


@pytest.mark.parametrize("ordering", ["gauss-seidel", "jacobi"])
def test_native_is_bit_identical_at_a_t_end_stop_with_t0_and_other_disturbance(fmu_dir, ordering):
    kw = dict(h=0.003, t0=0.25, t_end=4.0, stop_on_path_done=False, record_every=5,
              plant={"disturbance": "telegraph"}, ordering=ordering)
    py = run(fmu_dir, 3, "python", **kw)
    nat = run(fmu_dir, 3, "native", **kw)
    assert nat.meta["stopped_by"] == "t_end" and nat.step[-1] == nat.meta["steps"]
    assert np.array_equal(nat.time, 0.25 + nat.step * 0.003)
    assert_identical(py, nat)


def test_progress_is_reported_at_the_same_points_by_both_engines(fmu_dir):
    calls = {}
    for engine in ("python", "native"):
        seen = []
        run(fmu_dir, 2, engine, h=0.01, t_end=3.0,
            progress=lambda t, t_end, seen=seen: seen.append((t, t_end)))
        calls[engine] = seen
    assert calls["native"] == calls["python"]
    assert len(calls["native"]) == 101  # every 3 steps of 300, plus the final call
    assert calls["native"][-1] == (3.0, 3.0)


def test_an_fmu_error_inside_the_native_loop_is_the_same_fmu_error_with_its_log(fmu_dir):
    # h / max_step = 2e9 internal sub-steps: the plant refuses the first doStep with a message
    messages = {}
    for engine in ("python", "native"):
        with pytest.raises(FmuError) as err:
            run(fmu_dir, 2, engine, h=2.0, t_end=10.0, plant={"max_step": 1e-9})
        assert "fmi2DoStep(t=0.0, h=2.0) failed with status ERROR" in str(err.value)
        assert any("sub-steps" in m.message for m in err.value.log)
        assert err.value.status == 3 and err.value.function == "fmi2DoStep"
        messages[engine] = str(err.value)
    assert messages["native"] == messages["python"]


def test_engine_auto_falls_back_to_python_once_with_the_reason(fmu_dir, monkeypatch, tmp_path):
    missing = tmp_path / "nowhere" / native.library_filename()
    monkeypatch.setenv(native.ENV_LIBRARY, str(missing))
    monkeypatch.setattr(native, "_noted", set())
    with pytest.warns(RuntimeWarning, match="does not exist"):
        first = run(fmu_dir, 2, "auto", h=0.05, t_end=2.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the second run must not warn again
        run(fmu_dir, 2, "auto", h=0.05, t_end=2.0)
    assert first.meta["engine"] == "python"
    with pytest.raises(native.NativeUnavailable, match="does not exist"):
        run(fmu_dir, 2, "native", h=0.05, t_end=2.0)


def test_a_stale_native_library_is_refused(fmu_dir, monkeypatch, tmp_path):
    lib = native_build.build(tmp_path, digest="0123456789abcdef")
    monkeypatch.setenv(native.ENV_LIBRARY, str(lib))
    assert "stale build" in native.unavailable_reason()
    with pytest.raises(native.NativeUnavailable, match="stale"):
        run(fmu_dir, 2, "native", h=0.05, t_end=1.0)


def test_unknown_engine_is_rejected(fmu_dir):
    with pytest.raises(ValueError, match="unknown engine 'fast'"):
        run(fmu_dir, 2, "fast")
