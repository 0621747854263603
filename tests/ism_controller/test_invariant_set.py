"""Invariant set S of Theorem 1 (eq. 11-12) and the sliding manifold (eq. 9)."""

import math

import numpy as np
import pytest

from ism_controller.control_law import sigma
from ism_controller.invariant_set import (
    L1,
    L2,
    boundary,
    gamma1,
    gamma2,
    in_S,
    sliding_manifold,
)

R, P, Q = 0.8, 0.182, 0.59
PAPER_ERRORS = [(-0.5, 30.0), (0.5, -30.0), (0.5, 30.0), (-0.5, -30.0)]


@pytest.mark.parametrize("reading", ["appendix", "all"])
@pytest.mark.parametrize("y0,th0_deg", PAPER_ERRORS)
def test_paper_initial_errors_in_S(y0, th0_deg, reading):
    assert bool(in_S(y0, math.radians(th0_deg), R, P, reading=reading))


def test_gamma_values_by_hand():
    th = math.radians(30)
    # (0.5, 30 deg) is the tight one: Gamma1 = -2 + 0.818 - 0.625*0.818 + sqrt(3).
    assert gamma1(0.5, th, R, P) == pytest.approx(-2 + 0.818 - 0.625 * 0.818 + math.sqrt(3))
    assert gamma1(0.5, th, R, P) == pytest.approx(0.03880, abs=1e-4)
    assert gamma2(0.5, th, R, P) == pytest.approx(-2 + 0.818 + 0.625 * 0.818 + math.sqrt(3))
    assert L1(0.5, th, R, P) == pytest.approx(1.625)
    assert L2(0.5, th, R, P) == pytest.approx(0.375)
    assert L1(-0.8, 0.0, R, P, y_R_d=0.5) == pytest.approx(-0.5)


def test_points_outside_S():
    th = math.radians(30)
    assert not in_S(0.7, th, R, P)            # Gamma1 < 0
    assert not in_S(-0.7, -th, R, P)          # Gamma2 < 0
    assert not in_S(0.81, 0.0, R, P)          # |y| > R
    assert not in_S(-0.3, 1.6, R, P)          # |theta| > pi/2
    assert not in_S(0.3, 0.0, R, P, y_R_d=0.3)  # outside the (y/R)_d intercept


def test_readings_differ():
    # Appendix reading bounds theta >= 0 by Gamma1 only; "all" also needs Gamma2.
    y, th = -0.5, math.radians(60)
    assert gamma1(y, th, R, P) > 0 > gamma2(y, th, R, P)
    assert in_S(y, th, R, P, reading="appendix")
    assert not in_S(y, th, R, P, reading="all")
    with pytest.raises(ValueError, match="appendix"):
        in_S(0, 0, R, P, reading="literal")


def test_vectorised_and_all_subset_of_appendix():
    yy, tt = np.meshgrid(np.linspace(-0.9, 0.9, 181), np.linspace(-1.7, 1.7, 181))
    app = in_S(yy, tt, R, P)
    alls = in_S(yy, tt, R, P, reading="all")
    assert app.shape == yy.shape and app.dtype == bool
    assert np.all(app[alls])                 # "all" is a subset
    assert alls.sum() < app.sum()            # ... and a strict one
    # "all" is symmetric under (y, theta) -> (-y, theta); "appendix" is not.
    assert np.array_equal(alls, alls[:, ::-1])
    assert not np.array_equal(app, app[:, ::-1])
    # ... but "appendix" is symmetric under (y, theta) -> (-y, -theta).
    assert np.array_equal(app, app[::-1, ::-1])
    # scalar path agrees with the vectorised one
    i, j = 120, 40
    assert bool(in_S(float(yy[i, j]), float(tt[i, j]), R, P)) == bool(app[i, j])


@pytest.mark.parametrize("reading", ["appendix", "all"])
@pytest.mark.parametrize("p,y_R_d", [(P, 1.0), (0.4, 0.7), (0.0, 1.0)])
def test_boundary_lies_on_gamma_or_side(reading, p, y_R_d):
    yb, tb = boundary(R, p, y_R_d, reading=reading, n=300)
    assert yb[0] == yb[-1] and tb[0] == tb[-1]       # closed curve
    g1 = gamma1(yb, tb, R, p, y_R_d)
    g2 = gamma2(yb, tb, R, p, y_R_d)
    on_side = np.isclose(np.abs(yb), y_R_d * R, atol=1e-12)
    on_gamma = np.isclose(g1, 0, atol=1e-9) | np.isclose(g2, 0, atol=1e-9)
    assert np.all(on_side | on_gamma)
    assert np.abs(yb).max() <= y_R_d * R + 1e-12
    assert np.abs(tb).max() <= math.pi / 2 + 1e-12
    # The points are on the boundary of S: inside it (up to rounding) and a tiny
    # step away from the centroid leaves it.
    cy, ct = 0.0, 0.0
    inside = in_S(cy + (yb - cy) * (1 - 1e-9), ct + (tb - ct) * (1 - 1e-9), R, p, y_R_d, reading)
    outside = in_S(cy + (yb - cy) * (1 + 1e-6), ct + (tb - ct) * (1 + 1e-6), R, p, y_R_d, reading)
    assert inside.mean() > 0.99
    assert not outside.any()


@pytest.mark.parametrize("reading", ["appendix", "all"])
def test_boundary_encloses_in_S_area(reading):
    yb, tb = boundary(R, P, reading=reading, n=2000)
    area_curve = 0.5 * abs(np.dot(yb[:-1], tb[1:]) - np.dot(yb[1:], tb[:-1]))
    ny, nt = 801, 801
    yy, tt = np.meshgrid(np.linspace(-R, R, ny), np.linspace(-math.pi / 2, math.pi / 2, nt))
    frac = in_S(yy, tt, R, P, reading=reading).mean()
    area_grid = frac * (2 * R) * math.pi
    assert area_grid == pytest.approx(area_curve, rel=1e-2)


def test_sliding_manifold_is_sigma_zero():
    th = np.linspace(-math.pi / 2, math.pi / 2, 101)
    y = sliding_manifold(R, Q, th)
    assert np.allclose(sigma(y, th, R, Q), 0.0, atol=1e-14)
    # sigma = 0 runs through the origin and has y_tilde of opposite sign to theta.
    assert sliding_manifold(R, Q, 0.0) == 0.0
    big = np.abs(th) > 1e-6
    assert np.all(y[big & (th > 0)] < 0) and np.all(y[big & (th < 0)] > 0)
    # y on the manifold at theta = pi/2 is -R/(1-q).
    assert sliding_manifold(R, Q, math.pi / 2) == pytest.approx(-R / (1 - Q))
