"""docs/design.md, "Metrics" metrics on synthetic signals with known answers."""

import math

import numpy as np
import pytest

from cosim.engine.master import CosimResult
from cosim.experiments.metrics import (
    THETA_TOL,
    Y_TOL,
    evaluation_mask,
    fit_exponent,
    omega_tv_rate,
    settling_time,
    sign_changes,
    summarize,
    switching_rate,
    ultimate_bounds,
)

H = 1e-3


def grid(t_end, h=H):
    # Same construction as the master: t_k = k*h from an integer counter.
    return np.arange(int(round(t_end / h)) + 1) * h


# --- settling time ---------------------------------------------------------------------------
def test_settling_time_known_instant_of_exponential_decay():
    t = grid(10.0)
    y = 0.5 * np.exp(-t)             # |y| <= 0.02 from t = ln(25) = 3.2189 on
    th = np.zeros_like(t)
    expected = t[np.argmax(np.abs(y) <= Y_TOL)]
    assert math.log(25) <= expected < math.log(25) + H
    assert settling_time(t, y, th) == expected


def test_settling_time_is_the_last_entry_not_the_first():
    # Inside at t in [1, 2), outside again in [2, 3), inside from 3 on: settling is 3, not 1.
    t = grid(6.0)
    y = np.where(t < 1.0, 0.5, 0.0)
    y = np.where((t >= 2.0) & (t < 3.0), 0.03, y)
    th = np.zeros_like(t)
    assert settling_time(t, y, th) == pytest.approx(3.0, abs=1e-12)


def test_settling_time_needs_both_errors_and_uses_theta_tolerance_in_radians():
    t = grid(5.0)
    y = np.zeros_like(t)
    th = np.where(t < 4.0, math.radians(2.5), math.radians(1.9))
    assert settling_time(t, y, th) == pytest.approx(4.0, abs=1e-12)
    assert settling_time(t, y, th, theta_tol=math.radians(3.0)) == 0.0
    assert THETA_TOL == pytest.approx(math.radians(2.0))


def test_settling_time_nan_if_outside_at_the_end_and_t0_if_always_inside():
    t = grid(2.0)
    assert math.isnan(settling_time(t, np.full_like(t, 0.1), np.zeros_like(t)))
    y = np.zeros_like(t)
    y[-1] = 0.021
    assert math.isnan(settling_time(t, y, np.zeros_like(t)))
    assert settling_time(t + 7.0, np.zeros_like(t), np.zeros_like(t)) == 7.0


# --- window and bounds ----------------------------------------------------------------------
def test_default_window_is_the_last_half_and_bounds_ignore_the_first_half():
    t = grid(10.0)
    y = np.where(t < 5.0, 1.0, 0.01 * np.sin(7 * t))
    th = np.where(t < 5.0, 1.0, -0.02 * np.cos(3 * t))
    m = evaluation_mask(t)
    assert t[m][0] == pytest.approx(5.0, abs=1e-12) and t[m][-1] == t[-1]
    yb, thb = ultimate_bounds(t, y, th)
    assert yb == pytest.approx(np.max(np.abs(y[t >= 5.0])))
    assert yb <= 0.01 and thb <= 0.02 and thb > 0.019
    yb2, _ = ultimate_bounds(t, y, th, window=(0.0, 10.0))
    assert yb2 == 1.0


def test_window_errors_are_clear():
    t = grid(1.0)
    with pytest.raises(ValueError, match="no samples"):
        evaluation_mask(t, (5.0, 6.0))
    with pytest.raises(ValueError, match="t_start <= t_stop"):
        evaluation_mask(t, (0.8, 0.2))


# --- switching ------------------------------------------------------------------------------
@pytest.mark.parametrize("f", [1.0, 3.0, 12.5])
def test_square_wave_switching_rate_is_twice_its_frequency(f):
    # Sample times are offset by half a step so no sample falls on an edge.
    t = grid(8.0) + 0.5 * H
    omega = np.where(np.sin(2 * np.pi * f * t) >= 0, 1.0, -1.0)
    window = (t[0], t[-1])
    rate = switching_rate(t, omega, window)
    duration = t[-1] - t[0]
    assert rate == pytest.approx(2 * f * 8.0 / duration, rel=1e-9)
    # The default window is the last half: the same rate within one edge.
    assert abs(switching_rate(t, omega) - 2 * f) <= 1.0 / 4.0


