"""The chattering check of one co-simulation result (cosim.experiments.chattering) and `ism-cosim run`."""
from __future__ import annotations

import math

import pytest

from conftest import fmu_path
from cosim.experiments.chattering import assess, predicted_onset, verdict
from cosim.cli import main
from cosim.experiments.scenarios import PAPER_INITIAL_ERRORS, run_scenario


def _run(fmu_dir, h, phi, ordering="gauss-seidel"):
    return run_scenario(fmu_path(fmu_dir, "IsmController", 2), fmu_path(fmu_dir, "DubinsPlant", 2),
                        *PAPER_INITIAL_ERRORS[0], h=h, phi=phi, ordering=ordering)


def test_sign_law_chatters_at_the_sampling_rate(fmu_dir):
    metrics, v = assess(_run(fmu_dir, 2e-3, 0.0))
    assert v.code == "sampling-chattering"
    assert 0.3 < metrics["switches_per_step"] <= 0.5          # about every other step
    assert metrics["switches_per_step"] == pytest.approx(metrics["switching_rate"] * 2e-3, rel=1e-3)
    assert math.isnan(metrics["layer_exit_fraction"])
    assert "halve the heading bound" in v.text and "1/(2h) = 250/s" in v.text


def test_boundary_layer_that_holds_and_one_that_is_too_thin(fmu_dir):
    phi = 1e-3
    onset = predicted_onset(phi, "gauss-seidel")
    metrics, v = assess(_run(fmu_dir, 2e-3, phi), onset_h=onset)
    assert v.code == "layer-holds"
    assert metrics["layer_exit_fraction"] == 0 and metrics["sigma_bound"] < phi
    assert metrics["switches_per_step"] < 0.01
    assert "removed the chattering" in v.text and "below it" in v.text
    metrics, v = assess(_run(fmu_dir, 3 * onset, phi), onset_h=onset)
    assert v.code == "layer-broken"
    assert metrics["layer_exit_fraction"] > 0 and metrics["sigma_bound"] > phi
    assert "too long for phi" in v.text


def test_verdict_codes_on_synthetic_metrics():
    base = {"switching_rate": 1.0, "y_tilde_bound": 1e-3, "theta_tilde_bound": 1e-2}
    assert verdict({**base, "switches_per_step": 0.01}, 1e-2).code == "no-chattering"
    inside_fast = {**base, "switches_per_step": 0.3, "layer_exit_fraction": 0.0, "sigma_bound": 0.9e-3}
    assert verdict(inside_fast, 1e-2, 1e-3).code == "layer-oscillating"
    grazing = {**base, "switches_per_step": 0.01, "layer_exit_fraction": 0.01, "sigma_bound": 1.1e-3}
    assert verdict(grazing, 1e-2, 1e-3).code == "layer-grazed"
    assert predicted_onset(0.0, "jacobi") is None


def test_run_prints_the_verdict(fmu_dir, tmp_path, capsys):
    assert main(["run", "--fmu-dir", str(fmu_dir), "--h", "0.004", "--phi", "0", "--no-plot",
                 "--out", str(tmp_path / "run")]) == 0
    out = capsys.readouterr().out
    assert "chattering (sampling-chattering): Chattering set by the sampling rate" in out
    assert "switches_per_step" in out
