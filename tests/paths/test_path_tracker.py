"""The FMUs' committed projection (docs/design.md, "Paths: projection"): the windowed local
search, its branch rule on paths that come back near themselves, and the lap count."""

import math

import numpy as np
import pytest

from ism_controller.paths import PathTracker, named_path, parse_path, random_path_document


def _offset(path, s, d):
    x, y, th, _ = path.evaluate(s)
    return x - d * math.sin(th), y + d * math.cos(th), th


def test_global_until_the_first_commit():
    p = named_path("paper")
    t = PathTracker(p)
    assert not t.committed
    for xy in [(0.5, 5.0), (3.0, -5.0), (2.0, 0.3), (-3.0, 2.0)]:
        assert t.project(*xy) == p.project(*xy)
    assert t.errors(2.0, 0.3, 0.2) == p.frenet_errors(2.0, 0.3, 0.2)


@pytest.mark.parametrize("form", ["segments", "waypoints", "poses"])
def test_windowed_equals_global_near_simple_paths(form):
    rng = np.random.default_rng(3)
    same = other_branch = 0
    for _ in range(4):
        p = parse_path(random_path_document(rng, 1.0, form=form, n_segments=40))
        t = PathTracker(p)
        # Drive along the path with a wobbling offset well inside the radius: the nearest
        # point of the vehicle's own branch is the point at s itself.
        for s in np.arange(0.0, p.length, 0.07):
            x, y, _ = _offset(p, s, 0.4 * math.sin(s))
            g = p.project(x, y)
            w = t.project(x, y)
            assert w.s == pytest.approx(s, abs=1e-9)          # always its own branch
            if abs(g.s - w.s) > 1e-9:
                # only where another part of the path comes closer than the own branch
                assert g.d2 < w.d2 and abs(g.s - s) > p.window
                other_branch += 1
            else:
                assert (w.x, w.y, w.index) == (g.x, g.y, g.index)
                same += 1
            t.commit(w)
    assert same > 2000 and other_branch < 0.05 * same


def test_window_is_local_on_long_paths():
    rng = np.random.default_rng(8)
    p = parse_path(random_path_document(rng, 1.0, n_segments=1000))
    t = PathTracker(p)
    t.commit(t.project(*_offset(p, p.length / 2, 0.2)[:2]))
    cands = t._window(*_offset(p, p.length / 2 + 0.1, 0.2)[:2])
    assert 1 <= len(cands) < 20 and [c[0] for c in cands] == sorted(c[0] for c in cands)


def test_hairpin_stays_on_its_branch():
    # Two parallel 10 m lines 2 m apart joined by a half circle of radius 1.
    p = parse_path('{"start": [0, 0, 0], "segments": [{"line": 10}, {"arc": [1, 180]}, {"line": 10}]}')
    t = PathTracker(p)
    t.commit(t.project(2.0, 0.5))
    # 1.2 m left of the outbound line is nearer to the return line (0.8 m) ...
    assert p.project(5.0, 1.2).index == 2
    # ... but the vehicle drives out along the outbound line: it stays on it.
    for x in np.arange(2.0, 8.0, 0.1):
        pr = t.project(x, 1.2)
        assert pr.index == 0 and pr.s == pytest.approx(x)
        t.commit(pr)
    # coming round the bend it reaches the return line in order
    for s in np.arange(8.0, 10.0 + math.pi + 5.0, 0.05):
        pr = t.project(*_offset(p, s, 0.3)[:2])
        assert pr.s == pytest.approx(s, abs=1e-9)
        t.commit(pr)


def test_figure_eight_goes_through_the_crossing_in_order():
    r = 2.0
    doc = (f'{{"start": [0, 0, 45], "segments": [{{"line": {r}}}, {{"arc": [{r}, -270]}}, '
           f'{{"line": {2 * r}}}, {{"arc": [{r}, 270]}}, {{"line": {r}}}], "closed": true}}')
    p = parse_path(doc)
    assert p.closed
    t = PathTracker(p)
    crossing = 0
    for s in np.arange(1.0, 1.0 + 2.5 * p.length, 0.02):
        x, y, _ = _offset(p, s, 0.05)
        pr = t.project(x, y)
        assert pr.s == pytest.approx(p.wrap_s(s), abs=1e-9)         # never the other branch
        if abs(x) < 0.1 and abs(y) < 0.1:
            crossing += 1
            assert p.project(x, y).d2 < pr.d2 or p.project(x, y).s == pytest.approx(pr.s)
        t.commit(pr)
    assert crossing > 10 and t.laps == 2


