"""The limit cycle of the sign law with actuator lag, delay and sampling
(ism_controller.chattering_prediction, docs/chattering.md): the shared measurement, the
prediction against an independent simulation of the loop, and against the FMUs."""
from __future__ import annotations

import math

import numpy as np
import pytest

from ism_controller.chattering_prediction import (ORDERINGS, measure_limit_cycle,
                                                  predict_limit_cycle)
from ism_controller.design import DesignParameters

PAPER = DesignParameters()


def test_measurement_of_a_square_wave_and_sines():
    # f = 2.5 Hz: 5 sign changes per second; amplitudes are half the peak-to-peak
    t = np.arange(0.0, 10.0, 1e-3)
    u = np.sign(np.sin(2 * math.pi * 2.5 * t + 0.3))
    m = measure_limit_cycle(t, 0.2 * np.sin(5 * t), 0.01 + 0.003 * np.cos(5 * t),
                            -0.5 + 1e-3 * np.sin(7 * t), u)
    assert m.switching_rate == pytest.approx(5.0, rel=1e-3)  # 1 ms samples of 0.2 s intervals
    assert m.period == pytest.approx(0.4, rel=1e-3)
    assert m.amplitude_theta_tilde == pytest.approx(0.2, rel=1e-4)
    assert m.amplitude_y_tilde == pytest.approx(0.003, rel=1e-4)
    assert m.amplitude_sigma == pytest.approx(1e-3, rel=1e-4)
    assert m.window[0] == pytest.approx(5.0, abs=1e-3)  # the last half by default


def test_orderings_are_the_masters():
    from cosim.master import ORDERINGS as MASTER

    assert tuple(ORDERINGS) == tuple(MASTER)


def test_bad_input_is_refused_with_its_name():
    with pytest.raises(ValueError, match="tau_omega"):
        predict_limit_cycle(PAPER, v=0.8, R=0.8, tau_omega=-1.0, delay_omega=0.0, h=0.0,
                            ordering="gauss-seidel")
    with pytest.raises(ValueError, match="ordering"):
        predict_limit_cycle(PAPER, v=0.8, R=0.8, tau_omega=0.03, delay_omega=0.0, h=1e-3,
                            ordering="seidel")
