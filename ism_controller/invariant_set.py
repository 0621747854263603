"""The robust invariant set S of Theorem 1 (eq. 11-12) and the sliding manifold
sigma = 0 (eq. 9), in the (y_tilde, theta_tilde) plane.

Two readings of S are offered:

* ``"appendix"`` (default; the one the IsmController FMU's ``in_S`` output uses):
  the set the appendix proof actually bounds,
  |y_tilde| <= (y/R)_d R, |theta_tilde| <= pi/2,
  Gamma1 >= 0 where theta_tilde >= 0 and Gamma2 >= 0 where theta_tilde <= 0.
  Its boundary is made of L1 = 0, L2 = 0, Gamma1 = 0 and Gamma2 = 0 (Boundaries
  1-4 of the proof).
* ``"all"``: the literal set-builder of eq. (11), all four of L1, L2, Gamma1,
  Gamma2 >= 0 at every point.  It is a smaller set, symmetric in y_tilde.

All functions accept scalars or numpy arrays (broadcast together).
"""

from __future__ import annotations

import math

import numpy as np

READINGS = ("appendix", "all")


def _cos(a):
    # Scalars go through libm (math.cos), as the C FMU does, so that in_S agrees
    # with it bit for bit even on the boundary; numpy's SIMD cos may differ by an ulp.
    if np.ndim(a) == 0:
        return math.cos(float(a))
    return np.cos(a)


def L1(y_tilde, theta_tilde, R, p, y_R_d=1.0):
    """eq. (11): L1 = y_tilde/R + (y/R)_d."""
    y, _ = np.broadcast_arrays(np.asarray(y_tilde, dtype=float), np.asarray(theta_tilde, dtype=float))
    return y / R + y_R_d


def L2(y_tilde, theta_tilde, R, p, y_R_d=1.0):
    """eq. (11): L2 = (y/R)_d - y_tilde/R."""
    y, _ = np.broadcast_arrays(np.asarray(y_tilde, dtype=float), np.asarray(theta_tilde, dtype=float))
    return y_R_d - y / R


def gamma1(y_tilde, theta_tilde, R, p, y_R_d=1.0):
    """eq. (12): Gamma1 = -2 + (y/R)_d (1-p) - (y_tilde/R)(1-p) + 2 cos(theta_tilde)."""
    y = np.asarray(y_tilde, dtype=float)
    return -2.0 + y_R_d * (1.0 - p) - (y / R) * (1.0 - p) + 2.0 * _cos(theta_tilde)


def gamma2(y_tilde, theta_tilde, R, p, y_R_d=1.0):
    """eq. (12): Gamma2 = -2 + (y/R)_d (1-p) + (y_tilde/R)(1-p) + 2 cos(theta_tilde)."""
    y = np.asarray(y_tilde, dtype=float)
    return -2.0 + y_R_d * (1.0 - p) + (y / R) * (1.0 - p) + 2.0 * _cos(theta_tilde)


def _check_reading(reading: str) -> None:
    if reading not in READINGS:
        raise ValueError(f"unknown reading {reading!r}; valid readings: {', '.join(READINGS)}")


def in_S(y_tilde, theta_tilde, R, p, y_R_d=1.0, reading="appendix"):
    """Membership of (y_tilde, theta_tilde) in S (Theorem 1, eq. 11-12).

    Returns a numpy bool (array); see the module docstring for ``reading``.
    Comparisons are exact (no tolerance) to match the C FMU output ``in_S``.

    Parameters
    ----------
    y_tilde, theta_tilde : float or array_like
        Frenet errors [m], [rad].
    R : float
        Minimum turning radius [m].
    p : float
        Shape of S, eq. (13).
    y_R_d : float
        (y/R)_d.
    reading : {"appendix", "all"}
        Which reading of eq. (11)-(12).

    Returns
    -------
    bool or numpy.ndarray of bool
        True where the error is in S.
    """
    _check_reading(reading)
    y = np.asarray(y_tilde, dtype=float)
    th = np.asarray(theta_tilde, dtype=float)
    g1 = gamma1(y, th, R, p, y_R_d)
    g2 = gamma2(y, th, R, p, y_R_d)
    box = (np.abs(y) <= y_R_d * R) & (np.abs(th) <= math.pi / 2)
    if reading == "appendix":
        # Gamma1 only bounds the upper half-plane and Gamma2 the lower one; on
        # theta_tilde = 0 both apply, which keeps the set closed.
        return box & ((th < 0) | (g1 >= 0)) & ((th > 0) | (g2 >= 0))
    return (box & (L1(y, th, R, p, y_R_d) >= 0) & (L2(y, th, R, p, y_R_d) >= 0)
            & (g1 >= 0) & (g2 >= 0))


