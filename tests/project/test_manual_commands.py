"""The commands of the manual's "Your vehicle and your path" do what the manual says: each is
run as written (in a fresh folder, with the FMUs of this session as the shipped ones), and what
it prints and the files its comment names are checked."""
from __future__ import annotations

import re
import shlex
import shutil

import pandas as pd
import pytest

from conftest import ROOT

from cosim.cli import main

PAGE = ROOT / "docs" / "manual" / "your-vehicle.md"
#: the files a command's comment names
_FILE = re.compile(r"\b[\w-]+\.(?:csv|png|toml|md|ssp|fmu)\b")
#: commands not run here: the studies run dozens of loops (tests/cosim/test_studies.py runs
#: them on small grids)
NOT_RUN = ("study",)


def manual_blocks() -> list[list[tuple[list[str], str]]]:
    """The page's sh blocks that run ism-cosim: each a list of (argv, comment)."""
    blocks = []
    for body in re.findall(r"```sh\n(.*?)```", PAGE.read_text(), re.S):
        commands = []
        for line in body.replace("\\\n", " ").splitlines():  # a command continued over lines
            if not line.startswith("ism-cosim "):
                continue
            command, _, comment = line.partition("  #")
            commands.append((shlex.split(command)[1:], comment.strip()))
        if commands:
            blocks.append(commands)
    return blocks


def _out_dir(argv: list[str]):
    if "--out" not in argv:
        return None
    return argv[argv.index("--out") + 1]


@pytest.fixture
def shipped(fmu_dir, monkeypatch):
    """This session's FMUs as the package's, as the commands are written without --fmu-dir."""
    from cosim.engine import locate

    monkeypatch.setattr(locate, "SHIPPED_FMUS", fmu_dir)


def test_the_scenario_commands_run_as_written(shipped, tmp_path, monkeypatch, capsys):
    first = manual_blocks()[0]
    assert [argv[:2] for argv, _ in first] == [["scenario", "init"], ["design", "--suggest"],
                                               ["scenario", "check"]]
    monkeypatch.chdir(tmp_path)
    for argv, _ in first:
        assert main(argv) == 0, argv  # the design check of the suggestion has no path to refuse
        out = capsys.readouterr().out
        if argv[0] == "design":
            assert "result: OK" in out and "R_low = 2.28947 m" in " ".join(out.split())
    assert (tmp_path / "my_vehicle.toml").is_file()


def test_the_commands_that_take_the_example_file_do_what_their_comments_say(
        shipped, tmp_path, monkeypatch, capsys):
    from cosim.experiments.scenario import read_scenario

    (block,) = [b for b in manual_blocks() if b[0][0][0] == "run"]
    shutil.copy(ROOT / "examples" / "scenarios" / "my_vehicle.toml", tmp_path / "my_vehicle.toml")
    monkeypatch.chdir(tmp_path)
    errors = read_scenario("my_vehicle.toml").errors()
    ran = []
    for argv, comment in block:
        if argv[0] in NOT_RUN:
            continue
        assert "--scenario" in argv and argv[argv.index("--scenario") + 1] == "my_vehicle.toml"
        assert main(argv) == 0, argv
        out = capsys.readouterr().out
        ran.append(argv[0] if argv[0] != "path" else "path show")
        folder = tmp_path / (_out_dir(argv) or f"results/{argv[0]}")
        for name in _FILE.findall(comment):
            if name == "my_vehicle.toml":
                continue
            where = folder if folder.is_dir() else tmp_path
            assert (where / name).is_file(), (argv, name)
        if argv[0] == "paper":
            # the comment says "the file's initial errors": one run, one column, one row each
            assert "initial errors" in comment and "four" not in comment
            summary = pd.read_csv(folder / "summary.csv")
            assert list(zip(summary["y_tilde0"], summary["theta_tilde0_deg"])) == list(errors)
            assert out.count(f"run 1/{len(errors)}:") == 1
        if argv[0] == "compare":
            table = pd.read_csv(folder / "comparison.csv")
            assert sorted(set(table["controller"])) == ["ism", "lqdg"]
            assert len(table) == 2 * len(errors)
        if argv[0] == "export":
            assert {p.name for p in folder.iterdir()} >= {"ClosedLoop.ssp", "ClosedLoop.fmu"}
        if argv[0] == "design":
            assert "path min |R_hat| = 2.5 m  [ok]" in out and "result: OK" in out
        if argv[0] == "path":
            assert "eq. (10) holds" in out and (tmp_path / _out_dir(argv)).is_file()
    assert ran == ["run", "paper", "compare", "export", "design", "path show"]
