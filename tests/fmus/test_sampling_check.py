"""The IsmController FMU's check of its communication step against the sampled loop's h_max
(parameter sampling_check; docs/sampled-loop.md, "The FMU's check of its step"), FMI 2 and 3:
"warn" logs one Warning naming h, h_max and the design, "refuse" fails the step with that
message, "off" is silent, and the outputs are the same bit for bit in all three."""
from __future__ import annotations

import re

import numpy as np
import pytest

from conftest import FMI_VERSIONS, fmu_path
from cosim.engine.fmus import Fmu, FmuError
from cosim.engine.master import run_closed_loop
from ism_controller.design import DesignParameters
from ism_controller.paths import named_path
from ism_controller.sampled_loop import h_max

PHI = 0.01  # the paper's design with this layer: h_max = 0.13 ms on its path (Gauss-Seidel)
RADII = [s.radius for s in named_path("paper").segments]
H_MAX = h_max(DesignParameters(), RADII, "gauss-seidel", PHI)
MESSAGE = re.compile(r"doStep: the communication step h = (\S+) s is not below h_max = (\S+) s "
                     r"of the sampled loop .* for the design R = 0\.8 m, v = 0\.8 m/s, p = 0\.182, "
                     r"q = 0\.59, .*phi = 0\.01 on this path .*, (gauss-seidel|jacobi),")


def _steps(fmu_dir, version, h, n, **params):
    """n doSteps of the controller alone at a fixed pose: its outputs after each, the doStep
    statuses it logged, and the log."""
    with Fmu(fmu_path(fmu_dir, "IsmController", version)) as f:
        f.setup()
        f.set(**{"phi": PHI, "x": 0.3, "y": 0.05, "theta": 0.2, **params})
        f.exit_init()
        outputs = []
        for k in range(n):
            f.set(x=0.3 + 0.8 * h * k, y=0.05, theta=0.2 - 0.1 * h * k)
            f.do_step(k * h, h)
            outputs.append(tuple(f.get(["omega", "sigma", "y_tilde", "theta_tilde", "s"]).values()))
        return outputs, list(f.log)


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_warn_logs_once_naming_h_h_max_and_the_design(fmu_dir, version):
    h = 1e-3
    assert h > H_MAX
    _, log = _steps(fmu_dir, version, h, 20)  # the default is "warn"
    assert [m.status for m in log] == ["WARNING"]
    match = MESSAGE.search(log[0].message)
    assert match, log[0].message
    assert float(match.group(1)) == h
    # printed with 9 significant digits
    assert float(match.group(2)) == pytest.approx(H_MAX, rel=1e-8)
    assert "Reported once per instance" in log[0].message


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_jacobi_halves_h_max_and_a_step_below_it_is_silent(fmu_dir, version):
    h = 0.9 * H_MAX  # below Gauss-Seidel's h_max, above Jacobi's
    _, log = _steps(fmu_dir, version, h, 5)
    assert log == []
    _, log = _steps(fmu_dir, version, h, 5, ordering="jacobi")
    match = MESSAGE.search(log[0].message)
    assert [m.status for m in log] == ["WARNING"] and match.group(3) == "jacobi"
    assert float(match.group(2)) == pytest.approx(H_MAX / 2, rel=1e-8)


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_the_assumed_delay_lowers_h_max(fmu_dir, version):
    _, log = _steps(fmu_dir, version, 1e-5, 3, delay_omega=0.99 * H_MAX)
    match = MESSAGE.search(log[0].message)
    assert float(match.group(2)) == pytest.approx(
        h_max(DesignParameters(), RADII, "gauss-seidel", PHI, delay_omega=0.99 * H_MAX), rel=1e-8)
    assert "delay_omega = " in log[0].message


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_refuse_fails_the_step_with_the_message(fmu_dir, version):
    with pytest.raises(FmuError, match="DoStep") as err:
        _steps(fmu_dir, version, 1e-3, 2, sampling_check="refuse")
    assert [m.status for m in err.value.log] == ["ERROR"]
    assert MESSAGE.search(err.value.log[0].message)
    assert 'sampling_check = "refuse" stops here' in err.value.log[0].message


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_off_is_silent_and_every_setting_gives_the_same_outputs(fmu_dir, version):
    off, log = _steps(fmu_dir, version, 1e-3, 20, sampling_check="off")
    assert log == []
    warn, _ = _steps(fmu_dir, version, 1e-3, 20, sampling_check="warn")
    assert off == warn
    assert len(set(off)) > 1  # the pose moved: the outputs compared are not one sample


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_refuse_passes_a_step_below_h_max_silently(fmu_dir, version):
    """The sign law on the paper's path: h_max = 179 ms, so 1 ms steps are covered."""
    _, log = _steps(fmu_dir, version, 1e-3, 20, sampling_check="refuse", phi=0.0)
    assert log == []


@pytest.mark.parametrize("value,message", [
    ({"sampling_check": "Warn"}, "Unknown sampling_check 'Warn'; known values: warn, refuse, off."),
    ({"ordering": "seidel"}, "Unknown ordering 'seidel'; known orderings: gauss-seidel, jacobi"),
])
@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_an_unknown_value_is_refused_at_initialisation(fmu_dir, version, value, message):
    with Fmu(fmu_path(fmu_dir, "IsmController", version)) as f:
        f.setup()
        f.set(**value)
        with pytest.raises(FmuError, match="ExitInitializationMode"):
            f.exit_init()
        assert any(message in m.message for m in f.log), f.log


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_the_warned_flag_is_part_of_the_fmu_state(fmu_dir, version):
    """A state saved after the warning restores 'already warned'; one saved before it warns
    again after restoring."""
    with Fmu(fmu_path(fmu_dir, "IsmController", version)) as f:
        f.setup()
        f.set(phi=PHI, x=0.3)
        f.exit_init()
        slave = f._slave
        before = slave.getFMUState()
        f.do_step(0.0, 1e-3)
        after = slave.getFMUState()
        f.do_step(1e-3, 1e-3)
        assert len(f.log) == 1
        slave.setFMUState(before)
        f.do_step(0.0, 1e-3)
        assert len(f.log) == 2
        slave.setFMUState(after)
        f.do_step(1e-3, 1e-3)
        assert len(f.log) == 2
        slave.freeFMUState(before)
        slave.freeFMUState(after)


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_closed_loop_outputs_are_bit_identical_with_and_without_the_check(fmu_dir, version):
    runs = {}
    for check in ("off", "warn"):
        res = run_closed_loop(fmu_path(fmu_dir, "IsmController", version),
                              fmu_path(fmu_dir, "DubinsPlant", version), h=1e-3, t_end=2.0,
                              controller_params={"phi": PHI, "sampling_check": check},
                              plant_params={"disturbance": "sine", "y0": 0.1})
        runs[check] = res
    assert runs["off"].meta["controller_log"] == []
    assert len(runs["warn"].meta["controller_log"]) == 1
    assert runs["off"].keys() == runs["warn"].keys()
    for key in runs["off"].keys():
        np.testing.assert_array_equal(runs["off"][key], runs["warn"][key], err_msg=key)
