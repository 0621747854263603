"""The boundary layer's ultimate bound (docs/boundary-layer-bound.md): its conditions for a
design, the adversarial disturbance profiles of the plant, the bound against adversarial runs
through the FMUs, and the false candidate against its counterexample."""
from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from conftest import FMI_VERSIONS, fmu_path
from cosim.cli import main
from cosim.engine.fmus import Fmu, FmuError
from cosim.engine.master import run_closed_loop
from cosim.experiments.metrics import late_window_maxima
from cosim.experiments.scenarios import controller_parameters, initial_pose, plant_parameters, resolve_path
from ism_controller.boundary_layer import R_gamma, layer_bound
from ism_controller.design import DesignParameters, R_low, p_min
from ism_controller.sampling import layer_loop, limit_cycle

PAPER = DesignParameters()
LINE = '{"start": [0, 0, 0], "segments": [{"line": 400}]}'
# two half circles: a closed path of one full-circle segment loses its nearest point after the
# first lap (the projection stays at s = 0)
CIRCLE4 = '{"start": [0, 0, 0], "segments": [{"arc": [4, 180]}, {"arc": [4, 180]}], "closed": true}'
PHI = 0.05
H = 1e-3


def omega_n(design: DesignParameters, phi: float) -> float:
    """The layer's natural frequency on a line, (v/R) sqrt((1 - q)/phi) [rad/s]."""
    return (design.v / design.R) * math.sqrt((1.0 - design.q) / phi)


# --- the conditions ---------------------------------------------------------------------------
def test_paper_arcs_qualify_below_the_phi_where_R_gamma_reaches_2_m():
    """R_gamma is affine in phi (Y0 = R phi/(1-q)); the paper's 2 m arcs break (A2) exactly
    where it crosses 2 m, and only the arcs (segments 0 and 2), never the line (segment 1)."""
    d = PAPER
    beta = (1 + d.d1_bar) / (1 - d.d2_bar)
    slope, intercept = d.R / (1 - d.q), d.R / (1 / beta - (1 - d.q))
    phi_star = (2.0 - intercept) / slope
    assert 0.02 < phi_star < 0.021
    path = resolve_path("paper", d)
    below, above = layer_bound(d, phi_star * (1 - 1e-6), path), layer_bound(d, phi_star * (1 + 1e-6), path)
    assert below.holds and below.a2 and not above.a2 and above.a1
    assert [s.index for s in above.breaking] == [0, 2]
    assert R_gamma(d, phi_star) == pytest.approx(2.0, rel=1e-12)
    # what needs (A2) is withdrawn, what does not is kept (the open regime)
    assert math.isnan(above.sigma_max) and math.isnan(above.y_tilde_min)
    assert math.isnan(above.theta_tilde_max)
    assert above.sigma_min == pytest.approx(-beta * (1 - d.q) * above.phi, rel=1e-12)
    assert above.y_tilde_max == pytest.approx(d.R * beta * above.phi, rel=1e-12)


def test_bounds_on_a_line_and_their_order():
    d = PAPER
    b = layer_bound(d, PHI)
    beta = (1 + d.d1_bar) / (1 - d.d2_bar)
    assert b.holds and b.gamma == pytest.approx(beta * (1 - d.q), rel=1e-12)
    # on a line the lateral bounds are symmetric (gamma/(1-q) = beta) and inside Y0
    assert b.y_tilde_min == pytest.approx(-b.y_tilde_max, rel=1e-12)
    assert b.y_tilde_max < b.Y0
    assert 1 - math.cos(b.theta_tilde_max) == pytest.approx(b.gamma * PHI, rel=1e-12)
    # it does not shrink with the disturbance bounds: at d = 0 it is R phi
    b0 = layer_bound(replace(d, d1_bar=0.0, d2_bar=0.0, p=0.0, q=0.5), PHI)
    assert b0.y_tilde_max == pytest.approx(d.R * PHI, rel=1e-12)


def test_A1_needs_both_ends_and_q_above_p():
    pm = p_min(0.1, 0.1)
    d = DesignParameters(p=pm, q=0.8)           # 1 - q = 0.2 < q - p = 0.618
    radii = [R_low(d.R, d.p, d.y_R_d)]
    assert layer_bound(d, 0.19, radii=radii).a1
    out = layer_bound(d, 0.25, radii=radii)     # meets q - p, not 1 - q
    assert not out.a1 and any("(A1)" in r for r in out.reasons)
    assert math.isnan(out.y_tilde_max)
    assert not layer_bound(replace(PAPER, q=PAPER.p), 1e-4).a1    # q = p leaves no layer
    with pytest.raises(ValueError, match="phi > 0"):
        layer_bound(PAPER, 0.0)


