"""Monte-Carlo study of Theorems 1-2 (cosim.studies.monte_carlo: spec, study, report): sampling,
a complete table, convergence inside the guarantees, replay, detection outside them, the
Clopper-Pearson bounds, the exit depth of S and resumption after a kill."""
from __future__ import annotations

import csv
import math
import os
import textwrap
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from conftest import KILLABLE_STUDY_HEAD, ROOT, fmu_path, importer, kill_study_after_rows
from cosim.cli import main
from cosim.studies.monte_carlo import report as mc_report
from cosim.studies.executor import run_study
from cosim.studies.monte_carlo.study import replay_run, run_monte_carlo_study
from cosim.studies.monte_carlo.spec import (COLUMNS, LATE_COLUMNS, Ranges, execute_monte_carlo_run,
                                      sample_runs)
from cosim.studies.spec import fmu_info
from cosim.studies.store import ResultsStore, read_results
from ism_controller.design import check_design, p_min
from ism_controller.invariant_set import exit_depth, gamma1, in_S

N = 240
# larger steps than the default (fewer steps per run) keep the suite short; still inside the
# documented range, where the sampled sign law settles
FAST = Ranges(eta=(1e-3, 4e-3))
ISSUE_COLUMNS = ("run_id", "inside_guarantees", "in_S_always", "max_exit", "converged",
                 "settling_time", "y_tilde_bound", "theta_tilde_bound", "y_tilde0",
                 "theta_tilde0_deg", "p", "q", "phi", "h", "ordering", "path", "disturbance",
                 "d1_bar", "d2_bar", "d1_freq", "d2_freq", "seed")


def _fmus(fmu_dir):
    return fmu_path(fmu_dir, "IsmController", 2), fmu_path(fmu_dir, "DubinsPlant", 2)


def _infos(fmu_dir):
    return tuple(fmu_info(f) for f in _fmus(fmu_dir))


