"""The boundary-layer loop linearised inside the layer and sampled with a zero-order hold
(ism_controller.sampling): poles, limit cycle, predicted onset against the FMU co-simulation."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import fmu_path
from cosim.experiments.chattering import chattering_metrics
from cosim.engine.master import run_closed_loop
from cosim.experiments.scenarios import PAPER_INITIAL_ERRORS, controller_parameters, initial_pose, plant_parameters
from ism_controller.design import DesignParameters
from ism_controller.sampling import (
    discrete_poles,
    layer_loop,
    limit_cycle,
    predicted_onset_step,
    sampled_layer_loop,
)

D = DesignParameters()


def test_continuous_layer_loop_is_an_undamped_oscillator():
    """The (1 - cos) term of eq. (9) is of second order: the linear loop has no damping."""
    phi = 1e-3
    loop = layer_loop(phi, D)
    poles = loop.closed_loop.poles()
    w_n = D.v / D.R * math.sqrt((1 - D.q) / phi)          # K v with K = v(1-q)/(R^2 phi)
    assert loop.omega_n == pytest.approx(w_n, rel=1e-12)
    assert np.allclose(poles.real, 0, atol=1e-9)
    assert sorted(poles.imag) == pytest.approx([-w_n, w_n], rel=1e-9)
    assert loop.K[0, 1] == 0.0 and loop.sigma_eq == 0.0


@pytest.mark.parametrize("h", [1e-4, 1e-3, 1e-2, 0.1])
def test_sampled_loop_is_unstable_for_every_h(h):
    """ZOH + no delay on a line: det = 1 + (omega_n h)^2/2 > 1; one step of delay is worse."""
    loop = layer_loop(1e-3, D)
    gs = np.abs(discrete_poles(loop, h, "gauss-seidel"))
    jac = np.abs(discrete_poles(loop, h, "jacobi"))
    expected = math.sqrt(1 + (loop.omega_n * h) ** 2 / 2)
    if loop.omega_n * h < 4:  # complex pair: both poles have modulus sqrt(det)
        assert gs == pytest.approx([expected, expected], rel=1e-9)
    assert np.prod(gs) == pytest.approx(expected ** 2, rel=1e-9)
    assert gs.max() > 1 and jac.max() > gs.max()
    assert sampled_layer_loop(loop, h).dt == h


def test_arc_equilibrium_carries_the_turn_rate_of_the_arc():
    phi = 1e-2
    loop = layer_loop(phi, D, R_hat=2.0, d1=0.1, d2=-0.1)
    # (1+d2)(v/R) sigma_eq/phi = (1+d1) v/(R_hat - y_eq), y_eq = -R sigma_eq/(1-q)
    lhs = (1 - 0.1) * D.v / D.R * loop.sigma_eq / phi
    rhs = (1 + 0.1) * D.v / (2.0 - loop.y_eq)
    assert lhs == pytest.approx(rhs, rel=1e-12)
    assert 0.45 < loop.sigma_eq / phi < 0.5          # about R/R_hat * 1.1/0.9
    with pytest.raises(ValueError, match="no equilibrium inside the layer"):
        layer_loop(phi, D, R_hat=0.5)                # tighter than the vehicle can turn
    with pytest.raises(ValueError, match="phi > 0"):
        layer_loop(0.0, D)


def test_small_h_limit_cycle_matches_the_closed_form():
    """Theta* -> (3 pi/8)(1-q)(v/R) h for small h, independent of phi (module docstring)."""
    h = 1e-4
    for phi in (1e-3, 1e-2):
        lc = limit_cycle(layer_loop(phi, D), h)
        assert lc.theta_amplitude == pytest.approx(3 * math.pi / 8 * (1 - D.q) * D.v / D.R * h,
                                                   rel=1e-3)


def test_predicted_onset_solves_the_balance_and_scales_like_sqrt_phi():
    h1 = predicted_onset_step(1e-4, D, R_hat=2.0)
    h2 = predicted_onset_step(1e-3, D, R_hat=2.0)
    lc = limit_cycle(layer_loop(1e-3, D, 2.0, D.d1_bar, -D.d2_bar), h2)
    assert lc.sigma_peak == pytest.approx(1e-3, rel=1e-5)
    assert h2 / h1 == pytest.approx(math.sqrt(10), rel=0.15)
    jac = predicted_onset_step(1e-3, D, "jacobi", R_hat=2.0)
    assert 2.5 < h2 / jac < 3.5   # one step of delay triples the growth rate for small h


@pytest.mark.parametrize("ordering", ["gauss-seidel", "jacobi"])
def test_prediction_separates_inside_and_outside_the_layer_in_the_cosimulation(fmu_dir, ordering):
    """Without disturbance, the co-simulation stays inside the layer at 2/3 of the predicted
    onset step and leaves it at 3/2 of it (paper path and design, first initial error)."""
    phi = 1e-3
    h_on = predicted_onset_step(phi, D, ordering, R_hat=2.0, d1=0.0, d2=0.0)
    exits = []
    for h in (h_on / 1.5, h_on * 1.5):
        res = run_closed_loop(fmu_path(fmu_dir, "IsmController", 2), fmu_path(fmu_dir, "DubinsPlant", 2),
                              h=h, t_end=40.0, ordering=ordering,
                              controller_params=controller_parameters(phi=phi),
                              plant_params=plant_parameters(initial_pose(*PAPER_INITIAL_ERRORS[0]),
                                                            disturbance="none"))
        exits.append(chattering_metrics(res, phi=phi)["layer_exit_fraction"])
    assert exits[0] == 0.0 and exits[1] > 0.0
