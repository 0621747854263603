"""The limit cycle of the sign law with actuator lag, delay and sampling
(ism_controller.chattering_prediction, docs/chattering.md): the shared measurement, the exact
cycle against its closed form, its scaling and an independent event-driven integration, the
sampled prediction and the in-layer cycle against a time-stepping reference of the sampled loop."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cosim.experiments.chattering import measure_limit_cycle
from ism_controller.chattering_prediction import (ORDERINGS, predict_layer_cycle, predict_limit_cycle,
                                                  predict_limit_cycle_df, relay_cycle)
from ism_controller.design import DesignParameters, suggest_design

PAPER = DesignParameters()
#: the project's non-paper vehicle (tests/cosim/test_scenario.py), with Remark 1's design for it
VEHICLE = suggest_design(1.5, 2.0, 0.2, 0.05).design

_X, _W = np.polynomial.legendre.leggauss(6)


def sampled_loop(tau, delay, h, ordering, phi=0.0, *, v, R, q, t_end, y0=0.0):
    """The sampled loop of docs/chattering.md, "Setting", stepped one communication step at a
    time for arrays of (tau, delay, phi): u_k = M sign(sigma) (M sat(sigma/phi) for phi > 0)
    from the sample at t_k (Gauss-Seidel) or t_k-1 (Jacobi), in force over
    [t_k + delay, t_k+1 + delay) (0 before the first); each piece between two input changes is
    integrated exactly: the lag and theta in closed form, y by 6-point Gauss-Legendre (exact to
    rounding for steps of a few ms).  Returns t, theta, y, sigma, u as (steps, points) arrays."""
    tau, delay, phi = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, float))
                                            for a in (tau, delay, phi)))
    P, M, n = tau.size, v / R, int(round(t_end / h))
    lag = tau > 0
    tau_ = np.where(lag, tau, 1.0)[:, None]
    m = np.floor(delay / h + 1e-9).astype(int)
    r = np.clip(delay - m * h, 0.0, None)
    depth = int(m.max()) + 2
    ring, cols = np.zeros((depth, P)), np.arange(P)
    y, th, w = np.full(P, float(y0)), np.zeros(P), np.zeros(P)
    rec = np.empty((5, n, P))

    def sig(y, th):
        return -(1 - q) * y / R - np.sign(th) * (1 - np.cos(th))

    def piece(y, th, w, u, dt):
        s = 0.5 * dt[:, None] * (_X[None, :] + 1.0)
        gap = (w - u)[:, None]
        ths = th[:, None] + u[:, None] * s + np.where(lag[:, None], gap * tau_ * -np.expm1(-s / tau_), 0.0)
        d = dt[:, None]
        th1 = th + u * dt + np.where(lag, (gap * tau_ * -np.expm1(-d / tau_))[:, 0], 0.0)
        w1 = np.where(lag, u + (gap * np.exp(-d / tau_))[:, 0], u)
        return y + v * 0.5 * dt * (np.sin(ths) @ _W), th1, w1

    prev = sig(y, th)
    for k in range(n):
        s = sig(y, th)
        sk, prev = (s if ordering == "gauss-seidel" else prev), s
        u = np.where(phi > 0, M * np.clip(sk / np.where(phi > 0, phi, 1.0), -1, 1), M * np.sign(sk))
        ring[k % depth] = u
        rec[:, k] = np.stack([np.full(P, k * h), th, y, s, u])
        old = np.where(k - m - 1 >= 0, ring[(k - m - 1) % depth, cols], 0.0)
        new = np.where(k - m >= 0, ring[(k - m) % depth, cols], 0.0)
        y, th, w = piece(y, th, w, old, r)
        y, th, w = piece(y, th, w, new, h - r)
    return rec


def continuous_loop(tau, delay, *, v, R, q, t_end, y0=0.01, dt_out=1e-4):
    """The continuous-time relay loop (h = 0) by event location: scipy's DOP853 stops at each
    zero of sigma, the relay flips there and the lag's input flips delay later.  Independent
    of the periodic solution: nothing of (C1)-(C4) is used.  Resampled at dt_out."""
    M, k = v / R, (1 - q) / R

    def sigma(x):
        return -k * x[0] - math.copysign(1.0, x[1]) * (1 - math.cos(x[1])) if x[1] else -k * x[0]

    def rhs(t, x, u):
        turn = x[2] if tau > 0 else u
        return [v * math.sin(x[1]), turn, (u - x[2]) / tau if tau > 0 else 0.0]

    x = np.array([y0, 0.0, 0.0])
    relay = math.copysign(1.0, sigma(x))
    pending = [(delay, relay * M)] if delay > 0 else []
    u_in = 0.0 if delay > 0 else relay * M
    t, pieces, flips = 0.0, [], []
    while t < t_end:
        t_next = min(pending[0][0] if pending else math.inf, t_end)

        def crossing(t, x, u):
            return sigma(x)
        crossing.terminal = True
        crossing.direction = -relay  # the next zero: sigma leaving the relay's sign
        sol = solve_ivp(rhs, (t, t_next), x, args=(u_in,), method="DOP853", rtol=1e-11,
                        atol=1e-13, events=crossing, dense_output=True)
        pieces.append((t, sol.t[-1], sol.sol, u_in, relay))
        t, x = sol.t[-1], sol.y[:, -1]
        if sol.status == 1:  # a zero of sigma: the relay flips
            relay = -relay
            flips.append(t)
            if delay > 0:
                pending.append((t + delay, relay * M))
            else:
                u_in = relay * M
        elif pending and t >= pending[0][0]:
            u_in = pending.pop(0)[1]
    ts = np.arange(0.0, t_end, dt_out)
    out = np.empty((4, ts.size))
    for a, b, f, _, rel in pieces:
        sel = (ts >= a) & (ts <= b)
        if sel.any():
            z = f(ts[sel])
            out[0, sel], out[1, sel] = z[1], z[0]
            out[2, sel] = -k * z[0] - np.sign(z[1]) * (1 - np.cos(z[1]))
            out[3, sel] = rel
    return ts, out, np.array(flips)


def _relative_errors(pred, meas) -> dict:
    return {f: abs(getattr(pred, f) / getattr(meas, f) - 1.0)
            for f in ("switching_rate", "amplitude_theta_tilde", "amplitude_y_tilde",
                      "amplitude_sigma")}


# --- the measurement ---------------------------------------------------------------------------
def test_measurement_of_a_square_wave_and_sines():
    # f = 2.5 Hz: 5 sign changes per second; amplitudes are half the peak-to-peak
    t = np.arange(0.0, 10.0, 1e-3)
    u = np.sign(np.sin(2 * math.pi * 2.5 * t + 0.3))
    m = measure_limit_cycle(t, 0.2 * np.sin(5 * t), 0.01 + 0.003 * np.cos(5 * t),
                            -0.5 + 1e-3 * np.sin(7 * t), u)
    assert m.switching_rate == pytest.approx(5.0, rel=1e-3)  # 1 ms samples of 0.2 s intervals
    assert m.period == pytest.approx(0.4, rel=1e-3)
    assert m.amplitude_theta_tilde == pytest.approx(0.2, rel=1e-4)
    assert m.amplitude_y_tilde == pytest.approx(0.003, rel=1e-4)
    assert m.amplitude_sigma == pytest.approx(1e-3, rel=1e-4)
    assert m.window[0] == pytest.approx(5.0, abs=1e-3)  # the last half by default


def test_orderings_are_the_masters():
    from cosim.engine.master import ORDERINGS as MASTER

    assert tuple(ORDERINGS) == tuple(MASTER)


def test_bad_input_is_refused_with_its_name():
    with pytest.raises(ValueError, match="tau_omega"):
        predict_limit_cycle(PAPER, v=0.8, R=0.8, tau_omega=-1.0, delay_omega=0.0, h=0.0,
                            ordering="gauss-seidel")
    with pytest.raises(ValueError, match="ordering"):
        predict_limit_cycle(PAPER, v=0.8, R=0.8, tau_omega=0.03, delay_omega=0.0, h=1e-3,
                            ordering="seidel")


# --- the exact cycle -------------------------------------------------------------------------
@pytest.mark.parametrize("q", [0.0, 0.59, 0.8])
def test_pure_delay_cycle_has_the_closed_form_C0(q):
    # small angles (Delta = 1e-4 s, Theta ~ 2e-4 rad): sin and cos depart from the closed form's
    # theta and theta^2/2 by a relative Theta^2/6 ~ 1e-8
    delay, M, v = 1e-4, 1.0, 0.8
    c = relay_cycle(q, v, v / M, 0.0, delay)
    T = 4 * delay * ((2 - q) + math.sqrt((2 - q) * (1 - q)))
    assert c.period == pytest.approx(T, rel=1e-7)
    assert c.theta == pytest.approx(M * T / 4, rel=1e-7)
    assert c.y == pytest.approx(v * M * T ** 2 / 32, rel=1e-6)
    assert c.sigma == pytest.approx(c.theta ** 2 / 2, rel=1e-6)


def test_cycle_scales_with_the_total_delay():
    a = relay_cycle(0.59, 0.8, 0.8, 2e-5, 1e-5)
    b = relay_cycle(0.59, 0.8, 0.8, 6e-5, 3e-5)  # everything three times longer
    assert b.period / a.period == pytest.approx(3.0, rel=1e-6)
    assert b.theta / a.theta == pytest.approx(3.0, rel=1e-6)
    assert b.y / a.y == pytest.approx(9.0, rel=1e-6)
    assert b.sigma / a.sigma == pytest.approx(9.0, rel=1e-6)


@pytest.mark.parametrize("tau, delay", [(0.03, 0.01), (0.0, 0.03), (0.1, 0.0)])
def test_exact_cycle_matches_an_event_driven_integration(tau, delay):
    p = predict_limit_cycle(PAPER, v=0.8, R=0.8, tau_omega=tau, delay_omega=delay, h=0.0,
                            ordering="gauss-seidel")
    assert p.exact and p.valid and p.method == "exact (Tsypkin)" and p.tolerance == 0.0
    t_end = 40 * p.period
    ts, (th, y, sig, u), flips = continuous_loop(tau, delay, v=0.8, R=0.8, q=0.59, t_end=t_end)
    late = flips[flips > t_end / 2]
    assert np.mean(np.diff(late)) * 2 == pytest.approx(p.period, rel=1e-6)  # event times: exact
    m = measure_limit_cycle(ts, th, y, sig, u)
    for name, err in _relative_errors(p, m).items():
        # the resampling at 0.1 ms cuts a peak by at most its change over 0.05 ms: a relative
        # 1e-3 of the heading's corner peak (tau = 0), far less for the smooth ones
        assert err < 1e-3, (name, err)


def test_describing_function_is_the_cruder_estimate():
    exact = predict_limit_cycle(PAPER, v=0.8, R=0.8, tau_omega=0.0, delay_omega=0.03, h=0.0,
                                ordering="gauss-seidel")
    df = predict_limit_cycle_df(PAPER, v=0.8, R=0.8, tau_omega=0.0, delay_omega=0.03, h=0.0,
                                ordering="gauss-seidel")
    # docs/chattering.md, "Describing function": 2 pi/(pi/2 - atan(0.41 * 3 pi^2/16)) Delta
    a = 0.41 * 3 * math.pi ** 2 / 16
    assert df.period == pytest.approx(2 * math.pi * 0.03 / (math.pi / 2 - math.atan(a)), rel=1e-9)
    assert df.period / exact.period == pytest.approx(0.785, abs=0.005)


# --- the sampled loop ------------------------------------------------------------------------
@pytest.mark.parametrize("design, ordering, h", [(PAPER, "gauss-seidel", 2e-3),
                                                 (VEHICLE, "jacobi", 2e-3)])
def test_sampled_prediction_against_the_reference_inside_its_tolerance(design, ordering, h):
    points = [(0.03, 0.01), (0.1, 0.0), (0.0, 0.03)]
    preds = [predict_limit_cycle(design, v=design.v, R=design.R, tau_omega=a, delay_omega=b,
                                 h=h, ordering=ordering) for a, b in points]
    assert all(p.valid and not p.exact for p in preds)
    t_end = 40 * max(p.period for p in preds)
    rec = sampled_loop([a for a, _ in points], [b for _, b in points], h, ordering,
                       v=design.v, R=design.R, q=design.q, t_end=t_end, y0=0.01)
    for i, p in enumerate(preds):
        m = measure_limit_cycle(*(rec[j][:, i] for j in range(5)))
        assert p.period_range[0] <= m.period <= p.period_range[1], (points[i], m.period)
        errs = _relative_errors(p, m)
        assert max(errs.values()) <= p.tolerance, (points[i], errs, p.tolerance)


def test_sampling_dominated_regime_is_outside_the_validity_range():
    p = predict_limit_cycle(PAPER, v=0.8, R=0.8, tau_omega=0.0, delay_omega=0.0, h=1e-3,
                            ordering="gauss-seidel")
    assert not p.valid and "sampling-dominated" in p.reason
    assert p.period_range[0] == 0.0
    rec = sampled_loop([0.0], [0.0], 1e-3, "gauss-seidel", v=0.8, R=0.8, q=0.59, t_end=2.0,
                       y0=0.01)
    m = measure_limit_cycle(*(rec[j][:, 0] for j in range(5)))
    # the sampled sign law's period-4 orbit lies inside the bracket [0, T(h)]
    assert m.period == pytest.approx(4e-3, rel=1e-9)
    assert m.period <= p.period_range[1]


def test_ideal_sliding_has_no_cycle():
    p = predict_limit_cycle(PAPER, v=0.8, R=0.8, tau_omega=0.0, delay_omega=0.0, h=0.0,
                            ordering="jacobi")
    assert p.valid and p.exact and p.period == 0.0 and p.amplitude_sigma == 0.0


def test_cycle_outside_S_is_invalid():
    # a 2 s lag on the paper's vehicle: a heading swing beyond pi/2
    p = predict_limit_cycle(PAPER, v=0.8, R=0.8, tau_omega=2.0, delay_omega=0.0, h=0.0,
                            ordering="gauss-seidel")
    assert not p.valid and "leaves" in p.reason


# --- inside the boundary layer ---------------------------------------------------------------
def test_layer_cycle_against_the_reference():
    phis = [0.003, 0.02]
    preds = [predict_layer_cycle(PAPER, v=0.8, R=0.8, tau_omega=0.03, delay_omega=0.0, h=2e-3,
                                 ordering="gauss-seidel", phi=phi) for phi in phis]
    assert all(c.valid and c.holds for c in preds)
    rec = sampled_loop(0.03, 0.0, 2e-3, "gauss-seidel", phis, v=0.8, R=0.8, q=0.59, t_end=30.0,
                       y0=max(c.amplitude_y_tilde for c in preds))
    for i, c in enumerate(preds):
        m = measure_limit_cycle(*(rec[j][:, i] for j in range(5)))
        errs = _relative_errors(c, m)
        # (L1) is a describing-function balance: docs/chattering.md claims a few per cent where
        # the in-layer oscillation is nearly sinusoidal (Omega D << 1)
        assert max(errs.values()) < 0.05, (phis[i], errs)
        assert np.max(np.abs(rec[3][rec[0][:, i] >= 15.0, i])) < phis[i]  # the layer holds
    # the heading amplitude does not depend on phi (L2), the frequency falls like phi^-1/2
    assert preds[0].amplitude_theta_tilde == pytest.approx(preds[1].amplitude_theta_tilde, rel=0.02)
    assert preds[0].switching_rate / preds[1].switching_rate == pytest.approx(
        math.sqrt(0.02 / 0.003), rel=0.02)


# --- the FMUs --------------------------------------------------------------------------------
#: (design, tau_omega, delay_omega, h, ordering, FMI version): both vehicles, both orderings,
#: lag alone, delay alone and both, both FMI versions
FMU_POINTS = [(PAPER, 0.03, 0.01, 1e-3, "gauss-seidel", 2),
              (PAPER, 0.0, 0.03, 1e-3, "jacobi", 3),
              (PAPER, 0.1, 0.0, 2e-3, "gauss-seidel", 3),
              (VEHICLE, 0.05, 0.0, 1e-3, "jacobi", 2),
              (VEHICLE, 0.02, 0.02, 2e-3, "gauss-seidel", 2)]


def fmu_line_run(fmu_dir, design, tau, delay, h, ordering, version, phi=0.0, *, t_end, y0):
    """The FMUs on a straight line, no disturbance, the plant's lag and delay, every step
    recorded: the loop of the prediction (cosim.experiments.scenario.run_loop)."""
    import json
    from dataclasses import replace

    from cosim.experiments.scenario import Scenario, run_loop

    line = json.dumps({"start": [0, 0, 0], "segments": [{"line": 1.2 * design.v * t_end + 1}]})
    s = replace(Scenario(), R=design.R, v=design.v, d1_bar=design.d1_bar, d2_bar=design.d2_bar,
                p=design.p, q=design.q, y_R_d=design.y_R_d, phi=phi, tau_omega=tau,
                delay_omega=delay, disturbance="none", path=line, h=h, ordering=ordering,
                fmi_version=version, t_end=t_end, initial_errors=((y0, 0.0),))
    return run_loop(s, fmu_dir)


@pytest.mark.parametrize("design, tau, delay, h, ordering, version", FMU_POINTS)
def test_prediction_against_the_fmus_inside_its_tolerance(fmu_dir, design, tau, delay, h,
                                                          ordering, version):
    from cosim.experiments.chattering import measure_result

    p = predict_limit_cycle(design, v=design.v, R=design.R, tau_omega=tau, delay_omega=delay,
                            h=h, ordering=ordering)
    assert p.valid, p.reason
    res = fmu_line_run(fmu_dir, design, tau, delay, h, ordering, version,
                       t_end=40 * p.period, y0=0.01)
    m = measure_result(res)
    assert p.period_range[0] <= m.period <= p.period_range[1]
    errs = _relative_errors(p, m)
    assert max(errs.values()) <= p.tolerance, (errs, p.tolerance)


@pytest.mark.parametrize("ordering", ["gauss-seidel", "jacobi"])
def test_the_tolerance_covers_every_measurement_inside_the_bracket(ordering):
    """Normalised to the bracket's ends: a 'measurement' anywhere between them, its error
    taken relative to it as the study does, never exceeds the claimed tolerance; and the
    candidate cycles are the periods 2 n h inside the bracket."""
    from ism_controller.chattering_prediction import relay_cycle, sampling_delay_range

    d = DesignParameters()
    h, tau, delay = 1e-3, 0.005, 0.005
    p = predict_limit_cycle(d, v=d.v, R=d.R, tau_omega=tau, delay_omega=delay, h=h,
                            ordering=ordering)
    assert p.valid
    lo, hi = sampling_delay_range(h, ordering)
    for x in np.linspace(0.0, 1.0, 11):
        m = relay_cycle(d.q, d.v, d.R, tau, delay + lo + x * (hi - lo))
        errors = [abs(2 / p.period - 2 / m.period) / (2 / m.period),
                  abs(p.amplitude_theta_tilde - m.theta) / m.theta,
                  abs(p.amplitude_y_tilde - m.y) / m.y,
                  abs(p.amplitude_sigma - m.sigma) / m.sigma]
        assert max(errors) <= p.tolerance * (1 + 1e-12)
    n = np.array(p.sampled_periods) / (2 * h)
    assert np.allclose(n, np.round(n)) and np.all(np.diff(np.round(n)) == 1)
    assert p.period_range[0] <= p.sampled_periods[0] and p.sampled_periods[-1] <= p.period_range[1]
    assert p.period_range[0] > p.sampled_periods[0] - 2 * h
