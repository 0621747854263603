"""The implicit sampled iSM law (docs/implicit-law.md): its C in the IsmController FMU against
the Python reference, finite-step reaching of sigma = 0 in the nominal model, the law
parameter's contract (the sign law's outputs unchanged, refusals with messages) and the FMU
state in both FMI versions."""
from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from conftest import FMI_VERSIONS, fmu_path
from cosim.engine.fmus import Fmu, FmuError
from ism_controller.control_law import ism_outputs, sigma
from ism_controller.implicit_law import implicit_omega, implicit_outputs, sigma_next
from ism_controller.paths import PathTracker, frenet_state, named_path

DESIGN = dict(R=0.8, v=0.8, q=0.59, p=0.182, d1_bar=0.1, d2_bar=0.1, y_R_d=1.0)
OUTPUTS = ("omega", "v_cmd", "sigma", "y_tilde", "theta_tilde", "s", "in_S")


def _poses(path, rng, n):
    """Poses within 1.2 m of the path with headings within 2 rad of its tangent."""
    poses = []
    for s, offset, dth in zip(rng.uniform(0, path.length, n), rng.uniform(-1.2, 1.2, n),
                              rng.uniform(-2.0, 2.0, n)):
        x, y, heading, _ = path.evaluate(s)
        poses.append((x - offset * math.sin(heading), y + offset * math.cos(heading), heading + dth))
    return poses


def _near_manifold(path, s, theta_tilde, dy=0.0):
    """The pose at Frenet errors (y_tilde, theta_tilde) from the point s of the path, y_tilde
    dy off sigma = 0 (eq. 9), where the inclusion's root lies inside the bounds."""
    x, y, heading, kappa = path.evaluate(s)
    sgn = 1.0 if kappa >= 0 else -1.0
    y_tilde = -math.copysign(1.0 - math.cos(theta_tilde), theta_tilde) * DESIGN["R"] / (
        1.0 - DESIGN["q"]) + dy
    left = sgn * y_tilde
    return x - left * math.sin(heading), y + left * math.cos(heading), heading + sgn * theta_tilde


def _controller(fmu_dir, version, **params):
    fmu = Fmu(fmu_path(fmu_dir, "IsmController", version))
    fmu.setup()
    fmu.set(**params)
    return fmu


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("path_name,h", [("paper", 1e-3), ("circle", 2e-2), ("straight", 1e-4)])
def test_the_fmu_runs_the_python_reference(fmu_dir, version, path_name, h):
    # The same libm calls in the same order and the same bisection: agreement to rounding. A
    # last-bit difference of sigma_next at a midpoint may send the bisection to the other half
    # once, which moves the root by about that difference over the slope (>= h^2 scale), hence
    # the 1e-9 rad/s.
    path = named_path(path_name)
    rng = np.random.default_rng(7 + version)
    with _controller(fmu_dir, version, path=path_name, law="implicit", h_law=h, **DESIGN) as fmu:
        fmu.exit_init()
        saturated = interior = 0
        near = [_near_manifold(path, si, th, dy) for si, th, dy in zip(
            rng.uniform(0.5, path.length - 0.5, 100), rng.uniform(-1.0, 1.0, 100),
            rng.uniform(-h * h, h * h, 100))]
        for x, y, theta in _poses(path, rng, 100) + near:
            fmu.set(x=x, y=y, theta=theta)
            got = fmu.get(OUTPUTS)
            want = implicit_outputs(x, y, theta, path, h_law=h, **DESIGN)
            for name in OUTPUTS:
                assert got[name] == pytest.approx(want[name], rel=1e-12, abs=1e-9), (name, x, y, theta)
            if abs(abs(got["omega"]) - DESIGN["v"] / DESIGN["R"]) < 1e-12:
                saturated += 1
            else:
                interior += 1
    assert saturated and interior  # both branches of the inclusion were exercised


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_the_default_law_is_the_sign_law_and_layer_is_eq_15(fmu_dir, version):
    path = named_path("paper")
    rng = np.random.default_rng(3)
    poses = _poses(path, rng, 100)
    fmus = {key: _controller(fmu_dir, version, path="paper", **DESIGN, **params)
            for key, params in (("default", {}), ("sign", {"law": "sign"}),
                                ("layer", {"law": "layer", "phi": 0.05}),
                                ("sign phi", {"phi": 0.05}))}
    try:
        for f in fmus.values():
            f.exit_init()
        for x, y, theta in poses:
            got = {}
            for key, f in fmus.items():
                f.set(x=x, y=y, theta=theta)
                got[key] = f.get(OUTPUTS)
            # omega = sgn sign(sigma) v/R is exactly +-v/R or 0: an exact contract
            assert got["default"]["omega"] == ism_outputs(x, y, theta, path, phi=0.0, **DESIGN)["omega"]
            assert got["sign"] == got["default"]
            assert got["layer"] == got["sign phi"]  # C against C
    finally:
        for f in fmus.values():
            f.close()


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("params,words", [
    ({"law": "bang"}, 'Unknown law "bang": choose sign, layer or implicit'),
    ({"law": "layer"}, 'law = "layer" needs a boundary layer phi > 0'),
    ({"law": "implicit", "phi": 0.1}, 'law = "implicit" has no boundary layer: set phi = 0'),
])
def test_a_bad_law_is_refused_with_a_message(fmu_dir, version, params, words):
    with _controller(fmu_dir, version, path="paper", **params) as fmu:
        with pytest.raises(FmuError):
            fmu.exit_init()
            fmu.get("omega")
        assert words in "\n".join(m.message for m in fmu.log)


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_the_law_survives_an_fmu_state_in_another_instance(fmu_dir, version):
    """An FMU state of an implicit-law instance restored into a sign-law instance carries the
    parameters, so the second instance then answers with the implicit law."""
    pose = dict(zip(("x", "y", "theta"), _near_manifold(named_path("paper"), 1.0, 0.3)))
    with _controller(fmu_dir, version, path="paper", law="implicit", h_law=5e-3) as a, \
            _controller(fmu_dir, version, path="paper") as b:
        a.exit_init()
        b.exit_init()
        a.set(**pose)
        b.set(**pose)
        want = a.get("omega")
        assert b.get("omega") != want and abs(want) < 0.8 / 0.8
        state = a._slave.getFMUState()
        b._slave.setFMUState(state)
        b.set(**pose)
        assert b.get("omega") == want  # C against C: exact
        a._slave.freeFMUState(state)


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_extreme_inputs_give_a_finite_command(fmu_dir, version):
    with _controller(fmu_dir, version, path="paper", law="implicit", h_law=10.0, R=0.001) as f:
        f.exit_init()
        for pose in ((1e7, -1e7, 1e7), (-1e7, 1e7, -3.0), (0.0, 1e-300, 0.0)):
            f.set(**dict(zip(("x", "y", "theta"), pose)))
            assert math.isfinite(f.get("omega")) and abs(f.get("omega")) <= f.get("v_cmd") / 0.001


