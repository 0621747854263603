"""Reference Dubins plant (eq. 1) with actuator limits (eq. 2)."""

import math

import numpy as np
import pytest

from plant_models.disturbances import make_disturbance
from plant_models.dubins import rhs, saturate, step_reference

R, VMAX = 0.8, 0.8


def arc(state, t, w, v):
    """Closed form of eq. (1) for constant speed v and turn rate w (d = 0)."""
    x, y, th = state
    if w == 0:
        return np.array([x + v * t * math.cos(th), y + v * t * math.sin(th), th])
    rho = v / w
    th1 = th + w * t
    return np.array([x + rho * (math.sin(th1) - math.sin(th)),
                     y - rho * (math.cos(th1) - math.cos(th)), th1])


def test_saturate():
    assert saturate(0.3, 0.5, R, VMAX) == (0.3, 0.5)
    assert saturate(5.0, 0.8, R, VMAX) == (1.0, 0.8)          # |w| <= v/R
    assert saturate(-5.0, 0.4, R, VMAX) == (-0.5, 0.4)
    w, v = saturate(2.0, 2.0, R, VMAX)
    assert (w, v) == (1.0, 0.8)                                # v clamped first
    assert saturate(1.0, -1.0, R, VMAX) == (0.0, 0.0)          # no reversing


def test_rhs():
    d = make_disturbance("constant", 0.1, -0.2)
    f = rhs(0.0, [0.0, 0.0, math.pi / 2], 0.5, 0.8, d)
    assert f == pytest.approx([0.0, 0.88, 0.4], abs=1e-15)
    assert rhs(0.0, [1, 2, 0.0], 0.5, 0.8, None) == pytest.approx([0.8, 0.0, 0.5])


@pytest.mark.parametrize("w,v,th0", [(0.7, 0.8, 0.3), (-1.0, 0.8, 2.0), (0.0, 0.6, -1.0),
                                     (0.25, 0.5, math.pi)])
def test_circle_arc_closed_form(w, v, th0):
    s0 = [1.0, -2.0, th0]
    for h in (0.05, 1.0, 7.5):
        got = step_reference(s0, 3.0, h, w, v, R, VMAX, None)
        assert got == pytest.approx(arc(s0, h, w, v), abs=1e-9)


def test_chained_steps_match_one_long_arc():
    s = np.array([0.0, 4.0, math.pi])
    t = 0.0
    for _ in range(40):
        s = step_reference(s, t, 0.1, 1.0, 0.8, R, VMAX, make_disturbance("none", 0.1, 0.1))
        t += 0.1
    assert s == pytest.approx(arc([0.0, 4.0, math.pi], 4.0, 1.0, 0.8), abs=1e-9)


def test_saturation_applied_inside_step():
    s0 = [0.0, 0.0, 0.0]
    # Commands beyond the limits behave as the clamped ones.
    got = step_reference(s0, 0.0, 2.0, 10.0, 3.0, R, VMAX, None)
    assert got == pytest.approx(arc(s0, 2.0, VMAX / R, VMAX), abs=1e-9)
    got = step_reference(s0, 0.0, 2.0, -10.0, 0.4, R, VMAX, None)
    assert got == pytest.approx(arc(s0, 2.0, -0.4 / R, 0.4), abs=1e-9)
    # Negative speed is clamped to 0: the vehicle cannot turn on the spot.
    assert step_reference(s0, 0.0, 2.0, 1.0, -0.5, R, VMAX, None) == pytest.approx(s0)


def test_constant_disturbance_scales_speed_and_turn_rate():
    d = make_disturbance("constant", 0.1, -0.1)
    s0 = [0.5, 0.5, 0.2]
    got = step_reference(s0, 0.0, 3.0, 0.6, 0.8, R, VMAX, d)
    assert got == pytest.approx(arc(s0, 3.0, 0.9 * 0.6, 1.1 * 0.8), abs=1e-9)


def test_telegraph_pieces_are_exact_arcs():
    d = make_disturbance("telegraph", 0.1, 0.1, d1_freq=2.0, d2_freq=3.0, seed=9)
    t0, h, w, v = 1.0, 4.0, 0.9, 0.8
    cuts = d.discontinuities(t0, t0 + h)
    assert len(cuts) >= 5   # the step really crosses several switches
    s = np.array([0.0, 0.0, 0.0])
    edges = [t0] + cuts + [t0 + h]
    for a, b in zip(edges[:-1], edges[1:]):
        d1, d2 = d.value(0.5 * (a + b))
        s = arc(s, b - a, (1 + d2) * w, (1 + d1) * v)
    got = step_reference([0.0, 0.0, 0.0], t0, h, w, v, R, VMAX, d)
    assert got == pytest.approx(s, abs=1e-9)
    # Ignoring the switches gives a visibly different answer.
    d1, d2 = d.value(t0)
    assert np.max(np.abs(arc([0, 0, 0], h, (1 + d2) * w, (1 + d1) * v) - got)) > 1e-3


def test_smooth_disturbance_against_fine_rk4():
    d = make_disturbance("random", 0.1, 0.1, seed=3)
    w_a, v_a = 0.5, 0.8
    t0, h = 2.0, 2.0
    n = 4000
    dt = h / n
    y = np.array([0.0, 0.0, 0.0])
    t = t0
    for _ in range(n):
        k1 = rhs(t, y, w_a, v_a, d)
        k2 = rhs(t + dt / 2, y + dt / 2 * k1, w_a, v_a, d)
        k3 = rhs(t + dt / 2, y + dt / 2 * k2, w_a, v_a, d)
        k4 = rhs(t + dt, y + dt * k3, w_a, v_a, d)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += dt
    got = step_reference([0.0, 0.0, 0.0], t0, h, w_a, v_a, R, VMAX, d)
    assert got == pytest.approx(y, abs=1e-10)
    # and differs from the undisturbed arc, so the disturbance was applied
    assert np.max(np.abs(got - arc([0, 0, 0], h, w_a, v_a))) > 1e-3


def test_zero_and_negative_step():
    s0 = [1.0, 2.0, 3.0]
    assert step_reference(s0, 0.0, 0.0, 1.0, 0.8, R, VMAX, None) == pytest.approx(s0)
    with pytest.raises(ValueError):
        step_reference(s0, 0.0, -0.1, 1.0, 0.8, R, VMAX, None)
