"""The path document (docs/design.md, "Paths"): every form, built-in names, refusals."""

import json
import math

import numpy as np
import pytest

from ism_controller.paths import (BUILTIN_DOCUMENTS, DEG, PATHS, Path, PathError, Segment,
                                  named_path, parse_path, path_document, random_path_document,
                                  wrap_angle)

PI = math.pi


def _end(path):
    return path.segments[-1].end()


def test_builtin_names_are_their_documents():
    assert set(PATHS) == set(BUILTIN_DOCUMENTS) == {"paper", "straight", "circle"}
    for name, doc in BUILTIN_DOCUMENTS.items():
        a, b = parse_path(name), parse_path(doc)
        assert a.segments == b.segments and a.length == b.length
        assert parse_path(f"  \n{name}\t") .segments == a.segments   # blanks are ignored
    paper = named_path("paper")
    assert [s.kind for s in paper.segments] == ["arc", "line", "arc"]
    assert [s.k for s in paper.segments] == [0.5, 0.0, -0.5]
    assert paper.length == 4 * PI + 4
    assert _end(paper)[:2] == pytest.approx((4.0, -4.0), abs=1e-14)
    assert named_path("circle").length == 4 * PI and not named_path("circle").closed


def test_segments_form_chains_the_segments():
    p = parse_path('{"start": [1, 2, 90], "segments": [{"line": 3}, {"arc": [2, -90]},'
                   ' {"arc": [1, 45]}]}')
    a, b, c = p.segments
    assert (a.x0, a.y0, a.th0) == (1.0, 2.0, 90 * DEG)
    assert b.k == -0.5 and b.length == 2 * (90 * DEG) and b.s0 == 3.0
    assert (b.x0, b.y0) == pytest.approx((1.0, 5.0), abs=1e-15)
    assert c.k == 1.0 and c.length == 45 * DEG
    assert (c.x0, c.y0, c.th0) == b.end()          # each segment starts where the last ends
    assert (c.x0, c.y0) == pytest.approx((3.0, 7.0), abs=1e-15)
    assert p.length == 3.0 + PI + PI / 4
    assert p.min_radius == 1.0 and p.min_radius_segment == 2
    assert p.window == pytest.approx(PI)
    assert not p.closed


def test_min_radius_and_window_of_lines():
    p = parse_path('{"start": [0, 0, 0], "segments": [{"line": 3}, {"line": 4}]}')
    assert p.min_radius == math.inf and p.min_radius_segment is None and p.window == 7.0
    p = parse_path('{"start": [0, 0, 0], "segments": [{"arc": [3, 10]}, {"arc": [2, 10]},'
                   ' {"arc": [2, -10]}]}')
    assert p.min_radius == 2.0 and p.min_radius_segment == 1          # the first that attains it
    assert p.window == p.length                                         # shorter than pi R


def test_waypoints_fillets_are_tangent_arcs_of_radius_r():
    r = 1.5
    pts = [[0, 0], [10, 0], [10, 8], [3, 12]]
    p = parse_path(json.dumps({"waypoints": pts, "radius": r}))
    kinds = [s.kind for s in p.segments]
    assert kinds == ["line", "arc", "line", "arc", "line"]
    assert (p.segments[0].x0, p.segments[0].y0, p.segments[0].th0) == (0.0, 0.0, 0.0)
    for seg in p.segments:
        if seg.kind == "arc":
            assert seg.radius == r
    # Tangency: heading continuous at every joint, and each fillet arc is tangent to both legs
    for j in range(1, len(p.segments)):
        end, start = p.segments[j - 1].end(), p.segments[j]
        assert (start.x0, start.y0, start.th0) == end
    h = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(pts, pts[1:])]
    for i, seg in ((1, p.segments[1]), (2, p.segments[3])):
        assert wrap_angle(seg.th0 - h[i - 1]) == pytest.approx(0.0, abs=1e-12)
        assert wrap_angle(seg.end()[2] - h[i]) == pytest.approx(0.0, abs=1e-12)
        # the arc's end points lie on the legs: distance of the centre to each leg line is r
        for leg in (i - 1, i):
            (ax, ay), (bx, by) = pts[leg], pts[leg + 1]
            dist = abs((bx - ax) * (ay - seg.cy) - (ax - seg.cx) * (by - ay)) / math.hypot(bx - ax, by - ay)
            assert dist == pytest.approx(r, abs=1e-12)
    assert _end(p)[:2] == pytest.approx((3.0, 12.0), abs=1e-12)


