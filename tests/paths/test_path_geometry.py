"""Paths and Frenet geometry (eq. 4-5) on the paper's Sec. 4 path."""

import math

import numpy as np
import pytest

from ism_controller.paths import Path, Segment, named_path, paper_path, wrap_angle

PI = math.pi


@pytest.fixture(scope="module")
def path():
    return paper_path()


def test_wrap_angle():
    assert wrap_angle(PI) == -PI            # range is [-pi, pi)
    assert wrap_angle(-PI) == -PI
    assert wrap_angle(3 * PI / 2) == pytest.approx(-PI / 2)
    assert wrap_angle(-7.0) == pytest.approx(-7.0 + 2 * PI)
    a = np.linspace(-20, 20, 1001)
    w = wrap_angle(a)
    assert np.all((w >= -PI) & (w < PI))
    assert np.allclose(np.sin(w), np.sin(a)) and np.allclose(np.cos(w), np.cos(a))


def test_length_and_radius(path):
    assert path.length == pytest.approx(4 * PI + 4, rel=1e-15)
    assert path.min_radius == 2.0
    assert [seg.s0 for seg in path.segments] == pytest.approx([0, 2 * PI, 2 * PI + 4])


@pytest.mark.parametrize("s,expected", [
    (0.0, (0.0, 4.0, PI, 0.5)),
    (PI, (-2.0, 2.0, 1.5 * PI, 0.5)),
    (2 * PI, (0.0, 0.0, 0.0, 0.0)),
    (2 * PI + 2, (2.0, 0.0, 0.0, 0.0)),
    (2 * PI + 4 + PI, (6.0, -2.0, -PI / 2, -0.5)),
    (4 * PI + 4, (4.0, -4.0, -PI, -0.5)),
])
def test_known_points(path, s, expected):
    x, y, th, k = path.evaluate(s)
    assert (x, y, k) == pytest.approx((expected[0], expected[1], expected[3]), abs=1e-12)
    assert wrap_angle(th - expected[2]) == pytest.approx(0.0, abs=1e-12)


def test_matches_paper_parametrisation(path):
    # The paper gives g(s) on s in [0, 1]; our arc length is L * s_paper.
    for sp in np.linspace(0, 1, 41):
        if sp < 0.25:
            ref = (-2 * math.sin(4 * PI * sp), 2 + 2 * math.cos(4 * PI * sp))
        elif sp < 0.75:
            ref = (8 * (sp - 0.25), 0.0)
        else:
            ref = (4 + 2 * math.sin(4 * PI * (sp - 0.75)), -2 + 2 * math.cos(4 * PI * (sp - 0.75)))
        # Paper's middle line has speed 8 per unit s vs 4 pi on the arcs: map by segment.
        if sp < 0.25:
            s = sp / 0.25 * 2 * PI
        elif sp < 0.75:
            s = 2 * PI + (sp - 0.25) / 0.5 * 4
        else:
            s = 2 * PI + 4 + (sp - 0.75) / 0.25 * 2 * PI
        x, y, _, _ = path.evaluate(s)
        assert (x, y) == pytest.approx(ref, abs=1e-12)


@pytest.mark.parametrize("j", [1, 2])
def test_continuity_at_joints(path, j):
    s_j = path.segments[j].s0
    eps = 1e-9
    a = path.evaluate(s_j - eps)
    b = path.evaluate(s_j + eps)
    assert a[0] == pytest.approx(b[0], abs=1e-8)
    assert a[1] == pytest.approx(b[1], abs=1e-8)
    assert wrap_angle(a[2] - b[2]) == pytest.approx(0.0, abs=1e-8)   # C1 path
    # The end of segment j-1 evaluated locally coincides with the start of j.
    prev = path.segments[j - 1]
    end = prev.point(prev.length)
    start = path.segments[j].point(0.0)
    assert end[:2] == pytest.approx(start[:2], abs=1e-12)