@pytest.fixture(scope="module")
def study(fmu_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("mc")
    c, p = _fmus(fmu_dir)
    return run_monte_carlo_study(c, p, n=N, seed=7, ranges=FAST, out=out, workers=2,
                                 progress=None, fmu_dir=str(fmu_dir), command="test")


# --- sampling -----------------------------------------------------------------------------
def test_sampling_is_reproducible_extensible_and_inside_the_documented_ranges(fmu_dir):
    c, p = _infos(fmu_dir)
    a = sample_runs(400, 11, c, p)
    assert [s.run_id for s in a[:50]] == [s.run_id for s in sample_runs(50, 11, c, p)]
    assert len({s.run_id for s in a}) == 400
    assert {s.run_id for s in sample_runs(50, 12, c, p)}.isdisjoint(s.run_id for s in a)
    r = Ranges()
    for s in a:
        assert 1 - s.d2_bar >= 0.5 * (1 + s.d1_bar)                       # eq. (19)
        # eq. (10), (13), (18); q from the paper's eq. (18), so q < p is drawn too, and those
        # designs run with allow_q_below_p
        assert check_design(s.run_design, s.path_min_radius).ok
        assert s.run_design.allow_q_below_p == (s.q < s.p)
        assert p_min(s.d1_bar, s.d2_bar) <= s.p <= r.p_max
        assert r.R[0] <= s.R <= r.R[1] and r.v[0] <= s.v <= r.v[1]
        assert r.eta[0] <= s.h * s.v / s.R <= r.eta[1]
        assert s.phi == 0 or r.phi[0] <= s.phi <= r.phi[1]
        inside = bool(in_S(s.y_tilde0, math.radians(s.theta_tilde0_deg), s.R, s.p))
        assert inside == (s.population != "outside-S")
        if s.population == "outside-S":
            assert 0 < s.exit0 <= r.shell
        assert s.disturbance_scale == {"beyond-1.2x": 1.2, "beyond-2x": 2.0}.get(s.population, 1.0)
    pops = pd.Series([s.population for s in a]).value_counts(normalize=True)
    assert abs(pops["inside"] - 0.6) < 0.08 and abs(pops["outside-S"] - 0.2) < 0.06
    assert {s.disturbance for s in a} == {"none", "constant", "sine", "random", "telegraph",
                                          "antiphase_sine", "antiphase_square"}
    # draw 10: an antiphase profile under a boundary layer hits omega_n or 2 omega_n
    for s in a:
        if s.phi > 0 and s.disturbance.startswith("antiphase"):
            w_n = (s.v / s.R) * math.sqrt((1 - s.q) / s.phi)
            assert min(abs(s.d1_freq - k * w_n / (2 * math.pi)) for k in (1, 2)) < 1e-12 * w_n
    assert {s.ordering for s in a} == {"gauss-seidel", "jacobi"}
    assert 0.2 < np.mean([s.phi > 0 for s in a]) < 0.4
    assert 0.15 < np.mean([s.q < s.p for s in a]) < 0.5  # the paper-only designs


def test_exit_depth_is_zero_on_S_and_the_lateral_distance_outside(fmu_dir):
    rng = np.random.default_rng(0)
    y, th = rng.uniform(-2.0, 2.0, 50_000), rng.uniform(-math.pi, math.pi, 50_000)
    for p in (0.0, 0.182, 0.6):
        assert np.array_equal(exit_depth(y, th, 1.0, p) <= 0, in_S(y, th, 1.0, p))
    # on Gamma1 = 0 at theta = 40 deg, a step of 0.1 R to the right is a depth of 0.1
    R, p, th0 = 0.8, 0.3, math.radians(40.0)
    y_edge = R * (1.0 - 2.0 * (1.0 - math.cos(th0)) / (1.0 - p))
    assert gamma1(y_edge, th0, R, p) == pytest.approx(0.0, abs=1e-12)
    assert exit_depth(y_edge + 0.1 * R, th0, R, p) == pytest.approx(0.1, rel=1e-9)
    assert exit_depth(1.3 * R, -0.01, R, p) == pytest.approx(0.3 + 0.0, abs=2e-4)


# --- the small study ----------------------------------------------------------------------
def test_table_is_complete_one_row_per_run_every_column(study, fmu_dir):
    rows = study.rows
    c, p = _infos(fmu_dir)
    ids = {s.run_id for s in sample_runs(N, 7, c, p, FAST)}
    assert len(rows) == N and rows["run_id"].is_unique and set(rows["run_id"]) == ids
    assert list(read_results(study.files[0]).columns) == list(COLUMNS)
    assert set(ISSUE_COLUMNS) <= set(COLUMNS)
    assert (rows["error"] == "").all() and (rows["engine"] == "native").all()
    must = [c for c in ISSUE_COLUMNS if c != "settling_time"]
    assert rows[must].notna().all().all()
    assert rows.loc[rows["converged"], "settling_time"].notna().all()
    assert rows.loc[~rows["converged"], "settling_time"].isna().all()
    # max_exit goes through numpy's vectorised cos (SIMD kernels chosen per CPU, not libm) and
    # in_S through the FMU's libm cos: they may disagree only on a sample within rounding of
    # the boundary of S, where max_exit is 0 to a few ulps
    disagree = (rows["max_exit"] > 0) != ~rows["in_S_always"]
    assert (rows.loc[disagree, "max_exit"].abs() < 1e-12).all()
    assert (~rows["in_S_always"]).any() and (rows["max_exit"] > 1e-3).any()
    layer = rows[rows["phi"] > 0]
    assert len(layer) > 30
    # every boundary-layer run has its late-window maxima; the bound exists where (A1)-(A2) hold
    assert layer[list(LATE_COLUMNS) + ["layer_Y0"]].notna().all().all()
    holds = layer[layer["layer_bound_holds"].astype(bool)]
    assert len(holds) > 0
    assert holds[["y_tilde_ult_bound", "theta_tilde_ult_bound", "sigma_ult_bound"]].notna().all().all()
    assert (rows.loc[rows["phi"] == 0, list(LATE_COLUMNS)].isna()).all().all()


def test_no_run_inside_the_guarantees_fails_to_converge(study):
    rows = study.rows
    inside = rows[rows["inside_guarantees"]]
    assert len(inside) > 50  # about 60 % in S x 70 % sign law x 2/3 with q >= p of the 240
    assert inside["converged"].all()
    assert (inside["phi"] == 0).all() and (inside["q"] >= inside["p"]).all()
    assert ((inside["disturbance_scale"] == 1) | (inside["disturbance"] == "none")).all()
    assert (inside["outside_reasons"] == "").all()
    outside = rows[~rows["inside_guarantees"]]
    assert (outside["outside_reasons"] != "").all()


def test_the_paper_only_designs_are_a_population_of_their_own_and_the_only_exits(study):
    """On Gamma2 = 0 at y_tilde = (y/R)_d R, sigma = (q-p)(y/R)_d, so the sign law turns the error
    out of S only when q < p: the runs inside the guarantees (q >= p) stay in S, the paper-only
    runs (q < p, every other condition met) are counted apart, with their exits."""
    from cosim.studies.monte_carlo.spec import PAPER_ONLY_REASON

    rows = study.rows
    inside = rows[rows["inside_guarantees"]]
    assert inside["in_S_always"].all()
    paper_only = mc_report.paper_only(rows)
    assert len(paper_only) > 15 and (paper_only["q"] < paper_only["p"]).all()
    assert (paper_only["outside_reasons"] == PAPER_ONLY_REASON).all()
    assert (paper_only["phi"] == 0).all() and (paper_only["population"] != "outside-S").all()
    counts = study.counts.set_index("group")
    assert counts.loc[mc_report.PAPER_ONLY, "runs"] == len(paper_only)
    assert counts.loc[mc_report.PAPER_ONLY, "left_S"] == int((~paper_only["in_S_always"]).sum())
    text = study.files[-1].read_text()
    assert "## Paper-only designs (q < p): the counterexample to Theorem 1 as stated" in text
    assert f"{len(paper_only)} runs inside the paper's conditions with q < p" in text


def test_report_counts_bounds_figures(study):
    counts = study.counts.set_index("group")
    g = counts.loc[mc_report.INSIDE]
    assert g["not_converged"] == 0
    assert g["not_converged_upper95"] == pytest.approx(1 - 0.05 ** (1 / g["runs"]), rel=1e-9)
    text = (study.files[-1]).read_text()
    for heading in ("## Counts", "## Inside the guarantees", "### max_exit against h",
                    "## Outside the guarantees", "## The boundary layer's ultimate bound",
                    "## Speed", "runs/s"):
        assert heading in text
    layer = study.rows[study.rows["phi"] > 0]
    n_holds = int(layer["layer_bound_holds"].astype(bool).sum())
    assert f"{len(layer)} boundary-layer runs, {n_holds} inside (A1)-(A2)" in text
    assert f"- inside (A1)-(A2): {n_holds} runs; worst ratios y_ratio" in text
    for name in ("phase_portrait.png", "max_exit_vs_h.png"):
        f = next(f for f in study.files if f.name == name)
        assert f.stat().st_size > 20_000 and f"![{name}]" in text


def test_replayed_rows_give_the_same_settling_time_and_bounds(study, fmu_dir, capsys):
    rows = study.rows
    results = study.files[0]
    picks = [rows[rows["inside_guarantees"]].iloc[0], rows[rows["phi"] > 0].iloc[0],
             rows[rows["population"] == "beyond-2x"].iloc[0]]
    for r in picks:
        rep = replay_run(results, r["run_id"], fmu_dir)
        assert rep.identical
        for c in ("settling_time", "y_tilde_bound", "theta_tilde_bound", "max_exit"):
            a, b = rep.replayed[c], r[c]
            assert (math.isnan(a) and math.isnan(b)) or a == b, c
    rid = picks[0]["run_id"]
    assert main(["run", "--from-results", str(results), "--run-id", rid,
                 "--fmu-dir", str(fmu_dir)]) == 0
    out = capsys.readouterr().out
    assert "identical to the table" in out and "settling_time" in out
    assert main(["run", "--from-results", str(results), "--run-id", "0000000000000000",
                 "--fmu-dir", str(fmu_dir)]) == 2
    assert "is not in" in capsys.readouterr().err


def test_replay_detects_a_changed_row(study, fmu_dir, tmp_path, capsys):
    rows = list(csv.DictReader(open(study.files[0], newline="")))
    r = next(r for r in rows if r["inside_guarantees"] == "True")
    r["settling_time"] = repr(float(r["settling_time"]) + 1.0)
    f = tmp_path / "results.csv"
    with open(f, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(COLUMNS), lineterminator="\n")
        w.writeheader()
        w.writerow(r)
    assert main(["run", "--from-results", str(f), "--run-id", r["run_id"],
                 "--fmu-dir", str(fmu_dir)]) == 1
    assert "REPLAY DIFFERS" in capsys.readouterr().out


# --- detection ----------------------------------------------------------------------------
def test_runs_outside_the_guarantees_are_classified_and_their_failures_reported(fmu_dir, tmp_path):
    c, p = _fmus(fmu_dir)
    base = next(s for s in sample_runs(100, 5, *_infos(fmu_dir))
                if s.population == "inside" and s.phi == 0 and s.q >= s.p
                and 0.2 < s.d2_bar and s.d1_bar < s.d2_bar)
    # a disturbance far beyond its bound: the plant turns at 5% of the commanded rate
    strong = replace(base, disturbance="constant", disturbance_scale=0.95 / base.d2_bar)
    # an initial error far outside S: 1.6 R to the side, heading 120 deg off
    far = replace(base, y_tilde0=1.6 * base.R, theta_tilde0_deg=120.0, population="outside-S")
    specs = [base, strong, far]
    with ResultsStore(tmp_path / "results.csv", COLUMNS) as store:
        run_study(specs, store, c, p, workers=1, progress=None, worker=execute_monte_carlo_run)
        rows = store.load().set_index("run_id")
    assert rows.loc[base.run_id, "inside_guarantees"] and rows.loc[base.run_id, "converged"]
    s, f = rows.loc[strong.run_id], rows.loc[far.run_id]
    assert not s["inside_guarantees"] and "x the design bounds" in s["outside_reasons"]
    assert not f["inside_guarantees"] and "initial error outside S" in f["outside_reasons"]
    assert not s["converged"] and not s["in_S_always"]
    assert f["exit0"] > 0.5 and not f["in_S_always"] and f["max_exit"] >= f["exit0"] - 1e-9
    text = mc_report.markdown_report(rows.reset_index(), command="", n_runs=3,
                                     results_csv=tmp_path / "results.csv", fmu_dir=str(fmu_dir),
                                     speed={}, figures=[])
    outside = text.split("## Outside the guarantees")[1].split("## The boundary layer")[0]
    assert strong.run_id in outside and "--from-results" in outside
    inside = text.split("## Inside the guarantees")[1].split("## Outside")[0]
    assert strong.run_id not in inside and far.run_id not in inside
    counts = mc_report.count_table(rows.reset_index()).set_index("group")
    assert counts.loc["disturbance 2 x the bounds (sign law)", "runs"] == 0
    assert counts.loc[mc_report.INSIDE, "runs"] == 1


# --- statistics ---------------------------------------------------------------------------
def test_clopper_pearson_against_known_values():
    assert mc_report.clopper_pearson_upper(0, 100) == pytest.approx(1 - 0.05 ** 0.01, rel=1e-9)
    assert mc_report.clopper_pearson_upper(0, 3000) == pytest.approx(0.000998, abs=2e-6)  # ~3/n
    assert mc_report.clopper_pearson_upper(1, 10) == pytest.approx(0.3942, abs=1e-4)
    assert mc_report.clopper_pearson_upper(10, 10) == 1.0
    lo, hi = mc_report.clopper_pearson_interval(3, 20)
    assert (lo, hi) == (pytest.approx(0.0321, abs=1e-4), pytest.approx(0.3789, abs=1e-4))
    lo, hi = mc_report.clopper_pearson_interval(0, 10)
    assert lo == 0.0 and hi == pytest.approx(1 - 0.025 ** 0.1, rel=1e-9)


# --- resumption ---------------------------------------------------------------------------
_KILLABLE = KILLABLE_STUDY_HEAD + textwrap.dedent("""
    from cosim.studies.monte_carlo.study import run_monte_carlo_study
    from cosim.studies.monte_carlo.spec import Ranges

    if __name__ == "__main__":           # the spawned pool workers import this file too
        controller, plant, out, k = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
        run_monte_carlo_study(controller, plant, n=12, seed=3, ranges=Ranges(eta=(1e-3, 4e-3)),
                              out=out, workers=2, plots=False, progress=progress,
                              progress_interval=0)
""")


def test_killed_study_resumes_with_exactly_one_row_per_run(fmu_dir, tmp_path):
    c, p = _fmus(fmu_dir)
    script = tmp_path / "mc.py"
    script.write_text(_KILLABLE)
    out = tmp_path / "mc"
    argv = ["study", "monte-carlo", "--n", "12", "--study-seed", "3", "--eta-range", "1e-3,4e-3",
            "--fmu-dir", str(fmu_dir), "--out", str(out), "--workers", "2", "--no-plot"]
    # the command starts the study (and its study.json), the same study's script is killed in it
    assert main(argv + ["--max-runs", "1"]) == 0
    kill_study_after_rows(script, [c, p, out], 3)
    results = out / "results.csv"
    before = results.read_text().splitlines()[1:]
    assert len(before) == 4
    with open(results, "ab") as f:       # as if killed in the middle of writing a fifth row
        f.write(before[0][:40].encode())
    assert main(argv) == 0
    after = results.read_text().splitlines()[1:]
    assert len(after) == 12 and after[:4] == before
    table = pd.read_csv(results)
    ids = {s.run_id for s in sample_runs(12, 3, *_infos(fmu_dir), Ranges(eta=(1e-3, 4e-3)))}
    assert table["run_id"].is_unique and set(table["run_id"]) == ids
    assert "12 of 12 runs in the table" in (out / "report.md").read_text()


def test_cli_rejects_bad_ranges_before_running(fmu_dir, tmp_path, capsys):
    base = ["study", "monte-carlo", "--n", "5", "--fmu-dir", str(fmu_dir), "--out", str(tmp_path / "x")]
    assert main(base + ["--disturbance", "gusty"]) == 2
    assert "unknown disturbance profile 'gusty'" in capsys.readouterr().err
    assert main(base + ["--populations", "inside=1,elsewhere=1"]) == 2
    assert "unknown population 'elsewhere'" in capsys.readouterr().err
    assert main(base + ["--eta-range", "4e-3,1e-3"]) == 2
    with pytest.raises(SystemExit) as e:  # neither built-in names nor a path file
        main(base + ["--path", "nowhere"])
    assert e.value.code == 2 and "unknown path 'nowhere'" in capsys.readouterr().err
    assert not (tmp_path / "x" / "results.csv").exists()


@pytest.mark.dask
def test_local_pool_and_dask_cluster_give_identical_rows(fmu_dir, tmp_path, monkeypatch):
    distributed = importer("distributed", "distributed")
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    c, p = _fmus(fmu_dir)
    kw = dict(n=8, seed=21, ranges=FAST, plots=False, progress=None)
    local = run_monte_carlo_study(c, p, **kw, out=tmp_path / "local", workers=2)
    with distributed.LocalCluster(host="127.0.0.1", n_workers=2, threads_per_worker=1,
                                  processes=True, dashboard_address=None) as cluster:
        remote = run_monte_carlo_study(c, p, **kw, out=tmp_path / "dask",
                                       scheduler=cluster.scheduler_address)
    assert local.run.ran == remote.run.ran == 8
    a = (tmp_path / "local" / "results.csv").read_text().splitlines()
    b = (tmp_path / "dask" / "results.csv").read_text().splitlines()
    assert len(a) == 9 and a[0] == b[0] and sorted(a[1:]) == sorted(b[1:])  # byte-identical rows


def test_every_run_is_classified_against_S_h_at_its_own_h(study):
    """h_max of the run's design, phi, path and ordering (docs/sampled-loop.md); a run whose h
    lies below it and inside the guarantees is one of Theorem S_h's, and none left S."""
    from ism_controller.sampled_loop import h_max
    from cosim.experiments.scenarios import resolve_path
    from cosim.studies.monte_carlo.spec import spec_from_row

    ok = study.rows[study.rows["error"].fillna("") == ""]
    for _, r in ok.iterrows():
        spec = spec_from_row(r.to_dict())
        radii = [s.radius for s in resolve_path(spec.path, spec.design).segments]
        assert r["h_max"] == pytest.approx(h_max(spec.applied_design, radii, spec.ordering,
                                                 spec.phi), rel=1e-12, nan_ok=True)
        assert bool(r["S_h_proved"]) == bool(r["inside_guarantees"] and r["h"] < r["h_max"])
    proved = ok[ok["S_h_proved"].astype(bool)]
    assert len(proved) > 0 and proved["in_S_after_entry"].astype(bool).all()
    assert "At its own step h" in study.files[-1].read_text()
