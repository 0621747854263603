"""The step-size study's law and actuator axes (cosim.studies.step_size): the (law, phi) pairs,
their refusals, one small sweep through the FMUs and the implicit law's targets."""
from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
import pytest

from cosim.studies.spec import FmuInfo
from cosim.studies.step_size.analysis import implicit_targets, law_comparison
from cosim.studies.step_size.spec import law_phis, step_size_grid
from cosim.studies.step_size.study import run_step_size_study
from conftest import fmu_path


def _info(name, params=("R", "v", "q", "phi", "p", "d1_bar", "d2_bar", "y_R_d", "path", "law")):
    return FmuInfo(path=Path(name), model_name=name, token="t", fmi_version=2,
                   parameters=tuple(params), outputs=())


def test_the_laws_take_their_phi():
    assert law_phis(None, [0.0, 0.01]) == [("sign", 0.0), ("sign", 0.01)]
    assert law_phis(["sign", "layer", "implicit"], [0.0, 0.01, 0.1]) == [
        ("sign", 0.0), ("layer", 0.01), ("layer", 0.1), ("implicit", 0.0)]
    with pytest.raises(ValueError, match="unknown law 'bang'; choose from sign, layer, implicit"):
        law_phis(["bang"], [0.0])
    with pytest.raises(ValueError, match="the layer law needs a phi > 0"):
        law_phis(["layer"], [0.0])


def test_the_grid_crosses_laws_and_actuators():
    specs = step_size_grid(_info("IsmController"), _info("DubinsPlant", ()), [1e-3, 1e-2], [0.05],
                           [(0.1, 0.0)], ["none"], ["jacobi"], laws=["sign", "layer", "implicit"],
                           actuators=[(0.0, 0.0), (0.05, 0.02)])
    assert len(specs) == 3 * 2 * 2
    assert {(s.law, s.phi) for s in specs} == {("sign", 0.0), ("layer", 0.05), ("implicit", 0.0)}
    assert {(s.tau_omega, s.delay_omega) for s in specs} == {(0.0, 0.0), (0.05, 0.02)}
    assert len({s.run_id for s in specs}) == len(specs)
    with pytest.raises(ValueError, match="has no parameter 'law'"):
        step_size_grid(_info("BalluchiController", ("R", "v", "phi", "path")),
                       _info("DubinsPlant", ()), [1e-3], [0.0], [(0.1, 0.0)], ["none"],
                       ["jacobi"], laws=["implicit"])
    with pytest.raises(ValueError, match="tau_omega and delay_omega must be finite and >= 0"):
        step_size_grid(_info("IsmController"), _info("DubinsPlant", ()), [1e-3], [0.0],
                       [(0.1, 0.0)], ["none"], ["jacobi"], actuators=[(-1.0, 0.0)])


def test_a_small_sweep_compares_the_laws_on_the_fmus(fmu_dir, tmp_path):
    study = run_step_size_study(
        fmu_path(fmu_dir, "IsmController", 2), fmu_path(fmu_dir, "DubinsPlant", 2),
        h_values=[2e-3, 2e-2], phis=[0.0], initial_errors=[(0.3, 10.0)], disturbances=["random"],
        orderings=["gauss-seidel"], path="straight", t_end=8.0, out=tmp_path, laws=["sign", "implicit"],
        actuators=[(0.0, 0.0)], plots=False, progress=None, workers=1)
    laws = study.laws.set_index(["law", "h"])
    assert len(laws) == 4 and laws["runs"].eq(1).all()
    # the implicit law removes the sampling's bang-bang: far less variation of omega at each h
    for h in (2e-3, 2e-2):
        assert laws.loc[("implicit", h), "omega_tv_rate"] < 0.1 * laws.loc[("sign", h), "omega_tv_rate"]
    assert set(study.targets["target"].str.split(" ").str[0]) >= {"switching_rate", "late", "convergence"}
    text = (tmp_path / "report.md").read_text()
    assert "## The laws side by side" in text and "## The implicit law's targets" in text


def _rows(**by_law):
    base = dict(controller="IsmController", ordering="jacobi", tau_omega=0.0, delay_omega=0.0,
                y_tilde0=0.5, theta_tilde0_deg=30.0, disturbance="random", seed=0, error="",
                run_id="x", sigma_bound=0.0, theta_tilde_bound=0.0)
    rows = []
    for law, values in by_law.items():
        for h, (y, tv, rate, settle, in_S) in values.items():
            rows.append({**base, "law": law, "phi": 0.0, "h": h, "y_tilde_bound": y,
                         "omega_tv_rate": tv, "switching_rate": rate, "settling_time": settle,
                         "in_S_always": in_S})
    return pd.DataFrame(rows)


def test_the_targets_say_what_is_missed_and_by_how_much():
    rows = _rows(sign={1e-3: (1e-3, 900.0, 450.0, 2.0, True), 1e-2: (5e-3, 90.0, 45.0, 2.0, True)},
                 implicit={1e-3: (5e-4, 3.0, 8.0, 2.1, True), 1e-2: (6e-3, 1.0, 2.0, 2.5, False)})
    t = implicit_targets(rows).set_index("target")
    flat_rate = t.loc[[i for i in t.index if i.startswith("switching_rate")][0]]
    assert not flat_rate["met"] and flat_rate["worst"] == pytest.approx(4.0)
    flat_tv = t.loc[[i for i in t.index if i.startswith("omega_tv_rate")][0]]
    assert not flat_tv["met"] and flat_tv["worst"] == pytest.approx(3.0)
    late = t.loc[[i for i in t.index if i.startswith("late")][0]]
    assert not late["met"] and late["worst"] == pytest.approx(1.2) and "h 0.01 s" in late["where"]
    conv = t.loc[[i for i in t.index if i.startswith("convergence")][0]]
    assert not conv["met"] and conv["worst"] == pytest.approx(0.25)
    in_S = t.loc[[i for i in t.index if i.startswith("stays in S")][0]]
    assert not in_S["met"] and in_S["worst"] == 1
    side = law_comparison(rows).set_index(["law", "h"])
    assert not side.loc[("implicit", 1e-2), "in_S_always"]
    assert math.isclose(side.loc[("sign", 1e-3), "omega_tv_rate"], 900.0)
