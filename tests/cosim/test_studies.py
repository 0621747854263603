"""Step-size studies (cosim.studies): sampled-relay exponents, the boundary layer, local pool vs
Dask, and a killed study that resumes with exactly one row per run."""
from __future__ import annotations

import math
import os
import textwrap

import numpy as np
import pandas as pd
import pytest

from conftest import KILLABLE_STUDY_HEAD, ROOT, fmu_path, importer, kill_study_after_rows
from cosim.cli import main
from cosim.studies.step_size.analysis import Bounds
from cosim.studies.executor import run_study
from cosim.studies.spec import fmu_info
from cosim.studies.step_size.spec import COLUMNS, METRIC_COLUMNS, step_size_grid
from cosim.studies.step_size.study import run_step_size_study
from cosim.studies.store import ResultsStore, StoreLockedError, read_results

PAPER_DEG = [(-0.5, 30.0), (0.5, -30.0)]  # the paper's first two initial errors (m, deg)
SMALL = dict(h_values=[4e-3, 8e-3], phis=[0.0, 1e-3], initial_errors=PAPER_DEG[:1],
             disturbances=["random"], orderings=["gauss-seidel", "jacobi"])


def _fmus(fmu_dir, version=2):
    return fmu_path(fmu_dir, "IsmController", version), fmu_path(fmu_dir, "DubinsPlant", version)


def _data_lines(path) -> list[str]:
    return path.read_text().splitlines()[1:]


@pytest.fixture(scope="module")
def sweep(fmu_dir, tmp_path_factory):
    """Sign law and a boundary layer phi = 0.01 >> the layer's needs at h = 0.5 ... 4 ms."""
    out = tmp_path_factory.mktemp("sweep")
    c, p = _fmus(fmu_dir)
    return run_step_size_study(c, p, h_values=[5e-4, 1e-3, 2e-3, 4e-3], phis=[0.0, 0.01],
                               initial_errors=PAPER_DEG, disturbances=["random"],
                               orderings=["gauss-seidel", "jacobi"], out=out, workers=2,
                               bounds=Bounds(max_switching_rate=10.0), progress=None)


# --- what the results show ---------------------------------------------------------------
def test_sign_law_exponents_match_sampled_relay_theory(sweep):
    """switching rate ~ h^-1, theta bound ~ h, y bound ~ h^2 for every case and ordering."""
    e = sweep.exponents[sweep.exponents["phi"] == 0]
    assert len(e) == 4  # 2 initial errors x 2 orderings
    assert (e["switching_rate_points"] == 4).all()
    np.testing.assert_allclose(e["switching_rate_exponent"], -1.0, atol=0.25)
    np.testing.assert_allclose(e["theta_tilde_bound_exponent"], 1.0, atol=0.25)
    np.testing.assert_allclose(e["y_tilde_bound_exponent"], 2.0, atol=0.25)
    signs = sweep.rows[sweep.rows["phi"] == 0]
    assert (signs["verdict"] == "sampling-chattering").all()


def test_boundary_layer_stops_the_switching_and_the_h_dependence(sweep):
    rows = sweep.rows
    layer = rows[rows["phi"] == 0.01]
    assert (layer["verdict"] == "layer-holds").all() and (layer["layer_exit_fraction"] == 0).all()
    assert (layer["switches_per_step"] < 0.01).all()
    sign = rows[rows["phi"] == 0].set_index(["ordering", "y_tilde0", "h"])
    for _, r in layer.iterrows():
        assert r["switching_rate"] < 0.05 * sign.loc[(r["ordering"], r["y_tilde0"], r["h"]), "switching_rate"]
    for _, grp in layer.groupby(["ordering", "y_tilde0"]):
        for m in ("y_tilde_bound", "theta_tilde_bound"):
            assert grp[m].max() / grp[m].min() < 1.1, m
    e = sweep.exponents[sweep.exponents["phi"] == 0.01]
    assert (e["y_tilde_bound_exponent"].abs() < 0.1).all()
    assert (e["theta_tilde_bound_exponent"].abs() < 0.1).all()


