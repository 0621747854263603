"""Documentation that must match the code: the README's variable tables and its examples."""
from __future__ import annotations

import re
import subprocess
import sys

from conftest import ROOT

from fmu_build import package, readme


def test_readme_variable_tables_are_generated_from_the_variable_tables():
    models = [package.load(name) for name in package.model_names()]
    text = (ROOT / "README.md").read_text()
    assert readme.updated_readme(text, models) == text, "run: python build_fmu.py --readme"


def test_readme_tables_list_every_contract_variable():
    text = (ROOT / "README.md").read_text()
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
    from cosim import locate

    text = (ROOT / "README.md").read_text()
    block = re.search(r"### With this project's master\n\n```python\n(.*?)```", text, re.S).group(1)
    monkeypatch.setattr(locate, "SHIPPED_FMUS", fmu_dir)  # the snippet takes the shipped FMUs
    exec(block, {})
    printed = capsys.readouterr().out.split()
    assert printed[0] == "path_done" and float(printed[1]) > 0.4


def test_ci_runs_exactly_the_readme_test_command():
    readme_text = (ROOT / "README.md").read_text()
    command = re.search(r"\*\*Run the tests\*\*.*?```sh\n(.*?)\n```", readme_text, re.S).group(1)
    ci = [line for line in (ROOT / ".ci" / "run").read_text().splitlines()
          if line and not line.startswith(("#", "set ", "cd "))]
    assert ci == [command]
