"""What a command writes (cosim.cli.outputs): places checked before any work, nothing replaced
without --force, no output over an input, one study per study folder, Ctrl-C as one line;
every study taking the files the tool writes; the messages that name a problem and its fix."""

import importlib
import json

import pandas as pd
import pytest

from cosim.cli import main

#: a short, cheap run of every command that simulates (the paper's vehicle, R/v = 1 s)
SHORT = ["--h", "0.02", "--t-end", "0.4"]


def _one_line_error(capsys, *names) -> str:
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err
    lines = [line for line in cap.err.splitlines() if line.startswith("ism-cosim")]
    assert len(lines) == 1, cap.err
    for name in names:
        assert name in lines[0], lines[0]
    return lines[0]


def _no_work(monkeypatch):
    """Make every closed loop fail the test: an output place is checked before any work."""
    import cosim.engine.master as master

    def refuse(*a, **k):
        raise AssertionError("simulated before checking where it writes")

    # the modules that bind the name at import, imported before it is replaced
    bound = [importlib.import_module(m) for m in ("cosim", "cosim.experiments.compare",
                                                  "cosim.experiments.scenarios",
                                                  "cosim.studies.cosim_error.study")]
    for module in (master, *bound):
        monkeypatch.setattr(module, "run_closed_loop", refuse)


def _ship(monkeypatch, fmu_dir) -> None:
    """The session's FMUs as the package's own, for ``ism-cosim fmus`` (which copies those)."""
    from cosim.engine import locate

    monkeypatch.setattr(locate, "SHIPPED_FMUS", fmu_dir)


def _commands(fmu_dir, out: str) -> dict[str, list[str]]:
    f = ["--fmu-dir", str(fmu_dir)]
    return {
        "run": ["run", *f, *SHORT, "--out", out],
        "paper": ["paper", *f, *SHORT, "--out", out],
        "compare": ["compare", *f, *SHORT, "--controller", "ism", "--out", out],
        "step-size": ["study", "step-size", *f, "--h", "0.02", "--phi", "0", "--paper-error", "1",
                      "--ordering", "gauss-seidel", "--t-end", "0.4", "--workers", "1", "--out", out],
        "cosim-error": ["study", "cosim-error", *f, "--h", "0.02", "--t-end", "0.4", "--out", out],
        "chattering": ["study", "chattering", *f, "--tau-omega", "0", "--delay-omega", "0", "--h",
                       "0.02", "--t-end", "0.4", "--workers", "1", "--out", out],
        "monte-carlo": ["study", "monte-carlo", *f, "--n", "1", "--workers", "1", "--out", out],
        "export": ["export", *f, "--no-container", "--out", out],
        "fmus": ["fmus", "--out", out],
        "path plan": ["path", "plan", "--poses", "0,0,0;5,0,0", "--radius", "1", "--out",
                      out + "/p.json"],
        "path show": ["path", "show", "straight", "--out", out + "/p.png"],
        "scenario init": ["scenario", "init", "--out", out + "/s.toml"],
        "counterexample": ["counterexample", "--t-end", "0.5", "--out", out + "/c.png"],
    }


@pytest.mark.parametrize("place", ["proc", "file-as-folder"])
def test_every_writing_command_checks_its_output_place_before_any_work(fmu_dir, tmp_path, capsys,
                                                                      monkeypatch, place):
    _no_work(monkeypatch)
    _ship(monkeypatch, fmu_dir)
    if place == "proc":
        out = "/proc/ism-cosim-x"
    else:
        (tmp_path / "a_file").write_text("mine\n")
        out = str(tmp_path / "a_file" / "sub")
    for name, argv in _commands(fmu_dir, out).items():
        assert main(argv) == 2, name
        line = _one_line_error(capsys, "/proc" if place == "proc" else "a_file")
        assert "cannot write" in line, (name, line)
    if place != "proc":
        assert (tmp_path / "a_file").read_text() == "mine\n"