def test_waypoints_collinear_corner_has_no_fillet_and_closed_polygon():
    p = parse_path('{"waypoints": [[0, 0], [1, 0], [2, 0]], "radius": 1}')
    assert [s.kind for s in p.segments] == ["line", "line"] and p.length == 2.0
    sq = '{"waypoints": [[0, 0], [6, 0], [6, 6], [0, 6]], "radius": 1, "closed": true}'
    p = parse_path(sq)
    assert p.closed and [s.kind for s in p.segments] == ["line", "arc"] * 4
    assert (p.segments[0].x0, p.segments[0].y0) == pytest.approx((1.0, 0.0), abs=1e-15)  # P_0 + t_0 (cos h_0, sin h_0)
    assert p.length == pytest.approx(4 * 4 + 2 * PI, abs=1e-12)
    assert _end(p)[:2] == pytest.approx((1.0, 0.0), abs=1e-12)
    # a repeated first waypoint is dropped
    again = parse_path('{"waypoints": [[0, 0], [6, 0], [6, 6], [0, 6], [0, 0]], "radius": 1,'
                       ' "closed": true}')
    assert again.segments == p.segments


def test_poses_form_and_closed_poses():
    p = parse_path('{"poses": [[0, 0, 0], [10, 0, 0], [10, 10, 180]], "radius": 2}')
    assert _end(p)[:2] == pytest.approx((10.0, 10.0), abs=1e-9)
    assert wrap_angle(_end(p)[2] - PI) == pytest.approx(0.0, abs=1e-9)
    c = parse_path('{"poses": [[0, 0, 0], [10, 0, 90], [0, 10, 180]], "radius": 2,'
                   ' "closed": true}')
    assert c.closed and _end(c)[:2] == pytest.approx((0.0, 0.0), abs=1e-9)
    same = parse_path('{"poses": [[0, 0, 0], [10, 0, 90], [0, 10, 180], [0, 0, 360]],'
                      ' "radius": 2, "closed": true}')
    assert same.segments == c.segments


def test_radius_R_low():
    doc = '{"waypoints": [[0, 0], [10, 0], [10, 10]], "radius": "R_low"}'
    p = parse_path(doc, R_low=1.156)
    assert [s.radius for s in p.segments if s.kind == "arc"] == [1.156]
    with pytest.raises(PathError, match=r'^path: radius "R_low" needs a controller design'):
        parse_path(doc)
    with pytest.raises(PathError, match=r'^path: radius must be a number or "R_low", got "Rlow"$'):
        parse_path(doc.replace('"R_low"', '"Rlow"'))


def test_closed_segments_path_wraps_s():
    p = parse_path('{"start": [0, 0, 0], "segments": [{"arc": [2, 360]}], "closed": true}')
    assert p.closed and p.length == 4 * PI
    assert p.evaluate(p.length + 1.0) == pytest.approx(p.evaluate(1.0), abs=1e-12)
    assert p.evaluate(-1.0) == pytest.approx(p.evaluate(p.length - 1.0), abs=1e-12)
    assert p.wrap_s(3 * p.length + 0.5) == pytest.approx(0.5)
    assert named_path("circle").evaluate(5 * PI)[:2] == pytest.approx((0.0, 0.0), abs=1e-12)  # open: clamped


