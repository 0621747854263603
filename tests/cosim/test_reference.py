"""The monolithic continuous-time reference (python-control nlsys) and the co-simulation error
against it: first order in h for the zero-order-held boundary-layer law."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import fmu_path
from cosim.engine.master import run_closed_loop
from cosim.experiments.metrics import fit_exponent
from cosim.experiments.reference import closed_loop_system, cosim_error, simulate_reference
from cosim.experiments.scenarios import PAPER_INITIAL_ERRORS, controller_parameters, initial_pose, plant_parameters
from ism_controller.paths import paper_path

POSE = initial_pose(*PAPER_INITIAL_ERRORS[0])


def test_reference_is_a_python_control_nonlinear_system_of_the_whole_loop():
    import control

    sys_ = closed_loop_system(0.01)
    assert isinstance(sys_, control.NonlinearIOSystem)
    assert sys_.ninputs == 0 and sys_.nstates == 3
    with pytest.raises(ValueError, match="phi > 0"):
        closed_loop_system(0.0)


def test_reference_converges_and_tightening_tolerances_changes_it_little():
    t = np.linspace(0.0, 12.0, 241)
    a = simulate_reference(POSE, t, 0.01, disturbance="random")
    b = simulate_reference(POSE, t, 0.01, disturbance="random", rtol=1e-12, atol=1e-13)
    assert np.max(np.abs(a["theta"] - b["theta"])) < 1e-6
    # the outputs are the Frenet errors of the states (eq. 4) and reach the layer's scale
    y_t, th_t, _, _ = paper_path().frenet_errors(a["x"][-1], a["y"][-1], a["theta"][-1])
    assert a["y_tilde"][-1] == y_t and a["theta_tilde"][-1] == th_t
    assert a["y_tilde"][0] == pytest.approx(-0.5, abs=1e-12)
    assert np.max(np.abs(a["y_tilde"][t > 6])) < 0.05


@pytest.mark.parametrize("ordering, disturbance", [("gauss-seidel", "random"),
                                                   ("jacobi", "telegraph")])
def test_cosimulation_error_is_first_order_in_h(fmu_dir, ordering, disturbance):
    phi, t_end = 0.01, 6.0
    hs = [0.002, 0.004, 0.008]
    errors = []
    for h in hs:
        pparams = plant_parameters(POSE, disturbance=disturbance, seed=1)
        res = run_closed_loop(fmu_path(fmu_dir, "IsmController", 3), fmu_path(fmu_dir, "DubinsPlant", 3),
                              h=h, t_end=t_end, ordering=ordering,
                              controller_params=controller_parameters(phi=phi),
                              plant_params=pparams, stop_on_path_done=False)
        ref = simulate_reference(POSE, res.time, phi, disturbance=disturbance, seed=1)
        errors.append(cosim_error(res, ref))
    order = fit_exponent(hs, [e["position_error"] for e in errors])
    assert order == pytest.approx(1.0, abs=0.2)
    assert fit_exponent(hs, [e["heading_error"] for e in errors]) == pytest.approx(1.0, abs=0.25)
    assert fit_exponent(hs, [e["y_tilde_error"] for e in errors]) == pytest.approx(1.0, abs=0.25)
    assert errors[0]["position_error"] < 1e-3
