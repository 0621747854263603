"""The paper's comparison (``ism-cosim compare``): every controller converges on the paper path
from the four initial errors with its default gains, and the table is recomputed from the
recorded trajectories."""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from cosim.cli import main
from cosim.experiments.compare import (
    CONTROLLERS,
    comparison_table,
    controller_summary,
    ordering_report,
    run_comparison,
    run_metrics,
)
from cosim.experiments.scenarios import PAPER_INITIAL_ERRORS
from ism_controller.paths import paper_path

TOL_Y, TOL_TH = 0.02, math.radians(2.0)  # the settling tolerances of docs/design.md, "Metrics"


@pytest.fixture(scope="module")
def comparison(fmu_dir):
    """The default comparison: all five controllers, the paper's Fig. 1 setting (random
    disturbance at d1_bar = d2_bar = 0.1, seed 0), FMI 2, h = 1e-3 s."""
    return run_comparison(fmu_dir, 2)


def _assert_converged(table, runs_by_key):
    for key, runs in runs_by_key.items():
        rows = table[table["controller"] == key]
        assert len(rows) == len(PAPER_INITIAL_ERRORS)
        for (_, row), res in zip(rows.iterrows(), runs):
            where = (key, row["y_tilde0"], row["theta_tilde0_deg"])
            assert row["stopped_by"] == "path_done", where
            assert row["t_path_end"] == pytest.approx(res.time[-1]), where
            # settled (0.02 m, 2 deg) well before the path end and stayed there
            assert row["settling_time"] < 0.6 * row["t_path_end"], where
            assert row["y_tilde_bound"] <= TOL_Y and row["theta_tilde_bound"] <= TOL_TH, where
            # the disturbance acted at the paper's bounds
            d = np.abs(np.concatenate([res["plant.d1"], res["plant.d2"]]))
            assert 0.05 < d.max() <= 0.1 + 1e-15, where


def test_every_controller_converges_with_default_gains(comparison):
    assert list(comparison.results) == list(CONTROLLERS)
    _assert_converged(comparison.table, comparison.results)


def test_baselines_converge_under_the_worst_constant_disturbance(fmu_dir):
    """d1 = +d1_bar, d2 = -d2_bar (the worst constant case, docs/design.md, "Disturbances") all the
    run."""
    cmp = run_comparison(fmu_dir, 2, ["balluchi", "fosm", "sosm", "lqdg"], disturbance="constant",
                         plant_params={"d1_bar": 0.1, "d2_bar": -0.1})
    _assert_converged(cmp.table, cmp.results)
    assert np.all(cmp.results["lqdg"][0]["plant.d2"] == -0.1)


def test_under_a_bang_bang_disturbance_only_fosm_misses_the_tolerance(fmu_dir):
    """Telegraph profile: |d1| = |d2| = 0.1 at every instant.  Balluchi, SOSM and LQDG settle;
    FOSM stays within a band of a few cm but not 0.02 m: while d1 = -0.1 its top ground speed
    0.9 v_max = 0.72 m/s is below vd = 0.75 m/s, the reference point pulls away (e1 > 0 with
    v_cmd held at v_max) and the lateral error grows on the last arc (docs/comparison.md)."""
    keys = ["balluchi", "fosm", "sosm", "lqdg"]
    cmp = run_comparison(fmu_dir, 2, keys, disturbance="telegraph", seed=5)
    _assert_converged(cmp.table, {k: cmp.results[k] for k in keys if k != "fosm"})
    fosm = cmp.table[cmp.table["controller"] == "fosm"]
    assert (fosm["stopped_by"] == "path_done").all()
    assert (fosm["y_tilde_bound"] > TOL_Y).all() and (fosm["y_tilde_bound"] < 0.05).all()
    res = cmp.results["fosm"][0]
    slowed = res["plant.d1"] < 0
    lagging = (res["controller.e1"] > 0.02) & (res["controller.v_cmd"] == 0.8)
    assert np.count_nonzero(lagging & slowed) > 0.5 * np.count_nonzero(lagging)


