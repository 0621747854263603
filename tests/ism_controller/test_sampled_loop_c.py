"""The sampled loop's h_max in C (fmu_src/lib/sampled_loop.c, which the IsmController FMU's
doStep uses) against its Python reference ism_controller.sampled_loop, through the driver
tests/c/sampled_loop_harness.c: the paper's vehicle and two others, the sign law and boundary
layers, lines, arcs near R_low and the paper's path, both orderings, with and without the
actuator's lag and delay."""
from __future__ import annotations

import itertools
import math
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import ROOT, missing
from ism_controller.design import DesignParameters, R_low, suggest_design
from ism_controller.paths import parse_path
from ism_controller.sampled_loop import h_max, layer_invariance_age, s_invariance_age

LIB = ROOT / "fmu_src" / "lib"

# C and Python evaluate the same expressions in the same order; the results can still differ in
# the last bits where log() (the lag term) is not correctly rounded in one libm, and where a
# compiler contracts a multiply-add. A few ulps of the ~20 operations, amplified by at most
# the cancellations (sigma_B - phi), (age - delay_omega) that the grid keeps away from 0:
REL = 1e-12
ABS = 1e-15  # s: far below any communication step a master can set


@pytest.fixture(scope="module")
def harness(tmp_path_factory) -> Path:
    if shutil.which("gcc") is None:
        missing("gcc is needed to build tests/c/sampled_loop_harness.c")
    out = tmp_path_factory.mktemp("sampled") / "sampled_loop_harness"
    cmd = ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{LIB}",
           str(ROOT / "tests" / "c" / "sampled_loop_harness.c"), str(LIB / "sampled_loop.c"),
           str(LIB / "design.c"), "-lm", "-o", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return out


PAPER = DesignParameters()
VEHICLES = {
    "paper": PAPER,
    "fast-small": suggest_design(0.3, 2.0, 0.2, 0.15).design,
    "slow-wide": suggest_design(2.5, 0.5, 0.05, 0.3).design,
}


def _paths(d: DesignParameters) -> dict[str, list[float]]:
    r_low = R_low(d.R, d.p, d.y_R_d)
    return {"line": [math.inf],
            "paper": [s.radius for s in parse_path("paper").segments],
            "at-R_low": [math.inf, r_low, 3.0 * r_low],
            "wide-arcs": [10.0 * r_low, math.inf, 4.0 * r_low]}


def _cases():
    for (name, d), phi, ordering, (tau, delay) in itertools.product(
            VEHICLES.items(), (0.0, 1e-4, 0.01), ("gauss-seidel", "jacobi"),
            ((0.0, 0.0), (0.005, 0.0), (0.0, 0.002), (0.005, 0.005))):
        for path, radii in _paths(d).items():
            yield name, d, phi, radii, path, ordering, tau, delay


def _c_values(harness, rows):
    lines = [" ".join(map(repr, (d.R, d.v, d.p, d.q, d.d1_bar, d.d2_bar, d.y_R_d, phi)))
             + f" {int(d.allow_q_below_p)} {min(radii)!r} {ordering} {tau!r} {delay!r}"
             for d, phi, radii, ordering, tau, delay in rows]
    proc = subprocess.run([str(harness)], input="\n".join(lines) + "\n", capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    out = [line.split() for line in proc.stdout.splitlines()]
    assert len(out) == len(rows)
    return [(float(a), float(b), float(c), k == "1") for a, b, c, k in out]


def _close(c: float, py: float) -> bool:
    return (math.isnan(c) and math.isnan(py)) or math.isclose(c, py, rel_tol=REL, abs_tol=ABS)


def test_h_max_in_c_is_the_python_reference(harness):
    cases = list(_cases())
    c = _c_values(harness, [(d, phi, radii, o, tau, delay)
                            for _, d, phi, radii, _, o, tau, delay in cases])
    mismatches, positive = [], 0
    for (name, d, phi, radii, path, o, tau, delay), (c_h, c_s, c_k, _) in zip(cases, c):
        py_h = h_max(d, radii, o, phi, tau, delay)
        py_s = s_invariance_age(d, radii, phi, tau)
        py_k = layer_invariance_age(d, phi, radii) if phi > 0 else math.nan
        positive += py_h > 0
        # Outside Theorem 1 (a path below the vehicle's R_low) the C stops at the NaN h_max.
        compared = (("h_max", c_h, py_h),) if math.isnan(py_h) else (
            ("h_max", c_h, py_h), ("h_S", c_s, py_s), ("h_K", c_k, py_k))
        for what, cv, pv in compared:
            if not _close(cv, pv):
                mismatches.append(f"{name} {path} phi={phi} {o} tau={tau} delay={delay}: "
                                  f"{what} C {cv!r} Python {pv!r}")
    assert mismatches == []
    assert positive > len(cases) // 2  # the grid compares steps, not only zeros


def test_designs_outside_theorem_1_give_nan_or_zero_in_both(harness):
    """q < p: NaN unless allow_q_below_p, then 0 (S is not invariant even at h = 0); v = 0 and
    a path tighter than R_low: NaN."""
    from dataclasses import replace
    below = replace(PAPER, p=0.3, q=0.25)  # both in eq. (13), (18), q < p
    rows = [(below, 0.0, [2.0], "gauss-seidel", 0.0, 0.0),
            (replace(below, allow_q_below_p=True), 0.0, [2.0], "gauss-seidel", 0.0, 0.0),
            (replace(PAPER, v=0.0), 0.0, [math.inf], "jacobi", 0.0, 0.0),
            (PAPER, 0.0, [1.0], "gauss-seidel", 0.0, 0.0)]
    c = _c_values(harness, rows)
    got = [ch for ch, *_ in c]
    want = [h_max(d, radii, o, phi, tau, delay) for d, phi, radii, o, tau, delay in rows]
    assert math.isnan(want[0]) and want[1] == 0.0 and math.isnan(want[2]) and math.isnan(want[3])
    assert all(_close(a, b) for a, b in zip(got, want)), (got, want)


def test_the_harness_refuses_an_unknown_ordering(harness):
    proc = subprocess.run([str(harness)], input="0.8 0.8 0.182 0.59 0.1 0.1 1 0 0 2 seidel 0 0\n",
                          capture_output=True, text=True, timeout=60)
    assert proc.stdout.startswith("ERR Unknown ordering 'seidel'; known orderings: gauss-seidel, jacobi")
