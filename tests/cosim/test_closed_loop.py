"""The closed loop end to end: convergence from the paper's initial errors, and the same
trajectory in an independent importer (libcosim)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import fmu_path, importer
from cosim.engine.master import run_closed_loop
from cosim.experiments.metrics import settling_time
from cosim.experiments.scenarios import PAPER_INITIAL_ERRORS, controller_parameters, initial_pose, plant_parameters

#: every profile at the paper's bounds; "constant" is the worst constant case d1 = +d1_bar,
#: d2 = -d2_bar (docs/design.md, "Disturbances")
PROFILES = {
    "none": {},
    "constant": {"d1_bar": 0.1, "d2_bar": -0.1},
    "sine": {},
    "random": {"seed": 3},
    "telegraph": {"seed": 5},
}


@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("error", PAPER_INITIAL_ERRORS,
                         ids=[f"{y:+.1f}m{math.degrees(t):+.0f}deg" for y, t in PAPER_INITIAL_ERRORS])
def test_pure_sign_law_converges_and_stays_in_S(fmu_dir, profile, error):
    """Theorems 1-2 at h = 1e-3: S is invariant (in_S never turns false) and the error reaches
    the sliding manifold and the path (settling to 0.02 m / 2 deg) well before the path end."""
    pose = initial_pose(*error)
    plant = plant_parameters(pose, disturbance=profile)
    plant.update(PROFILES[profile])
    result = run_closed_loop(fmu_path(fmu_dir, "IsmController", 2), fmu_path(fmu_dir, "DubinsPlant", 2),
                             h=1e-3, t_end=40.0, controller_params=controller_parameters(),
                             plant_params=plant)
    assert result.meta["stopped_by"] == "path_done"
    assert result["controller.in_S"].all()
    t = result.time
    y_t, th_t = result["controller.y_tilde"], result["controller.theta_tilde"]
    t_settle = settling_time(t, y_t, th_t)
    assert t_settle < 0.5 * t[-1]
    late = t > t_settle
    assert np.max(np.abs(y_t[late])) <= 0.02 and np.max(np.abs(th_t[late])) <= math.radians(2)
    if profile != "none":
        d1 = result["plant.d1"]
        assert 0 < np.max(np.abs(d1)) <= 0.1 + 1e-15


@pytest.mark.libcosim
def test_libcosim_gives_the_same_trajectory_as_the_jacobi_master(fmu_dir):
    """libcosim's fixed-step algorithm exchanges values after every step, so it matches this
    project's Jacobi ordering (to rounding of the time); the Gauss-Seidel trajectory differs measurably."""
    importer("libcosimpy", "libcosimpy")
    from cosim.importers.libcosim import run_libcosim

    controller, plant = fmu_path(fmu_dir, "IsmController", 2), fmu_path(fmu_dir, "DubinsPlant", 2)
    cparams = controller_parameters()
    pparams = plant_parameters(initial_pose(*PAPER_INITIAL_ERRORS[2]), disturbance="telegraph", seed=1)
    h, n = 1e-3, 4000
    lc = run_libcosim(controller, plant, h, n, cparams, pparams)
    ours = {o: run_closed_loop(controller, plant, h=h, t_end=n * h, ordering=o,
                               controller_params=cparams, plant_params=pparams,
                               stop_on_path_done=False)
            for o in ("jacobi", "gauss-seidel")}
    # libcosim reports the state after each step: our samples 1..n
    assert np.allclose(lc["time"], ours["jacobi"].time[1:n + 1], rtol=0, atol=1e-12)
    for name in ("plant.x", "plant.y", "plant.theta", "controller.omega", "controller.sigma"):
        # 1e-12, not 0: libcosim passes t = k ns / 1e9, which differs from t0 + k h in the last
        # bit, and the disturbance profiles see that bit
        np.testing.assert_allclose(lc[name], ours["jacobi"][name][1:n + 1], rtol=0, atol=1e-12,
                                   err_msg=name)
    gap = np.max(np.abs(lc["plant.theta"] - ours["gauss-seidel"]["plant.theta"][1:n + 1]))
    assert gap > 1e-4


@pytest.mark.libcosim
@pytest.mark.parametrize("controller_model", ["BalluchiController", "FosmController",
                                              "SosmController", "LqdgController"])
def test_baseline_controllers_give_the_same_trajectory_in_libcosim(fmu_dir, controller_model):
    """Every controller FMU behaves the same in a second importer (default parameters)."""
    importer("libcosimpy", "libcosimpy")
    from cosim.importers.libcosim import run_libcosim

    controller = fmu_path(fmu_dir, controller_model, 2)
    plant = fmu_path(fmu_dir, "DubinsPlant", 2)
    pparams = plant_parameters(initial_pose(*PAPER_INITIAL_ERRORS[0]), disturbance="random", seed=2)
    h, n = 1e-3, 3000
    lc = run_libcosim(controller, plant, h, n, None, pparams)
    ours = run_closed_loop(controller, plant, h=h, t_end=n * h, ordering="jacobi",
                           plant_params=pparams, stop_on_path_done=False)
    compared = [k for k in lc if k != "time"]
    assert {"controller.omega", "controller.v_cmd", "plant.x", "plant.y"} <= set(compared)
    for name in compared:
        np.testing.assert_allclose(lc[name], ours[name][1:n + 1], rtol=0, atol=1e-9, err_msg=name)