def test_projection_known_points(path):
    # Outside the left arc at its leftmost point: right of travel, y_tilde < 0.
    y_t, th_t, s, sgn = path.frenet_errors(-3.0, 2.0, 1.5 * PI)
    assert (y_t, th_t, s, sgn) == pytest.approx((-1.0, 0.0, PI, 1.0), abs=1e-12)
    # Above the line: left of travel, sgn = +1 on lines.
    y_t, th_t, s, sgn = path.frenet_errors(2.0, 0.3, 0.2)
    assert (y_t, th_t, s, sgn) == pytest.approx((0.3, 0.2, 2 * PI + 2, 1.0), abs=1e-12)
    # Outside the right arc: geometrically left of travel, but sgn = -1 flips it.
    y_t, th_t, s, sgn = path.frenet_errors(6.5, -2.0, -PI / 2 + 0.1)
    assert (y_t, th_t, s, sgn) == pytest.approx((-0.5, -0.1, 2 * PI + 4 + PI, -1.0), abs=1e-12)
    pr = path.project(6.5, -2.0)
    assert (pr.x, pr.y, pr.kappa) == pytest.approx((6.0, -2.0, -0.5), abs=1e-12)


def test_projection_clamps_to_ends(path):
    pr = path.project(0.5, 5.0)      # before the start, beyond the arc's first point
    assert pr.s == 0.0 and (pr.x, pr.y) == pytest.approx((0.0, 4.0), abs=1e-12)
    pr = path.project(3.0, -5.0)     # past the end
    assert pr.s == pytest.approx(path.length) and (pr.x, pr.y) == pytest.approx((4.0, -4.0))


def test_projection_tie_goes_to_earlier_segment():
    # Two parallel lines (heading 0, so no rounding in cos/sin) and a point exactly
    # between them: the distances tie and the earlier segment must win.
    lo = Segment.line(0.0, 0.0, 0.0, 1.0)
    hi = Segment.line(0.0, 1.0, 0.0, 1.0)
    pr = Path([lo, hi]).project(0.5, 0.5)
    assert (pr.s, pr.y) == (0.5, 0.0)
    pr = Path([hi, lo]).project(0.5, 0.5)
    assert (pr.s, pr.y) == (0.5, 1.0)
    # Moving the point slightly breaks the tie in favour of the nearer line.
    assert Path([lo, hi]).project(0.5, 0.5 + 1e-12).y == 1.0


def test_pose_from_error_round_trip(path):
    rng = np.random.default_rng(1234)
    for _ in range(400):
        s = rng.uniform(0, path.length)
        y0 = rng.uniform(-0.499, 0.499)
        th0 = rng.uniform(-1.5, 1.5)
        x, y, th = path.pose_from_error(s, y0, th0)
        y_t, th_t, s_hat, _ = path.frenet_errors(x, y, th)
        assert s_hat == pytest.approx(s, abs=1e-9)
        assert y_t == pytest.approx(y0, abs=1e-12)
        assert th_t == pytest.approx(th0, abs=1e-12)


def test_paper_initial_poses(path):
    # Sec. 4: errors placed at s = 0, where the path heads -x and turns left.
    x, y, th = path.pose_from_error(0.0, -0.5, math.radians(30))
    assert (x, y) == pytest.approx((0.0, 4.5), abs=1e-12)   # right of travel = +y here
    assert th == pytest.approx(PI + math.radians(30))
    x, y, th = path.pose_from_error(0.0, 0.5, -math.radians(30))
    assert (x, y) == pytest.approx((0.0, 3.5), abs=1e-12)
    assert th == pytest.approx(PI - math.radians(30))


def test_sample_and_named_paths(path):
    xs, ys = path.sample(200)
    assert xs.shape == ys.shape == (200,)
    assert (xs[0], ys[0], xs[-1], ys[-1]) == pytest.approx((0, 4, 4, -4), abs=1e-12)
    assert named_path("paper").length == path.length
    for name in ("straight", "circle"):
        assert named_path(name).length > 0
    with pytest.raises(ValueError, match="paper"):
        named_path("nope")


def test_segment_validation():
    with pytest.raises(ValueError):
        Segment("spiral", 0, 0, 0, 0, 1)
    with pytest.raises(ValueError):
        Segment.arc(0, 0, 0, 0.0, 1)
    with pytest.raises(ValueError):
        Segment.line(0, 0, 0, -1)