def test_nothing_already_there_is_replaced_without_force(fmu_dir, tmp_path, capsys, monkeypatch):
    import cosim.engine.master as master

    run_closed_loop = master.run_closed_loop
    for name in _commands(fmu_dir, "x"):
        if name in ("step-size", "chattering", "monte-carlo"):
            continue  # a study folder: test_a_study_folder_holds_one_study
        out = tmp_path / name.replace(" ", "-")
        argv = _commands(fmu_dir, str(out))[name]
        monkeypatch.setattr(master, "run_closed_loop", run_closed_loop)
        _ship(monkeypatch, fmu_dir)
        assert main(argv) == 0, name
        written = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
        assert written, name
        capsys.readouterr()
        _no_work(monkeypatch)
        assert main(argv) == 2, name
        line = _one_line_error(capsys, "exists", "--force", str(out))
        assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == written, (name, line)
        monkeypatch.undo()


def test_run_never_writes_over_its_own_scenario_file(fmu_dir, tmp_path, capsys, monkeypatch):
    assert main(["scenario", "init", "--out", str(tmp_path / "scenario.toml")]) == 0
    mine = tmp_path / "scenario.toml"
    mine.write_text(mine.read_text() + "# my notes\n")
    before = mine.read_bytes()
    monkeypatch.chdir(tmp_path)
    _no_work(monkeypatch)
    for force in ([], ["--force"]):
        assert main(["run", "--fmu-dir", str(fmu_dir), "--scenario", "scenario.toml",
                     "--out", "run.csv", *force]) == 2
        _one_line_error(capsys, "scenario.toml", "input")
    assert mine.read_bytes() == before and not (tmp_path / "run.csv").exists()


def test_a_study_folder_holds_one_study(fmu_dir, tmp_path, capsys):
    out = tmp_path / "ss"
    argv = _commands(fmu_dir, str(out))["step-size"] + ["--no-plot"]
    assert main(argv) == 0
    manifest = json.loads((out / "study.json").read_text())
    assert manifest["study"] == "step-size" and manifest["scenario"]["v"] == 0.8
    rows = pd.read_csv(out / "results.csv")
    capsys.readouterr()
    assert main(argv) == 0  # the same study resumes: nothing to run, nothing added
    assert "1 already in" in capsys.readouterr().out
    assert pd.read_csv(out / "results.csv").equals(rows)
    # another scenario into the same folder: refused with the key that differs, nothing mixed
    assert main(argv + ["--v", "1.5"]) == 2
    line = _one_line_error(capsys, "scenario.v", "0.8", "1.5", "--force", "--out")
    assert "another study" in line
    assert pd.read_csv(out / "results.csv").equals(rows)
    # another grid too
    assert main(argv[:-1] + ["--phi", "0.01", "--no-plot"]) == 2
    _one_line_error(capsys, "grid.phi")
    # --force replaces the study: the table holds the new runs only
    assert main(argv + ["--v", "1.5", "--force"]) == 0
    new = pd.read_csv(out / "results.csv")
    assert list(new["v"]) == [1.5]
    # a folder of something else is not taken for a study
    other = tmp_path / "run"
    assert main(["run", "--fmu-dir", str(fmu_dir), *SHORT, "--no-plot", "--out", str(other)]) == 0
    capsys.readouterr()
    assert main(_commands(fmu_dir, str(other))["step-size"]) == 2
    _one_line_error(capsys, "scenario.toml", "not this study's")


def test_ctrl_c_in_a_study_is_one_line_and_exit_130_and_the_same_command_resumes(
        fmu_dir, tmp_path, capsys, monkeypatch):
    import cosim.studies.executor as executor
    from cosim.studies.spec import failed_row
    from cosim.studies.step_size.spec import METRIC_COLUMNS

    calls = []

    def runner(spec, controller, plant):  # two runs finish, Ctrl-C during the third
        calls.append(spec.run_id)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return failed_row(spec, METRIC_COLUMNS, "stand-in run", initial_in_S=True)

    monkeypatch.setattr(executor, "execute_run", runner)
    out = tmp_path / "ss"
    argv = ["study", "step-size", "--fmu-dir", str(fmu_dir), "--h", "0.01,0.02", "--phi", "0",
            "--paper-error", "1,2", "--ordering", "gauss-seidel", "--workers", "1", "--no-plot",
            "--out", str(out)]
    assert main(argv) == 130
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1] == (f"interrupted: 2 of 4 runs are stored in {out}; "
                                            "the same command resumes")
    assert len(pd.read_csv(out / "results.csv")) == 2
    assert main(argv) == 0
    assert "4 runs, 2 already in" in capsys.readouterr().out
    assert len(pd.read_csv(out / "results.csv")) == 4


