"""Documentation that must match the code: the manual's variable tables and the README's examples."""
from __future__ import annotations

import math
import re
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT, fmu_path

from fmu_build import manual_tables, package


def test_manual_variable_tables_are_generated_from_the_variable_tables():
    models = [package.load(name) for name in package.model_names()]
    text = (ROOT / manual_tables.PAGE).read_text()
    assert manual_tables.updated_page(text, models) == text, "run: python build_fmu.py --tables"


def test_manual_tables_list_every_contract_variable():
    text = (ROOT / manual_tables.PAGE).read_text()
    for name in ("x", "y", "theta", "R", "v", "q", "phi", "p", "d1_bar", "d2_bar", "path", "omega",
                 "v_cmd", "sigma", "y_tilde", "theta_tilde", "s", "in_S", "path_done", "x0", "y0",
                 "theta0", "v_max", "disturbance", "d1_freq", "d2_freq", "seed", "max_step", "d1",
                 "d2", "omega_applied", "v_applied"):
        assert f"| `{name}` |" in text


def test_plain_fmpy_example_runs(fmu_dir):
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "closed_loop_fmpy.py"),
                          str(fmu_dir / "fmi2")], capture_output=True, text=True, check=True)
    assert "path end reached" in out.stdout and "in S: True" in out.stdout


def test_readme_master_snippet_runs(fmu_dir, capsys, monkeypatch):
    from cosim.engine import locate

    text = (ROOT / "README.md").read_text()
    block = re.search(r"### With this project's master\n\n```python\n(.*?)```", text, re.S).group(1)
    monkeypatch.setattr(locate, "SHIPPED_FMUS", fmu_dir)  # the snippet takes the shipped FMUs
    ns: dict = {}
    exec(block, ns)
    printed = capsys.readouterr().out.split()
    result, df = ns["result"], ns["df"]
    # what it prints: the stop reason and the largest |y_tilde|, the initial 0.5 m
    assert printed == [result.meta["stopped_by"], str(df["controller.y_tilde"].abs().max())]
    assert printed[0] == "path_done" and float(printed[1]) == pytest.approx(0.5, abs=1e-12)
    # the paper's Fig. 1 (a): it converges inside S and reaches the path end before t_end
    assert result.time[-1] < 40.0 and df["controller.in_S"].all()
    assert abs(df["controller.y_tilde"].iloc[-1]) < 0.02
    assert abs(df["controller.theta_tilde"].iloc[-1]) < math.radians(2.0)
    # the same loop as the library's scenario runner, bit for bit (both C, the same steps)
    from cosim.experiments.scenarios import run_scenario

    again = run_scenario(fmu_path(fmu_dir, "IsmController", 3), fmu_path(fmu_dir, "DubinsPlant", 3),
                         -0.5, 0.5235987755982988, h=1e-3, t_end=40.0, disturbance="telegraph",
                         seed=1)
    for key in result.arrays:
        assert np.array_equal(result[key], again[key]), key


def test_ci_runs_exactly_the_readme_test_command():
    readme_text = (ROOT / "README.md").read_text()
    command = re.search(r"\*\*Run the tests\*\*.*?```sh\n(.*?)\n```", readme_text, re.S).group(1)
    ci = [line for line in (ROOT / ".ci" / "run").read_text().splitlines()
          if line and not line.startswith(("#", "set ", "cd "))]
    assert ci == [command]


def _table_rows(text: str, header: str) -> list[list[str]]:
    """The rows of the Markdown table whose header line starts with ``header``."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header))
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip("|").split("|")])
    return rows


def test_getting_started_shows_what_ism_cosim_paper_prints(fmu_dir, tmp_path, capsys):
    """The summary table of docs/manual/getting-started.md, "The paper scenario", against a fresh
    run of the command it quotes. The runs go through libm (sin, cos in the plant and the law),
    so the numbers are compared to the 4 significant digits the table prints (a relative 1e-3
    covers the rounding of the last digit), the verdicts exactly."""
    from cosim.cli import main

    header = "| y_tilde0 | theta_tilde0_deg |"
    page = (ROOT / "docs" / "manual" / "getting-started.md").read_text()
    assert main(["paper", "--fmu-dir", str(fmu_dir), "--out", str(tmp_path / "paper")]) == 0
    capsys.readouterr()
    fresh = _table_rows((tmp_path / "paper" / "summary.md").read_text(), header)
    shown = _table_rows(page, header)
    assert len(shown) == len(fresh) == 4
    for row_shown, row_fresh in zip(shown, fresh):
        for a, b in zip(row_shown, row_fresh, strict=True):
            try:
                assert float(a) == pytest.approx(float(b), rel=1e-3), (row_shown, row_fresh)
            except ValueError:
                assert a == b, (row_shown, row_fresh)


DISPLAY_OPEN = re.compile(r"^\s*\$\$\s*$")
DISPLAY_CLOSE = re.compile(r"^\s*\$\$\s*(\S.*)?$")
TARGET = re.compile(r"^\s*\(([\w-]+)\)=$")


def test_display_mathematics_renders_on_the_site_and_on_the_repository_view():
    """Every `$$ ... $$` block of the docs (MyST dollarmath, and GitHub's Markdown view, which
    knows no labels): set off by blank lines (GitHub reads two blocks without one between them as
    one), nothing after the closing `$$` (MyST's `$$ (label)` is no GitHub syntax), a label only
    as a MyST target line `(label)=` and a blank line before the block, each label once in the
    whole site, and no \\label, \\ref or \\eqref, which neither renderer resolves across pages.
    The theory pages number their labelled equations in the LaTeX, \\tag{...}, which both
    renderers show (docs/conf.py)."""
    labels: dict[str, str] = {}
    blocks = 0
    for page in sorted((ROOT / "docs").rglob("*.md")):
        lines = page.read_text().splitlines()
        in_fence, i = False, 0
        while i < len(lines):
            line = lines[i]
            if line.lstrip().startswith("```"):
                in_fence = not in_fence
            if in_fence or not DISPLAY_OPEN.match(line):
                i += 1
                continue
            where = f"{page.relative_to(ROOT)}:{i + 1}"
            end = next(j for j in range(i + 1, len(lines)) if DISPLAY_CLOSE.match(lines[j]))
            body = "\n".join(lines[i + 1:end])
            blocks += 1
            assert i == 0 or not lines[i - 1].strip(), f"{where}: a blank line before $$"
            assert end + 1 == len(lines) or not lines[end + 1].strip(), f"{where}: a blank line after $$"
            assert not DISPLAY_CLOSE.match(lines[end]).group(1), f"{where}: text after the closing $$"
            assert not re.search(r"\\(label|ref|eqref)\b", body), f"{where}: \\label/\\ref/\\eqref"
            target = TARGET.match(lines[i - 2]) if i >= 2 else None
            if target:
                label = target.group(1)
                assert label not in labels, f"{where}: label {label} also at {labels[label]}"
                labels[label] = where
                assert "\\tag{" in body, f"{where}: labelled equation {label} carries its number"
            i = end + 1
    assert blocks > 0 and labels
