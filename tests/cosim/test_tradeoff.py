"""``ism-cosim design --tradeoff``: the laws measured on the paper's path with the vehicle's lag
and delay, the recommendation from a budget, its figure and its refusals
(cosim.experiments.tradeoff)."""
from __future__ import annotations

import json

import pytest

from cosim.cli import main
from cosim.experiments.tradeoff import LawPoint, recommend

#: the paper-path case of a lagged, delayed vehicle with no disturbance
CASE = ["design", "--tradeoff", "--tau-omega", "0.05", "--delay-omega", "0.02",
        "--disturbance", "none"]
BUDGET = 0.01  # m


def test_the_recommendation_on_the_paper_path_stays_within_the_budget(fmu_dir, tmp_path, capsys):
    out = tmp_path / "tradeoff"
    # the layer at the two phi: phi_edge and the sign-change-ratio recommendation
    status = main([*CASE, "--max-y-tilde", str(BUDGET), "--tradeoff-phi", "0.0111,0.385",
                   "--fmu-dir", str(fmu_dir), "--out", str(out)])
    text = capsys.readouterr().out
    report = json.loads((out / "tradeoff.json").read_text())
    assert (out / "tradeoff.png").stat().st_size > 10_000
    points = {(p["law"], p["phi"]): p for p in report["points"]}
    assert set(points) == {("sign", 0.0), ("implicit", 0.0), ("layer", 0.0111), ("layer", 0.385)}
    assert all(not p["error"] for p in points.values())
    sign, wide = points[("sign", 0.0)], points[("layer", 0.385)]
    rec = report["recommended"]
    # the wide layer is the failure on this path (|y_tilde| tens of cm, the sign law's about
    # a centimetre): the budget must rule it out
    assert wide["y_tilde_late"] > 20 * sign["y_tilde_late"]
    assert rec["y_tilde_late"] <= sign["y_tilde_late"] + BUDGET
    assert rec["y_tilde_late_arcs"] <= sign["y_tilde_late_arcs"] + BUDGET
    assert (status == 0) == report["met"]
    # the recommendation is the least total variation of omega within the budget
    within = [p for p in points.values() if max(p["y_tilde_late"], p["y_tilde_late_arcs"]) <= BUDGET]
    if within:
        assert rec["omega_tv_rate"] == min(p["omega_tv_rate"] for p in within)
    assert "assumptions:" in text and "tau_omega = 0.05 s, delay_omega = 0.02 s" in text
    # the files are not overwritten without --force
    assert main([*CASE, "--max-y-tilde", str(BUDGET), "--fmu-dir", str(fmu_dir),
                 "--out", str(out)]) == 2
    assert "--force replaces it" in capsys.readouterr().err


def _point(law, phi, y, tv):
    return LawPoint(law, phi, y, y, 0.0, tv, tv / 2, 1.0, True)


def test_the_budgets_pick_from_the_front():
    pts = [_point("sign", 0.0, 0.010, 10.0), _point("implicit", 0.0, 0.009, 4.0),
           _point("layer", 0.01, 0.020, 1.0), _point("layer", 0.4, 0.4, 0.1)]
    assert recommend(pts, max_y_tilde=0.015)[0].law == "implicit"
    assert recommend(pts, max_y_tilde=0.05)[0].phi == 0.01
    assert recommend(pts, max_omega_tv=5.0)[0].law == "implicit"
    assert recommend(pts, max_omega_tv=0.5)[0].phi == 0.4
    rec, met, _ = recommend(pts, max_y_tilde=0.001)
    assert not met and rec.law == "implicit"  # the closest when nothing meets it
    with pytest.raises(ValueError, match="exactly one budget"):
        recommend(pts)
    with pytest.raises(ValueError, match="exactly one budget"):
        recommend(pts, max_y_tilde=0.01, max_omega_tv=1.0)
