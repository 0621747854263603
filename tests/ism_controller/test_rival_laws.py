"""The controllers users pick instead of the iSM (pure pursuit, Stanley, rear-wheel feedback,
LQR; docs/rivals.md) as FMUs against their Python references (ism_controller.geometric_laws,
ism_controller.lqr_law), the LQR closed form against python-control, and each closed loop on
the paper's path.

Agreement to rounding is required on random poses, projected globally (before the first step)
and by the windowed projection along a closed-loop run (after each step)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import FMI_VERSIONS, fmu_path
from law_checks import assert_outputs_match, random_poses
from cosim.engine.fmus import Fmu
from cosim.engine.master import run_closed_loop
from cosim.experiments.metrics import frenet_trajectory
from cosim.experiments.scenarios import initial_pose
from ism_controller.geometric_laws import pure_pursuit_outputs, rear_wheel_outputs, stanley_outputs
from ism_controller.lqr_law import lqr_gains, lqr_gains_control, lqr_outputs
from ism_controller.paths import PathTracker, named_path

REFERENCES = {
    "PurePursuitController": pure_pursuit_outputs,
    "StanleyController": stanley_outputs,
    "RearWheelFeedbackController": rear_wheel_outputs,
    "LqrController": lqr_outputs,
}
#: parameter sets away from the defaults, one per model, so that every parameter is exercised
PARAMS = {
    "PurePursuitController": {"lookahead": 0.3, "lookahead_gain": 0.7, "v": 0.6},
    "StanleyController": {"k": 5.0, "k_soft": 0.0, "wheelbase": 0.3, "R": 0.5},
    "RearWheelFeedbackController": {"k_e": 8.0, "k_psi": 1.5, "v": 1.1, "R": 1.0},
    "LqrController": {"q_y": 100.0, "q_psi": 10.0, "r_u": 0.5, "t_preview": 0.4},
}


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("model", REFERENCES)
@pytest.mark.parametrize("path_name,defaults", [("paper", True), ("circle", False)])
def test_fmu_matches_its_reference_on_random_poses(fmu_dir, version, model, path_name, defaults):
    rng = np.random.default_rng(5 + version + len(model))
    path = named_path(path_name)
    params = {} if defaults else PARAMS[model]
    limited = 0
    with Fmu(fmu_path(fmu_dir, model, version)) as fmu:
        fmu.setup()
        fmu.set(path=path_name, **params)
        fmu.exit_init()
        for x, y, theta in random_poses(path, rng, 150, spread=1.0):
            fmu.set(x=x, y=y, theta=theta)
            got = fmu.get(list(fmu.output_names))
            assert_outputs_match(got, REFERENCES[model](x, y, theta, path, **params), (x, y, theta))
            limited += got["saturated"]
            w_max = got["v_cmd"] / params.get("R", 0.8)
            assert abs(got["omega"]) <= w_max * (1 + 1e-12)  # the limit of eq. (2)
    assert 0 < limited < 150  # both sides of the limit were exercised


@pytest.mark.parametrize("model", REFERENCES)
def test_fmu_matches_its_reference_along_a_closed_loop(fmu_dir, model):
    """The windowed projection after each doStep: a closed-loop run's recorded poses fed to the
    reference with a PathTracker committed as the FMU commits."""
    path = named_path("paper")
    x0, y0, th0 = initial_pose(0.5, math.radians(-30.0))
    res = run_closed_loop(fmu_path(fmu_dir, model, 3), fmu_path(fmu_dir, "DubinsPlant", 3),
                          h=0.01, t_end=4.0, controller_params={"path": "paper"},
                          plant_params={"x0": x0, "y0": y0, "theta0": th0}, engine="python")
    tracker = PathTracker(path)
    for k in range(len(res.time)):
        x, y, th = res["plant.x"][k], res["plant.y"][k], res["plant.theta"][k]
        want = REFERENCES[model](x, y, th, tracker)
        assert res["controller.omega"][k] == pytest.approx(want["omega"], rel=1e-12, abs=1e-12)
        assert res["controller.s"][k] == pytest.approx(want["s"], rel=1e-12, abs=1e-12)
        tracker.commit(tracker.project(x, y))


@pytest.mark.parametrize("v,kappa,weights", [
    (0.8, 0.0, (2500.0, 820.7, 2.78)),
    (0.8, 0.5, (2500.0, 820.7, 2.78)),
    (0.8, -1.25, (1.0, 0.0, 1.0)),
    (3.0, 2.0, (1e4, 1e-3, 1e-2)),
])
def test_lqr_closed_form_is_control_lqr(v, kappa, weights):
    """The FMU's closed-form Riccati solution against python-control's lqr (SciPy's Schur
    solver, accurate to a few ulps of the larger gain)."""
    got = lqr_gains(v, kappa, *weights)
    want = lqr_gains_control(v, kappa, *weights)
    assert got == pytest.approx(want, rel=1e-9)


def test_lqr_fmu_gains_follow_the_segment_curvature(fmu_dir):
    """On the paper path the gains differ between the arcs (|kappa| = 1/2) and the line."""
    with Fmu(fmu_path(fmu_dir, "LqrController", 2)) as fmu:
        fmu.setup()
        fmu.exit_init()
        path = named_path("paper")
        gains = []
        for s in (1.0, 2 * math.pi + 2.0, path.length - 1.0):
            x, y, th, k = path.evaluate(s)
            fmu.set(x=x, y=y, theta=th)
            got = fmu.get(["k_y", "k_psi"])
            assert (got["k_y"], got["k_psi"]) == pytest.approx(
                lqr_gains_control(0.8, k, 2500.0, 820.7011375, 2.7777777777777777), rel=1e-9)
            gains.append(got["k_y"])
        assert gains[0] == gains[2] != gains[1]


@pytest.mark.parametrize("model", REFERENCES)
def test_closed_loop_converges_on_the_paper_path(fmu_dir, model):
    """From the paper's initial error (b) (0.5 m, -30 deg), undisturbed, every law with its
    default gains brings the lateral error within 0.05 m and keeps it there to the path end;
    but Stanley, which has no curvature feed-forward, holds the arcs at the offset where its
    steering equals the arc's, k e_y/(k_soft + v) = L/Rhat: 0.1125 m with the defaults
    (docs/rivals.md)."""
    path = named_path("paper")
    x0, y0, th0 = initial_pose(0.5, math.radians(-30.0))
    res = run_closed_loop(fmu_path(fmu_dir, model, 2), fmu_path(fmu_dir, "DubinsPlant", 2),
                          h=0.01, t_end=40.0, controller_params={"path": "paper"},
                          plant_params={"x0": x0, "y0": y0, "theta0": th0, "disturbance": "none"})
    assert res.meta["stopped_by"] == "path_done"
    y_t, _, s_hat = frenet_trajectory(res, path)
    assert abs(y_t[0]) == pytest.approx(0.5, abs=1e-9)
    late = res.time > 8.0
    if model != "StanleyController":
        assert np.max(np.abs(y_t[late])) < 0.05, np.max(np.abs(y_t[late]))
        return
    offset = 0.5 * 0.5 * (0.1 + 0.8) / 2.0  # L kappa (k_soft + v) / k
    on_arc = late & (s_hat > 2 * math.pi + 4.0 + 2.0)  # well into the last (right) half-circle
    assert np.median(np.abs(y_t[on_arc])) == pytest.approx(offset, rel=0.1)
