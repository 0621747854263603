"""The boundary layer designed from the vehicle (ism_controller.vehicle_layer, cosim.experiments.layer_check,
``ism-cosim design --tau-omega T --delay-omega D --h H``, the scenario's [vehicle] keys;
docs/chattering.md, "The boundary layer designed from the vehicle")."""
from __future__ import annotations

import json
import math

import pytest

from cosim.cli import main
from cosim.experiments.scenario import Scenario, check_scenario, scenario_from_document, scenario_toml
from ism_controller.boundary_layer import layer_bound
from ism_controller.chattering_prediction import LAYER_TOLERANCE, predict_layer_cycle
from ism_controller.design import DesignParameters, suggest_design
from ism_controller.boundary_layer import phi_within_conditions
from ism_controller.vehicle_layer import recommend_phi

PAPER = DesignParameters()
#: three vehicles: the paper's, the project's other one (tests/cosim/test_scenario.py) and a small
#: robot, each with a lag and/or a delay of its own
VEHICLES = {
    "paper": (PAPER, 0.03, 0.01),
    "R1.5-v2": (suggest_design(1.5, 2.0, 0.2, 0.05).design, 0.05, 0.0),
    "R0.3-v0.5": (suggest_design(0.3, 0.5, 0.1, 0.1).design, 0.02, 0.01),
}


def _recommend(design, tau, delay, h=1e-3, ordering="gauss-seidel", radii=(math.inf,)):
    return recommend_phi(design, v=design.v, R=design.R, tau_omega=tau, delay_omega=delay, h=h,
                         ordering=ordering, radii=radii)


def test_phi_rate_meets_the_target_with_both_tolerances_against_it():
    rec = _recommend(PAPER, 0.03, 0.01)
    s = rec.sign_law
    assert rec.phi == max(rec.phi_edge, rec.phi_rate) == rec.phi_rate
    assert (rec.layer.switching_rate * (1 + LAYER_TOLERANCE) * 10
            == pytest.approx(s.switching_rate * (1 - s.tolerance), rel=1e-6))
    # phi_edge: the predicted sigma oscillation just reaches the layer's edge there, under the
    # worst constant disturbance d1 = +d1_bar, d2 = -d2_bar
    edge = predict_layer_cycle(PAPER, v=0.8, R=0.8, tau_omega=0.03, delay_omega=0.01, h=1e-3,
                               ordering="gauss-seidel", phi=rec.phi_edge, d1=0.1, d2=-0.1)
    assert edge.sigma_peak == pytest.approx(rec.phi_edge, rel=1e-6)
    # at phi_edge omega keeps changing sign about as often as with the sign law
    assert 0.5 < edge.switching_rate / s.switching_rate < 2


def test_phi_within_conditions_is_the_edge_of_A1_and_A2():
    for radii in ([math.inf], [2.0, math.inf]):
        top = phi_within_conditions(PAPER, radii)
        assert layer_bound(PAPER, top, radii=radii).holds
        assert not layer_bound(PAPER, top * 1.001, radii=radii).holds
    assert math.isnan(phi_within_conditions(PAPER, [1.2]))  # an arc no phi can qualify


def test_recommendation_outside_the_conditions_says_so():
    rec = _recommend(PAPER, 0.03, 0.01, radii=[2.0, math.inf])  # the paper path's 2 m arcs
    assert not rec.within_conditions
    assert any("outside the bound's conditions" in n for n in rec.notes)
    assert any(f"{rec.phi_conditions_max:.4g}" in n for n in rec.notes)
    assert _recommend(PAPER, 0.03, 0.01).within_conditions  # on a line they are met


def test_no_recommendation_without_chattering():
    assert _recommend(PAPER, 0.0, 0.0, h=0.0) is None


def test_design_prints_the_recommendation(capsys):
    assert main(["design", "--tau-omega", "0.03", "--delay-omega", "0.01", "--no-measure"]) == 0
    out = capsys.readouterr().out
    rec = _recommend(PAPER, 0.03, 0.01, radii=[2.0, 4.0, 2.0])  # the paper path's segments
    assert f"recommended phi = {rec.phi:.4g}" in out
    assert "outside the bound's conditions" in out and "VIOLATED" in out
    assert "measured on the FMUs" not in out
    assert main(["design"]) == 0
    assert "boundary layer from the vehicle" not in capsys.readouterr().out


