"""A car-like vehicle in the scenario file ([vehicle] model = "bicycle" | "single_track") and the
car-robustness study: what the scenario check refuses, the plant parameters a car takes, one
closed loop on each car plant, and the study's table, figure and report on a small grid."""
from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import pytest

from conftest import ROOT, fmu_path
from cosim.engine.master import run_closed_loop
from cosim.experiments.scenario import Scenario, check_scenario, scenario_from_document
from cosim.experiments.metrics import summarize
from cosim.studies import car_robustness

CAR = {"vehicle": {"model": "single_track", "parameter_set": "f1tenth", "R": 1.0, "v": 2.0,
                   "tau_delta": 0.05, "mu": 0.8},
       "path": {"name": "straight"}, "initial": {"y_tilde0": -0.3, "theta_tilde0_deg": 10.0},
       "disturbance": {"profile": "none"}, "cosim": {"h": 0.002, "t_end": 4.0}}


def test_a_car_scenario_sets_the_car_plant_and_its_chain():
    s = scenario_from_document(CAR)
    assert s.plant_model == "SingleTrackPlant"
    params = s.plant_parameters(-0.3, 10.0)
    assert "R" not in params  # a car's smallest radius is its steering's
    assert params["tau_delta"] == 0.05 and params["mu"] == 0.8
    assert params["delta_rate_max"] == 3.2  # the set's rate limit comes with the lag
    assert params["v_max"] == 2.0 and params["lf"] == 0.15875
    assert check_scenario(s) == []


@pytest.mark.parametrize("change,message", [
    ({"tau_omega": 0.1}, "vehicle.tau_omega: the single_track vehicle has a steering lag"),
    ({"R": 0.5}, "vehicle.R: steering reach"),
    ({"parameter_set": "tractor"}, "vehicle.parameter_set: 'tractor' is not one of"),
    ({"vehicle_model": "tank"}, "vehicle.model: 'tank' is not one of"),
])
def test_the_check_names_what_a_car_cannot_do(change, message):
    s = replace(scenario_from_document(CAR), **change)
    assert any(p.startswith(message) for p in check_scenario(s)), check_scenario(s)


def test_the_dubins_vehicle_refuses_the_car_keys():
    s = replace(Scenario(), tau_delta=0.1)
    assert "vehicle.tau_delta: only a car-like vehicle" in " ".join(check_scenario(s))


@pytest.mark.parametrize("model", ["bicycle", "single_track"])
def test_the_ism_drives_each_car_plant_unchanged(fmu_dir, model):
    s = replace(scenario_from_document(CAR), vehicle_model=model, tau_delta=0.0, mu=None)
    result = run_closed_loop(fmu_path(fmu_dir, "IsmController", 2),
                             fmu_path(fmu_dir, s.plant_model, 2), h=s.h, t_end=s.stop_time(),
                             controller_params=s.controller_parameters(),
                             plant_params=s.plant_parameters(-0.3, 10.0))
    m = summarize(result)
    assert m["in_S_always"] and m["y_tilde_bound"] < 0.01  # converged onto the line


def test_the_study_marks_prediction_and_measurement(tmp_path, monkeypatch, fmu_dir):
    monkeypatch.setattr(car_robustness, "AXES", {"delay_delta": ("delay_delta", (0.0, 0.4))})
    rows = car_robustness.run_study(["f1tenth_bicycle"], fmu_dir=fmu_dir, h=4e-3)
    assert [r["predicted"] for r in rows] == [True, False]  # a dead time is not a bounded d2
    assert rows[0]["in_S_always"] and rows[0]["y_tilde_bound"] < 1e-3
    assert rows[1]["y_tilde_bound"] > 100 * rows[0]["y_tilde_bound"]
    text = car_robustness.report_text(rows)
    assert "the prediction first breaks at delay_delta = 0.4 (fast steering)" in text
    png = car_robustness.plot_study(rows, tmp_path / "f.png")
    assert png.stat().st_size > 10_000


def test_the_study_command_refuses_to_overwrite(tmp_path):
    (tmp_path / "results.csv").write_text("earlier\n")
    out = subprocess.run([sys.executable, "-m", "cosim", "study", "car-robustness", "--out",
                          str(tmp_path)], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 2 and "--force overwrites them" in out.stderr
    assert (tmp_path / "results.csv").read_text() == "earlier\n"
