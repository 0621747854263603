"""The sampled loop's theorems (docs/sampled-loop.md) against adversarial runs of the sampled
loop (cosim.experiments.sampled_adversary): below h_max no run leaves S or K and no run
leaves its band; above a small multiple of h_max the sign law does leave S, so h_max is not
absurdly conservative."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.experiments.sampled_adversary import alternating_arcs, arc, line, run_adversary
from ism_controller.design import DesignParameters
from ism_controller.sampled_loop import (SCOPE_NONE, SCOPE_PATH, SCOPE_SEGMENT, command_age, h_max,
                                         layer_invariance_age, s_invariance_age,
                                         sampled_guarantee)

PAPER = DesignParameters()
#: the greedy adversaries and two constant corners, one lane each per start
ADVERSARIES = ("exit", "sigma", "y", "corner:+1,-1", "corner:-1,+1")
#: the check's own RK4 integration error, far below every margin measured here
RK4_SLACK = 1e-7


def _lanes(y0, th0):
    n = len(ADVERSARIES)
    return np.repeat(y0, n), np.repeat(th0, n), list(ADVERSARIES) * len(y0)


def _boundary_starts(d: DesignParameters, inside: float = 0.995):
    """Points just inside Boundaries 3 and 4 of S, along their whole length."""
    u = np.linspace(-0.98, 0.98, 9) * d.y_R_d
    th = -np.arccos(1 - (1 - d.p) * (d.y_R_d + u) / 2) * inside
    return np.concatenate([u * d.R, -u * d.R]), np.concatenate([th, -th])


PATHS = {"line": line(), "arc 2 m": arc(2.0), "alternating 2 m": alternating_arcs(2.0)}


@pytest.mark.parametrize("ordering", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("name", list(PATHS))
def test_sign_law_stays_in_S_below_h_max_and_leaves_above(name, ordering):
    path = PATHS[name]
    hm = h_max(PAPER, path.radii, ordering)
    y0, th0, adv = _lanes(*_boundary_starts(PAPER))
    below = run_adversary(PAPER, path, 0.95 * hm, ordering, y0, th0, adv, t_end=5.0, substeps=8)
    assert below.max_exit.max() <= 0.0
    above = run_adversary(PAPER, path, 2.5 * hm, ordering, y0, th0, adv, t_end=5.0, substeps=8)
    assert above.max_exit.max() > 0.0


def test_sign_law_band_holds():
    """Late window within the band of Theorem B_h at h = 40 ms (Gauss-Seidel) and 20 ms
    (Jacobi) on a line and a 4 m arc, from errors outside the band."""
    for path in (line(), arc(4.0)):
        for ordering, h in (("gauss-seidel", 0.04), ("jacobi", 0.02)):
            g = sampled_guarantee(PAPER, path.radii, h, ordering)
            assert g.band.proved and g.band_scope == SCOPE_SEGMENT
            y0, th0, adv = _lanes(np.array([0.05, -0.05]), np.array([0.0, 0.2]))
            r = run_adversary(PAPER, path, h, ordering, y0, th0, adv, t_end=8.0, late=0.6)
            b = g.band
            assert r.sigma_max.max() <= b.sigma_max and r.sigma_min.min() >= b.sigma_min
            assert r.y_tilde_max.max() <= b.y_tilde_max and r.y_tilde_min.min() >= b.y_tilde_min
            assert r.theta_tilde_max.max() <= b.theta_tilde_max
            # the band is a band about the sliding manifold, not S: it is far smaller
            assert b.y_tilde_max < 0.05 * PAPER.R


def _K_boundary_starts(d: DesignParameters, phi: float):
    """Points on sigma = +-phi with |y_tilde| <= Y0 (the boundary of K)."""
    Y0 = d.R * phi / (1 - d.q)
    y = np.linspace(-Y0, Y0, 5)
    m = -(1 - d.q) * y / d.R - phi                 # sign(theta)(1 - cos theta) on sigma = phi
    th = np.sign(m) * np.arccos(1 - np.abs(m))
    return np.concatenate([y, -y]), np.concatenate([th, -th])


@pytest.mark.parametrize("ordering", ["gauss-seidel", "jacobi"])
def test_layer_K_invariant_below_h_K(ordering):
    phi = 0.05
    path = line()
    hk = layer_invariance_age(PAPER, phi, path.radii) / (1 if ordering == "gauss-seidel" else 2)
    assert h_max(PAPER, path.radii, ordering, phi) == pytest.approx(hk, rel=1e-12)
    y0, th0, adv = _lanes(*_K_boundary_starts(PAPER, phi))
    r = run_adversary(PAPER, path, 0.95 * hk, ordering, y0, th0, adv, phi=phi, t_end=4.0,
                      substeps=8)
    assert r.K_exit.max() <= RK4_SLACK
    g = sampled_guarantee(PAPER, path.radii, 0.95 * hk, ordering, phi)
    assert g.K_h["proved"] and g.K_h["scope"] == SCOPE_PATH
    b = g.band
    assert r.y_tilde_max.max() <= b.y_tilde_max and r.y_tilde_min.min() >= b.y_tilde_min
    assert r.sigma_max.max() <= b.sigma_max and r.sigma_min.min() >= b.sigma_min


def test_layer_band_tends_to_the_continuous_bound():
    from ism_controller.boundary_layer import layer_bound

    phi = 0.01
    lb = layer_bound(PAPER, phi, radii=[math.inf, 4.0])
    small = sampled_guarantee(PAPER, [math.inf, 4.0], 1e-7, "gauss-seidel", phi).band
    assert small.y_tilde_max == pytest.approx(lb.y_tilde_max, rel=1e-3)
    assert small.y_tilde_min == pytest.approx(lb.y_tilde_min, rel=1e-3)
    larger = sampled_guarantee(PAPER, [math.inf, 4.0], 1e-3, "gauss-seidel", phi).band
    assert larger.y_tilde_max > small.y_tilde_max and larger.sigma_max > small.sigma_max


def test_orderings_delay_and_lag_enter_as_the_theorem_says():
    radii = [2.0, math.inf]
    gs = h_max(PAPER, radii, "gauss-seidel")
    assert h_max(PAPER, radii, "jacobi") == pytest.approx(gs / 2, rel=1e-12)
    assert h_max(PAPER, radii, "gauss-seidel", delay_omega=0.05) == pytest.approx(gs - 0.05, rel=1e-12)
    assert command_age(0.01, "jacobi", 0.003) == pytest.approx(0.023)
    lagged = s_invariance_age(PAPER, radii, tau_omega=0.01)
    assert 0 < lagged < s_invariance_age(PAPER, radii)
    g = sampled_guarantee(PAPER, radii, 1e-3, "gauss-seidel", tau_omega=0.01)
    assert g.S_h["proved"] and not g.band.proved and g.band_scope == SCOPE_NONE
    # beyond h_max nothing is claimed
    g = sampled_guarantee(PAPER, radii, 1.5 * gs, "gauss-seidel")
    assert not g.S_h["proved"] and g.S_h["scope"] == SCOPE_NONE and not g.band.proved
    with pytest.raises(ValueError, match="ordering"):
        h_max(PAPER, radii, "parallel")


def test_design_outside_theorem1_has_no_step():
    bad = DesignParameters(q=0.1)   # q < p
    assert math.isnan(h_max(bad, [math.inf]))
    assert not sampled_guarantee(bad, [math.inf], 1e-3).S_h["proved"]

