"""Closed paths over ten laps in closed loop (IsmController and DubinsPlant, the paper's design):
circles at 4 m and just above R_low, two half circles, a rounded rectangle, a figure eight and a
closed Dubins circuit planned as `ism-cosim path plan --closed` plans it; FMI 2 and 3, h = 1 ms
and 10 ms, the random and the telegraph disturbance.

Every lap is counted: s + laps L, the unrolled arc length, advances by at most the distance of
a step at every step (it never stalls or jumps at the start of the path) and reaches ten laps.
After convergence |y_tilde| stays inside S at the level of an open path of the same curvature
(a half circle of the loop's smallest radius, started on it, same h and disturbance).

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
    r_min = path.min_radius
    open_doc = json.dumps({"start": [0, 0, 0], "segments": [{"arc": [r_min, 180]}]})
    open_result = _run(fmu_dir, open_doc, version, h, disturbance, math.inf, error=(0.0, 0.0))
    open_level = _late_y_bound(open_result, open_result.time[-1] / 2)
    closed_level = _late_y_bound(result, after)
    print(f"{name:18s} FMI {version} h={h:g} {disturbance:9s} laps {laps[-1]} "
          f"max|y_tilde| late {closed_level:.3g} m, open path {open_level:.3g} m")
    assert closed_level <= 2.0 * open_level + 1e-6, (closed_level, open_level)
