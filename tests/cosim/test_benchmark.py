"""The benchmark (cosim.studies.benchmark, ``ism-cosim benchmark``): a tiny budget end to end
(tuning, held-out runs, table, figure, report), its resumption, the disjoint training and
held-out sets, and the refusal of a folder that is not a benchmark's."""
from __future__ import annotations

import json

import pandas as pd
import pytest

from conftest import fmu_path, importer
from cosim.cli import main
from cosim.studies.benchmark import spec as bench_spec
from cosim.studies.benchmark.report import GUARANTEES
from cosim.studies.benchmark.study import run_benchmark
from cosim.studies.benchmark.tuning import FAILED_COST, trial_cost

GRID = {"disturbances": ("random",), "hs": (1e-2,), "lags": (0.0,)}
#: short runs keep the test short; the budget and the bookkeeping are what it checks
T_MAX = 4.0


@pytest.fixture(scope="module")
def tiny(fmu_dir, tmp_path_factory):
    importer("optuna", "optuna")
    out = tmp_path_factory.mktemp("benchmark")
    lines = []
    result = run_benchmark(lambda model: fmu_path(fmu_dir, model, 2), controllers=("ism", "lqr"),
                           trials=2, training_paths=1, held_out_random=0, out=out, grid=GRID,
                           workers=1, t_max=T_MAX, progress=lines.append)
    return out, result, lines


def test_a_tiny_budget_runs_end_to_end(tiny):
    out, result, _ = tiny
    for name in ("results.csv", "training.csv", "tuned.json", "summary.csv", "winners.csv",
                 "winners.png", "report.md", "tuning.log"):
        assert (out / name).is_file(), name
    # the paper's path and the circuit, one disturbance, one h, no lag: 2 runs per controller
    assert sorted(result.rows.groupby("controller").size().items()) == [("ism", 2), ("lqr", 2)]
    assert set(result.rows["path_kind"]) == {"paper", "circuit"}
    assert (result.rows["error"].fillna("") == "").all()
    # the same budget: 2 trials x 2 training runs (random, telegraph) for each controller
    training = pd.read_csv(out / "training.csv")
    assert sorted(training.groupby("controller").size().items()) == [("ism", 4), ("lqr", 4)]
    tuned = json.loads((out / "tuned.json").read_text())
    assert {k: v["trials"] for k, v in tuned.items()} == {"ism": 2, "lqr": 2}
    lo, hi = bench_spec.ism_p_range()
    p, q = tuned["ism"]["params"]["p"], tuned["ism"]["params"]["q"]
    assert lo <= p <= hi and p <= q  # the iSM is tuned inside its guarantees (corrected q >= p)
    for m in bench_spec.METRICS:
        s = result.summary
        assert ((s[f"{m}_lo"] <= s[m] + 1e-12) & (s[m] <= s[f"{m}_hi"] + 1e-12)).all(), m
    text = (out / "report.md").read_text()
    assert "2 trials per controller" in text and GUARANTEES["lqr"] in text
    assert "winners.png" in text


def test_a_rerun_resumes_without_running_anything_again(tiny, fmu_dir):
    out, result, _ = tiny
    before = (out / "training.csv").read_bytes(), (out / "results.csv").read_bytes()
    lines = []
    again = run_benchmark(lambda model: fmu_path(fmu_dir, model, 2), controllers=("ism", "lqr"),
                          trials=2, training_paths=1, held_out_random=0, out=out, grid=GRID,
                          workers=1, t_max=T_MAX, plots=False, progress=lines.append)
    assert ((out / "training.csv").read_bytes(), (out / "results.csv").read_bytes()) == before
    assert any("2 of 2 trials" in line and "0 to run" in line for line in lines)
    pd.testing.assert_frame_equal(again.rows, result.rows)


def test_the_held_out_set_shares_no_path_or_seed_with_the_training_set():
    training = bench_spec.training_conditions(0, 3)
    held_out = bench_spec.held_out_conditions(0, 3)
    assert {c.path for c in training}.isdisjoint(c.path for c in held_out)
    assert {c.seed for c in training}.isdisjoint(c.seed for c in held_out)
    assert {c.path_kind for c in held_out} == {"paper", "random", "circuit"}
    assert {c.disturbance for c in held_out} == set(bench_spec.HELD_OUT_DISTURBANCES)


def test_a_failed_run_costs_the_failure_price():
    assert trial_cost({"error": "refused"}) == FAILED_COST
    assert trial_cost({"error": "", "rms_y": 0.02, "rms_theta": 0.0, "tv_omega": 0.0}) == 1.0


def test_the_command_refuses_a_folder_that_is_not_a_benchmarks(tmp_path, capsys):
    """A results.csv of something else in --out is refused before any work, and so is another
    benchmark's folder (the study.json names the key that differs)."""
    (tmp_path / "results.csv").write_text("mine")
    assert main(["benchmark", "--out", str(tmp_path), "--trials", "1"]) == 2
    assert "results.csv" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.csv"]  # nothing written
    from cosim.studies.store import write_manifest

    other = tmp_path / "other"
    other.mkdir()
    write_manifest(other, {"study": "benchmark", "trials": 5})
    (other / "results.csv").write_text("run_id\nx\n")
    assert main(["benchmark", "--out", str(other), "--trials", "1"]) == 2
    assert "holds another study" in capsys.readouterr().err
    assert (other / "results.csv").read_text() == "run_id\nx\n"


def test_the_metrics_judge_every_controller_by_the_plant_pose(fmu_dir):
    """The errors the metrics take from the controllers' shared C path follower are those of
    frenet_trajectory on the recorded plant pose (the C and its Python reference agree to
    rounding)."""
    import numpy as np

    from cosim.experiments.metrics import frenet_trajectory
    from cosim.studies.spec import fmu_info

    c, p = (fmu_info(fmu_path(fmu_dir, m, 2)) for m in ("StanleyController", "DubinsPlant"))
    spec = [s for s in bench_spec.held_out_set(0, 0, "stanley", "dubins", {}, c, p, t_max=T_MAX,
                                               **GRID) if s.path_kind == "circuit"][0]
    result, path = bench_spec.run_spec(spec, c.path, p.path)
    y_t, th_t, _ = frenet_trajectory(result, path)
    assert np.allclose(result["controller.y_tilde"], y_t, rtol=0, atol=1e-12)
    assert np.allclose(result["controller.theta_tilde"], th_t, rtol=0, atol=1e-12)
