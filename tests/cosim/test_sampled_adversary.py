"""Theorem S_h (docs/sampled-loop.md) through the FMUs: the master drives the plant's `input`
disturbance profile with the greedy adversaries from starts next to the boundary of S; below
h_max no run leaves S, at 2.5 h_max one does; and the FMU loop agrees with the vectorised
check of the same theorem."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import fmu_path
from cosim.experiments.sampled_adversary import line, run_adversary, run_fmu_adversary
from ism_controller.design import DesignParameters
from ism_controller.sampled_loop import h_max

PAPER = DesignParameters()
LINE = '{"start": [0, 0, 0], "segments": [{"line": 400}]}'


def _starts(d: DesignParameters):
    """Just inside Boundary 4 (theta_tilde < 0) near both its corners and in its middle."""
    u = np.array([-0.9, 0.0, 0.9]) * d.y_R_d
    th = -np.arccos(1 - (1 - d.p) * (d.y_R_d + u) / 2) * 0.995
    return list(zip(u * d.R, th))


@pytest.mark.parametrize("ordering,version", [("gauss-seidel", 2), ("jacobi", 2),
                                              ("jacobi", 3)])
def test_the_fmus_stay_in_S_below_h_max_and_leave_it_above(fmu_dir, ordering, version):
    hm = h_max(PAPER, [math.inf], ordering)
    fmus = (fmu_path(fmu_dir, "IsmController", version), fmu_path(fmu_dir, "DubinsPlant", version))
    exits = {}
    for factor in (0.95, 2.5):
        exits[factor] = max(
            run_fmu_adversary(*fmus, PAPER, LINE, factor * hm, ordering, y0, th0, adv,
                              t_end=6.0)["max_exit"]
            for y0, th0 in _starts(PAPER) for adv in ("exit", "sigma", "corner:+1,-1"))
    assert exits[0.95] <= 0.0 < exits[2.5]


def test_the_fmu_loop_and_the_vectorised_check_agree(fmu_dir):
    """The same run (constant corner, so no feedback difference) in both: the exits agree to
    the plant's and the check's integration errors (RK4 on different grids)."""
    hm = h_max(PAPER, [math.inf], "gauss-seidel")
    y0, th0 = _starts(PAPER)[2]
    fmu = run_fmu_adversary(fmu_path(fmu_dir, "IsmController", 2),
                            fmu_path(fmu_dir, "DubinsPlant", 2), PAPER, LINE, 2.5 * hm,
                            "gauss-seidel", y0, th0, "corner:+1,-1", t_end=6.0)
    vec = run_adversary(PAPER, line(), 2.5 * hm, "gauss-seidel", [y0], [th0], "corner:+1,-1",
                        t_end=6.0, substeps=64)
    # the FMU's is sampled at the communication points, the check's too
    assert fmu["max_exit"] == pytest.approx(float(vec.max_exit[0]), abs=1e-4)
