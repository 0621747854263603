"""``ism-cosim design`` and the path: ``--suggest`` without a path suggests and states eq. (10)'s
R_low with the built-in paths it refuses; with a path it checks that path; a malformed path
document is refused by every command in the same words."""
from __future__ import annotations

import json
import re
import shlex

import pytest

from conftest import ROOT

from cosim.cli import main
from ism_controller.design import R_low, suggest_design
from ism_controller.paths import BUILTIN_DOCUMENTS, parse_path


def readme_design_command() -> list[str]:
    """The README's design command for a vehicle of its own, as the user pastes it."""
    text = (ROOT / "README.md").read_text()
    line = re.search(r"^ism-cosim (design --suggest [^#\n]*)", text, re.M).group(1)
    return shlex.split(line)


def test_readme_suggest_without_a_path_suggests_states_r_low_and_the_refused_builtin_paths(capsys):
    argv = readme_design_command()
    assert argv[:2] == ["design", "--suggest"] and "--path" not in argv and "--scenario" not in argv
    assert main(argv) == 0
    out = " ".join(capsys.readouterr().out.split())  # the lines are wrapped
    suggestion = suggest_design(1.5, 2.0, 0.2, 0.05)
    assert suggestion.R_low == pytest.approx(2.289473684, rel=1e-9)  # 2R/(1 - p_min) - R
    assert f"every arc needs |R_hat| >= R_low = {suggestion.R_low:.6g} m" in out
    refused = [n for n, doc in BUILTIN_DOCUMENTS.items() if parse_path(doc).min_radius < suggestion.R_low]
    admitted = [n for n in BUILTIN_DOCUMENTS if n not in refused]
    assert refused == ["paper", "circle"] and admitted == ["straight"]  # 2 m arcs; a line
    assert ("refuses " + ", ".join(f"{n} (min |R_hat| = 2 m)" for n in refused)
            + " and admits straight") in out
    assert "result: OK" in out and "INVALID" not in out and "VIOLATED" not in out
    assert main([*argv, "--json"]) == 0
    eq10 = json.loads(capsys.readouterr().out)["eq10"]
    assert eq10["checked"] is False and eq10["builtin_paths_refused"] == refused


@pytest.mark.parametrize("path, ok, radius", [("paper", False, "2"), ("straight", True, None)])
def test_suggest_with_a_path_checks_that_path(capsys, path, ok, radius):
    assert main([*readme_design_command(), "--path", path]) == (0 if ok else 1)
    out = capsys.readouterr().out
    assert "eq. (10) on your path" not in out  # the path is the user's: it is checked
    assert ("result: OK" if ok else "result: INVALID") in out
    if radius:
        assert f"path min |R_hat| = {radius} m  [VIOLATED]" in out


def test_suggest_checks_a_scenario_files_path_and_not_a_file_without_one(capsys, tmp_path):
    vehicle = ROOT / "examples" / "scenarios" / "my_vehicle.toml"  # a U-turn of radius 2.5 m
    assert main(["design", "--suggest", "--scenario", str(vehicle)]) == 0
    out = capsys.readouterr().out
    assert "path min |R_hat| = 2.5 m  [ok]" in out and "eq. (10) on your path" not in out
    bare = tmp_path / "bare.toml"  # the same vehicle, the path left to the default
    bare.write_text("[vehicle]\nR = 1.5\nv = 2.0\n[design]\nd1_bar = 0.2\nd2_bar = 0.05\n")
    assert main(["design", "--suggest", "--scenario", str(bare)]) == 0
    assert "eq. (10) on your path" in capsys.readouterr().out
    (tmp_path / "named.toml").write_text(bare.read_text() + "[path]\nname = 'paper'\n")
    assert main(["design", "--suggest", "--scenario", str(tmp_path / "named.toml")]) == 1


def test_a_design_with_its_own_r_low_is_judged_on_the_builtin_paths_with_it(capsys):
    # R = 0.5: R_low = 2 * 0.5/(1 - p_min) - 0.5 < 2, so every built-in path is admitted
    assert R_low(0.5, suggest_design(0.5, 1.0, 0.1, 0.1).design.p, 1.0) < 2.0
    assert main(["design", "--suggest", "--R", "0.5", "--v", "1"]) == 0
    assert "refuses none and admits paper, straight, circle" in " ".join(capsys.readouterr().out.split())


def test_a_document_of_the_wrong_schema_is_refused_by_every_command_in_the_same_words(
        fmu_dir, tmp_path, capsys):
    bad = tmp_path / "arc.json"
    bad.write_text(json.dumps({"arc": {"radius": 3, "angle": 90}}))  # valid JSON, not a path
    commands = {
        "run": ["run", "--fmu-dir", str(fmu_dir), "--path", str(bad), "--out", str(tmp_path / "r")],
        "design": ["design", "--path", str(bad)],
        "design --suggest": [*readme_design_command(), "--path", str(bad)],
        "path show": ["path", "show", str(bad), "--out", str(tmp_path / "p.png")],
    }
    said = {}
    for name, argv in commands.items():
        rc = main(argv)
        captured = capsys.readouterr()
        said[name] = (rc, captured.err)
        assert "holds" not in captured.out and "result: OK" not in captured.out, name
    assert said["run"] == (1, "ism-cosim: scenario: 1 problem(s):\n  path: unknown key 'arc'\n")
    assert all(v == said["run"] for v in said.values()), said
    assert not (tmp_path / "r").exists() and not (tmp_path / "p.png").exists()