def test_ctrl_c_in_a_run_is_one_line_and_exit_130(fmu_dir, tmp_path, capsys, monkeypatch):
    import cosim.experiments.scenario as scenario

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(scenario, "run_closed_loop", interrupted, raising=False)
    import cosim.engine.master as master

    monkeypatch.setattr(master, "run_closed_loop", interrupted)
    assert main(["run", "--fmu-dir", str(fmu_dir), *SHORT, "--out", str(tmp_path / "r")]) == 130
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.strip() == "interrupted"


# --- every study takes the files the tool writes -------------------------------------------
def test_every_study_takes_the_template_and_a_run_folders_scenario(fmu_dir, tmp_path, capsys):
    template = tmp_path / "s.toml"
    assert main(["scenario", "init", "--out", str(template)]) == 0
    text = template.read_text()
    assert "d1_freq = 0.5" in text
    # the plant's frequencies and bounds of the file, as a user edits them
    template.write_text(text.replace("d1_freq = 0.5", "d1_freq = 0.9"))
    run_dir = tmp_path / "run"
    assert main(["run", "--fmu-dir", str(fmu_dir), "--scenario", str(template), *SHORT,
                 "--plant-d2-bar", "0.05", "--no-plot", "--out", str(run_dir)]) == 0
    written = run_dir / "scenario.toml"
    capsys.readouterr()
    for i, file in enumerate((template, written)):
        f = ["--fmu-dir", str(fmu_dir), "--scenario", str(file), "--workers", "1", "--no-plot"]
        ss = tmp_path / f"ss{i}"
        assert main(["study", "step-size", *f, "--h", "0.02", "--phi", "0", "--ordering",
                     "gauss-seidel", "--t-end", "0.4", "--out", str(ss)]) == 0, capsys.readouterr().err
        row = pd.read_csv(ss / "results.csv").iloc[0]
        assert row["d1_freq"] == 0.9 and row["plant_d2_bar"] == (0.05 if i else 0.1)
        ch = tmp_path / f"ch{i}"
        assert main(["study", "chattering", *f, "--tau-omega", "0", "--delay-omega", "0",
                     "--h", "0.02", "--ordering", "gauss-seidel", "--t-end", "0.4",
                     "--out", str(ch)]) == 0, capsys.readouterr().err
        row = pd.read_csv(ch / "results.csv").iloc[0]
        assert row["d1_freq"] == 0.9 and row["plant_d2_bar"] == (0.05 if i else 0.1)
        err = tmp_path / f"err{i}"
        assert main(["study", "cosim-error", *f[:-3], "--h", "0.02", "--ordering", "gauss-seidel",
                     "--t-end", "0.4", "--no-plot", "--out", str(err)]) == 0, capsys.readouterr().err
    # the template of scenario init runs as the base of the Monte-Carlo study too
    assert main(["study", "monte-carlo", "--fmu-dir", str(fmu_dir), "--scenario", str(template),
                 "--n", "1", "--workers", "1", "--no-plot", "--out", str(tmp_path / "mc")]) == 0


def test_a_study_runs_the_plant_the_file_gives(fmu_dir):
    """The frequency in the spec reaches the plant FMU: two specs that differ only in d1_freq
    give different trajectories under the same random disturbance."""
    from dataclasses import replace

    from cosim.studies.spec import fmu_info
    from cosim.studies.step_size.spec import execute_run, step_size_grid
    from conftest import fmu_path

    c, p = fmu_path(fmu_dir, "IsmController", 2), fmu_path(fmu_dir, "DubinsPlant", 2)
    (spec,) = step_size_grid(fmu_info(c), fmu_info(p), [0.02], [0.0], [(0.2, 10.0)], ["sine"],
                             ["gauss-seidel"], t_end=2.0)
    a = execute_run(spec, c, p)
    b = execute_run(replace(spec, d1_freq=spec.d1_freq * 3), c, p)
    assert a["error"] == "" and b["error"] == ""
    assert a["y_tilde_bound"] != b["y_tilde_bound"]


