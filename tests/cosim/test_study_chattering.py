"""The chattering study (cosim.studies.chattering): every row holds the prediction and the
measurement of its grid point, a rerun skips the finished rows, the report names the worst
relative error and where it is, the figure has its axes, a local pool and a Dask cluster give
the same rows, and bad input is refused before any run."""
from __future__ import annotations

import math
import os
import tomllib

import numpy as np
import pandas as pd
import pytest

from conftest import ROOT, fmu_path, importer
from cosim.cli import main
from cosim.studies.chattering.spec import (COLUMNS, QUANTITIES, chattering_grid,
                                           execute_chattering_run, relative_error,
                                           replay_chattering_run)
from cosim.studies.chattering.study import run_chattering_study
from cosim.studies.chattering.report import (chattering_figure, describe_point, judge,
                                             markdown_report, regimes, worst_errors)
from cosim.studies.spec import fmu_info
from cosim.studies.store import read_results

# A tiny grid: the instantaneous actuator and one lag, no delay and one, two steps, both
# orderings (16 runs of 4 s, each well under a second).
GRID = dict(tau_omegas=[0.0, 0.02], delay_omegas=[0.0, 0.005], h_values=[2e-3, 4e-3],
            orderings=["gauss-seidel", "jacobi"], t_end=4.0)


def _fmus(fmu_dir, version=2):
    return fmu_path(fmu_dir, "IsmController", version), fmu_path(fmu_dir, "DubinsPlant", version)


def _data_lines(path) -> list[str]:
    return path.read_text().splitlines()[1:]