def test_exact_zeros_are_not_switches():
    assert sign_changes([1, 0, 1]) == 0
    assert sign_changes([1, 0, 0, -1]) == 1
    assert sign_changes([0, 0, -1, 0, -1, 1, 0]) == 1
    assert sign_changes([0.0, 0.0]) == 0
    assert sign_changes([1, -1, 1, -1]) == 3
    t = np.arange(5) * 0.25            # window of 1 s
    assert switching_rate(t, [1, 0, 1, 0, 1], (0, 1)) == 0.0
    assert switching_rate(t, [1, 0, -1, 0, 1], (0, 1)) == 2.0


def test_total_variation_rate_of_square_wave():
    t = grid(4.0) + 0.5 * H
    f, amp = 2.0, 0.7
    omega = amp * np.where(np.sin(2 * np.pi * f * t) >= 0, 1.0, -1.0)
    window = (t[0], t[-1])
    # every switch jumps by 2*amp
    expected = 2 * amp * sign_changes(omega) / (t[-1] - t[0])
    assert omega_tv_rate(t, omega, window) == pytest.approx(expected, rel=1e-12)
    assert expected == pytest.approx(2 * amp * 2 * f * 4.0 / (t[-1] - t[0]), rel=1e-9)
    # a ramp has variation = slope per second
    assert omega_tv_rate(t, 3.0 * t, window) == pytest.approx(3.0, rel=1e-9)


def test_switching_needs_a_window_of_positive_duration():
    with pytest.raises(ValueError, match="two distinct"):
        switching_rate([1.0], [1.0])


# --- exponents ------------------------------------------------------------------------------
@pytest.mark.parametrize("a", [-1.0, 1.0, 2.0, 0.5])
def test_fit_exponent_recovers_a_power_law(a):
    h = np.array([1e-4, 3e-4, 1e-3, 3e-3, 1e-2])
    assert fit_exponent(h, 4.2 * h**a) == pytest.approx(a, abs=1e-12)


def test_fit_exponent_is_least_squares_with_noise():
    rng = np.random.default_rng(0)
    h = np.logspace(-4, -2, 9)
    noisy = 2.0 * h**2 * np.exp(0.05 * rng.standard_normal(h.size))
    expected = np.polyfit(np.log(h), np.log(noisy), 1)[0]
    assert fit_exponent(h, noisy) == pytest.approx(expected, rel=1e-12)
    assert abs(fit_exponent(h, noisy) - 2.0) < 0.1


def test_fit_exponent_rejects_non_positive_values_and_single_h():
    with pytest.raises(ValueError, match="positive"):
        fit_exponent([1e-3, 1e-2], [0.0, 1.0])
    with pytest.raises(ValueError, match="two distinct"):
        fit_exponent([1e-3, 1e-3], [1.0, 2.0])
    with pytest.raises(ValueError, match="differ in length"):
        fit_exponent([1e-3, 1e-2, 1e-1], [1.0, 2.0])


# --- summarize ------------------------------------------------------------------------------
def _fake_result(record_every=1):
    t = grid(4.0)
    y = 0.3 * np.exp(-2 * t)
    th = np.zeros_like(t)
    omega = np.where(t < 2.0, 1.0, np.where(np.arange(t.size) % 2 == 0, 1.0, -1.0))
    arrays = {
        "time": t,
        "controller.y_tilde": y,
        "controller.theta_tilde": th,
        "controller.omega": omega,
        "controller.path_done": t >= 4.0,
        "controller.in_S": np.ones(t.size, dtype=bool),
    }
    return CosimResult(arrays=arrays, step=np.arange(t.size),
                       meta={"record_every": record_every})


def test_summarize_keys_and_values():
    res = _fake_result()
    s = summarize(res)
    assert set(s) == {"settling_time", "y_tilde_bound", "theta_tilde_bound", "switching_rate",
                      "omega_tv_rate", "t_final", "path_done", "in_S_always"}
    t = res.time
    assert s["settling_time"] == settling_time(t, res["controller.y_tilde"], np.zeros_like(t))
    # last half [2, 4]: omega alternates every step -> 2000 changes in 2 s
    assert s["switching_rate"] == pytest.approx(1000.0, rel=1e-9)
    assert s["omega_tv_rate"] == pytest.approx(2000.0, rel=1e-9)
    assert s["t_final"] == pytest.approx(4.0)
    assert s["path_done"] is True and s["in_S_always"] is True


def test_summarize_warns_when_steps_were_skipped():
    with pytest.warns(UserWarning, match="record_every"):
        summarize(_fake_result(record_every=10))
