"""The baseline controller FMUs (Balluchi, FOSM, SOSM, LQDG) against their Python references
(ism_controller.baselines), and the provenance of their default gains.

The references exist to check the C; agreement to rounding is required on random states, and
for the time-dependent (FOSM, SOSM) and stateful (SOSM) laws over sequences of steps that take
the moving reference point past the path end.
"""
from __future__ import annotations

import math

import control
import numpy as np
import pytest

from conftest import FMI_VERSIONS, fmu_path
from law_checks import assert_outputs_match, random_poses
from cosim.engine.fmus import Fmu, FmuError
from fmu_build import package
from ism_controller.baselines import (
    SosmReference,
    balluchi_outputs,
    fosm_gain_bounds,
    fosm_outputs,
    lqdg_outputs,
    super_twisting_gains,
)
from ism_controller.lqdg import DEFAULT_WEIGHTS, design_lqdg, solve_lqdg
from ism_controller.paths import named_path

BASELINES = ("BalluchiController", "FosmController", "SosmController", "LqdgController")


def _default(model: str, name: str):
    return package.load(model).by_name(name).start


def _open(fmu_dir, model, version, **params) -> Fmu:
    fmu = Fmu(fmu_path(fmu_dir, model, version))
    fmu.setup()
    fmu.set(**params)
    fmu.exit_init()
    return fmu


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("path_name,params", [
    ("paper", {}),
    ("paper", {"phi": 0.05}),
    ("circle", {"phi": 0.2, "R": 0.5, "v": 0.6}),
    ("straight", {"R": 1.3}),
])
def test_balluchi_matches_reference_on_random_states(fmu_dir, version, path_name, params):
    rng = np.random.default_rng(11 + version + len(params))
    path = named_path(path_name)
    law = dict(R=0.8, v=0.8, phi=0.0)
    law.update(params)
    with _open(fmu_dir, "BalluchiController", version, path=path_name, **law) as fmu:
        for x, y, theta in random_poses(path, rng, 300):
            fmu.set(x=x, y=y, theta=theta)
            assert_outputs_match(fmu.get(list(fmu.output_names)),
                                  balluchi_outputs(x, y, theta, path, **law), (x, y, theta))


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("path_name,params", [
    ("paper", {}),
    ("circle", {"k_y": 3.0, "k_psi": 2.5, "R": 0.5, "v": 0.6}),
    ("straight", {"k_y": 2.0, "k_psi": 1.0}),
])
def test_lqdg_matches_reference_on_random_states(fmu_dir, version, path_name, params):
    rng = np.random.default_rng(23 + version + len(params))
    path = named_path(path_name)
    with _open(fmu_dir, "LqdgController", version, path=path_name, **params) as fmu:
        limited = 0
        for x, y, theta in random_poses(path, rng, 300, spread=0.3):
            fmu.set(x=x, y=y, theta=theta)
            got = fmu.get(list(fmu.output_names))
            assert_outputs_match(got, lqdg_outputs(x, y, theta, path, **params), (x, y, theta))
            limited += abs(got["omega_ff"] + got["u"]) > abs(got["omega"])
    assert 0 < limited < 300  # both sides of the curvature limit were exercised


def _track_sequence(fmu, reference, poses, h):
    """Step the FMU from t = 0 with the given poses as inputs, one per step, and compare its
    outputs with ``reference(x, y, theta, t)`` at the FMU's own time (t_k + h after a step)."""
    t = 0.0
    seen = []
    for k, (x, y, theta) in enumerate(poses):
        fmu.set(x=x, y=y, theta=theta)
        got = fmu.get(list(fmu.output_names))
        want = reference(x, y, theta, t)
        assert_outputs_match(got, want, (k, x, y, theta))
        seen.append(got)
        fmu.do_step(k * h, h)
        t = k * h + h  # how the FMU advances its time: currentCommunicationPoint + h
    return seen