def test_study_writes_table_plots_and_report_with_the_bounds(sweep):
    rows = sweep.rows
    assert len(rows) == 32 and rows["run_id"].is_unique
    assert list(read_results(sweep.files[0]).columns) == list(COLUMNS)
    assert (rows["error"] == "").all() and rows["path_done"].all()
    names = {f.name for f in sweep.files}
    assert {"results.csv", "exponents.csv", "worst_case.csv", "metrics_vs_h.png",
            "report.md"} <= names
    png = next(f for f in sweep.files if f.name == "metrics_vs_h.png")
    assert png.stat().st_size > 20_000
    # switching <= 10/s: the boundary layer meets it at every h, the sign law at none
    adm = sweep.admissible.set_index(["phi", "ordering"])
    assert (adm.loc[0.01, "meets_at"] == 4).all() and (adm.loc[0.01, "largest_h"] == 4e-3).all()
    assert (adm.loc[0.0, "meets_at"] == 0).all() and adm.loc[0.0, "largest_h"].isna().all()
    report = next(f for f in sweep.files if f.name == "report.md").read_text()
    assert "switching rate <= 10/s" in report and "Fitted exponents" in report


# --- run ids and the results table -------------------------------------------------------
def test_run_ids_are_deterministic_and_depend_on_every_parameter(fmu_dir):
    c, p = (fmu_info(f) for f in _fmus(fmu_dir))
    a = step_size_grid(c, p, **SMALL)
    b = step_size_grid(c, p, **SMALL)
    assert [s.run_id for s in a] == [s.run_id for s in b]
    assert len({s.run_id for s in a}) == len(a) == 8
    other = step_size_grid(c, p, **{**SMALL, "h_values": [4e-3 * (1 + 1e-15), 8e-3]})
    assert len({s.run_id for s in a} & {s.run_id for s in other}) == 4
    # seeds multiply only the seeded profiles
    seeded = step_size_grid(c, p, **{**SMALL, "disturbances": ["none", "random"]}, seeds=[0, 1])
    assert len(seeded) == 8 * 3


def test_store_tolerates_a_torn_line_dedupes_and_round_trips_floats(tmp_path):
    cols = ("run_id", "h", "error")
    path = tmp_path / "r.csv"
    with ResultsStore(path, cols) as s:
        s.append({"run_id": "a", "h": 0.1 + 0.2, "error": ""})
        s.append({"run_id": "a", "h": 9.0, "error": ""})          # same id: skipped
        s.append({"run_id": "b", "h": math.nan, "error": "bad,\n\"value\""})
        with pytest.raises(StoreLockedError):
            ResultsStore(path, cols).open()
    with open(path, "ab") as f:
        f.write(b"c,0.5")                                         # killed mid-write
    df = read_results(path, cols)
    assert list(df["run_id"]) == ["a", "b"] and df["h"].iloc[0] == 0.1 + 0.2
    assert math.isnan(df["h"].iloc[1]) and df["error"].iloc[1] == 'bad, "value"'
    with open(path, "ab") as f:                                   # a duplicate from elsewhere
        f.write(b"\na,1.0,\n")
    with pytest.warns(UserWarning, match="1 duplicate"):
        assert len(read_results(path, cols)) == 2
    with pytest.warns(UserWarning), ResultsStore(path, cols) as s:  # the torn tail is cut off
        assert s.done_ids == {"a", "b"}
        s.append({"run_id": "c", "h": 0.5, "error": ""})
    with pytest.warns(UserWarning):
        assert list(read_results(path, cols)["run_id"]) == ["a", "b", "c"]
    with pytest.raises(ValueError, match="other columns"):
        ResultsStore(path, ("run_id", "x")).open()


