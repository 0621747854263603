"""Closed paths over ten laps in closed loop (IsmController and DubinsPlant, the paper's design):
circles at 4 m and just above R_low, two half circles, a rounded rectangle, a figure eight and a
closed Dubins circuit planned as `ism-cosim path plan --closed` plans it; FMI 2 and 3, h = 1 ms
and 10 ms, the random and the telegraph disturbance.

Every lap is counted: s + laps L, the unrolled arc length, advances by at most the distance of
a step at every step (it never stalls or jumps at the start of the path) and reaches ten laps.
After convergence |y_tilde| stays inside S at the level of an open path of the same curvature
(the loop's segments but the first as one open path, a 340 deg arc for a circle, started on it,
same h and disturbance).

A representative subset runs in the normal suite; the whole grid is marked slow.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import fmu_path
from cosim.engine.master import run_closed_loop
from cosim.experiments.scenarios import controller_parameters, initial_pose, plant_parameters
from ism_controller.design import R_low as design_R_low
from ism_controller.paths import parse_path, path_document

R_LOW = design_R_low(0.8, 0.182, 1.0)
V = 0.8
LAPS = 10


def _dubins_circuit() -> str:
    """A closed Dubins circuit through three random poses at turning radius R_low (seeded)."""
    rng = np.random.default_rng(26)
    poses = [[0.0, 0.0, 0.0]] + [[float(rng.uniform(-12, 12)), float(rng.uniform(-12, 12)),
                                  float(rng.uniform(-180, 180))] for _ in range(2)]
    doc = json.dumps({"poses": poses, "radius": "R_low", "closed": True})
    return path_document(parse_path(doc, R_low=R_LOW))  # what `path plan --closed` writes


LOOPS = {
    "circle 4 m": json.dumps({"start": [0, 0, 0], "closed": True, "segments": [{"arc": [4, 360]}]}),
    "circle R_low": json.dumps({"start": [0, 0, 0], "closed": True,
                                "segments": [{"arc": [1.01 * R_LOW, 360]}]}),
    "half circles": json.dumps({"start": [0, 0, 0], "closed": True,
                                "segments": [{"arc": [3, 180]}, {"arc": [3, 180]}]}),
    "rounded rectangle": json.dumps({"waypoints": [[0, 0], [8, 0], [8, 5], [0, 5]],
                                     "radius": 2, "closed": True}),
    "figure eight": json.dumps({"start": [0, 0, 0], "closed": True,
                                "segments": [{"arc": [3, 360]}, {"arc": [3, -360]}]}),
    "Dubins circuit": _dubins_circuit(),
}
GRID = [(name, version, h, disturbance) for name in LOOPS for version in (2, 3)
        for h in (1e-3, 1e-2) for disturbance in ("random", "telegraph")]
NORMAL = {("circle 4 m", 2, 1e-2, "random"), ("circle R_low", 3, 1e-2, "telegraph"),
          ("figure eight", 3, 1e-2, "random"), ("Dubins circuit", 2, 1e-2, "telegraph"),
          ("circle 4 m", 3, 1e-3, "telegraph")}
ERROR0 = (-0.5, math.radians(30))  # the paper's first initial error, at s = 0


def _run(fmu_dir, doc, version, h, disturbance, t_end, error=ERROR0):
    return run_closed_loop(fmu_path(fmu_dir, "IsmController", version),
                           fmu_path(fmu_dir, "DubinsPlant", version), h=h, t_end=t_end,
                           controller_params=controller_parameters(path_name=doc),
                           plant_params=plant_parameters(initial_pose(*error, path=doc),
                                                         disturbance=disturbance),
                           record_every=1)


def _open_reference(doc: str) -> str:
    """The loop's segments from the second on, the last cut to 95 %, as an open path: the same
    curvatures and joints, with no lap wrap and no end on its start (where the first, global
    projection could not tell the two apart)."""
    loop = parse_path(doc, R_low=R_LOW)
    segments = json.loads(path_document(loop))["segments"]
    if len(segments) == 1:  # a circle: an open arc of 340 deg of its radius
        segments = [{"arc": [loop.min_radius, 340.0 * math.copysign(1.0, loop.segments[0].k)]}]
    else:
        segments = segments[1:]
        last = segments[-1]  # 95 % of it, so that the end does not meet the start
        segments[-1] = ({"line": 0.95 * last["line"]} if "line" in last else
                        {"arc": [last["arc"][0], 0.95 * last["arc"][1]]})
    x, y, th = loop.segments[1 if len(loop.segments) > 1 else 0].point(0.0)
    return json.dumps({"start": [x, y, math.degrees(th)], "segments": segments})


def _late_y_bound(result, after: float) -> float:
    late = result.time >= after
    return float(np.max(np.abs(result["controller.y_tilde"][late])))


@pytest.mark.parametrize("name, version, h, disturbance", [
    pytest.param(*case, marks=() if case in NORMAL else pytest.mark.slow) for case in GRID])
def test_ten_laps_are_counted_and_stay_at_the_open_path_level(fmu_dir, name, version, h,
                                                              disturbance):
    doc = LOOPS[name]
    path = parse_path(doc, R_low=R_LOW)
    L = path.length
    t_end = (LAPS + 0.3) * L / V
    result = _run(fmu_dir, doc, version, h, disturbance, t_end)
    s, laps = result["controller.s"], result["controller.laps"]
    unrolled = s + laps * L
    steps = np.diff(unrolled)
    # The plant's speed is v (1 + d1), |d1| <= d1_bar = 0.1; s moves at most 1.75 times as fast
    # (1/(1 - y_tilde/R_hat) at the initial error on the tightest loop).
    assert steps.min() > 0.0 and steps.max() <= 2.5 * V * h, (steps.min(), steps.max())
    assert laps[-1] == LAPS, laps[-1]
    # After convergence (the second lap on): inside S, at the open path's level.
    after = L / V
    assert result["controller.in_S"][result.time >= after].all()
    open_doc = _open_reference(doc)
    open_result = _run(fmu_dir, open_doc, version, h, disturbance,
                       parse_path(open_doc, R_low=R_LOW).length / V, error=(0.0, 0.0))
    open_level = _late_y_bound(open_result, 2.0)
    closed_level = _late_y_bound(result, after)
    print(f"{name:18s} FMI {version} h={h:g} {disturbance:9s} laps {laps[-1]} "
          f"max|y_tilde| late {closed_level:.3g} m, open path {open_level:.3g} m")
    # The open run sees other disturbance phases and fewer joints: the same order, not the same
    # number (a lost projection is metres, the chattering level here is millimetres).
    assert closed_level <= 4.0 * open_level + 1e-3, (closed_level, open_level)