def test_table_is_recomputed_from_the_recorded_trajectories(comparison):
    path = paper_path()
    table = comparison.table
    # independently of cosim.experiments.metrics: the lateral error from the plant pose, by hand
    res = comparison.results["fosm"][3]
    row = table[(table["controller"] == "fosm")].iloc[3]
    x, y, th = res["plant.x"], res["plant.y"], res["plant.theta"]
    y_t = np.array([path.frenet_errors(a, b, c)[0] for a, b, c in zip(x, y, th)])
    late = res.time >= res.time[0] + 0.5 * (res.time[-1] - res.time[0])
    assert row["y_tilde_bound"] == np.max(np.abs(y_t[late]))
    assert row["y_tilde_max"] == np.max(np.abs(y_t))
    assert row["mean_speed"] == pytest.approx(np.mean(res["plant.v_applied"][1:]), rel=1e-12)
    # the FOSM law tracks a moving point: its own errors are not what the table judges
    assert not np.allclose(res["controller.e2"], res["controller.y_tilde"])

    # perturb one recorded trajectory: the table follows the record, nothing is carried over
    perturbed = copy.deepcopy(comparison.results["ism"][0])
    i = int(0.75 * len(perturbed))
    heading = path.project(perturbed["plant.x"][i], perturbed["plant.y"][i]).heading
    for name, shift in (("plant.x", -0.3 * math.sin(heading)), ("plant.y", 0.3 * math.cos(heading))):
        perturbed.arrays[name] = perturbed[name].copy()
        perturbed.arrays[name][i] += shift  # 0.3 m off the path, along its normal
    perturbed.arrays["plant.v_applied"] = perturbed["plant.v_applied"] * 0.5
    before = run_metrics(comparison.results["ism"][0], path)
    after = run_metrics(perturbed, path)
    assert after["y_tilde_bound"] > 0.25 > before["y_tilde_bound"]
    assert after["settling_time"] == pytest.approx(perturbed.time[i + 1])
    assert after["mean_speed"] == pytest.approx(0.5 * before["mean_speed"])
    recomputed = comparison_table({"ism": [perturbed]}, path)
    assert recomputed["y_tilde_bound"][0] == after["y_tilde_bound"]


def test_summary_and_ordering_report_follow_the_table(comparison):
    table = comparison.table
    summary = controller_summary(table)
    for _, row in summary.iterrows():
        g = table[table["controller"] == row["controller"]]
        assert row["settling_time_max"] == g["settling_time"].max()
        assert row["mean_speed"] == pytest.approx(g["mean_speed"].mean())
    report = ordering_report(table)
    means = {k: table[table["controller"] == k]["settling_time"].mean() for k in ("ism", "sosm", "fosm")}
    assert report["mean"] == (means["ism"] < means["sosm"] < means["fosm"])
    assert report["n"] == 4 and 0 <= report["held_in"] <= 4
    # swap two controllers' rows: the verdict must change with the numbers
    swapped = table.replace({"controller": {"ism": "fosm", "fosm": "ism"}})
    assert ordering_report(swapped)["mean"] is False


def test_compare_command_writes_figure_and_tables(fmu_dir, tmp_path, capsys):
    out = tmp_path / "cmp"
    rc = main(["compare", "--fmu-dir", str(fmu_dir), "--controller", "ism,lqdg", "--h", "0.02",
               "--disturbance", "sine", "--out", str(out), "--dpi", "50"])
    assert rc == 0
    printed = capsys.readouterr().out
    assert "| lqdg |" in printed and "Paper's ordering" in printed
    for name in ("comparison.png", "comparison.csv", "comparison_summary.csv", "comparison.md"):
        assert (out / name).stat().st_size > 0
    import pandas as pd

    csv = pd.read_csv(out / "comparison.csv")
    assert list(csv["controller"]) == ["ism"] * 4 + ["lqdg"] * 4
    assert main(["compare", "--fmu-dir", str(fmu_dir), "--controller", "ism,pid"]) == 2
    assert "unknown pid" in capsys.readouterr().err


def test_docs_page_shows_the_default_comparison(comparison):
    """docs/comparison.md quotes the table of `ism-cosim compare` in the default setting; the
    fresh run must reproduce it digit for digit (rerun the command and update the page if not).

    The tables print 4 significant digits: the LQDG gains come from a Riccati solve whose last
    bits depend on the BLAS kernel, and that rounding is the tolerance that absorbs them (the
    FMU trajectories themselves are C, the same on every machine for the same gains)."""
    from conftest import ROOT
    from cosim.experiments.tables import markdown_table

    text = (ROOT / "docs" / "comparison.md").read_text()
    assert markdown_table(comparison.table) in text
    assert markdown_table(comparison.summary) in text
    report = ordering_report(comparison.table)
    assert f"holds in {report['held_in']} of 4 cases" in text and report["mean"]
    assert (ROOT / "docs" / "comparison.png").stat().st_size < 300_000
