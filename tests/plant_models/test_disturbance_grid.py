"""The random profile on the RK4 grid (fmu_src/lib/disturbances.c, disturbance_value_on_grid):
the sum of sines computed by rotating phasors between anchors stays within the stated bound
(disturbance_grid_bound; docs/design.md, "Disturbances: the random profile on the RK4 grid")
of the direct sum over 10^7 grid points and at t = 1e6 s, equals it bit for bit at the anchors,
and is a pure function of the grid point (a fresh channel gives the walk's value bit for bit).
The driver tests/c/disturbance_harness.c runs the walk in C: 10^7 points take about a second."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, fmu_path, missing
from cosim.engine.fmus import Fmu
from plant_models.disturbances import make_disturbance
from plant_models.dubins import step_reference

LIB = ROOT / "fmu_src" / "lib"


@pytest.fixture(scope="module")
def harness(tmp_path_factory) -> Path:
    if shutil.which("gcc") is None:
        missing("gcc is needed to build tests/c/disturbance_harness.c")
    out = tmp_path_factory.mktemp("disturbance") / "disturbance_harness"
    cmd = ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{LIB}",
           str(ROOT / "tests" / "c" / "disturbance_harness.c"), str(LIB / "disturbances.c"),
           "-lm", "-o", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return out


def _walk(harness, seed, channel, frequency, bound, delta, j0, n):
    proc = subprocess.run([str(harness), str(seed), str(channel), repr(frequency), repr(bound),
                           repr(delta), str(j0), str(n)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    points, max_error, max_ratio, anchors, fresh = proc.stdout.split()
    assert int(points) == n
    return float(max_error), float(max_ratio), anchors == "1", fresh == "1"


@pytest.mark.parametrize("seed,channel,frequency,bound,delta,j0,n", [
    (0, 0, 0.5, 0.1, 5e-4, 0, 10**7),               # h = max_step = 1 ms, 5000 s
    (3, 1, 0.5, 0.1, 5e-4, 2 * 10**9, 10**6),       # at t = 1e6 s
    (3, 1, 1e3, 0.999999, 5e-4, 2 * 10**9, 10**5),  # the highest frequency and bound, t = 1e6 s
    (9, 0, 1e3, 0.5, 5e-10, 0, 10**6),              # the smallest max_step
    (5, 1, 1e-9, -0.3, 5e2, 0, 10**5),              # the lowest frequency, max_step = 1e3 s
], ids=["1e7-steps", "t=1e6", "fastest-t=1e6", "smallest-step", "slowest"])
def test_incremental_sines_stay_within_the_bound_of_the_direct_sum(harness, seed, channel,
                                                                   frequency, bound, delta, j0,
                                                                   n):
    max_error, max_ratio, anchors_exact, fresh_exact = _walk(harness, seed, channel, frequency,
                                                             bound, delta, j0, n)
    assert max_ratio <= 1.0, max_error
    assert anchors_exact  # the anchors are the direct sum itself
    assert fresh_exact    # the value at a grid point does not depend on the walk to it
    assert max_error > 0.0  # the recurrence is in use (it is not the direct sum)


def test_the_plant_with_the_random_profile_matches_the_direct_reference(fmu_dir):
    """Through the FMU (the RK4 stages and the communication points on the grid of the 1 ms
    sub-steps): the pose against DOP853 on the direct sum, to 1e-10 as every profile's, and
    the outputs d1, d2 within the grid's bound of the direct sum (Disturbance.grid_bound,
    the Python mirror of disturbance_grid_bound)."""
    h, start = 0.01, dict(disturbance="random", d1_bar=0.1, d2_bar=-0.1, d1_freq=2.0,
                          d2_freq=3.0, seed=7)
    dist = make_disturbance("random", 0.1, -0.1, d1_freq=2.0, d2_freq=3.0, seed=7)
    state = np.zeros(3)
    with Fmu(fmu_path(fmu_dir, "DubinsPlant", 2)) as f:
        f.set(**start)
        f.setup(0.0)
        f.exit_init()
        for k in range(300):
            f.set(omega=0.7, v=0.9)
            got = f.get(["d1", "d2"])
            # the grid's bound, plus 1e-15 for the direct sums in C and Python (the same
            # libm sin, but the C compiler may round 2 pi f t + phi otherwise)
            bound = max(dist.grid_bound(k * h, 1e-3))
            assert (got["d1"], got["d2"]) == pytest.approx(dist.value(k * h), abs=bound + 1e-15)
            f.do_step(k * h, h)
            state = step_reference(state, k * h, h, 0.7, 0.9, 0.8, 0.8, dist)
            pose = f.get(["x", "y", "theta"])
            np.testing.assert_allclose(list(pose.values()), state, rtol=0, atol=1e-10)
