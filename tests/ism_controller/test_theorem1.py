"""The corrected Theorem 1 (docs/design.md, "Theorem 1: the missing condition q >= p"): the
counterexample with q < p in continuous time and through the FMUs, and the IsmController's
refusal of q < p in both FMI versions with the words of the Python reference."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from conftest import FMI_VERSIONS, ROOT, fmu_path
from cosim.cli import main
from cosim.engine.fmus import Fmu, FmuError
from cosim.engine.master import run_closed_loop
from cosim.experiments.scenarios import controller_parameters, initial_pose, plant_parameters
from ism_controller.design import DesignParameters, check_design, theorem1_corrected_message
from ism_controller.invariant_set import gamma2, in_S
from ism_controller.sliding_reference import (COUNTEREXAMPLE, corner_start, counterexample_runs,
                                              sign_law_on_a_line)

#: the counterexample's design, run on a straight line (any R_low): p = 0.5, q = 0.3
PAPER_ONLY = COUNTEREXAMPLE
PREFIX = "Inadmissible parameters (Theorem 1, corrected): "


def test_the_continuous_time_sign_law_leaves_S_with_q_below_p_and_stays_with_q_equal_p():
    runs = counterexample_runs(PAPER_ONLY)
    assert len(runs["q"]) == len(runs["q = p"]) == 5  # no disturbance and the four corners
    for d, run in runs["q"].items():
        assert not run.in_S(PAPER_ONLY).all(), d
        # Gamma2 falls well below 0 (about -0.28), not by a rounding step
        assert np.min(run.gamma2(PAPER_ONLY)[run.theta_tilde <= 0]) < -0.2, d
        # sigma = (q - p)(y/R)_d < 0 at the corner: the first phase turns theta_tilde down
        assert run.phases[0][1] == "reaching" and run.theta_tilde[1] < run.theta_tilde[0], d
    at_p = replace(PAPER_ONLY, q=PAPER_ONLY.p)
    for d, run in runs["q = p"].items():
        assert run.in_S(at_p).all(), d
        assert [k for _, k in run.phases] == ["reaching", "sliding", "origin"], d
        assert run.y_tilde[-1] == 0.0 and run.theta_tilde[-1] == 0.0


def test_the_reference_slides_on_sigma_zero_with_the_equivalent_control():
    """On sigma = 0 the solution stays there (the equivalent control keeps sigma' = 0) and
    reaches the origin; the corner start lies in S next to Gamma2 = L2 = 0."""
    from ism_controller.control_law import sigma

    d = replace(PAPER_ONLY, q=0.5)
    y0, th0 = corner_start(d)
    assert bool(in_S(y0, th0, d.R, d.p, d.y_R_d))
    assert gamma2(y0, th0, d.R, d.p, d.y_R_d) == pytest.approx(0.002, abs=1e-12)
    run = sign_law_on_a_line(y0, th0, d, (0.1, -0.1), t_end=4.0)
    t_slide = next(t for t, k in run.phases if k == "sliding")
    t_rest = next(t for t, k in run.phases if k == "origin")
    on = (run.time > t_slide) & (run.time < t_rest)
    assert on.sum() > 100
    assert np.max(np.abs(sigma(run.y_tilde[on], run.theta_tilde[on], d.R, d.q))) < 1e-9
    with pytest.raises(ValueError, match="no sliding motion"):
        sign_law_on_a_line(y0, th0, replace(d, q=0.05), (0.1, -0.1))


def _fmu_counterexample(fmu_dir, version, design, d):
    y0, th0 = corner_start(design)
    pose = initial_pose(y0, th0, "straight", design=design)
    # the constant profile applies the signed bounds as (d1, d2)
    plant = plant_parameters(pose, replace(design, d1_bar=d[0], d2_bar=d[1]),
                             disturbance="constant" if any(d) else "none")
    return run_closed_loop(fmu_path(fmu_dir, "IsmController", version),
                           fmu_path(fmu_dir, "DubinsPlant", version), h=1e-3, t_end=4.0,
                           controller_params=controller_parameters(design, 0.0, "straight"),
                           plant_params=plant, stop_on_path_done=True)


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_the_fmu_with_allow_q_below_p_shows_the_counterexample_and_q_equal_p_stays_in_S(
        fmu_dir, version):
    corners = [(0.0, 0.0), (0.1, 0.1), (0.1, -0.1), (-0.1, 0.1), (-0.1, -0.1)]
    for d in corners:
        below = _fmu_counterexample(fmu_dir, version, PAPER_ONLY, d)
        inside = np.asarray(below["controller.in_S"], dtype=bool)
        assert inside[0] and not inside.all(), d
        equal = _fmu_counterexample(fmu_dir, version, replace(PAPER_ONLY, q=0.5,
                                                               allow_q_below_p=False), d)
        assert np.asarray(equal["controller.in_S"], dtype=bool).all(), d


@pytest.mark.parametrize("version", FMI_VERSIONS)
@pytest.mark.parametrize("p,q", [(0.5, 0.3), (0.9, 0.5)])
def test_the_fmu_refuses_q_below_p_in_the_words_of_the_python_reference(fmu_dir, version, p, q):
    design = DesignParameters(p=p, q=q)
    (violation,) = check_design(design).violations
    assert violation.message == theorem1_corrected_message(design)
    with Fmu(fmu_path(fmu_dir, "IsmController", version)) as fmu:
        fmu.setup()
        fmu.set(p=p, q=q, path="straight")
        with pytest.raises(FmuError):
            fmu.exit_init()
        logged = [m.message for m in fmu.log if m.message.startswith(PREFIX)]
    assert logged == [PREFIX + violation.message]


@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_allow_q_below_p_changes_nothing_but_the_admission(fmu_dir, version):
    """The flag is read by the design check alone: a loop with q >= p is bit for bit the same
    with it set, and a loop with q < p runs with it as the FMU ran before the check existed
    (the same law, checked against the reference by tests/fmus/test_fmu_vs_reference.py)."""
    def run(design):
        pose = initial_pose(0.3, math.radians(-20), "straight", design=design)
        return run_closed_loop(fmu_path(fmu_dir, "IsmController", version),
                               fmu_path(fmu_dir, "DubinsPlant", version), h=2e-3, t_end=3.0,
                               controller_params=controller_parameters(design, 0.0, "straight"),
                               plant_params=plant_parameters(pose, design, "random", 3))

    paper = DesignParameters()
    a, b = run(paper), run(replace(paper, allow_q_below_p=True))
    assert set(a.arrays) == set(b.arrays)
    for key in a.arrays:
        assert np.array_equal(a[key], b[key]), key
    below = run(PAPER_ONLY)
    assert below.meta["steps"] == 1500 and np.isfinite(below["controller.sigma"]).all()


def test_counterexample_command_prints_the_table_and_draws_the_figure(tmp_path, capsys):
    out = tmp_path / "cx.png"
    assert main(["counterexample", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    rows = [line for line in text.splitlines() if line.startswith("| 0.")]
    assert len(rows) == 10
    assert sum("| yes |" in r for r in rows if r.startswith("| 0.3 |")) == 5
    assert sum("| no |" in r for r in rows if r.startswith("| 0.5 |")) == 5
    assert out.stat().st_size > 20_000
    assert main(["counterexample", "--q", "0.6", "--out", str(out)]) == 2
    assert "needs q < p" in capsys.readouterr().err


def test_design_document_carries_the_proof_and_the_figure():
    text = (ROOT / "docs" / "design.md").read_text()
    assert "### Theorem 1: the missing condition q >= p" in text
    assert "theorem1_counterexample.png" in text
    assert (ROOT / "docs" / "theorem1_counterexample.png").stat().st_size < 300_000
