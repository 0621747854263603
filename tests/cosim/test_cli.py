"""The ``ism-cosim`` command line (cosim.cli.main)."""

import math

import pandas as pd
import pytest

from cosim.cli import main


def test_design_prints_the_paper_numbers(capsys):
    assert main(["design"]) == 0
    out = capsys.readouterr().out
    # p_min = 1 - 0.9/1.1, q range [p_min, 0.9/1.1], R_low = 2*0.8/(1-0.182) - 0.8
    for number in ("0.1818", "0.8182", "1.1560"):
        assert number in out, number
    assert "VIOLATED" not in out


def test_design_exits_1_for_p_below_p_min(capsys):
    assert main(["design", "--p", "0.1"]) == 1
    out = capsys.readouterr().out
    assert "eq. (13) p range" in out and "VIOLATED" in out


def test_design_checks_the_path_radius(capsys):
    # R_low = 1.156 m: a path of radius 1 is too tight for the paper design
    assert main(["design", "--path-radius", "1.0"]) == 1
    assert "eq. (10)" in capsys.readouterr().out
    assert main(["design", "--path-radius", "none"]) == 0
    assert "path min |R_hat|" not in capsys.readouterr().out  # eq. (10) reported as not checked
    with pytest.raises(SystemExit):
        main(["design", "--path-radius", "-1"])


def test_run_prints_metrics_and_writes_csv(fmu_dir, tmp_path, capsys):
    out_csv = tmp_path / "run.csv"
    rc = main(["run", "--fmu-dir", str(fmu_dir), "--fmi-version", "3", "--h", "0.01",
               "--t-end", "1.5", "--y-tilde0", "0.5", "--theta-tilde0-deg", "-30",
               "--disturbance", "constant", "--out", str(out_csv)])
    assert rc == 0
    out = capsys.readouterr().out
    for key in ("settling_time", "y_tilde_bound", "switching_rate", "in_S_always"):
        assert key in out
    assert "stopped by t_end" in out
    df = pd.read_csv(out_csv)
    assert len(df) == 151 and df["time"].iloc[-1] == pytest.approx(1.5)
    assert df["controller.y_tilde"].iloc[0] == pytest.approx(0.5, abs=1e-12)
    assert df["controller.theta_tilde"].iloc[0] == pytest.approx(math.radians(-30), abs=1e-12)
    assert (df["plant.d1"] == 0.1).all()  # constant disturbance d1 = +d1_bar


def test_paper_writes_figure_and_tables(fmu_dir, tmp_path, capsys):
    out = tmp_path / "paper"
    rc = main(["paper", "--fmu-dir", str(fmu_dir), "--h", "0.02", "--out", str(out)])
    assert rc == 0
    text = capsys.readouterr().out
    assert text.count("stopped by path_done") == 4  # one progress line per run
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary["y_tilde0"]) == [-0.5, 0.5, 0.5, -0.5]
    assert list(summary["theta_tilde0_deg"].round(9)) == [30.0, -30.0, 30.0, -30.0]
    assert summary["path_done"].all()
    assert (out / "fig1.png").stat().st_size > 10_000
    assert (out / "summary.md").read_text().count("\n| ") >= 4


def test_missing_fmus_exit_2_and_say_how_to_build(tmp_path, capsys):
    assert main(["run", "--fmu-dir", str(tmp_path / "nowhere")]) == 2
    err = capsys.readouterr().err
    assert "build_fmu.py" in err
    assert main(["paper", "--fmu-dir", str(tmp_path / "nowhere"), "--out", str(tmp_path / "o")]) == 2
    assert not (tmp_path / "o").exists()


def test_fmu_error_is_reported_with_the_fmu_message(fmu_dir, capsys):
    # h is fine for the master, but phi < 0 is rejected by the controller FMU
    rc = main(["run", "--fmu-dir", str(fmu_dir), "--h", "0.01", "--t-end", "0.1", "--phi", "-1"])
    assert rc == 1
    assert "phi" in capsys.readouterr().err


def test_design_prints_the_corrected_q_range_and_refuses_q_below_p(capsys):
    assert main(["design", "--p", "0.5", "--q", "0.3", "--path-radius", "none"]) == 1
    out = capsys.readouterr().out
    assert "Theorem 1, corrected (q >= p): max(p, p_min) = 0.5000 <= q = 0.3 <= 0.8182  [VIOLATED]" in out
    assert main(["design", "--p", "0.5", "--q", "0.3", "--path-radius", "none",
                 "--allow-q-below-p"]) == 0
    assert "admitted by allow_q_below_p" in capsys.readouterr().out


def test_suggested_design_pastes_into_the_commands_and_keeps_the_paper_runs_in_S(fmu_dir, capsys):
    import shlex

    from cosim.cli import build_parser
    from cosim.cli.options import scenario_from
    from cosim.experiments.scenarios import run_paper_scenario
    from ism_controller.design import check_design, suggest_design

    assert main(["design", "--suggest"]) == 0  # the paper's vehicle and bounds
    out = capsys.readouterr().out
    options = next(line for line in out.splitlines() if line.strip().startswith("options:"))
    options = shlex.split(options.split("options:", 1)[1])
    assert "result: OK" in out and "VIOLATED" not in out
    design = scenario_from(build_parser().parse_args(["design", *options])).design
    assert design == suggest_design(0.8, 0.8, 0.1, 0.1).design  # the printed values are exact
    assert check_design(design, path_min_radius=2.0).ok            # eq. (10) on the paper path
    assert main(["design", *options]) == 0
    capsys.readouterr()
    summary = run_paper_scenario(fmu_dir, h=2e-3, design=design).summary
    assert summary["in_S_always"].all() and summary["path_done"].all()


def test_design_suggest_refuses_inadmissible_bounds(capsys):
    assert main(["design", "--suggest", "--d1-bar", "0.5", "--d2-bar", "0.3"]) == 2
    assert "eq. (19)" in capsys.readouterr().err


def test_design_cli_prints_and_carries_the_sampled_guarantee(capsys):
    import json

    from ism_controller.design import DesignParameters
    from ism_controller.sampled_loop import SCOPE_NONE, SCOPE_PATH, SCOPE_SEGMENT, h_max

    args = ["design", "--h", "0.002", "--ordering", "jacobi", "--phi", "0.01", "--no-measure"]
    assert main(args) == 0
    out = capsys.readouterr().out
    expected = h_max(DesignParameters(), [2.0, math.inf], "jacobi", 0.01)
    assert f"h_max = {expected:.6g} s" in out
    # the per-segment limsups are never labelled as holding for the path
    assert "on the whole path, once inside K" in out and "per segment, ultimately" in out
    assert main(args + ["--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    s = report["sampled_loop"]
    assert s["h_max"] == pytest.approx(expected, rel=1e-12) and s["h_age"] == pytest.approx(0.004)
    assert s["S_h"]["scope"] == SCOPE_PATH and s["K_h"]["scope"] == SCOPE_NONE  # 2 ms > h_max
    assert s["band"]["scope"] == SCOPE_NONE
    scope = report["boundary_layer"]["scope"]
    assert scope["y_tilde_max"] == SCOPE_SEGMENT and scope["K"] == SCOPE_PATH
