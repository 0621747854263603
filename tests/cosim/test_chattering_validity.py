"""The limit-cycle prediction (ism_controller.chattering_prediction) is derived for a straight
line: a cycle measured where the nearest path point runs over an arc is outside its validity
range, in the chattering study's rows and in ``ism-cosim run``'s line."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import fmu_path
from cosim.experiments.chattering import arc_radii_in_window, outside_line_reason
from cosim.experiments.scenarios import resolve_path
from cosim.studies.chattering.report import judge
from cosim.studies.chattering.spec import chattering_grid, execute_chattering_run
from cosim.studies.spec import fmu_info

ARC = '{"start": [0, 0, 0], "segments": [{"arc": [5, 300]}]}'  # one left arc of radius 5 m


def test_the_arcs_under_the_window_are_those_the_nearest_point_passes():
    paper = resolve_path("paper")  # arc of 2 m (s in [0, 2 pi)), line of 4 m, arc of 2 m
    t = np.linspace(0.0, 10.0, 101)
    on_line = {"time": t, "controller.s": np.linspace(0.0, 2 * math.pi + 3.9, 101)}
    # the last half (t >= 5) covers s from pi + 1.95 on: the first arc, then the line
    assert arc_radii_in_window(on_line, paper) == [2.0]
    assert arc_radii_in_window(on_line, paper, window=(9.0, 10.0)) == []  # s on the line only
    assert outside_line_reason(on_line, paper, window=(9.0, 10.0)) == ""
    assert "measured on an arc (|R_hat| = 2 m)" in outside_line_reason(on_line, paper)
    assert arc_radii_in_window(on_line, resolve_path("straight")) == []


@pytest.fixture(scope="module")
def rows(fmu_dir):
    c, p = fmu_path(fmu_dir, "IsmController", 2), fmu_path(fmu_dir, "DubinsPlant", 2)
    out = {}
    for name, path in (("line", "straight"), ("arc", ARC)):
        (spec,) = chattering_grid(fmu_info(c), fmu_info(p), tau_omegas=[0.02], delay_omegas=[0.0],
                                  h_values=[2e-3], orderings=["gauss-seidel"], path=path,
                                  t_end=4.0)
        out[name] = execute_chattering_run(spec, c, p)
    return out


def test_a_study_point_on_an_arc_is_outside_the_validity_range_and_on_a_line_inside(rows):
    line, arc = rows["line"], rows["arc"]
    assert line["error"] == arc["error"] == ""
    assert line["prediction_valid"] and line["verdict"] == "predicted"
    assert not arc["prediction_valid"] and arc["verdict"] == "outside-validity"
    assert "measured on an arc (|R_hat| = 5 m)" in arc["prediction_reason"]
    # the prediction itself is the line's on both: only its claim of validity differs
    assert arc["predicted_switching_rate"] == line["predicted_switching_rate"]
    import pandas as pd

    statuses = judge(pd.DataFrame([line, arc]))["status"].tolist()
    assert statuses[1] == "invalid" and statuses[0] in ("holds", "fails")


def test_run_names_the_arc_in_its_actuator_cycle_line(fmu_dir, tmp_path, capsys):
    from cosim.cli import main

    base = ["run", "--fmu-dir", str(fmu_dir), "--tau-omega", "0.02", "--h", "0.002", "--t-end", "4",
            "--y-tilde0", "0.1", "--theta-tilde0-deg", "0", "--disturbance", "none", "--no-plot"]
    assert main([*base, "--path", ARC, "--out", str(tmp_path / "arc")]) == 0
    assert "measured on an arc (|R_hat| = 5 m)" in " ".join(capsys.readouterr().out.split())
    assert main([*base, "--path", "straight", "--out", str(tmp_path / "line")]) == 0
    assert "measured on an arc" not in capsys.readouterr().out
