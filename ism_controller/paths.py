"""Reference paths and Frenet geometry (paper Sec. 2, eq. 4-5).

A path is a chain of arc-length parametrised line and circular-arc segments,
which is what Dubins paths are made of and what the paper's Sec. 4 path is.
Everything here follows docs/design.md, "Frenet errors" to the operation, because the C
IsmController FMU implements the same formulas and the two must agree to
~1e-12: same segment formulas, same clamped nearest-point search, ties going to
the earlier segment, sgn = +1 on lines, and the same angle wrap.

Scalar geometry uses the ``math`` module (libm, as the C code) rather than
numpy, whose vectorised transcendental functions may differ by an ulp.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Iterable, NamedTuple, Tuple

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap_angle(a):
    """Wrap to [-pi, pi): a - 2 pi floor((a + pi)/(2 pi)).  Used for theta_tilde
    in eq. (4) and the arc nearest-point search.  Works on arrays too."""
    if np.ndim(a) == 0:
        a = float(a)
        return a - TWO_PI * math.floor((a + math.pi) / TWO_PI)
    a = np.asarray(a, dtype=float)
    return a - TWO_PI * np.floor((a + math.pi) / TWO_PI)


def _sign(x: float) -> float:
    return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)


def _clamp(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else (hi if x > hi else x)


@dataclass(frozen=True)
class Segment:
    """One line (``kind="line"``, k = 0) or circular arc (``kind="arc"``, k != 0;
    k > 0 turns left, k < 0 right) of a path.

    (x0, y0) and th0 are the start point and heading, ``length`` the arc length,
    ``s0`` the cumulative arc length at the start (set by :class:`Path`).
    """

    kind: str
    x0: float
    y0: float
    th0: float
    k: float
    length: float
    s0: float = 0.0

    def __post_init__(self):
        if self.kind not in ("line", "arc"):
            raise ValueError(f"segment kind {self.kind!r} must be 'line' or 'arc'")
        if self.kind == "line" and self.k != 0.0:
            raise ValueError("a line segment must have curvature k = 0")
        if self.kind == "arc" and self.k == 0.0:
            raise ValueError("an arc segment needs non-zero curvature k")
        if not self.length > 0.0:
            raise ValueError(f"segment length {self.length!r} must be > 0")

    @classmethod
    def line(cls, x0: float, y0: float, th0: float, length: float) -> "Segment":
        return cls("line", float(x0), float(y0), float(th0), 0.0, float(length))

    @classmethod
    def arc(cls, x0: float, y0: float, th0: float, k: float, length: float) -> "Segment":
        return cls("arc", float(x0), float(y0), float(th0), float(k), float(length))

    # --- arc geometry -------------------------------------------------------
    @property
    def centre(self) -> Tuple[float, float]:
        return (self.x0 - math.sin(self.th0) / self.k, self.y0 + math.cos(self.th0) / self.k)

    @property
    def radius(self) -> float:
        """|R_hat| (Assumption 1-B); inf on lines."""
        return math.inf if self.kind == "line" else 1.0 / abs(self.k)

    @property
    def sgn(self) -> float:
        """sign(R_hat) of eq. (4); +1 on lines so that eq. (8) stays active there."""
        return _sign(self.k) if self.kind == "arc" else 1.0

    def point(self, u: float) -> Tuple[float, float, float]:
        """(x, y, heading) at local arc length u (not clamped)."""
        if self.kind == "line":
            return (self.x0 + u * math.cos(self.th0), self.y0 + u * math.sin(self.th0), self.th0)
        cx, cy = self.centre
        r = 1.0 / abs(self.k)
        phi0 = math.atan2(self.y0 - cy, self.x0 - cx)
        phi = phi0 + self.k * u
        return (cx + r * math.cos(phi), cy + r * math.sin(phi), self.th0 + self.k * u)

    def nearest_u(self, px: float, py: float) -> float:
        """Clamped local arc length of the point nearest to (px, py)."""
        if self.kind == "line":
            u = (px - self.x0) * math.cos(self.th0) + (py - self.y0) * math.sin(self.th0)
            return _clamp(u, 0.0, self.length)
        cx, cy = self.centre
        phi0 = math.atan2(self.y0 - cy, self.x0 - cx)
        beta = math.atan2(py - cy, px - cx)
        # Measuring the angle from the arc midpoint puts the cut of wrap() on the
        # far side of the circle, so the clamp picks the nearer arc end.
        phim = phi0 + self.k * self.length / 2
        u = wrap_angle(beta - phim) / self.k + self.length / 2
        return _clamp(u, 0.0, self.length)


class Projection(NamedTuple):
    """Nearest path point to a position (eq. 5: x_tilde = 0)."""

    s: float
    x: float
    y: float
    heading: float
    kappa: float
    sgn: float


class Path:
    """A chain of :class:`Segment` objects; s0 is recomputed as the running sum
    of the lengths in the given order (so ``length == s0_last + len_last``)."""

    def __init__(self, segments: Iterable[Segment]):
        segs = []
        s0 = 0.0
        for seg in segments:
            segs.append(replace(seg, s0=s0))
            s0 = s0 + seg.length
        if not segs:
            raise ValueError("a path needs at least one segment")
        self.segments: Tuple[Segment, ...] = tuple(segs)
        self.length: float = segs[-1].s0 + segs[-1].length

    @property
    def min_radius(self) -> float:
        """min |R_hat(s)| over the path (inf for a straight path); eq. (10) input."""
        return min(seg.radius for seg in self.segments)

    def _segment_at(self, s: float) -> Segment:
        # At a joint the later segment owns s, so kappa is right-continuous in s.
        for seg in reversed(self.segments):
            if s >= seg.s0:
                return seg
        return self.segments[0]

    def evaluate(self, s: float) -> Tuple[float, float, float, float]:
        """(x_hat, y_hat, theta_hat, kappa) at arc length s, clamped to [0, length].

        theta_hat is not wrapped (th0 + k u); eq. (4) wraps the difference.
        """
        s = _clamp(float(s), 0.0, self.length)
        seg = self._segment_at(s)
        u = _clamp(s - seg.s0, 0.0, seg.length)
        x, y, th = seg.point(u)
        return (x, y, th, seg.k)

    def project(self, x: float, y: float) -> Projection:
        """Nearest point s_hat (eq. 5); the strictly closest segment wins, ties go
        to the earlier one."""
        px, py = float(x), float(y)
        best = None
        best_d2 = math.inf
        for seg in self.segments:
            u = seg.nearest_u(px, py)
            xh, yh, th = seg.point(u)
            dx = px - xh
            dy = py - yh
            d2 = dx * dx + dy * dy
            if d2 < best_d2:
                best_d2 = d2
                best = Projection(seg.s0 + u, xh, yh, th, seg.k, seg.sgn)
        if best is None:  # only if the position is NaN
            raise ValueError(f"cannot project position ({x!r}, {y!r})")
        return best

    def frenet_errors(self, x: float, y: float, theta: float) -> Tuple[float, float, float, float]:
        """Frenet errors of eq. (4) at s_hat: (y_tilde, theta_tilde, s_hat, sgn)."""
        pr = self.project(x, y)
        c = math.cos(pr.heading)
        sn = math.sin(pr.heading)
        y_tilde = pr.sgn * ((float(y) - pr.y) * c - (float(x) - pr.x) * sn)
        theta_tilde = pr.sgn * wrap_angle(float(theta) - pr.heading)
        return (y_tilde, theta_tilde, pr.s, pr.sgn)

    def pose_from_error(self, s: float, y_tilde0: float, theta_tilde0: float) -> Tuple[float, float, float]:
        """Pose (x, y, theta) whose Frenet errors at s are (y_tilde0, theta_tilde0):
        g(s) + sgn y_tilde0 n(s) with n the left normal, heading theta_hat(s) + sgn theta_tilde0
        (the paper's Sec. 4 initial conditions are placed at s = 0)."""
        x, y, th, k = self.evaluate(s)
        s_c = _clamp(float(s), 0.0, self.length)
        sgn = self._segment_at(s_c).sgn
        nx = -math.sin(th)
        ny = math.cos(th)
        return (x + sgn * y_tilde0 * nx, y + sgn * y_tilde0 * ny, th + sgn * theta_tilde0)

    def sample(self, n: int = 500) -> Tuple[np.ndarray, np.ndarray]:
        """n points equally spaced in s (for plotting)."""
        ss = np.linspace(0.0, self.length, int(n))
        pts = [self.evaluate(s) for s in ss]
        return (np.array([p[0] for p in pts]), np.array([p[1] for p in pts]))

    def __repr__(self) -> str:
        return f"Path({len(self.segments)} segments, length={self.length:.6g})"


def paper_path() -> Path:
    """The Sec. 4 path: left half circle of radius 2 from (0,4) to (0,0), a line
    to (4,0), a right half circle of radius 2 to (4,-4); length 4 pi + 4."""
    return Path([
        Segment.arc(0.0, 4.0, math.pi, 0.5, TWO_PI),
        Segment.line(0.0, 0.0, 0.0, 4.0),
        Segment.arc(4.0, 0.0, 0.0, -0.5, TWO_PI),
    ])


def _straight_path() -> Path:
    return Path([Segment.line(0.0, 0.0, 0.0, 20.0)])


def _circle_path() -> Path:
    # Full left circle of radius 2 centred at (0, 2), starting at the origin.
    return Path([Segment.arc(0.0, 0.0, 0.0, 0.5, 2.0 * TWO_PI)])


PATHS = {
    "paper": paper_path,
    "straight": _straight_path,
    "circle": _circle_path,
}


def named_path(name: str) -> Path:
    """Path by name; ValueError lists the known names."""
    try:
        factory = PATHS[name]
    except KeyError:
        raise ValueError(
            f"unknown path {name!r}; valid paths: {', '.join(sorted(PATHS))}") from None
    return factory()