def _poses_around_reference(path, rng, n, h, vd):
    """Poses near the moving reference point, in three phases: lagging 1 m behind it and turned
    left of it (commands driven into their limits), 1 m ahead of it facing back (s1 > 0 with
    cos e3 < 0: the speed integral grows towards its bound), then anywhere near the path."""
    poses = []
    for k in range(n):
        s_ref = vd * k * h
        if k < n // 3:
            s, offset, turn = s_ref - 1.0 + rng.uniform(-0.2, 0.2), rng.uniform(-0.3, 0.3), 0.8
        elif k < 2 * n // 3:
            s, offset, turn = s_ref + 1.0 + rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), math.pi
        else:
            s, offset, turn = rng.uniform(0.0, path.length), rng.uniform(-1.0, 1.0), rng.uniform(-3, 3)
        x, y, heading, _ = path.evaluate(min(max(s, 0.0), path.length))
        poses.append((x - offset * math.sin(heading), y + offset * math.cos(heading), heading + turn))
    return poses


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("params", [{}, {"vd": 0.6, "rho1": 0.3, "rho2": 0.9, "delta1": 0.3,
                                         "delta2": 2.5, "R": 0.5, "v_max": 1.0}])
def test_fosm_matches_reference_over_a_sequence_of_steps(fmu_dir, version, params):
    rng = np.random.default_rng(31 + version + len(params))
    path = named_path("paper")
    h, n = 0.1, 320  # the reference point passes the path end (s_ref up to 24 m > 16.6 m)
    vd = params.get("vd", 0.75)
    with _open(fmu_dir, "FosmController", version, **params) as fmu:
        seen = _track_sequence(fmu, lambda x, y, th, t: fosm_outputs(x, y, th, t, path, **params),
                               _poses_around_reference(path, rng, n, h, vd), h)
    assert seen[-1]["s_ref"] > path.length
    assert {o["v_law"] != o["v_cmd"] for o in seen} == {True, False}  # limited and not limited


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("params", [{}, {"vd": 0.5, "lambda_v": 0.4, "alpha_v": 1.5, "lambda_w": 0.7,
                                         "alpha_w": 3.0, "delta1": 0.8, "delta2": 0.5, "R": 1.0}])
def test_sosm_matches_reference_over_a_sequence_of_steps(fmu_dir, version, params):
    rng = np.random.default_rng(41 + version + len(params))
    path = named_path("paper")
    h, n = 0.05, 600
    ref = SosmReference(path, **params)

    def reference(x, y, theta, t):
        if t > 0:
            ref.step(h)  # the FMU advanced its integrals over the step just taken
        return ref.outputs(x, y, theta, t)

    with _open(fmu_dir, "SosmController", version, **params) as fmu:
        seen = _track_sequence(fmu, reference, _poses_around_reference(path, rng, n, h, ref.vd), h)
    z_v = np.array([o["z_v"] for o in seen])
    z_w = np.array([o["z_w"] for o in seen])
    s1 = np.array([o["s1"] for o in seen])
    limited = np.array([o["v_law"] > o["v_cmd"] for o in seen])
    assert np.ptp(z_v) > 0.3 and np.ptp(z_w) > 0.1  # the integrals moved
    # the anti-windup froze z_v while v_cmd sat at v_max with s1 > 0 ...
    frozen = (np.diff(z_v) == 0) & limited[:-1] & (s1[:-1] > 0)
    assert np.count_nonzero(frozen) > 10
    if params:  # ... and with a small lambda_v the integral reached its bound v_max
        assert np.max(np.abs(z_v)) == ref.v_max


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("model", BASELINES)
def test_unknown_path_is_refused(fmu_dir, version, model):
    with Fmu(fmu_path(fmu_dir, model, version)) as fmu:
        fmu.setup()
        fmu.set(path="nowhere")
        with pytest.raises(FmuError, match="unknown path 'nowhere'; known paths: paper"):
            fmu.exit_init()


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_balluchi_refuses_a_path_tighter_than_R(fmu_dir, version):
    """Balluchi's assumption |Rhat| >= R (eq. 10 with p = 0): the paper path has radius 2."""
    with Fmu(fmu_path(fmu_dir, "BalluchiController", version)) as fmu:
        fmu.setup()
        fmu.set(R=2.5)
        with pytest.raises(FmuError, match=r"needs a path with \|Rhat\| >= R"):
            fmu.exit_init()
    with _open(fmu_dir, "BalluchiController", version, R=2.0) as fmu:  # radius 2 = R is admissible
        assert fmu.state == "step"


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("model", ("FosmController", "SosmController"))
def test_asin_domain_is_guarded_by_the_delta1_range(fmu_dir, version, model):
    with Fmu(fmu_path(fmu_dir, model, version)) as fmu:
        fmu.setup()
        with pytest.raises(FmuError, match="delta1 = 1 is above its maximum"):
            fmu.set(delta1=1.0)