def test_design_json_has_the_recommendation(capsys):
    assert main(["design", "--h", "2e-3", "--ordering", "jacobi", "--tau-omega", "0.05",
                 "--path-radius", "none", "--no-measure", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    rec = _recommend(PAPER, 0.05, 0.0, h=2e-3, ordering="jacobi")
    got = report["vehicle_layer"]
    assert got["phi"] == pytest.approx(rec.phi, rel=1e-12)
    assert got["sign_law"]["switching_rate"] == pytest.approx(rec.sign_law.switching_rate,
                                                              rel=1e-12)
    assert got["within_conditions"] is True and got["measured"] is None


def test_vehicle_keys_of_the_scenario():
    s = scenario_from_document({"vehicle": {"tau_omega": 0.03, "delay_omega": 0.01}})
    assert (s.tau_omega, s.delay_omega) == (0.03, 0.01)
    assert "tau_omega = 0.03" in scenario_toml(s) and "delay_omega = 0.01" in scenario_toml(s)
    assert scenario_from_document({"vehicle": {"tau_omega": 0.03}}).plant_overrides() == {
        "tau_omega": 0.03}
    assert Scenario().plant_overrides() == {}  # none set on a vehicle without them
    problems = check_scenario(Scenario(tau_omega=-0.1, delay_omega=math.nan))
    assert any(p.startswith("vehicle.tau_omega: must be a finite number >= 0") for p in problems)
    assert any(p.startswith("vehicle.delay_omega: must be a finite number >= 0")
               for p in problems)
    assert sum("tau_omega" in p for p in problems) == 1  # once, not again by the FMU's range


def _check_on_fmus(fmu_dir, design, tau, delay, h, ordering):
    from dataclasses import replace

    from cosim.experiments.layer_check import check_layer

    rec = _recommend(design, tau, delay, h=h, ordering=ordering)
    s = replace(Scenario(), R=design.R, v=design.v, d1_bar=design.d1_bar, d2_bar=design.d2_bar,
                p=design.p, q=design.q, y_R_d=design.y_R_d, tau_omega=tau, delay_omega=delay,
                h=h, ordering=ordering)
    return rec, check_layer(s, rec, fmu_dir)


@pytest.mark.parametrize("h, ordering", [(1e-3, "gauss-seidel"), (2e-3, "jacobi")])
@pytest.mark.parametrize("actuator", ["own", "lag and delay"])
@pytest.mark.parametrize("name", sorted(VEHICLES))
def test_recommended_phi_cuts_the_switching_tenfold_within_the_bound(fmu_dir, name, actuator,
                                                                     h, ordering):
    design, tau, delay = VEHICLES[name]
    if actuator != "own":
        tau, delay = 0.01, 0.02
    rec, check = _check_on_fmus(fmu_dir, design, tau, delay, h, ordering)
    assert rec.within_conditions  # on a line (A1) and (A2) hold at every point of this grid
    assert check.reduction >= 10.0, (check.sign_law, check.layer)
    assert check.within_bound is True
    bound = layer_bound(design, rec.phi, radii=[math.inf])
    assert bound.y_tilde_min <= check.y_tilde_min and check.y_tilde_max <= bound.y_tilde_max
    assert check.sigma_max <= rec.phi  # the layer holds: omega never reaches +-v/R
    assert -rec.phi <= check.sigma_min


def test_a_phi_outside_the_conditions_still_cuts_the_switching_but_has_no_bound(fmu_dir):
    design = VEHICLES["R0.3-v0.5"][0]
    rec, check = _check_on_fmus(fmu_dir, design, 0.05, 0.01, 1e-3, "gauss-seidel")
    assert not rec.bound.a1 and math.isnan(rec.bound.y_tilde_max)  # (A1): phi above q - p
    assert check.reduction >= 10.0 and check.within_bound is None


def test_design_measures_the_recommendation_on_the_fmus(fmu_dir, capsys):
    args = ["design", "--fmu-dir", str(fmu_dir), "--tau-omega", "0.03", "--delay-omega", "0.01",
            "--path-radius", "none"]
    assert main(args + ["--json"]) == 0
    measured = json.loads(capsys.readouterr().out)["vehicle_layer"]["measured"]
    assert measured["reduction"] >= 10.0 and measured["within_bound"] is True
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "measured on the FMUs" in out and "inside the bound on a line" in out
    assert f"({measured['reduction']:.3g} times less)" in out


def test_run_with_a_lag_prints_the_predicted_cycle_beside_the_measured(fmu_dir, tmp_path, capsys):
    line = json.dumps({"start": [0, 0, 0], "segments": [{"line": 30}]})
    assert main(["run", "--fmu-dir", str(fmu_dir), "--tau-omega", "0.03", "--path", line,
                 "--disturbance", "none", "--y-tilde0", "0.01", "--theta-tilde0-deg", "0",
                 "--t-end", "10", "--no-plot", "--out", str(tmp_path / "r")]) == 0
    out = " ".join(capsys.readouterr().out.split())
    p = _recommend(PAPER, 0.03, 0.0).sign_law
    assert f"switching rate {p.switching_rate:.4g}/s" in out and "measured here" in out
    assert "tau_omega = 0.03" in (tmp_path / "r" / "scenario.toml").read_text()


def test_studies_refuse_a_lag_they_do_not_model(capsys, tmp_path):
    """The co-simulation error study (whose reference models no lag) and the Monte-Carlo study
    (Theorems 1-2) refuse a lag; the step-size and chattering studies run it."""
    lagged = tmp_path / "lagged.toml"
    lagged.write_text("[vehicle]\ntau_omega = 0.03\n")
    assert main(["study", "cosim-error", "--scenario", str(lagged), "--out", str(tmp_path / "ce")]) == 2
    assert "vehicle.tau_omega: the continuous-time reference of the study models no actuator lag" \
        in capsys.readouterr().err
    assert main(["study", "monte-carlo", "--scenario", str(lagged), "--out", str(tmp_path / "mc")]) == 2
    assert "vehicle.tau_omega: the Monte-Carlo study verifies Theorems 1-2" in capsys.readouterr().err
    assert not (tmp_path / "ce").exists() and not (tmp_path / "mc").exists()
