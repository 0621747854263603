"""The C inside the FMUs against the Python reference implementations, on many random states.

The references (ism_controller, plant_models) exist to check the C; agreement to rounding is
required for the algebraic outputs, and to far below the chattering amplitude for the plant's
RK4 against the tight-tolerance DOP853 reference.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import FMI_VERSIONS, fmu_path
from cosim.engine.fmus import Fmu
from ism_controller.control_law import ism_outputs
from ism_controller.paths import named_path
from plant_models.disturbances import KINDS, make_disturbance
from plant_models.dubins import saturate, step_reference

CONTROLLER_OUTPUTS = ("omega", "v_cmd", "sigma", "y_tilde", "theta_tilde", "s", "in_S", "path_done")


def _random_poses(path, rng, n):
    """Poses near the path (|offset| < 1.5 m, any heading), a few beyond its ends."""
    s = rng.uniform(-1.0, path.length + 1.0, n)
    offset = rng.uniform(-1.5, 1.5, n)
    poses = []
    for si, oi in zip(s, offset):
        x, y, heading, _ = path.evaluate(min(max(si, 0.0), path.length))
        poses.append((x - oi * math.sin(heading), y + oi * math.cos(heading),
                      heading + rng.uniform(-math.pi, math.pi)))
    return poses


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("seed,path_name,params", [
    (1, "paper", {}),
    (2, "paper", {"phi": 0.05, "q": 0.3, "p": 0.3, "y_R_d": 0.7}),
    (3, "circle", {"phi": 0.2, "R": 0.5, "v": 0.6}),
    (4, "straight", {"q": 0.8}),
])
def test_controller_outputs_match_reference_on_random_states(fmu_dir, version, seed, path_name,
                                                              params):
    # A fixed seed per case (not hash(), which Python salts per process), so a failure replays.
    rng = np.random.default_rng(100 * seed + version)
    path = named_path(path_name)
    design = dict(R=0.8, v=0.8, q=0.59, phi=0.0, p=0.182, d1_bar=0.1, d2_bar=0.1, y_R_d=1.0)
    design.update(params)
    poses = _random_poses(path, rng, 300)
    with Fmu(fmu_path(fmu_dir, "IsmController", version)) as fmu:
        fmu.setup()
        fmu.set(path=path_name, **design)
        fmu.exit_init()
        in_S_seen = set()
        for x, y, theta in poses:
            fmu.set(x=x, y=y, theta=theta)
            got = fmu.get(CONTROLLER_OUTPUTS)
            want = ism_outputs(x, y, theta, path, **design)
            for name in CONTROLLER_OUTPUTS:
                if isinstance(want[name], (bool, np.bool_)):
                    assert got[name] == bool(want[name]), (name, x, y, theta)
                else:
                    assert got[name] == pytest.approx(want[name], rel=1e-12, abs=1e-12), (name, x, y, theta)
            in_S_seen.add(got["in_S"])
    assert in_S_seen == {True, False}  # the sample exercised both sides of S


def _plant(fmu_dir, version, **params):
    fmu = Fmu(fmu_path(fmu_dir, "DubinsPlant", version))
    fmu.setup()
    fmu.set(**params)
    fmu.exit_init()
    return fmu


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("kind", KINDS)
def test_plant_steps_match_tight_reference(fmu_dir, version, kind):
    """Random held inputs, including ones beyond the actuator limits, over 60 steps of 0.05 s
    with telegraph switches inside steps; the RK4 error stays below 1e-10 (the chattering
    under study is >= 1e-6 m in y_tilde at h = 1e-3)."""
    rng = np.random.default_rng(KINDS.index(kind) + 10 * version)
    R, v_max, h, seed = 0.8, 0.8, 0.05, 7
    d1_bar, d2_bar = 0.1, -0.1
    pose0 = (rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-3, 3))
    dist = make_disturbance(kind, d1_bar, d2_bar, d1_freq=2.0, d2_freq=3.0, seed=seed)
    fmu = _plant(fmu_dir, version, x0=pose0[0], y0=pose0[1], theta0=pose0[2], R=R, v_max=v_max,
                 disturbance=kind, d1_bar=d1_bar, d2_bar=d2_bar, d1_freq=2.0, d2_freq=3.0,
                 seed=seed, max_step=1e-3)
    try:
        state = np.array(pose0)
        worst = 0.0
        switches = 0
        for k in range(60):
            t = k * h
            omega, v = rng.uniform(-2.0, 2.0), rng.uniform(-0.2, 1.2)
            fmu.set(omega=omega, v=v)
            if kind == "input":
                d_in = rng.uniform(-0.2, 0.2, 2)  # half of the requests beyond the bounds
                clamped = dist.set_input(*d_in)
                fmu.set(d1_in=d_in[0], d2_in=d_in[1])
                assert fmu.get("d_clamped") is clamped
            got = fmu.get(["omega_applied", "v_applied", "d1", "d2"])
            assert (got["omega_applied"], got["v_applied"]) == saturate(omega, v, R, v_max)
            # 1e-15: the C and Python roundings of the direct sum; plus, for the random
            # profile, the bound of its incremental evaluation on the plant's grid
            bound = max(dist.grid_bound(t, 1e-3))
            assert (got["d1"], got["d2"]) == pytest.approx(dist.value(t), abs=1e-15 + bound)
            switches += len(dist.discontinuities(t, t + h))
            fmu.do_step(t, h)
            state = step_reference(state, t, h, omega, v, R, v_max, dist)
            pose = fmu.get(["x", "y", "theta"])
            worst = max(worst, float(np.max(np.abs(np.array(list(pose.values())) - state))))
        assert worst < 1e-10
        if kind == "telegraph":
            assert switches > 5  # the test did cross switch instants inside steps
    finally:
        fmu.close()


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_step_is_split_into_equal_substeps_without_remainder(fmu_dir, version):
    """h = 0.0105 with max_step 1e-3 needs 11 sub-steps; a dropped remainder would leave the
    vehicle 0.5 ms short (4e-4 m at 0.8 m/s). Straight run with no disturbance: x = v t exactly."""
    fmu = _plant(fmu_dir, version, disturbance="none", max_step=1e-3)
    try:
        n = 40
        for k in range(n):
            fmu.set(omega=0.0, v=0.8)
            fmu.do_step(k * 0.0105, 0.0105)
        assert fmu.get("x") == pytest.approx(0.8 * 0.0105 * n, rel=1e-12)
        # value reference 0 is time in both versions (declared only in FMI 3)
        get = fmu._slave.getReal if version == 2 else fmu._slave.getFloat64
        assert get([0])[0] == pytest.approx(0.0105 * n, rel=1e-12)
    finally:
        fmu.close()
