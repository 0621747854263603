"""One scenario file through every command (cosim.experiments.scenario, ism-cosim scenario init|check,
--scenario and the design and plant options): a vehicle that is not the paper's, R = 1.5 m,
v = 2 m/s, d1_bar = 0.2, d2_bar = 0.05, with Remark 1's design for it."""

import json
import math
import tomllib
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from cosim.cli import build_parser, main
from cosim.experiments.scenario import (SCENARIO_FILE, Scenario, ScenarioError, check_scenario, read_scenario,
                            run_loop, scenario_from_document, scenario_toml)
from ism_controller.design import R_low, suggest_design

VEHICLE = suggest_design(1.5, 2.0, 0.2, 0.05)
D = VEHICLE.design


def _u_turn(radius: float) -> str:
    return json.dumps({"start": [0, 0, 0],
                       "segments": [{"line": 3}, {"arc": [radius, 180]}, {"line": 3}]})


def _vehicle_toml(radius: float = 2.5, extra: str = "") -> str:
    return (f"[vehicle]\nR = {D.R!r}\nv = {D.v!r}\n"
            f"[design]\nd1_bar = {D.d1_bar!r}\nd2_bar = {D.d2_bar!r}\np = {D.p!r}\nq = {D.q!r}\n"
            f"[path]\ndocument = '{_u_turn(radius)}'\n" + extra)


def _vehicle_options(radius: float = 2.5) -> list[str]:
    return ["--R", repr(D.R), "--v", repr(D.v), "--d1-bar", repr(D.d1_bar), "--d2-bar",
            repr(D.d2_bar), "--p", repr(D.p), "--q", repr(D.q), "--path", _u_turn(radius)]


@pytest.fixture
def vehicle_file(tmp_path):
    f = tmp_path / "vehicle.toml"
    f.write_text(_vehicle_toml(extra="[cosim]\nh = 0.02\n"))
    return f


def test_remark1_design_of_the_vehicle():
    # the numbers the other tests rely on: p = p_min, q = (1 + p)/2, R_low = 2R/(1-p) - R
    assert D.p == pytest.approx(1 - 0.95 / 1.2, rel=1e-12)
    assert D.q == pytest.approx((1 + D.p) / 2, rel=1e-12)
    assert VEHICLE.R_low == pytest.approx(2 * 1.5 / (1 - D.p) - 1.5, rel=1e-12)
    assert 2.0 < VEHICLE.R_low < 2.5


def test_template_reads_back_as_the_paper_scenario_and_is_admissible(tmp_path, capsys):
    out = tmp_path / "s.toml"
    assert main(["scenario", "init", "--out", str(out)]) == 0
    s = read_scenario(out)
    assert s.design == Scenario().design and s.path == "paper" and s.controller == "ism"
    assert s.initial_errors == ((-0.5, 30.0),)
    assert main(["scenario", "check", str(out)]) == 0
    assert "admissible" in capsys.readouterr().out
    assert main(["scenario", "init", "--out", str(out)]) == 2  # no silent overwrite


def test_written_document_reads_back_bit_identical():
    s = Scenario(R=1 / 3, v=0.1 + 0.2, d1_bar=0.2, d2_bar=0.05, p=D.p, q=D.q, y_R_d=0.9,
                 phi=1e-300, disturbance="telegraph", plant_d1_bar=0.3, plant_d2_bar=-0.07,
                 d1_freq=math.pi, d2_freq=2.0 ** -40, seed=2**31 - 1, path=_u_turn(2.5),
                 initial_errors=((0.1, -7.25), (-0.3, 1e-9)), h=1 / 300, ordering="jacobi",
                 fmi_version=3, t_end=7.0, controller="lqdg", allow_q_below_p=True)
    assert scenario_from_document(tomllib.loads(scenario_toml(s))) == s
    quoted = replace(s, path='{"start": [0, 0, 0], "segments": [{"line": 3}], "note": "it\'s"}')
    assert scenario_from_document(tomllib.loads(scenario_toml(quoted))) == quoted