# --- scale: local pool vs Dask, interruption ---------------------------------------------
@pytest.mark.dask
def test_local_pool_and_dask_cluster_give_identical_rows(fmu_dir, tmp_path, monkeypatch):
    distributed = importer("distributed", "distributed")
    # the workers import this project: the repository on their path
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    c, p = _fmus(fmu_dir)
    local = run_step_size_study(c, p, **SMALL, out=tmp_path / "local", workers=2, plots=False,
                                progress=None)
    with distributed.LocalCluster(host="127.0.0.1", n_workers=2, threads_per_worker=1,
                                  processes=True, dashboard_address=None) as cluster:
        remote = run_step_size_study(c, p, **SMALL, out=tmp_path / "dask", plots=False,
                                     scheduler=cluster.scheduler_address, progress=None)
    assert local.run.ran == remote.run.ran == 8
    a = _data_lines(tmp_path / "local" / "results.csv")
    b = _data_lines(tmp_path / "dask" / "results.csv")
    assert len(a) == 8 and sorted(a) == sorted(b)            # byte-identical rows
    pd.testing.assert_frame_equal(local.curve_exponents, remote.curve_exponents)


_KILLABLE = KILLABLE_STUDY_HEAD + textwrap.dedent("""
    from cosim.studies.step_size.study import run_step_size_study

    if __name__ == "__main__":           # the spawned pool workers import this file too
        controller, plant, out, k = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
        run_step_size_study(controller, plant, h_values=[4e-3, 8e-3, 1.6e-2], phis=[0.0],
                            initial_errors=[(-0.5, 30.0)], disturbances=["random"],
                            orderings=["gauss-seidel", "jacobi"], out=out, workers=2,
                            plots=False, progress=progress, progress_interval=0)
""")


def test_killed_study_resumes_with_exactly_one_row_per_run(fmu_dir, tmp_path):
    c, p = _fmus(fmu_dir)
    script = tmp_path / "study.py"
    script.write_text(_KILLABLE)
    out = tmp_path / "study"
    argv = ["study", "step-size", "--fmu-dir", str(fmu_dir), "--h", "4e-3,8e-3,1.6e-2",
            "--phi", "0", "--paper-error", "1", "--disturbance", "random",
            "--out", str(out), "--workers", "2", "--no-plot"]
    # the command starts the study (and its study.json), the same grid's script is killed in it
    assert main(argv + ["--max-runs", "1"]) == 0
    kill_study_after_rows(script, [c, p, out], 1)
    results = out / "results.csv"
    before = _data_lines(results)
    assert len(before) == 2
    with open(results, "ab") as f:       # as if killed in the middle of writing a third row
        f.write(before[0][:40].encode())

    rc = main(argv)
    assert rc == 0
    after = _data_lines(results)
    assert len(after) == 6 and after[:2] == before
    assert pd.read_csv(results)["run_id"].is_unique
    assert results.read_bytes().endswith(b"\n")


def test_interrupted_pool_keeps_finished_rows_and_resumes(fmu_dir, tmp_path):
    c, p = _fmus(fmu_dir)
    specs = step_size_grid(*(fmu_info(f) for f in (c, p)), **SMALL)
    seen = []

    def interrupt_after_three(line):
        if line.startswith("  ["):
            seen.append(line)
            if len(seen) == 3:
                raise KeyboardInterrupt

    with ResultsStore(tmp_path / "r.csv", COLUMNS) as store:
        with pytest.raises(KeyboardInterrupt):
            run_study(specs, store, c, p, workers=2, progress=interrupt_after_three,
                      progress_interval=0)
    assert len(read_results(tmp_path / "r.csv")) == 3
    with ResultsStore(tmp_path / "r.csv", COLUMNS) as store:
        done = run_study(specs, store, c, p, workers=2, progress=None)
    assert (done.skipped, done.ran) == (3, 5)
    rows = read_results(tmp_path / "r.csv")
    assert len(rows) == 8 and set(rows["run_id"]) == {s.run_id for s in specs}