@pytest.mark.parametrize("text, message", [
    ("nowhere", "path: unknown path 'nowhere'; known paths: paper, straight, circle, or a JSON"),
    ('{"start": [0, 0, 0], "segments": [{"arc": [-1, 90]}]}',
     "path: segments[0].arc: radius must be > 0, got -1"),
    ('{"start": [0, 0, 0], "segments": [{"line": 1}, {"line": 2}, {"line": 3}, {"arc": [-1, 90]}]}',
     "path: segments[3].arc: radius must be > 0, got -1"),
    ('{"start": [0, 0, 0], "segments": [{"line": 0}]}', "path: segments[0].line: length must be > 0, got 0"),
    ('{"start": [0, 0, 0], "segments": [{"line": 2e6}]}', "path: segments[0].line: length must be <= 1e6, got 2e+06"),
    ('{"start": [0, 0, 0], "segments": [{"arc": [1, 0]}]}', "path: segments[0].arc: angle must be != 0, got 0"),
    ('{"start": [0, 0, 0], "segments": [{"arc": [1, 2e6]}]}',
     "path: segments[0].arc: |angle| must be <= 1e6, got 2e+06"),
    ('{"start": [0, 0, 0], "segments": [{"arc": [1]}]}', "path: segments[0].arc: expected [radius, angle_deg]"),
    ('{"start": [0, 0, 0], "segments": [{"arc": [1, "90"]}]}', "path: segments[0].arc: angle: expected a number"),
    ('{"start": [0, 0, 0], "segments": [{"line": 1, "arc": [1, 90]}]}',
     "path: segments[0]: expected exactly one key, 'line' or 'arc'"),
    ('{"start": [0, 0, 0], "segments": [{"lin": 1}]}', "path: segments[0]: unknown key 'lin'"),
    ('{"start": [0, 0, 0], "segments": [{"line": 1, "line": 2}]}', "path: segments[0]: duplicate key 'line'"),
    ('{"start": [0, 0, 0], "segments": [3]}', 'path: segments[0]: expected {"line": length} or'),
    ('{"start": [0, 0, 0], "segments": []}', "path: segments: expected a non-empty array"),
    ('{"start": [0, 0], "segments": [{"line": 1}]}', "path: start: expected [x, y, heading_deg]"),
    ('{"start": [2e6, 0, 0], "segments": [{"line": 1}]}', "path: start: |x| must be <= 1e6, got 2e+06"),
    ('{"start": [0, 1e400, 0], "segments": [{"line": 1}]}', "path: start: |y| must be <= 1e6, got inf"),
    ('{"start": [0, 0, true], "segments": [{"line": 1}]}', "path: start: heading: expected a number"),
    ('{"segments": [{"line": 1}]}', "path: missing key 'start'"),
    ('{"start": [0, 0, 0], "segments": [{"line": 1}], "raduis": 1}', "path: unknown key 'raduis'"),
    ('{"start": [0, 0, 0], "start": [0, 0, 0], "segments": [{"line": 1}]}', "path: duplicate key 'start'"),
    ('{"start": [0, 0, 0], "segments": [{"line": 1}], "radius": 1}',
     "path: key 'radius' does not belong to the segments form"),
    ('{"start": [0, 0, 0], "segments": [{"line": 1}], "poses": []}',
     "path: keys 'segments' and 'poses' cannot be used together"),
    ('{"closed": true}', "path: missing key: one of 'segments', 'waypoints', 'poses'"),
    ('{"start": [0, 0, 0], "segments": [{"line": 1}], "closed": 1}', "path: closed: expected true or false"),
    ('[1, 2]', "path: unknown path '[1, 2]'"),  # not starting with '{': a name
    ('{"start": [0, 0, 0], "segments": [{"line": 1}]', "path: malformed JSON at character 47"),
    ('{"start": [0, 0, 0] "segments": []}', "path: malformed JSON at character 21: expected ',' or '}'"),
    ('  {"start": [0, 0, 0] "segments": []}', "path: malformed JSON at character 23: expected ',' or '}'"),
    ('{"start": [0, 0 0], "segments": []}', "path: malformed JSON at character 17: expected ',' or ']'"),
    ('{"start": [0, "a[\\"", 0 0], "segments": []}', "path: malformed JSON at character 25: expected ',' or ']'"),
    ('{"start": [0, 0, 0], "segments": [{"line": 1}]} x', "path: malformed JSON at character 49: text after"),
    ('{"start": [0, 0, NaN], "segments": [{"line": 1}]}', "path: malformed JSON at character 18: expected a value"),
    ('{"start": [0, 0, 0], "x": "NaN", "segments": [{"line": -Infinity}]}',
     "path: malformed JSON at character 56: expected a value"),
    ('{"start": [0, 0, 0], "segments": [{"line": 1}]', "path: malformed JSON at character"),
    ('{"a": ' * 20 + '1' + '}' * 20, "path: JSON nesting deeper than 16"),
    ('{"waypoints": [[0, 0], [1, 0]]}', "path: missing key 'radius'"),
    ('{"waypoints": [[0, 0], [1, 0]], "radius": -2}', "path: radius must be > 0, got -2"),
    ('{"waypoints": [[0, 0]], "radius": 1}', "path: waypoints: expected an array of at least 2 waypoints"),
    ('{"waypoints": [[0, 0], [1, 0, 3]], "radius": 1}', "path: waypoints[1]: expected [x, y]"),
    ('{"waypoints": [[0, 0], [1, 0], [1, 0]], "radius": 1}', "path: waypoints[2]: equals waypoints[1]"),
    ('{"waypoints": [[0, 0], [2, 0], [0, 0]], "radius": 1}',
     "path: waypoints[1]: the path turns back on itself there"),
    ('{"waypoints": [[0, 0], [3, 0], [3, 1.2], [0, 1.2]], "radius": 1}',
     "path: leg 1 (waypoints[1] to waypoints[2]) is 1.2 m long but its fillets need 2 m"),
    ('{"waypoints": [[0, 0], [5, 0], [0, 0]], "radius": 1, "closed": true}',
     "path: waypoints: a closed path needs at least 3 distinct waypoints"),
    ('{"poses": [[0, 0, 0], [0, 0, 360]], "radius": 1}', "path: poses[1]: equals poses[0]"),
    ('{"poses": [[0, 0, 0], [1, 0]], "radius": 1}', "path: poses[1]: expected [x, y, heading_deg]"),
    ('{"start": [0, 0, 0], "segments": [{"line": 1}, {"arc": [1, 90]}], "closed": true}',
     "path: closed is true but the path ends 2.23607 m and 90 deg from its start"),
    ('{"start": [0, 0, 0], "segments": [{"arc": [1, 359.9]}], "closed": true}',
     "path: closed is true but the path ends 0.00174533 m and 0.1 deg from its start"),
    ('{"start": [0, 0, 0], "segments": [' + ", ".join(['{"line": 1e6}'] * 11) + "]}",
     "path: length 1.1e+07 m, more than 1e7 m"),
])
def test_refusals_name_what_and_where(text, message):
    with pytest.raises(PathError) as info:
        parse_path(text)
    assert str(info.value).startswith(message), str(info.value)
    assert isinstance(info.value, ValueError)