def test_design_command_prints_the_bound_and_the_json_report(capsys):
    assert main(["design", "--phi", "0.05"]) == 0
    text = capsys.readouterr().out
    assert "(A2) gamma < 1 on every segment" in text and "VIOLATED on segment(s) 0" in text
    assert main(["design", "--phi", "0.05", "--path", "straight", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    bl = rep["boundary_layer"]
    assert bl["holds"] and bl["segments"][0]["radius"] == "inf"
    assert bl["y_tilde_max"] == pytest.approx(layer_bound(PAPER, 0.05).y_tilde_max, rel=1e-15)
    assert rep["theorems_1_2"]["q_range_corrected"][0] == PAPER.p
    assert rep["eq10"]["ok"] and rep["eq10"]["path_min_radius"] == "inf"
    assert main(["design", "--json", "--q", "0.1"]) == 1
    bad = json.loads(capsys.readouterr().out)
    assert not bad["theorems_1_2"]["ok"] and bad["boundary_layer"] is None


# --- the plant's adversarial profiles ---------------------------------------------------------
@pytest.mark.parametrize("version", FMI_VERSIONS)
def test_input_profile_applies_the_clamped_request_and_says_so(fmu_dir, version):
    with Fmu(fmu_path(fmu_dir, "DubinsPlant", version)) as fmu:
        fmu.setup()
        fmu.set(disturbance="input", d1_bar=0.1, d2_bar=-0.2, x0=0.0, y0=0.0, theta0=0.0)
        fmu.exit_init()
        for d_in, applied, clamped in (((0.05, -0.15), (0.05, -0.15), False),
                                       ((0.5, 0.1), (0.1, 0.1), True),
                                       ((-0.05, -7.0), (-0.05, -0.2), True)):
            fmu.set(d1_in=d_in[0], d2_in=d_in[1], omega=0.0, v=0.8)
            got = fmu.get(["d1", "d2", "d_clamped"])
            assert (got["d1"], got["d2"], got["d_clamped"]) == (*applied, clamped)
        x0 = fmu.get("x")
        fmu.do_step(0.0, 0.5)  # (1 + d1) v over the step, d1 = -0.05 held
        assert fmu.get("x") - x0 == pytest.approx(0.95 * 0.8 * 0.5, rel=1e-12)
        with pytest.raises(FmuError):
            fmu.set(d1_in=math.nan)  # refused with an error status, not applied
        assert fmu.log and any("d1_in" in str(m) for m in fmu.log)


@pytest.mark.parametrize("kind", ["sine", "telegraph", "antiphase_square"])
def test_the_other_profiles_do_not_read_the_new_inputs(fmu_dir, kind):
    """A C-against-C contract: d1_in, d2_in change nothing outside the input profile."""
    def run(d_in):
        with Fmu(fmu_path(fmu_dir, "DubinsPlant", 2)) as fmu:
            fmu.setup()
            fmu.set(disturbance=kind, d1_freq=1.3, d2_freq=0.4, seed=3)
            fmu.exit_init()
            out = []
            for k in range(200):
                fmu.set(omega=0.5, v=0.8, d1_in=d_in, d2_in=-d_in)
                out.append(tuple(fmu.get(["x", "y", "theta", "d1", "d2", "d_clamped"]).values()))
                fmu.do_step(k * 0.01, 0.01)
            return out

    assert run(0.0) == run(5.0)


# --- the bound against adversarial runs through the FMUs -------------------------------------
def _run(fmu_dir, path, kind, d1_freq, t_end, version=2, y_tilde0=0.1):
    d = PAPER
    pose = initial_pose(y_tilde0, 0.0, path, design=d)
    return run_closed_loop(
        fmu_path(fmu_dir, "IsmController", version), fmu_path(fmu_dir, "DubinsPlant", version),
        h=H, t_end=t_end, controller_params=controller_parameters(d, PHI, path),
        plant_params=plant_parameters(pose, d, kind, 5, d1_freq=d1_freq, d2_freq=d1_freq))


def _assert_inside(bound, t, y, theta, sigma, t_late):
    m = t >= t_late
    assert bound.y_tilde_min <= y[m].min() and y[m].max() <= bound.y_tilde_max
    assert bound.sigma_min <= sigma[m].min() and sigma[m].max() <= bound.sigma_max
    assert np.max(1 - np.cos(theta[m])) <= bound.gamma * bound.phi
    # and the invariant set K of a path with joints, at every sample after the transient
    assert np.all(np.abs(y[m]) <= bound.Y0) and np.all(np.abs(sigma[m]) <= bound.phi)


ADVERSARIAL = [(LINE, "antiphase_sine", 1), (LINE, "antiphase_sine", 2),
               (LINE, "antiphase_square", 2), (LINE, "telegraph", 2),
               (CIRCLE4, "antiphase_sine", 2), (CIRCLE4, "antiphase_square", 2),
               (CIRCLE4, "constant", 0)]


@pytest.mark.parametrize("path,kind,k", ADVERSARIAL)
def test_no_adversarial_run_exceeds_the_bound(fmu_dir, path, kind, k):
    """The bound is for the continuous-time loop; at h = 1 ms the FMUs stay below half of it on
    these runs (docs/boundary-layer-bound.md, "Numerical checks"), far more than the O(h)
    difference, so it is asserted with no tolerance. 'constant' is the worst constant case."""
    f = k * omega_n(PAPER, PHI) / (2 * math.pi) if k else 0.5
    res = _run(fmu_dir, path, kind, f, 120.0)
    bound = layer_bound(PAPER, PHI, resolve_path(path, PAPER))
    assert bound.holds
    t = res["time"]
    assert t[-1] == pytest.approx(120.0)
    _assert_inside(bound, t, res["controller.y_tilde"], res["controller.theta_tilde"],
                   res["controller.sigma"], 60.0)


def test_a_state_feedback_adversary_through_the_input_profile_stays_inside(fmu_dir):
    """The master picks d1, d2 at (twice) the bounds each step to pump the layer: the speed up
    while the error grows (y_tilde theta_tilde > 0), the turn rate up while omega turns the
    heading away from the path; the plant clamps the request to the bounds and says so."""
    d, path, t_end = PAPER, LINE, 40.0
    c, p = Fmu(fmu_path(fmu_dir, "IsmController", 2)), Fmu(fmu_path(fmu_dir, "DubinsPlant", 2))
    try:
        c.setup()
        p.setup()
        c.set(**controller_parameters(d, PHI, path))
        p.set(**plant_parameters(initial_pose(0.1, 0.0, path, design=d), d, "input", 0))
        c.exit_init()
        p.exit_init()
        rows = []
        for k in range(int(round(t_end / H))):
            c.set(**p.get(["x", "y", "theta"]))
            o = c.get(["omega", "v_cmd", "y_tilde", "theta_tilde", "sigma"])
            push = 1.0 if o["y_tilde"] * o["theta_tilde"] > 0 else -1.0
            turn = 1.0 if o["omega"] * o["theta_tilde"] > 0 else -1.0
            p.set(omega=o["omega"], v=o["v_cmd"], d1_in=2 * d.d1_bar * push,
                  d2_in=2 * d.d2_bar * turn)
            applied = p.get(["d1", "d2", "d_clamped"])
            assert applied == {"d1": d.d1_bar * push, "d2": d.d2_bar * turn, "d_clamped": True}
            rows.append((k * H, o["y_tilde"], o["theta_tilde"], o["sigma"]))
            p.do_step(k * H, H)
            c.do_step(k * H, H)
    finally:
        c.close()
        p.close()
    t, y, th, sig = np.array(rows).T
    bound = layer_bound(d, PHI, resolve_path(path, d))
    _assert_inside(bound, t, y, th, sig, 20.0)
    # the adversary does pump: far above the sampled limit cycle the layer would settle to
    cycle = limit_cycle(layer_loop(PHI, d, math.inf, d.d1_bar, -d.d2_bar), H, "gauss-seidel")
    assert np.abs(y[t >= 20.0]).max() > 10 * cycle.y_amplitude


# --- the false candidate ------------------------------------------------------------------
def test_the_documented_counterexample_command_reproduces_it(fmu_dir, capsys):
    """The command of docs/boundary-layer-bound.md, "A false candidate": its y_tilde_bound (the last
    half of the run, [100, 200] s) is far above the candidate of a straight line."""
    args = ["run", "--fmu-dir", str(fmu_dir), "--path", LINE, "--phi", "0.05",
            "--disturbance", "antiphase_sine", "--d1-freq", "0.9115", "--y-tilde0", "0.1",
            "--theta-tilde0-deg", "0", "--t-end", "200"]
    assert main(args) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if "y_tilde_bound" in x)
    cycle = limit_cycle(layer_loop(PHI, PAPER, math.inf, PAPER.d1_bar, -PAPER.d2_bar), H,
                        "gauss-seidel")
    assert float(line.split()[-1]) > 50 * cycle.y_amplitude
    assert main(["design", "--suggest", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["theorems_1_2"]["ok"]


def test_the_counterexample_exceeds_the_false_candidate(fmu_dir):
    """On a straight line the false candidate was the sampled limit cycle alone (no arc
    offset, no curvature jump). d2 in antiphase to d1 at twice the layer's natural frequency
    keeps an oscillation over 50 times larger in every late window (stationary, not a decaying
    transient), and still inside the proved bound."""
    f = 2 * omega_n(PAPER, PHI) / (2 * math.pi)
    res = _run(fmu_dir, LINE, "antiphase_sine", f, 150.0)
    cycle = limit_cycle(layer_loop(PHI, PAPER, math.inf, PAPER.d1_bar, -PAPER.d2_bar), H,
                        "gauss-seidel")
    late = late_window_maxima(res["time"], res["controller.y_tilde"])
    assert min(late) > 50 * cycle.y_amplitude
    assert max(late) < 1.05 * min(late)   # stationary: equal maxima, to 5 %
    assert max(late) < layer_bound(PAPER, PHI).y_tilde_max