# --- command line ----------------------------------------------------------------------
def test_cli_step_size_reports_progress_and_bounds_and_stops_after_max_runs(fmu_dir, tmp_path, capsys):
    out = tmp_path / "cli"
    args = ["study", "step-size", "--fmu-dir", str(fmu_dir), "--fmi-version", "3",
            "--h-min", "4e-3", "--h-max", "1.6e-2", "--n-h", "3", "--phi", "0,1e-3",
            "--paper-error", "2", "--ordering", "gauss-seidel", "--workers", "1",
            "--max-theta-tilde-deg", "1.5", "--out", str(out)]
    assert main(args + ["--max-runs", "2", "--no-plot"]) == 0
    text = capsys.readouterr().out
    assert "ETA" in text and len(_data_lines(out / "results.csv")) == 2
    assert "incomplete" in (out / "report.md").read_text()
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "2 already in" in text and "fitted exponents" in text and "onset phi=0.001" in text
    report = (out / "report.md").read_text()
    assert "theta_tilde bound <= 1.5 deg" in report and "incomplete" not in report
    assert (out / "onset.png").stat().st_size > 10_000
    rows = pd.read_csv(out / "results.csv")
    assert len(rows) == 6 and set(METRIC_COLUMNS) <= set(rows.columns)
    assert (rows["theta_tilde0_deg"] == -30.0).all() and (rows["fmi_version"] == 3).all()


def test_cli_rejects_bad_values_before_running(fmu_dir, tmp_path, capsys):
    base = ["study", "step-size", "--fmu-dir", str(fmu_dir), "--out", str(tmp_path / "x")]
    assert main(base + ["--disturbance", "gusty"]) == 2
    assert "unknown disturbance profile 'gusty'" in capsys.readouterr().err
    assert main(base + ["--paper-error", "7"]) == 2
    assert main(base + ["--controller-fmu", "NoSuchController"]) == 2
    assert "build_fmu.py" in capsys.readouterr().err
    assert not (tmp_path / "x" / "results.csv").exists()


@pytest.mark.parametrize("model", ["LqdgController", "FosmController"])
def test_any_controller_fmu_can_be_studied(fmu_dir, tmp_path, model):
    """A controller without phi, sigma or in_S: its own parameters stay at their defaults, the
    Frenet errors and S come from the plant's pose; phi must then stay 0."""
    controller = fmu_path(fmu_dir, model, 2)
    if not controller.is_file():
        pytest.skip(f"{model} is not built here")
    c, p = controller, fmu_path(fmu_dir, "DubinsPlant", 2)
    study = run_step_size_study(c, p, h_values=[5e-3, 1e-2], phis=[0.0], initial_errors=PAPER_DEG[:1],
                                orderings=["gauss-seidel"], out=tmp_path, workers=1, plots=False,
                                progress=None)
    rows = study.rows
    assert len(rows) == 2 and (rows["error"] == "").all() and (rows["controller"] == model).all()
    assert rows["y_tilde_bound"].notna().all() and rows["sigma_bound"].isna().all()
    with pytest.raises(ValueError, match="no parameter 'phi'"):
        run_step_size_study(c, p, h_values=[5e-3], phis=[0.01], initial_errors=PAPER_DEG[:1],
                            out=tmp_path / "phi", progress=None)


def test_cli_cosim_error_fits_first_order(fmu_dir, tmp_path, capsys):
    out = tmp_path / "err"
    assert main(["study", "cosim-error", "--fmu-dir", str(fmu_dir), "--h", "4e-3,8e-3",
                 "--phi", "0.01", "--t-end", "3", "--ordering", "gauss-seidel",
                 "--out", str(out)]) == 0
    assert "gauss-seidel: order" in capsys.readouterr().out
    orders = pd.read_csv(out / "cosim_error_orders.csv")
    assert orders["position_error_order"].iloc[0] == pytest.approx(1.0, abs=0.25)