def exit_depth(y_tilde, theta_tilde, R, p, y_R_d=1.0):
    """How far (y_tilde, theta_tilde) lies outside S (appendix reading), in units of R.

    The S boundary function of the Monte-Carlo study (``max_exit``):

        e = max(-L1, -L2, -Gamma1/(1-p) [theta_tilde >= 0], -Gamma2/(1-p) [theta_tilde <= 0])

    with L1, L2 of eq. (11) and Gamma1, Gamma2 of eq. (12).  Every term is a lateral
    distance divided by R at the same heading error: -L1 and -L2 measure |y_tilde|/R beyond
    (y/R)_d, and since d Gamma1 / d(y_tilde/R) = -(1-p) (Gamma2: +(1-p)), -Gamma/(1-p) is
    the lateral distance (/R) beyond the curve Gamma = 0.  So ``e * R`` is the lateral
    distance from the point to the boundary of S along y_tilde: e <= 0 exactly inside S
    (the constraint |theta_tilde| <= pi/2 is implied by Gamma >= 0 and L >= 0 for
    0 <= p < 1, (y/R)_d <= 1), e > 0 outside.  Defined for every theta_tilde in
    [-pi, pi), so errors that leave the box of S are measured too.
    """
    y = np.asarray(y_tilde, dtype=float)
    th = np.asarray(theta_tilde, dtype=float)
    if not p < 1.0:
        raise ValueError(f"p = {p!r} must be < 1 (eq. 13): S is empty")
    u = y / R
    side = np.maximum(u - y_R_d, -u - y_R_d)          # -L2, -L1
    g1 = -gamma1(y, th, R, p, y_R_d) / (1.0 - p)
    g2 = -gamma2(y, th, R, p, y_R_d) / (1.0 - p)
    curved = np.where(th > 0, g1, np.where(th < 0, g2, np.maximum(g1, g2)))
    return np.maximum(side, curved)


def _theta_edge(y_over_R, p, y_R_d, side):
    # Solve Gamma1 = 0 (side=+1) or Gamma2 = 0 (side=-1) for |theta_tilde|;
    # where no theta in [0, pi/2] reaches Gamma = 0 the box edge pi/2 bounds S.
    c = 1.0 - 0.5 * (1.0 - p) * (y_R_d - side * y_over_R)
    return np.arccos(np.clip(c, 0.0, 1.0))


def boundary(R, p, y_R_d=1.0, reading="appendix", n=400):
    """Closed boundary curve of S for plotting (first point repeated last).

    ``n`` points are used on each curved edge.  Every returned point lies on
    Gamma1 = 0, Gamma2 = 0 or |y_tilde| = (y/R)_d R (for p >= 0).
    Returns ``(y_tilde, theta_tilde)`` arrays.
    """
    _check_reading(reading)
    Y = y_R_d * R
    ys = np.linspace(-Y, Y, n)
    u = ys / R
    if reading == "appendix":
        upper = _theta_edge(u, p, y_R_d, +1)        # Gamma1 = 0, theta >= 0
        lower = -_theta_edge(u, p, y_R_d, -1)       # Gamma2 = 0, theta <= 0
        # Upper edge runs (-Y, theta_max) -> (Y, 0), lower edge (Y, -theta_max) ->
        # (-Y, 0); the jumps between them are the sides L2 = 0 and L1 = 0.
        yy = np.concatenate([ys, ys[::-1], ys[:1]])
        tt = np.concatenate([upper, lower[::-1], upper[:1]])
        return yy, tt
    edge = np.minimum(_theta_edge(u, p, y_R_d, +1), _theta_edge(u, p, y_R_d, -1))
    yy = np.concatenate([ys, ys[::-1][1:]])
    tt = np.concatenate([edge, -edge[::-1][1:]])
    return yy, tt


def sliding_manifold(R, q, theta_tilde):
    """y_tilde on sigma = 0 (eq. 9): y_tilde = -R sign(theta_tilde)(1 - cos theta_tilde)/(1-q)."""
    th = np.asarray(theta_tilde, dtype=float)
    return -R * np.sign(th) * (1.0 - np.cos(th)) / (1.0 - q)