def test_closed_path_wraps_s_and_counts_laps():
    p = parse_path('{"waypoints": [[0, 0], [10, 0], [10, 6], [0, 6]], "radius": 1.5, "closed": true}')
    t = PathTracker(p)
    laps = []
    for s in np.arange(2.0, 2.0 + 2.5 * p.length, 0.05):
        pr = t.project(*_offset(p, s, 0.3)[:2])
        assert 0.0 <= pr.s < p.length
        assert pr.s == pytest.approx(p.wrap_s(s), abs=1e-9)
        lap = t.laps_for(pr)
        assert lap == math.floor(s / p.length)
        t.commit(pr)
        laps.append(t.laps)
    assert laps[-1] == 2 and sorted(laps) == laps
    # driving backwards unwinds the count
    for s in np.arange(2.0 + 2.5 * p.length, 1.0, -0.05):
        pr = t.project(*_offset(p, s, 0.3)[:2])
        t.commit(pr)
    assert t.laps == 0


def test_open_paths_have_no_laps():
    p = named_path("circle")
    t = PathTracker(p)
    for s in np.arange(0.1, p.length, 0.05):
        pr = t.project(*_offset(p, s, 0.2)[:2])
        assert t.laps_for(pr) == 0
        t.commit(pr)


def test_references_follow_the_tracker_and_wrap_s_ref():
    from ism_controller.baselines import fosm_outputs
    from ism_controller.tracking import reference_arc_length, tracking_reference
    from ism_controller.control_law import ism_outputs

    p = parse_path('{"waypoints": [[0, 0], [8, 0], [8, 6], [0, 6]], "radius": 1.5, "closed": true}')
    # s_ref = vd t wraps modulo the length on a closed path (s - L floor(s/L))
    t = 2.5 * p.length / 0.75
    s_ref = reference_arc_length(p, t, 0.75)
    assert s_ref == 0.75 * t - p.length * math.floor(0.75 * t / p.length)
    assert 0.0 <= s_ref < p.length
    assert tracking_reference(p, 0.75 * t, 0.75)[:4] == p.evaluate(s_ref)
    out = fosm_outputs(*_offset(p, 1.0, 0.2), t, p)
    assert out["s_ref"] == s_ref and out["path_done"] is False and out["laps"] == 0
    # with a tracker, the iSM reference counts laps as the FMU does
    tracker = PathTracker(p)
    laps = []
    for s in np.arange(1.0, 1.0 + 1.5 * p.length, 0.1):
        x, y, th = _offset(p, s, 0.2)
        o = ism_outputs(x, y, th, tracker, 0.8, 0.8, 0.59, 0.0, 0.182, 0.1, 0.1)
        assert o["path_length"] == p.length and o["path_done"] is False
        assert o["y_tilde"] == pytest.approx(0.2, abs=1e-12)
        laps.append(o["laps"])
        tracker.commit(tracker.project(x, y))
    assert laps[0] == 0 and laps[-1] == 1


def test_a_vehicle_placed_at_s_0_of_a_closed_path_counts_no_lap_at_its_first_step():
    from cosim.experiments.scenarios import initial_pose

    rng = np.random.default_rng(0)
    at_end = 0
    for form in ("segments", "waypoints", "poses"):
        for _ in range(12):
            p = parse_path(random_path_document(rng, 1.2, form=form, closed=True))
            for y0, th0 in ((-0.5, 0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, -0.5)):
                x, y, _ = initial_pose(y0, th0, path=p)
                t = PathTracker(p)
                pr = t.project(x, y)
                at_end += pr.index == len(p.segments) - 1   # the joint end -> start
                assert pr.s == pytest.approx(0.0, abs=1e-9)
                t.commit(pr)
                for s in (0.05, 0.1, 0.2):
                    pr = t.project(*_offset(p, s, y0)[:2])
                    assert t.laps_for(pr) == 0
                    t.commit(pr)
    assert at_end > 10   # the case the snap at the end of a closed path is for