def test_too_many_segments_is_refused_before_building():
    doc = '{"start": [0, 0, 0], "segments": [' + ", ".join(['{"line": 1}'] * 100001) + "]}"
    with pytest.raises(PathError, match=r"^path: more than 100000 segments$"):
        parse_path(doc)


def test_not_a_string():
    with pytest.raises(PathError, match="expected a string"):
        parse_path(3)


@pytest.mark.parametrize("form", ["segments", "waypoints", "poses"])
@pytest.mark.parametrize("closed", [False, True])
def test_random_documents_are_admissible(form, closed):
    rng = np.random.default_rng(11)
    for _ in range(15):
        doc = random_path_document(rng, 1.2, form=form, closed=closed, n_segments=10)
        assert form in json.loads(doc)
        p = parse_path(doc)       # closed documents pass the closing check
        assert p.closed == closed
        assert p.min_radius >= 1.2
        assert len(p.segments) >= 2


def test_random_open_segments_keep_away_from_themselves():
    rng = np.random.default_rng(5)
    near = 0
    for _ in range(20):
        p = parse_path(random_path_document(rng, 1.0, n_segments=12))
        s = np.linspace(0, p.length, 400)
        xy = np.array([p.evaluate(v)[:2] for v in s])
        d = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
        far_along = np.abs(s[:, None] - s[None, :]) > 4 * math.pi
        near += bool((d[far_along] < 1.0).any())
    assert near <= 4   # best effort, but most random paths stay clear of themselves


def test_path_document_round_trip():
    rng = np.random.default_rng(2)
    for form in ("segments", "waypoints", "poses"):
        for closed in (False, True):
            p = parse_path(random_path_document(rng, 1.0, form=form, closed=closed))
            q = parse_path(path_document(p))
            assert q.closed == p.closed and len(q.segments) == len(p.segments)
            for a, b in zip(p.segments, q.segments):
                assert a.kind == b.kind and a.k == pytest.approx(b.k, rel=1e-14)
                assert (a.x0, a.y0, a.length) == pytest.approx((b.x0, b.y0, b.length), abs=1e-9)
    # the paper path's document gives the built-in paper path exactly
    assert parse_path(path_document(named_path("paper"))).segments == named_path("paper").segments


def test_path_constructor_still_takes_segments():
    p = Path([Segment.line(0, 0, 0, 1), Segment.arc(1, 0, 0, 1.0, 1.0)], closed=False)
    assert p.segments[1].s0 == 1.0 and p.length == 2.0
