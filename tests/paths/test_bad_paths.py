"""Paths the manual lists as refused or odd (docs/manual/your-vehicle.md, "Your own path"): a
closed path whose end misses its start, a closed path of one line, zero-length segments, arcs of
720 deg, and a path whose tube of S overlaps itself (docs/design.md, "Paths: exactness of the
projection"): C (tests/c/path_harness.c, IsmController FMI 2 and 3) and Python refuse with the
same words, and what is accepted is followed in order.
"""
from __future__ import annotations

import json
import math

import pytest

from conftest import FMI_VERSIONS
from ism_controller.paths import PathError, parse_path
from test_path_c import c_parse
from test_path_c import harness as harness  # noqa: F401  (the session fixture)
from test_path_fmus import _refused
from test_projection_properties import pose_at, track

REFUSED = [
    ({"start": [0, 0, 0], "closed": True, "segments": [{"arc": [4, 350]}]},
     "path: closed is true but the path ends 0.697246 m and 10 deg from its start"),
    ({"start": [0, 0, 0], "closed": True, "segments": [{"line": 5}]},
     "path: closed is true but the path ends 5 m and 0 deg from its start"),
    ({"start": [0, 0, 0], "segments": [{"line": 2}, {"line": 0}]},
     "path: segments[1].line: length must be > 0, got 0"),
    ({"start": [0, 0, 0], "segments": [{"line": 2}, {"arc": [2, 0]}]},
     "path: segments[1].arc: angle must be != 0, got 0"),
    ({"start": [0, 0, 0], "segments": [{"line": 2}, {"arc": [0, 90]}]},
     "path: segments[1].arc: radius must be > 0, got 0"),
    ({"waypoints": [[0, 0], [1, 0], [1, 0]], "radius": 1},
     "path: waypoints[2]: equals waypoints[1]"),
]


def test_refused_documents_say_why_in_c_and_python(harness):
    docs = [json.dumps(doc) for doc, _ in REFUSED]
    for doc, (_, message), got in zip(docs, REFUSED, c_parse(harness, docs)):
        assert got == ("err", message), doc
        with pytest.raises(PathError) as info:
            parse_path(doc)
        assert str(info.value) == message


OVERLAP = json.dumps({"start": [0, 0, 0], "segments": [{"arc": [1.2, 300]}]})
OVERLAP_MESSAGE = (
    "path: its tube |y_tilde| < 0.9 m overlaps itself: s = 0 m (segment 0) and s = 5.44169 m "
    "(segment 0) are 1.84091 m apart, 5.44169 m along the path; the projection needs more than "
    "2 x 0.9 m + 0.0560999 m there (docs/design.md, Paths: exactness of the projection)")


def test_a_tube_that_overlaps_itself_is_named_in_the_same_words(harness):
    """A 300 deg arc of radius 1.2 m in a tube of half-width 0.9 m: its start and its end come
    within 2 x 0.9 m of each other while they are less than pi R + 2.15 x 0.9 m apart along it."""
    import subprocess

    from test_path_c import SANITIZER_ENV, _records

    assert parse_path(OVERLAP).tube_overlap(0.9) == OVERLAP_MESSAGE
    assert parse_path(OVERLAP).tube_overlap(0.5) is None  # a narrower tube fits
    out = subprocess.run([str(harness), "track", "nan", "0.9"], input=_records([OVERLAP]) + b"E\n",
                         capture_output=True, env=SANITIZER_ENV, check=True).stdout.decode()
    assert out.splitlines()[0] == "OK " + OVERLAP_MESSAGE


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_ism_controller_refuses_a_tube_that_overlaps_itself(fmu_dir, version):
    """A design with R_low = 0.832 m (d1_bar = d2_bar = 0.01, p = p_min) and a 300 deg arc at
    its R_low: eq. (10) holds, the tube of half-width (y/R)_d R = 0.8 m overlaps itself."""
    design = dict(d1_bar=0.01, d2_bar=0.01, p=0.01980198019801982, q=0.5099009900990099)
    r_low = 2 * 0.8 / (1 - design["p"]) - 0.8
    doc = json.dumps({"start": [0, 0, 0], "segments": [{"arc": [r_low, 300]}]})
    message = parse_path(doc).tube_overlap(0.8)
    assert message is not None
    got = _refused(fmu_dir, "IsmController", version, path=doc, **design)
    assert "Inadmissible parameters (Theorems 1-2): " + message in got


def _walk(harness, doc, n_turns, step=0.02):
    """The harness's projections of poses carried along `doc` for n_turns turns of its circle."""
    path = parse_path(doc)
    r = path.segments[0].radius
    ss = [k * step for k in range(int(n_turns * 2 * math.pi * r / step) + 1)]
    poses = [pose_at(path, min(s, path.length) if not path.closed else s, 0.3, 0.0) for s in ss]
    got = track(harness, doc, ["H 0 0.0 0"] + [f"P {x!r} {y!r} {t!r}" for x, y, t in poses])
    return path, ss, got


def test_an_open_720_degree_arc_is_driven_through_both_turns_in_order(harness):
    doc = json.dumps({"start": [0, 0, 0], "segments": [{"arc": [4, 720]}]})
    path, ss, got = _walk(harness, doc, 2)
    assert all(abs(g[0] - min(s, path.length)) <= 1e-9 for s, g in zip(ss, got))
    assert got[-1][7] == 1 or ss[-1] < path.length  # path_done at the end of the second turn


def test_a_closed_720_degree_arc_counts_a_lap_every_second_turn(harness):
    doc = json.dumps({"start": [0, 0, 0], "closed": True, "segments": [{"arc": [4, 720]}]})
    path, ss, got = _walk(harness, doc, 5)
    L = path.length
    assert L == pytest.approx(2 * 2 * math.pi * 4)
    for s, g in zip(ss, got):
        assert abs(g[0] + g[4] * L - s) <= 1e-9 * L, (s, g)
    assert int(got[-1][4]) == 2  # five turns: two laps of two turns and one turn on