@pytest.fixture(scope="module")
def study(fmu_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("chattering")
    c, p = _fmus(fmu_dir)
    # in this process: the pool and Dask are compared below
    return run_chattering_study(c, p, **GRID, out=out, workers=1, progress=None)


# --- rows ----------------------------------------------------------------------------------
def test_every_row_holds_the_prediction_and_the_measurement_of_its_grid_point(study):
    from ism_controller.chattering_prediction import predict_limit_cycle

    rows = study.rows
    assert len(rows) == 16 and rows["run_id"].is_unique and (rows["error"] == "").all()
    assert list(read_results(study.files[0]).columns) == list(COLUMNS)
    grid = rows[["tau_omega", "delay_omega", "h", "ordering"]].drop_duplicates()
    assert len(grid) == 16
    for _, r in rows.iterrows():
        # the same function on the same inputs: the stored prediction exactly
        cycle = predict_limit_cycle(study_design(r), v=r["v"], R=r["R"], tau_omega=r["tau_omega"],
                                    delay_omega=r["delay_omega"], h=r["h"], ordering=r["ordering"])
        assert r["prediction_valid"] == cycle.valid and r["prediction_method"] == cycle.method
        for q in QUANTITIES:
            assert r[f"predicted_{q}"] == float(getattr(cycle, q)) or (
                math.isnan(r[f"predicted_{q}"]) and math.isnan(getattr(cycle, q)))
            measured = r[f"measured_{q}"]
            assert math.isfinite(measured) and measured > 0, (q, r["run_id"])
            assert r[f"rel_error_{q}"] == relative_error(r[f"predicted_{q}"], measured)
        errors = [r[f"rel_error_{q}"] for q in QUANTITIES]
        assert r["worst_rel_error"] == np.nanmax(errors)
        assert r["verdict"] == ("predicted" if cycle.valid else "outside-validity")


def study_design(r):
    from ism_controller.design import DesignParameters

    return DesignParameters(R=r["R"], v=r["v"], q=r["q"], p=r["p"], d1_bar=r["d1_bar"],
                            d2_bar=r["d2_bar"], y_R_d=r["y_R_d"])


def test_the_measurement_sees_the_lag_and_the_delay(study):
    """A lag and a delay slow the switching down and widen the cycle at every h and ordering:
    the runs really went through the plant's actuator parameters."""
    rows = study.rows.set_index(["ordering", "h", "tau_omega", "delay_omega"])
    for o in GRID["orderings"]:
        for h in GRID["h_values"]:
            base = rows.loc[(o, h, 0.0, 0.0)]
            for tau, delay in ((0.02, 0.0), (0.0, 0.005), (0.02, 0.005)):
                slow = rows.loc[(o, h, tau, delay)]
                assert slow["measured_switching_rate"] < base["measured_switching_rate"]
                assert slow["measured_amplitude_sigma"] > base["measured_amplitude_sigma"]


def test_the_run_ids_change_with_the_prediction_source(fmu_dir, monkeypatch):
    from cosim.studies.chattering import spec as chattering

    c, p = (fmu_info(f) for f in _fmus(fmu_dir))
    grid = {**GRID, "tau_omegas": [0.02], "delay_omegas": [0.0], "h_values": [2e-3]}
    before = {s.run_id for s in chattering_grid(c, p, **grid)}
    assert before == {s.run_id for s in chattering_grid(c, p, **grid)}
    monkeypatch.setattr(chattering, "prediction_digest", lambda: "0123456789abcdef")
    assert not before & {s.run_id for s in chattering_grid(c, p, **grid)}


def test_a_failed_run_is_a_row_with_its_error(fmu_dir):
    c, p = _fmus(fmu_dir)
    spec = chattering_grid(fmu_info(c), fmu_info(p), **{**GRID, "h_values": [2e-3],
                                                        "tau_omegas": [0.0], "delay_omegas": [0.0],
                                                        "orderings": ["jacobi"]})[0]
    row = execute_chattering_run(spec, c, fmu_path(fmu_dir, "NoSuchPlant", 2))
    assert row["verdict"] == "error" and "NoSuchPlant" in row["error"]
    assert set(row) == set(COLUMNS) and math.isnan(row["measured_switching_rate"])


def test_a_replayed_row_is_identical_to_the_stored_one(study, fmu_dir, tmp_path, capsys):
    results = study.files[0]
    r = study.rows[(study.rows["tau_omega"] > 0) & (study.rows["delay_omega"] > 0)].iloc[0]
    rep = replay_chattering_run(results, r["run_id"], fmu_dir)
    assert rep.identical and rep.spec.run_id == r["run_id"]
    assert main(["run", "--from-results", str(results), "--run-id", r["run_id"],
                 "--fmu-dir", str(fmu_dir), "--out", str(tmp_path / "replay.csv")]) == 0
    out = capsys.readouterr().out
    assert "replay of chattering run" in out and "identical to the table" in out
    assert "measured_switching_rate" in out and (tmp_path / "replay.csv").is_file()


# --- resumption ----------------------------------------------------------------------------
def test_a_rerun_skips_the_done_rows_and_a_larger_grid_runs_only_the_new_points(fmu_dir,
                                                                              tmp_path):
    c, p = _fmus(fmu_dir)
    small = {**GRID, "tau_omegas": [0.0], "delay_omegas": [0.0, 0.005]}
    first = run_chattering_study(c, p, **small, out=tmp_path, workers=1, plots=False,
                                 progress=None)
    assert (first.run.ran, first.run.skipped) == (8, 0)
    before = _data_lines(tmp_path / "results.csv")
    again = run_chattering_study(c, p, **small, out=tmp_path, workers=1, plots=False,
                                 progress=None)
    assert (again.run.ran, again.run.skipped) == (0, 8)
    assert _data_lines(tmp_path / "results.csv") == before
    larger = run_chattering_study(c, p, **{**small, "tau_omegas": [0.0, 0.02]}, out=tmp_path,
                                  workers=1, plots=False, progress=None)
    assert (larger.run.ran, larger.run.skipped) == (8, 8)
    after = _data_lines(tmp_path / "results.csv")
    assert after[:8] == before and len(after) == 16


# --- report and figure ---------------------------------------------------------------------
def test_report_names_the_worst_relative_error_and_its_grid_point(study):
    rows = study.rows
    valid = rows[rows["prediction_valid"].astype(bool)]
    report = next(f for f in study.files if f.name == "report.md").read_text()
    assert "## Worst relative error" in report
    if valid.empty:
        assert "inside the prediction's validity range: no grid point" in report
    else:
        r = valid.loc[valid["worst_rel_error"].idxmax()]
        point = study.worst["valid"]
        assert point["run_id"] == r["run_id"] and point["worst_rel_error"] == r["worst_rel_error"]
        assert (point["tau_omega"], point["delay_omega"], point["h"], point["ordering"]) == (
            r["tau_omega"], r["delay_omega"], r["h"], r["ordering"])
        assert describe_point(point) in report
        assert f"{r['worst_rel_error']:.1%} in {r['worst_quantity']}" in report
    r = rows.loc[rows["worst_rel_error"].idxmax()]
    assert study.worst["all"]["run_id"] == r["run_id"]
    names = {f.name for f in study.files}
    assert {"results.csv", "regimes.csv", "chattering_vs_tau_h.png", "report.md"} <= names


def test_figure_has_rate_and_amplitude_against_tau_and_h_for_each_ordering(study):
    import matplotlib.pyplot as plt

    judged = judge(study.rows, 0.2)
    fig = chattering_figure(judged)
    try:
        axes = np.array(fig.axes[:8]).reshape(2, 4)
        for row, ylabel in enumerate(("switching rate [1/s]", "sigma amplitude")):
            for k, o in enumerate(GRID["orderings"]):
                vs_tau, vs_h = axes[row, 2 * k], axes[row, 2 * k + 1]
                assert vs_tau.get_xlabel() == "actuator lag tau_omega [s]"
                assert vs_h.get_xlabel() == "communication step h [s]"
                assert (vs_tau.get_xscale(), vs_h.get_xscale()) == ("linear", "log")
                assert vs_tau.get_ylabel() == vs_h.get_ylabel() == ylabel
                assert vs_tau.get_yscale() == vs_h.get_yscale() == "log"
                assert vs_tau.get_title() == vs_h.get_title() == o
        # the measured switching rates of Gauss-Seidel against h are plotted as stored
        quantity = "measured_switching_rate"
        plotted = {float(y) for line in axes[0, 1].get_lines() for y in line.get_ydata()
                   if np.isfinite(y)}
        stored = set(judged.loc[judged["ordering"] == "gauss-seidel", quantity].astype(float))
        assert stored <= plotted
    finally:
        plt.close(fig)


def _table(statuses: dict[float, tuple[bool, float]]) -> pd.DataFrame:
    """A results table of one curve (Gauss-Seidel, no delay, no lag): h -> (valid, error)."""
    rows = []
    for h, (valid, err) in statuses.items():
        row = dict.fromkeys(COLUMNS, math.nan)
        row.update(run_id=f"id{h:g}", tau_omega=0.0, delay_omega=0.0, h=h, ordering="gauss-seidel",
                   prediction_valid=valid, prediction_method="m", error="",
                   prediction_reason="" if valid else "h beyond the lag",
                   worst_rel_error=err, worst_quantity="amplitude_sigma",
                   predicted_switching_rate=1 / h, measured_switching_rate=1 / h,
                   predicted_amplitude_sigma=h, measured_amplitude_sigma=h * (1 + err))
        rows.append(row)
    return pd.DataFrame(rows)


def test_statuses_and_regime_boundary_of_a_curve():
    judged = judge(_table({1e-3: (True, 0.05), 2e-3: (True, 0.1), 4e-3: (True, 0.3),
                           8e-3: (False, 0.9)}), 0.2)
    assert list(judged["status"]) == ["holds", "holds", "fails", "invalid"]
    first, second = regimes(judged).to_dict("records")   # one lag: no boundary along tau
    assert (first["along"], first["below"], first["above"]) == ("h", 2e-3, 4e-3)
    assert (first["below_status"], first["above_status"]) == ("holds", "fails")
    assert first["why"] == "amplitude_sigma off by 30.0% (tolerance 20.0%)"
    assert (second["below"], second["above"], second["above_status"]) == (4e-3, 8e-3, "invalid")
    assert second["why"].endswith("h beyond the lag") and first["fixed"] == "tau_omega = 0 s"
    worst = worst_errors(judged)
    assert worst["valid"]["h"] == 4e-3 and worst["all"]["h"] == 8e-3
    assert regimes(judge(_table({1e-3: (True, 0.05), 2e-3: (True, 0.1)}), 0.2)).empty
    # along the lag at one h: invalid without it, holding with it
    both = pd.concat([_table({4e-3: (False, 0.9)}),
                      _table({4e-3: (True, 0.05)}).assign(tau_omega=0.02)], ignore_index=True)
    (r,) = regimes(judge(both, 0.2)).to_dict("records")
    assert (r["along"], r["fixed"], r["below"], r["above"]) == ("tau_omega", "h = 0.004 s", 0.0, 0.02)
    assert (r["below_status"], r["above_status"]) == ("invalid", "holds")
    # without a tolerance of the user's: the one the derivation claims at each point
    claimed = _table({1e-3: (True, 0.05), 2e-3: (True, 0.05)})
    claimed["prediction_tolerance"] = [0.1, 0.01]
    assert list(judge(claimed)["status"]) == ["holds", "fails"]


def test_report_flags_a_window_with_few_switches():
    judged = judge(_table({1e-3: (True, 0.05), 2e-3: (True, 0.1)}), 0.2)
    judged["measured_switches"] = [40, 6]
    text = markdown_report(judged, regimes(judged), worst_errors(judged), command="c", n_runs=2,
                           tolerance=0.2, figures=[])
    section = text.split("## Short measurement windows")[1]
    assert "h = 0.002, gauss-seidel: 6 switch(es)" in section and "h = 0.001" not in section


def test_figure_shades_the_h_at_which_no_prediction_is_valid():
    import matplotlib.pyplot as plt

    judged = judge(_table({1e-3: (True, 0.05), 2e-3: (True, 0.1), 4e-3: (False, 0.3)}), 0.2)
    fig = chattering_figure(judged)
    try:
        vs_h = fig.axes[1]
        spans = list(vs_h.patches)
        assert len(spans) == 1
        x0, x1 = spans[0].get_x(), spans[0].get_x() + spans[0].get_width()
        assert x0 < 4e-3 < x1 and x0 > 2e-3  # around the invalid h only
        assert len(fig.axes[0].patches) == 0  # against tau: the one lag has a valid prediction
    finally:
        plt.close(fig)


# --- scale: local pool vs Dask -------------------------------------------------------------
@pytest.mark.dask
def test_local_pool_and_dask_cluster_give_identical_rows(fmu_dir, tmp_path, monkeypatch):
    distributed = importer("distributed", "distributed")
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    c, p = _fmus(fmu_dir)
    grid = {**GRID, "delay_omegas": [0.005], "orderings": ["jacobi"]}
    local = run_chattering_study(c, p, **grid, out=tmp_path / "local", workers=2, plots=False,
                                 progress=None)
    with distributed.LocalCluster(host="127.0.0.1", n_workers=2, threads_per_worker=1,
                                  processes=True, dashboard_address=None) as cluster:
        remote = run_chattering_study(c, p, **grid, out=tmp_path / "dask", plots=False,
                                      scheduler=cluster.scheduler_address, progress=None)
    assert local.run.ran == remote.run.ran == 4
    a = _data_lines(tmp_path / "local" / "results.csv")
    b = _data_lines(tmp_path / "dask" / "results.csv")
    assert len(a) == 4 and sorted(a) == sorted(b)            # byte-identical rows
    assert local.worst == remote.worst


# --- command line --------------------------------------------------------------------------
def test_cli_progress_resume_scenario_and_worst_error(fmu_dir, tmp_path, capsys):
    out = tmp_path / "cli"
    args = ["study", "chattering", "--fmu-dir", str(fmu_dir), "--tau-omega", "0,0.02",
            "--delay-omega", "0.005", "--h", "4e-3", "--ordering", "gauss-seidel,jacobi",
            "--t-end", "3", "--workers", "1", "--out", str(out)]
    assert main(args + ["--max-runs", "2", "--no-plot"]) == 0
    text = capsys.readouterr().out
    assert "ETA" in text and "tau_omega=" in text and len(_data_lines(out / "results.csv")) == 2
    assert "incomplete" in (out / "report.md").read_text()
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "2 already in" in text and "worst relative error inside the prediction's validity" in text
    rows = pd.read_csv(out / "results.csv")
    assert len(rows) == 4 and (rows["t_end"] == 3.0).all() and (rows["path"] == "straight").all()
    scenario = (out / "scenario.toml").read_text()
    assert "study chattering" in scenario.splitlines()[0]
    assert tomllib.loads(scenario)["path"]["name"] == "straight"
    assert (out / "chattering_vs_tau_h.png").is_file()


@pytest.mark.parametrize("option, value, message", [
    ("--tau-omega", "0,-0.01", "tau_omega values must be finite and >= 0"),
    ("--delay-omega", "nan", "delay_omega values must be finite and >= 0"),
    ("--h", "0", "h values must be finite and > 0"),
    ("--ordering", "gauss-seidel,sideways", "unknown ordering 'sideways'"),
    ("--tolerance", "0", "tolerance must be a finite number > 0"),
])
def test_cli_refuses_bad_values_before_running(fmu_dir, tmp_path, capsys, option, value, message):
    out = tmp_path / "x"
    rc = main(["study", "chattering", "--fmu-dir", str(fmu_dir), option, value,
               "--out", str(out)])
    assert rc == 2
    assert message in capsys.readouterr().err
    assert not (out / "results.csv").exists()


def test_cli_refuses_malformed_lists_and_several_initial_errors(fmu_dir, tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["study", "chattering", "--tau-omega", "0,fast"])
    assert e.value.code == 2
    assert "not a comma-separated list of numbers: '0,fast'" in capsys.readouterr().err
    scenario = tmp_path / "two.toml"
    scenario.write_text("[initial]\nerrors = [[0.1, 0.0], [0.2, 0.0]]\n")
    rc = main(["study", "chattering", "--fmu-dir", str(fmu_dir), "--scenario", str(scenario),
               "--out", str(tmp_path / "y")])
    assert rc == 2 and "takes one initial error" in capsys.readouterr().err


def test_cli_refuses_a_lag_for_a_plant_without_actuator_parameters(fmu_dir, tmp_path, capsys):
    rc = main(["study", "chattering", "--fmu-dir", str(fmu_dir), "--plant-fmu",
               str(fmu_path(fmu_dir, "BalluchiController", 2)), "--tau-omega", "0.01",
               "--out", str(tmp_path)])
    assert rc == 2
    assert "plant BalluchiController has no parameter 'tau_omega'" in capsys.readouterr().err


def test_a_scenario_lag_is_the_default_grid_here_and_refused_where_runs_have_none(fmu_dir,
                                                                                  tmp_path, capsys):
    scenario = tmp_path / "lag.toml"
    scenario.write_text("[vehicle]\ntau_omega = 0.02\n")
    out = tmp_path / "one"
    assert main(["study", "chattering", "--fmu-dir", str(fmu_dir), "--scenario", str(scenario),
                 "--delay-omega", "0", "--h", "4e-3", "--ordering", "jacobi", "--t-end", "2",
                 "--workers", "1", "--no-plot", "--out", str(out)]) == 0
    rows = pd.read_csv(out / "results.csv")
    assert list(rows["tau_omega"]) == [0.02]
    # the step-size study's runs carry the lag too
    assert main(["study", "step-size", "--fmu-dir", str(fmu_dir), "--scenario", str(scenario),
                 "--h", "4e-3", "--phi", "0", "--paper-error", "1", "--ordering", "jacobi",
                 "--t-end", "0.5", "--workers", "1", "--no-plot",
                 "--out", str(tmp_path / "step")]) == 0
    assert list(pd.read_csv(tmp_path / "step" / "results.csv")["tau_omega"]) == [0.02]
    capsys.readouterr()
    for study in ("cosim-error", "monte-carlo"):
        rc = main(["study", study, "--fmu-dir", str(fmu_dir), "--scenario", str(scenario),
                   "--out", str(tmp_path / study)])
        assert rc == 2, study
        err = capsys.readouterr().err
        assert "vehicle.tau_omega:" in err and "no actuator lag or delay" in err, err