@functools.cache
def _nominal_loop(path_name, h, t_end=3.0):
    """The implicit law against the exact nominal Dubins vehicle (d1 = d2 = 0): each sample
    holds omega over h, along a circle arc in closed form (an integration independent of the
    law's own Frenet-frame prediction). Returns |sigma| and omega per sample."""
    path = named_path(path_name)
    tracker = PathTracker(path)
    x0, y0, heading, _ = path.evaluate(1.0)
    x, y, th = x0 - 0.3 * math.sin(heading), y0 + 0.3 * math.cos(heading), heading + 0.4
    R, v, q = DESIGN["R"], DESIGN["v"], DESIGN["q"]
    sig, om = [], []
    for _ in range(int(round(t_end / h))):
        f = frenet_state(tracker, x, y, th)
        tracker.commit(f.projection)
        w = implicit_omega(f.y_tilde, f.theta_tilde, f.projection.kappa, f.sgn, R, v, q, h)
        sig.append(abs(sigma(f.y_tilde, f.theta_tilde, R, q)))
        om.append(w)
        if w == 0.0:
            x, y = x + v * h * math.cos(th), y + v * h * math.sin(th)
        else:
            x += v / w * (math.sin(th + w * h) - math.sin(th))
            y -= v / w * (math.cos(th + w * h) - math.cos(th))
        th += w * h
    sig, om = np.array(sig), np.array(om)
    sig.flags.writeable = om.flags.writeable = False  # shared by the cache
    return sig, om


def _reaching_step(sig):
    return int(np.argmax(sig < 1e-12))


@pytest.mark.parametrize("path_name", ["circle", "straight"])
@pytest.mark.parametrize("h", [2e-3, 1e-2, 5e-2])
def test_sigma_reaches_zero_in_finitely_many_steps_and_stays(path_name, h):
    sig, om = _nominal_loop(path_name, h)
    reached = _reaching_step(sig)
    assert 0 < reached < len(sig) // 2
    # the reaching time is the finest sampling's (the continuous-time one) to within 2 h
    t_fine = _reaching_step(_nominal_loop(path_name, 5e-4, t_end=1.5)[0]) * 5e-4
    assert reached * h == pytest.approx(t_fine, abs=2 * h)
    assert np.all(sig[reached:] < 1e-12)  # rounding of the prediction, no numerical band
    # before: the sign law's full turn; after: never again a saturated command, so no
    # bang-bang between +-v/R
    u_max = DESIGN["v"] / DESIGN["R"]
    assert np.all(np.abs(om[:reached - 1]) == u_max)
    assert np.all(np.abs(om[reached:]) < u_max - 1e-3)


def test_the_prediction_is_exact_for_the_nominal_model_on_a_circle():
    """sigma_next against the vehicle moved in world coordinates about a circle of radius 2."""
    R, v, q, h, rho = 0.8, 0.8, 0.59, 0.05, 2.0
    for y_t, th_t, u in ((0.3, 0.2, 0.5), (-0.4, -1.0, -0.8), (0.0, 0.0, 0.0)):
        # the frame of the Frenet errors: nearest point at the origin, centre at (0, rho)
        x1 = v / u * math.sin(th_t + u * h) - v / u * math.sin(th_t) if u else v * h * math.cos(th_t)
        y1 = y_t + (-(v / u) * (math.cos(th_t + u * h) - math.cos(th_t)) if u else v * h * math.sin(th_t))
        beta = math.atan2(y1 - rho, x1)
        y_next = rho - math.hypot(x1, y1 - rho)
        th_next = (th_t + u * h) - (beta + math.pi / 2)
        want = sigma(y_next, th_next, R, q)
        assert sigma_next(y_t, th_t, 1 / rho, u, v, h, R, q) == pytest.approx(want, abs=1e-13)