# --- messages ------------------------------------------------------------------------------
def test_an_initial_error_outside_S_or_beyond_the_path_says_so(fmu_dir, tmp_path, capsys):
    f = ["--fmu-dir", str(fmu_dir)]
    assert main(["run", *f, "--y-tilde0", "10", "--out", str(tmp_path / "a")]) == 2
    line = _one_line_error(capsys, "beyond the path", "initial.y_tilde0")
    assert "10 m" in line
    assert main(["run", *f, *SHORT, "--y-tilde0", "0.9", "--theta-tilde0-deg", "0", "--no-plot",
                 "--out", str(tmp_path / "b")]) == 0
    assert "outside S" in capsys.readouterr().err
    ss = tmp_path / "ss"
    assert main(["study", "step-size", *f, "--h", "0.02", "--phi", "0", "--initial-error", "0.9", "0",
                 "--initial-error", "0.1", "0", "--ordering", "gauss-seidel", "--t-end", "0.4",
                 "--workers", "1", "--no-plot", "--out", str(ss)]) == 0
    rows = pd.read_csv(ss / "results.csv").set_index("y_tilde0")
    assert rows.loc[0.9, "initial_in_S"] == False and rows.loc[0.1, "initial_in_S"] == True  # noqa: E712


@pytest.mark.parametrize("argv, words", [
    (["--R", "nan", "--v", "inf"], ["finite and > 0"]),
    (["--h", "5"], ["cosim.h", "R/v", "1 s"]),
    (["--theta-tilde0-deg", "400"], ["(-180, 180]", "40 deg"]),
])
def test_values_outside_their_range_are_refused_with_the_reason(tmp_path, capsys, argv, words):
    assert main(["run", *argv, "--out", str(tmp_path / "r")]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err
    for w in words:
        assert w in err, (w, err)


def test_a_step_near_the_loops_time_scale_is_warned(fmu_dir, tmp_path, capsys):
    assert main(["run", "--fmu-dir", str(fmu_dir), "--h", "0.3", "--t-end", "0.9", "--no-plot",
                 "--out", str(tmp_path / "r")]) == 0
    assert "warning: h = 0.3 s is 0.3 of the loop's time scale R/v" in capsys.readouterr().err


def test_the_record_every_advice_names_an_option_that_exists(fmu_dir, tmp_path, capsys,
                                                             monkeypatch):
    import cosim.engine.master as master
    import cosim.cli.closed_loop as closed_loop

    monkeypatch.setattr(master, "_MAX_RECORD_BYTES", 1e3)
    argv = ["run", "--fmu-dir", str(fmu_dir), *SHORT, "--no-plot"]
    assert main(argv + ["--out", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err
    assert "--record-every" in err
    # the option it names exists, and a big CSV is announced with it before it is written
    monkeypatch.setattr(master, "_MAX_RECORD_BYTES", 1e9)
    monkeypatch.setattr(closed_loop, "CSV_WARN_BYTES", 2e3)
    assert main(argv + ["--out", str(tmp_path / "b")]) == 0
    err = capsys.readouterr().err
    assert "warning: writing" in err and "--record-every" in err
    full = len(pd.read_csv(tmp_path / "b" / "run.csv"))
    assert main(argv + ["--record-every", "5", "--out", str(tmp_path / "c")]) == 0
    assert len(pd.read_csv(tmp_path / "c" / "run.csv")) == (full - 1) // 5 + 1 + ((full - 1) % 5 > 0)


def test_exports_install_advice_works_from_a_checkout():
    from cosim.importers.export.container import INSTALL_ADVICE

    assert 'python -m pip install -e ".[export]"' in INSTALL_ADVICE
    assert "--no-container" in INSTALL_ADVICE and "ism-dubins-fmi[export]" not in INSTALL_ADVICE