def test_check_reports_every_inadmissible_value_with_its_key(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text(_vehicle_toml(radius=2.0).replace(f"q = {D.q!r}", "q = 0.1\nphi = -1.0")
                 + "[disturbance]\nd1_bar = 1.5\nprofile = 'gusty'\n"
                   "[cosim]\nh = 0.0\nfmi_version = 4\n")
    assert main(["scenario", "check", str(f)]) == 1
    err = capsys.readouterr().err
    for key, words in (("design.q", "Theorem 1, corrected"), ("design.q", "eq. (18)"),
                       ("design.phi", "eq. (16)"), ("disturbance.d1_bar", "DubinsPlant.d1_bar"),
                       ("disturbance.profile", "'gusty'"), ("cosim.h", "> 0"),
                       ("cosim.fmi_version", "4"), ("path", "eq. (10)")):
        assert any(line.strip().startswith(f"{key}: ") and words in line
                   for line in err.splitlines()), (key, words, err)
    # the arc of radius 2 is below R_low of the vehicle's design
    assert f"R_low = 2R/(1-p) - (y/R)_d R = {VEHICLE.R_low:.6g}" in err


def test_unknown_keys_and_wrong_types_name_the_key(tmp_path, capsys):
    f = tmp_path / "typo.toml"
    f.write_text("[vehicle]\nR = '1.5'\nradius = 2\n[desing]\np = 0.2\n[initial]\nerrors = [[1]]\n")
    with pytest.raises(ScenarioError) as e:
        read_scenario(f)
    problems = e.value.problems
    assert any(p.startswith("vehicle.R: must be a number") for p in problems)
    assert any(p.startswith("vehicle.radius: unknown key") for p in problems)
    assert any(p.startswith("desing: unknown section") for p in problems)
    assert any(p.startswith("initial.errors[0]:") for p in problems)
    assert main(["run", "--scenario", str(f), "--out", str(tmp_path / "o")]) == 2
    assert "vehicle.radius: unknown key" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_options_are_taken_only_as_spelled(capsys):
    with pytest.raises(SystemExit) as e:  # not an abbreviation of --help: an error, exit 2
        main(["counterexample", "--h", "0.01"])
    assert e.value.code == 2
    assert "unrecognized arguments: --h" in capsys.readouterr().err
    args = build_parser().parse_args(["run", "--p", "0.25"])  # --p, not a prefix of --path or --phi
    assert args.p == 0.25 and args.path is None
    with pytest.raises(SystemExit):
        build_parser().parse_args(["study", "step-size", "--h-mi", "1e-3"])


def test_vehicle_arc_below_R_low_is_refused_and_above_is_tracked(fmu_dir, tmp_path, capsys):
    base = ["run", "--fmu-dir", str(fmu_dir), "--h", "0.02", "--no-plot"]
    assert main(base + _vehicle_options(radius=2.0) + ["--out", str(tmp_path / "r2")]) == 1
    err = capsys.readouterr().err
    assert "path: eq. (10)" in err and f"{VEHICLE.R_low:.6g}" in err
    assert not (tmp_path / "r2").exists()
    assert main(base + _vehicle_options(radius=2.5) + ["--out", str(tmp_path / "r25")]) == 0
    out = capsys.readouterr().out
    assert "R = 1.5 m, v = 2 m/s" in out and "stopped by path_done" in out
    df = pd.read_csv(tmp_path / "r25" / "run.csv")
    assert df["controller.in_S"].all()
    assert abs(df["controller.y_tilde"].iloc[-1]) < 0.05
    # the sign law commands the vehicle's own limit |omega| = v/R = 4/3 rad/s (eq. 2)
    assert df["plant.omega_applied"].abs().max() == pytest.approx(D.v / D.R, rel=1e-12)
    assert df["plant.v_applied"].max() == pytest.approx(D.v, rel=1e-12)


def test_options_override_the_file(fmu_dir, vehicle_file, tmp_path):
    out = tmp_path / "run"
    assert main(["run", "--fmu-dir", str(fmu_dir), "--scenario", str(vehicle_file), "--q", "0.7",
                 "--theta-tilde0-deg", "-10", "--plant-d2-bar", "0.08", "--t-end", "0.5",
                 "--disturbance", "constant",
                 "--no-plot", "--out", str(out)]) == 0
    s = read_scenario(out / SCENARIO_FILE)
    assert (s.q, s.p, s.R, s.v, s.h) == (0.7, D.p, 1.5, 2.0, 0.02)
    assert s.initial_errors == ((-0.5, -10.0),)      # y_tilde0 from the defaults, theta from the option
    assert (s.d2_bar, s.plant_d2_bar, s.plant_d1_bar) == (0.05, 0.08, 0.2)  # plant d1 = design's
    df = pd.read_csv(out / "run.csv")
    # 'constant' applies the plant's bounds as the values of d1, d2: its own d2, the design's d1
    assert (df["plant.d2"] == 0.08).all() and (df["plant.d1"] == 0.2).all()


def test_written_scenario_reproduces_the_run_bit_for_bit(fmu_dir, tmp_path):
    first, again = tmp_path / "first", tmp_path / "again"
    assert main(["run", "--fmu-dir", str(fmu_dir), *_vehicle_options(), "--h", "0.02",
                 "--disturbance", "telegraph", "--seed", "3", "--plant-d1-bar", "0.25",
                 "--d1-freq", "1.3", "--y-tilde0", "0.4", "--theta-tilde0-deg", "-20",
                 "--ordering", "jacobi", "--fmi-version", "3", "--no-plot",
                 "--out", str(first)]) == 0
    assert main(["run", "--fmu-dir", str(fmu_dir), "--scenario", str(first / SCENARIO_FILE),
                 "--no-plot", "--out", str(again)]) == 0
    a, b = pd.read_csv(first / "run.csv"), pd.read_csv(again / "run.csv")
    assert list(a.columns) == list(b.columns) and len(a) > 100
    for column in a.columns:
        assert np.array_equal(a[column].to_numpy(), b[column].to_numpy()), column
    body = [line for line in (first / SCENARIO_FILE).read_text().splitlines()
            if not line.startswith("#")]
    assert body == [line for line in (again / SCENARIO_FILE).read_text().splitlines()
                    if not line.startswith("#")]


def test_run_figure_has_the_four_panels(fmu_dir, vehicle_file, tmp_path):
    from cosim.experiments.plotting import RUN_PANELS, run_figure

    s = replace(read_scenario(vehicle_file), t_end=2.0)
    res = run_loop(s, fmu_dir)
    fig = run_figure(res, s)
    assert [ax.get_title() for ax in fig.axes] == list(RUN_PANELS)
    labels = [[line.get_label() for line in ax.get_lines()] for ax in fig.axes]
    assert "vehicle" in labels[0] and "reference" in labels[0]
    assert labels[1][1:] == ["ỹ [m]", "θ̃ [rad]"]
    assert "σ = 0" in labels[2] and "error" in labels[2]
    assert "ω applied" in labels[3]
    tube = fig.axes[0].patches[0].get_label()
    assert f"= {D.y_R_d * D.R:g} m" in tube        # the tube in the vehicle's metres
    omega = fig.axes[3].get_lines()[0].get_ydata()
    assert np.max(np.abs(omega)) <= D.v / D.R * (1 + 1e-12)
    out = tmp_path / "run"
    assert main(["run", "--fmu-dir", str(fmu_dir), "--scenario", str(vehicle_file),
                 "--t-end", "1", "--out", str(out)]) == 0
    assert (out / "run.png").stat().st_size > 10_000
    csv = tmp_path / "named" / "mine.csv"
    assert main(["run", "--fmu-dir", str(fmu_dir), "--scenario", str(vehicle_file),
                 "--t-end", "1", "--out", str(csv), "--no-plot"]) == 0
    assert csv.is_file() and (csv.parent / SCENARIO_FILE).is_file()
    assert not csv.with_suffix(".png").exists()


def test_baselines_take_their_own_gains(fmu_dir, vehicle_file, tmp_path, capsys):
    from ism_controller.lqdg import design_lqdg

    s = replace(read_scenario(vehicle_file), controller="lqdg")
    params = s.controller_parameters()
    assert params["R"] == 1.5 and params["k_y"] == design_lqdg(v=2.0)["k_y"]
    assert "q" not in params and check_scenario(s) == []
    assert main(["run", "--fmu-dir", str(fmu_dir), "--scenario", str(vehicle_file),
                 "--controller", "fosm", "--t-end", "1", "--no-plot",
                 "--out", str(tmp_path / "fosm")]) == 0
    assert "closed loop: fosm" in capsys.readouterr().out
    assert read_scenario(tmp_path / "fosm" / SCENARIO_FILE).controller == "fosm"


def test_design_and_path_commands_take_the_scenario(vehicle_file, tmp_path, capsys):
    assert main(["design", "--scenario", str(vehicle_file)]) == 0
    out = capsys.readouterr().out
    assert f"{VEHICLE.R_low:.4f}" in out and "VIOLATED" not in out
    tight = tmp_path / "tight.toml"
    tight.write_text(_vehicle_toml(radius=2.0))
    assert main(["design", "--scenario", str(tight)]) == 1      # eq. (10) on the file's path
    assert "eq. (10)" in capsys.readouterr().out
    assert main(["design", "--scenario", str(tight), "--p", "0.3", "--q", "0.65"]) == 1
    capsys.readouterr()
    plan = tmp_path / "plan.json"
    assert main(["path", "plan", "--scenario", str(vehicle_file), "--poses", "0,0,0;10,0,180",
                 "--radius", "R_low", "--out", str(plan)]) == 0
    assert f"turning radius {VEHICLE.R_low:g} m" in capsys.readouterr().out
    assert main(["path", "show", "--scenario", str(tight), "--out", str(tmp_path / "t.png")]) == 0
    assert f"below R_low = {VEHICLE.R_low:g} m" in capsys.readouterr().out
    assert main(["path", "show", "--scenario", str(vehicle_file),
                 "--out", str(tmp_path / "v.png")]) == 0
    assert "eq. (10) holds" in capsys.readouterr().out


def test_paper_and_compare_take_the_scenario(fmu_dir, vehicle_file, tmp_path, capsys):
    paper = tmp_path / "paper"
    assert main(["paper", "--fmu-dir", str(fmu_dir), "--scenario", str(vehicle_file),
                 "--h", "0.05", "--out", str(paper)]) == 0
    summary = pd.read_csv(paper / "summary.csv")
    assert list(summary["y_tilde0"]) == [-0.5, 0.5, 0.5, -0.5] and summary["path_done"].all()
    # every run ends at the end of the vehicle's path, travelled at about v = 2 m/s
    length = 6 + 2.5 * math.pi
    assert (summary["t_final"] < 1.5 * length / 2.0).all()
    s = read_scenario(paper / SCENARIO_FILE)
    assert (s.R, s.h, len(s.initial_errors)) == (1.5, 0.05, 4)
    capsys.readouterr()
    cmp_out = tmp_path / "compare"
    assert main(["compare", "--fmu-dir", str(fmu_dir), "--scenario", str(vehicle_file),
                 "--controller", "ism,lqdg", "--h", "0.05", "--y-tilde0", "0.3",
                 "--out", str(cmp_out)]) == 0
    table = pd.read_csv(cmp_out / "comparison.csv")
    assert list(table["controller"]) == ["ism", "lqdg"] and (table["y_tilde0"] == 0.3).all()
    assert read_scenario(cmp_out / SCENARIO_FILE).initial_errors == ((0.3, 30.0),)


def test_studies_and_export_take_the_scenario(fmu_dir, vehicle_file, tmp_path, capsys):
    from test_export import _ssv_values

    from cosim.importers.export import SSP_FILE
    from cosim.importers.export.system import CONTROLLER, PLANT

    step = tmp_path / "step"
    assert main(["study", "step-size", "--fmu-dir", str(fmu_dir), "--scenario", str(vehicle_file),
                 "--h", "0.02", "--phi", "0", "--initial-error", "0.2", "10", "--ordering",
                 "gauss-seidel", "--workers", "1", "--no-plot", "--out", str(step)]) == 0
    rows = pd.read_csv(step / "results.csv")
    assert len(rows) == 1 and rows["R"].iloc[0] == 1.5 and rows["q"].iloc[0] == D.q
    assert read_scenario(step / SCENARIO_FILE).initial_errors == ((0.2, 10.0),)
    err = tmp_path / "err"
    assert main(["study", "cosim-error", "--fmu-dir", str(fmu_dir), "--scenario", str(vehicle_file),
                 "--h", "0.01,0.02", "--ordering", "gauss-seidel", "--t-end", "1",
                 "--out", str(err)]) == 0
    s = read_scenario(err / SCENARIO_FILE)
    assert (s.R, s.phi, s.t_end) == (1.5, 0.01, 1.0)
    # what the study does not sweep its runs take from the scenario, the plant's bounds too
    assert main(["study", "cosim-error", "--fmu-dir", str(fmu_dir), "--scenario", str(vehicle_file),
                 "--h", "0.02", "--ordering", "gauss-seidel", "--t-end", "0.5",
                 "--plant-d1-bar", "0.3", "--out", str(tmp_path / "bound")]) == 0
    assert read_scenario(tmp_path / "bound" / SCENARIO_FILE).plant_d1_bar == 0.3
    export = tmp_path / "export"
    assert main(["export", "--fmu-dir", str(fmu_dir), "--scenario", str(vehicle_file),
                 "--no-container", "--d1-freq", "0.9", "--out", str(export)]) == 0
    s = read_scenario(export / SCENARIO_FILE)
    controller = _ssv_values(export / SSP_FILE, "default", CONTROLLER)
    plant = _ssv_values(export / SSP_FILE, "default", PLANT)
    assert (controller["R"], controller["v"], controller["q"]) == (s.R, s.v, s.q)
    assert controller["path"] == s.path and plant["d1_freq"] == 0.9
    start = s.reference_path.pose_from_error(0.0, -0.5, math.radians(30.0))
    assert (plant["x0"], plant["y0"], plant["theta0"]) == start
    assert main(["export", "--fmu-dir", str(fmu_dir), "--scenario", str(vehicle_file),
                 "--no-container", "--plant-d2-bar", "0.1", "--out", str(tmp_path / "x")]) == 2
    assert "disturbance.d2_bar" in capsys.readouterr().err


def _mc_specs(argv: list[str], fmu_dir, n: int = 40):
    """The runs that ``study monte-carlo`` with ``argv`` would sample (no run)."""
    from cosim.cli.studies import _monte_carlo_ranges
    from cosim.studies.monte_carlo.spec import sample_runs

    args = build_parser().parse_args(["study", "monte-carlo", *argv])
    ranges, base = _monte_carlo_ranges(args)
    return sample_runs(n, 0, *_mc_infos(fmu_dir), ranges), base


def test_monte_carlo_takes_the_scenario_as_the_base_its_ranges_vary(fmu_dir, vehicle_file):
    from cosim.studies.monte_carlo.spec import Ranges, sample_runs

    specs, base = _mc_specs(["--scenario", str(vehicle_file)], fmu_dir)
    assert base is not None and base.R == 1.5
    for name, value in (("R", D.R), ("v", D.v), ("d1_bar", D.d1_bar), ("d2_bar", D.d2_bar),
                        ("p", D.p), ("q", D.q), ("h", 0.02), ("phi", 0.0),
                        ("ordering", "gauss-seidel"), ("disturbance", "random"), ("d1_freq", 0.5)):
        assert {getattr(r, name) for r in specs} == {value}, name
    assert {r.path_min_radius for r in specs} == {2.5}
    # what a Monte-Carlo run draws whatever the base: population, initial error, seed
    assert len({r.population for r in specs}) > 1 and len({r.seed for r in specs}) == len(specs)
    assert len({r.y_tilde0 for r in specs}) == len(specs)
    # a range option varies its quantity only; an option overrides the file
    varied, _ = _mc_specs(["--scenario", str(vehicle_file), "--v-range", "1,3", "--h", "0.01"],
                          fmu_dir)
    assert len({r.v for r in varied}) == len(varied) and all(1 <= r.v <= 3 for r in varied)
    assert {r.R for r in varied} == {D.R} and {r.h for r in varied} == {0.01}
    designs, _ = _mc_specs(["--scenario", str(vehicle_file), "--p-max", "0.5"], fmu_dir)
    assert len({(r.p, r.q) for r in designs}) == len(designs)
    # without a scenario nothing is fixed: the documented ranges, as the library draws them
    free, base = _mc_specs([], fmu_dir, n=8)
    assert base is None
    assert free == sample_runs(8, 0, *_mc_infos(fmu_dir), Ranges())


def _mc_infos(fmu_dir):
    from conftest import fmu_path

    from cosim.studies import fmu_info

    return [fmu_info(fmu_path(fmu_dir, m, 2)) for m in ("IsmController", "DubinsPlant")]


def test_monte_carlo_runs_the_vehicle_and_refuses_what_it_cannot_vary(fmu_dir, vehicle_file,
                                                                      tmp_path, capsys):
    out = tmp_path / "mc"
    assert main(["study", "monte-carlo", "--fmu-dir", str(fmu_dir), "--scenario", str(vehicle_file),
                 "--n", "3", "--workers", "1", "--no-plot", "--out", str(out)]) == 0
    rows = pd.read_csv(out / "results.csv")
    assert len(rows) == 3 and (rows["R"] == 1.5).all() and (rows["error"].isna()).all()
    assert read_scenario(out / SCENARIO_FILE).R == 1.5
    lqdg = tmp_path / "lqdg.toml"
    lqdg.write_text(_vehicle_toml(extra="[controller]\nmodel = 'lqdg'\n"))
    for scenario, extra, key in ((vehicle_file, ["--plant-d1-bar", "0.3"], "disturbance.d1_bar"),
                                 (lqdg, [], "controller.model")):
        assert main(["study", "monte-carlo", "--fmu-dir", str(fmu_dir), "--scenario",
                     str(scenario), "--n", "1", *extra, "--out", str(tmp_path / "no")]) == 2
        assert key in capsys.readouterr().err


def test_path_is_judged_with_the_scenarios_design():
    # "radius": "R_low" is the vehicle's R_low, not the paper design's
    s = replace(Scenario(R=D.R, v=D.v, d1_bar=D.d1_bar, d2_bar=D.d2_bar, p=D.p, q=D.q),
                path='{"waypoints": [[0, 0], [12, 0], [12, 12]], "radius": "R_low"}')
    assert s.reference_path.min_radius == pytest.approx(R_low(D.R, D.p, D.y_R_d), rel=1e-12)
    assert check_scenario(s) == []


def test_manual_scenario_is_the_example_file_and_admissible():
    import re

    from conftest import ROOT

    text = (ROOT / "docs" / "manual" / "your-vehicle.md").read_text()
    section = text.split("# Your vehicle and your path", 1)[1].split("\n## ", 1)[0]
    (block,) = re.findall(r"```toml\n(.*?)```", section, re.S)
    example = read_scenario(ROOT / "examples" / "scenarios" / "my_vehicle.toml")
    assert scenario_from_document(tomllib.loads(block)) == example
    assert example.design == D and check_scenario(example) == []
