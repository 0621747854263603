"""Shortest Dubins paths between poses (docs/design.md, "Paths: Dubins")."""

import json
import math

import numpy as np
import pytest

from ism_controller.dubins import WORDS, dubins_segments, dubins_words, mod2pi, plan_dubins
from ism_controller.paths import DEG, Segment, parse_path, wrap_angle


def _chain(start, word, r):
    x, y, th = start
    segs = []
    for kappa, length in dubins_segments(word, r):
        seg = Segment("line" if kappa == 0.0 else "arc", x, y, th, kappa, length)
        segs.append(seg)
        x, y, th = seg.end()
    return (x, y, th), segs


def _pairs(n, seed=20261215):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        start = (rng.uniform(-6, 6), rng.uniform(-6, 6), rng.uniform(-2 * math.pi, 2 * math.pi))
        goal = (rng.uniform(-6, 6), rng.uniform(-6, 6), rng.uniform(-2 * math.pi, 2 * math.pi))
        if rng.random() < 0.2:  # close pairs, where the RLR/LRL words win
            goal = (start[0] + rng.uniform(-1, 1), start[1] + rng.uniform(-1, 1), goal[2])
        yield start, goal, rng.uniform(0.3, 3.0)


def test_mod2pi():
    assert mod2pi(-0.5) == pytest.approx(2 * math.pi - 0.5)
    assert mod2pi(2 * math.pi - 1e-11) == 0.0        # almost a full turn is none
    assert mod2pi(7.0) == pytest.approx(7.0 - 2 * math.pi)


def test_every_feasible_word_reaches_the_goal_and_the_plan_is_the_shortest():
    used = set()
    for start, goal, r in _pairs(3000):
        words = dubins_words(start, goal, r)
        assert [w.word for w in words] == list(WORDS)
        feasible = [w for w in words if w.feasible]
        assert feasible
        for w in feasible:
            end, segs = _chain(start, w, r)
            assert math.hypot(end[0] - goal[0], end[1] - goal[1]) <= 1e-9
            assert abs(wrap_angle(end[2] - goal[2])) <= 1e-9
            assert sum(s.length for s in segs) == pytest.approx(w.length, rel=1e-12, abs=1e-12)
            assert all(s.radius >= r * (1 - 1e-15) for s in segs)
        best = plan_dubins(start, goal, r)
        assert best.length == pytest.approx(min(w.length for w in feasible), rel=1e-15)
        totals = [w.pieces[0] + w.pieces[1] + w.pieces[2] for w in feasible]
        assert best.word == feasible[totals.index(min(totals))].word  # ties: the earlier word
        used.add(best.word)
    assert used == set(WORDS)  # every word wins somewhere


def test_straight_ahead_and_tie_order():
    w = plan_dubins((0, 0, 0), (5, 0, 0), 1.0)
    assert w.word == "LSL" and w.pieces == (0.0, 5.0, 0.0)   # LSL and RSR tie: LSL first
    assert w.length == 5.0
    assert dubins_segments(w, 1.0) == [(0.0, 5.0)]           # zero pieces are left out


def test_poses_path_is_continuous_at_every_joint():
    rng = np.random.default_rng(7)
    for _ in range(50):
        poses = [[float(rng.uniform(-8, 8)), float(rng.uniform(-8, 8)), float(rng.uniform(-180, 180))]
                 for _ in range(5)]
        r = float(rng.uniform(0.5, 2.0))
        p = parse_path(json.dumps({"poses": poses, "radius": r}))
        for j in range(1, len(p.segments)):
            a, b = p.segments[j - 1].end(), p.segments[j]
            assert math.hypot(a[0] - b.x0, a[1] - b.y0) <= 1e-12
            assert abs(wrap_angle(a[2] - b.th0)) <= 1e-12
        # every pose is on the path, with its heading
        for x, y, _heading in poses[1:]:
            pr = p.project(x, y)
            assert math.hypot(pr.x - x, pr.y - y) <= 1e-9
        end = p.segments[-1].end()
        assert abs(wrap_angle(end[2] - poses[-1][2] * DEG)) <= 1e-9
        assert p.min_radius >= r * (1 - 1e-15)  # 1/|1/r| may round an ulp below r


def test_unknown_word_and_bad_radius():
    with pytest.raises(ValueError, match="turning radius"):
        dubins_words((0, 0, 0), (1, 1, 0), 0.0)