# --- provenance of the default gains -------------------------------------------------------------
def test_lqdg_defaults_are_the_game_design_and_solve_the_game_riccati_equation():
    sol = solve_lqdg()
    designed = design_lqdg()
    assert set(designed) == {"v", "k_y", "k_psi"} and designed["v"] == 0.8
    # The Riccati solve goes through LAPACK and OpenBLAS, whose kernel (chosen per CPU) decides
    # the last bits of the gains: the stored defaults are the design to a relative 1e-12, about
    # 4500 ulps, which admits any kernel's rounding and no other set of weights.
    for gain in ("k_y", "k_psi"):
        assert designed[gain] == pytest.approx(_default("LqdgController", gain), rel=1e-12), gain
    v, r_u, gamma = 0.8, DEFAULT_WEIGHTS["r_u"], 2.0 * math.sqrt(DEFAULT_WEIGHTS["r_u"])
    A = np.array([[0.0, v], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    Q = np.diag([DEFAULT_WEIGHTS["q_y"], DEFAULT_WEIGHTS["q_psi"]])
    P = sol.P
    residual = A.T @ P + P @ A - P @ (B @ B.T / r_u - B @ B.T / gamma**2) @ P + Q
    assert np.max(np.abs(residual)) < 1e-9 * np.max(np.abs(Q))
    assert np.all(np.linalg.eigvalsh(P) > 0)
    assert np.allclose(sol.K, (B.T @ P / r_u).ravel(), rtol=1e-12)
    assert np.all(sol.poles.real < 0) and np.all(sol.poles_game.real < 0)


def test_lqdg_tends_to_lqr_without_a_disturbance_player_and_needs_gamma_above_sqrt_r():
    Q = np.diag([DEFAULT_WEIGHTS["q_y"], DEFAULT_WEIGHTS["q_psi"]])
    A = np.array([[0.0, 0.8], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    K_lqr, _, _ = control.lqr(A, B, Q, np.array([[DEFAULT_WEIGHTS["r_u"]]]))
    far = solve_lqdg(gamma=1e6)
    assert np.allclose(far.K, K_lqr.ravel(), rtol=1e-6)
    # the game's saddle point costs gain: every finite gamma asks for more than LQR
    assert solve_lqdg().k_y > far.k_y * 1.1
    with pytest.raises(ValueError, match="must exceed sqrt"):
        solve_lqdg(gamma=0.99 * math.sqrt(DEFAULT_WEIGHTS["r_u"]))
    with pytest.raises(ValueError, match="r_u must be a finite number > 0"):
        solve_lqdg(r_u=0.0)


def test_fosm_default_gains_are_the_reaching_bounds_plus_a_margin():
    rho2 = _default("FosmController", "rho2")
    rho1_min, rho2_min = fosm_gain_bounds(vd=_default("FosmController", "vd"), rho2=rho2)
    assert rho2_min + 0.1 <= rho2 < rho2_min + 0.2
    assert rho1_min + 0.1 <= _default("FosmController", "rho1") < rho1_min + 0.2


def test_sosm_default_gains_are_levants_choice():
    for channel, C in (("v", 0.5), ("w", 1.0)):
        lam, alpha = super_twisting_gains(C)
        assert _default("SosmController", f"lambda_{channel}") == pytest.approx(lam, abs=0.005)
        assert _default("SosmController", f"alpha_{channel}") == pytest.approx(alpha, abs=1e-12)
