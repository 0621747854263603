"""Path geometry: segments, paths, the nearest point of eq. (4)-(5) and the windowed tracker.

A path is a chain of arc-length parametrised line and circular-arc segments, which is what
Dubins paths are made of and what the paper's Sec. 4 path is.  Everything here follows
docs/design.md, "Paths: segments and chaining" and "Paths: projection", to the operation,
because the controller FMUs implement the same formulas in C (fmu_src/lib/path_geometry.c) and the
two must agree to ~1e-12: same segment formulas, same clamped nearest-point search, ties going
to the earlier segment, sgn = +1 on lines, and the same angle wrap.

:class:`PathTracker` is the C's committed ``PathHint`` with what the C does with it in the same
file (the windowed ``path_project`` and ``path_laps``); what a controller FMU derives from the
projection, its path outputs, is :mod:`ism_controller.path_follower`.

Scalar geometry uses the ``math`` module (libm, as the C code) rather than numpy, whose
vectorised transcendental functions may differ by an ulp.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

__all__ = ["TWO_PI", "wrap_angle", "Segment", "Projection", "Path", "PathTracker"]

TWO_PI = 2.0 * math.pi
CLOSE_SNAP = 1e-9  # m: on a closed path, s >= length - CLOSE_SNAP is s = 0
TUBE_STEP = 0.05  # the step condition of Path.tube_overlap, in half-widths per commit
TUBE_SAMPLES = 1e6  # grid points of Path.tube_overlap at most (longer paths: a coarser grid)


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
    ``s0`` the cumulative arc length at the start (set by :class:`Path`).  The derived
    geometry (cos/sin of th0, and for arcs the centre, radius and start angle phi0) is
    computed once, as the C segment stores it: the projection runs every step.
    """

    kind: str
    x0: float
    y0: float
    th0: float
    k: float
    length: float
    s0: float = 0.0
    cos_th0: float = field(init=False, repr=False, compare=False)
    sin_th0: float = field(init=False, repr=False, compare=False)
    cx: float = field(init=False, repr=False, compare=False)
    cy: float = field(init=False, repr=False, compare=False)
    r: float = field(init=False, repr=False, compare=False)
    phi0: float = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.kind not in ("line", "arc"):
            raise ValueError(f"segment kind {self.kind!r} must be 'line' or 'arc'")
        if self.kind == "line" and self.k != 0.0:
            raise ValueError("a line segment must have curvature k = 0")
        if self.kind == "arc" and self.k == 0.0:
            raise ValueError("an arc segment needs non-zero curvature k")
        if not self.length > 0.0:
            raise ValueError(f"segment length {self.length!r} must be > 0")
        put = object.__setattr__
        put(self, "cos_th0", math.cos(self.th0))
        put(self, "sin_th0", math.sin(self.th0))
        if self.kind == "arc":
            cx = self.x0 - math.sin(self.th0) / self.k
            cy = self.y0 + math.cos(self.th0) / self.k
            put(self, "cx", cx)
            put(self, "cy", cy)
            put(self, "r", 1.0 / abs(self.k))
            put(self, "phi0", math.atan2(self.y0 - cy, self.x0 - cx))
        else:
            put(self, "cx", math.nan)
            put(self, "cy", math.nan)
            put(self, "r", math.inf)
            put(self, "phi0", math.nan)

    @classmethod
    def line(cls, x0: float, y0: float, th0: float, length: float) -> Segment:
        return cls("line", float(x0), float(y0), float(th0), 0.0, float(length))

    @classmethod
    def arc(cls, x0: float, y0: float, th0: float, k: float, length: float) -> Segment:
        return cls("arc", float(x0), float(y0), float(th0), float(k), float(length))

    # --- arc geometry -------------------------------------------------------
    @property
    def radius(self) -> float:
        """|R_hat| (Assumption 1-B); inf on lines."""
        return self.r

    @property
    def sgn(self) -> float:
        """sign(R_hat) of eq. (4); +1 on lines so that eq. (8) stays active there."""
        return _sign(self.k) if self.kind == "arc" else 1.0

    def point(self, u: float) -> tuple[float, float, float]:
        """(x, y, heading) at local arc length u (not clamped); the heading is not wrapped."""
        if self.kind == "line":
            return (self.x0 + u * self.cos_th0, self.y0 + u * self.sin_th0, self.th0)
        phi = self.phi0 + self.k * u
        return (self.cx + self.r * math.cos(phi), self.cy + self.r * math.sin(phi),
                self.th0 + self.k * u)

    def end(self) -> tuple[float, float, float]:
        """End pose: where the next segment of a chain starts."""
        return self.point(self.length)

    def nearest_u(self, px: float, py: float) -> float:
        """Clamped local arc length of the point nearest to (px, py)."""
        if self.kind == "line":
            u = (px - self.x0) * self.cos_th0 + (py - self.y0) * self.sin_th0
            return _clamp(u, 0.0, self.length)
        beta = math.atan2(py - self.cy, px - self.cx)
        # Measuring the angle from the arc midpoint puts the cut of wrap() on the
        # far side of the circle, so the clamp picks the nearer arc end.
        phim = self.phi0 + self.k * self.length / 2.0
        u = wrap_angle(beta - phim) / self.k + self.length / 2.0
        return _clamp(u, 0.0, self.length)

    def nearest_u_within(self, px: float, py: float, lo: float, hi: float) -> float:
        """Nearest local arc length restricted to [lo, hi] (0 <= lo <= hi <= length): the
        unrestricted one if it lies inside, else the nearest point of the sub-segment
        (docs/design.md, "Paths: projection": the window cuts long segments)."""
        u = self.nearest_u(px, py)
        if lo <= u <= hi:
            return u
        if self.kind == "line":
            return _clamp(u, lo, hi)
        beta = math.atan2(py - self.cy, px - self.cx)
        mid = (lo + hi) / 2.0
        phim = self.phi0 + self.k * mid
        return _clamp(wrap_angle(beta - phim) / self.k + mid, lo, hi)


class Projection(NamedTuple):
    """Nearest path point to a position (eq. 5: x_tilde = 0) on segment ``index``.

    ``s`` is the arc length (on closed paths wrapped into [0, length)), ``u`` the local
    arc length on the segment and ``d2`` the squared distance from the position."""

    s: float
    x: float
    y: float
    heading: float
    kappa: float
    sgn: float
    index: int = 0
    u: float = 0.0
    d2: float = 0.0


class Path:
    """A chain of :class:`Segment` objects; s0 is recomputed as the running sum
    of the lengths in the given order (so ``length == s0_last + len_last``).

    ``closed`` paths wrap the arc length modulo the length (docs/design.md, "Paths: closed
    paths"); whether the chain really closes is checked by the parser, not here."""

    def __init__(self, segments: Iterable[Segment], closed: bool = False):
        segs = []
        s0 = 0.0
        for seg in segments:
            segs.append(seg if seg.s0 == s0 else replace(seg, s0=s0))
            s0 = s0 + seg.length
        if not segs:
            raise ValueError("a path needs at least one segment")
        self.segments: tuple[Segment, ...] = tuple(segs)
        self.length: float = segs[-1].s0 + segs[-1].length
        self.closed: bool = bool(closed)
        self._s0 = [seg.s0 for seg in segs]
        r_min, i_min = math.inf, None
        for i, seg in enumerate(segs):
            if seg.r < r_min:  # strict: the first segment that attains the minimum
                r_min, i_min = seg.r, i
        self._min_radius = r_min
        self._min_radius_segment = i_min

    @property
    def min_radius(self) -> float:
        """R_hat_min = min |R_hat(s)| over the path (inf for lines only); eq. (10) input."""
        return self._min_radius

    @property
    def min_radius_segment(self) -> int | None:
        """Index of the first segment with |R_hat| = min_radius (None for lines only)."""
        return self._min_radius_segment

    @property
    def window(self) -> float:
        """Lambda = min(pi R_hat_min, length) of the local projection (``length`` for a
        path of lines only); docs/design.md, "Paths: projection"."""
        if self._min_radius_segment is None:
            return self.length
        return min(math.pi * self._min_radius, self.length)

    def wrap_s(self, s: float) -> float:
        """s on a closed path wrapped as s - L floor(s/L); unchanged on an open path."""
        s = float(s)
        if self.closed:
            return s - self.length * math.floor(s / self.length)
        return s

    def tube_overlap(self, half_width: float) -> str | None:
        """Why the tube |y_tilde| < ``half_width`` overlaps itself within one window, or None.

        The condition of docs/design.md, "Paths: exactness of the projection": two points
        between Lambda and Lambda + (2 + 3 TUBE_STEP) half_width apart along the path (the shorter way round on
        a closed path) are more than 2 half_width apart in the plane.  Checked as the C
        (path_check_tube) does, on the grid s = k delta, delta = length/N <= half_width/16, with
        the margin delta (every point is within delta/2 of a grid point); the message names the
        first pair of grid points too close, in the C's words.
        """
        L = self.length
        lam = self.window
        if not self.closed and not lam < L:
            return None
        reach = lam + (2.0 + 3.0 * TUBE_STEP) * half_width
        step = max(half_width / 16.0, L / TUBE_SAMPLES)
        N = math.ceil(L / step)
        delta = L / N
        m_lo = max(math.ceil(lam / delta) - 1, 1)
        m_hi = math.floor(reach / delta) + 1
        m_hi = min(m_hi, N // 2) if self.closed else min(m_hi, N)
        n_points = N if self.closed else N + 1
        pts = np.array([self.evaluate(k * delta)[:2] for k in range(n_points)])
        limit = 2.0 * half_width + delta
        first = None  # (i, m) of the first pair too close, in the C's loop order
        for m in range(m_lo, m_hi + 1):
            i = np.arange(n_points) if self.closed else np.arange(n_points - m)
            j = (i + m) % N if self.closed else i + m
            d = np.hypot(pts[j, 0] - pts[i, 0], pts[j, 1] - pts[i, 1])
            close = np.flatnonzero(d <= limit)
            if close.size and (first is None or close[0] < first[0]):
                first = (int(close[0]), m)
        if first is None:
            return None
        i, m = first
        j = (i + m) % N if self.closed else i + m
        s_i, s_j = i * delta, j * delta
        d = math.hypot(pts[j, 0] - pts[i, 0], pts[j, 1] - pts[i, 1])
        return (f"path: its tube |y_tilde| < {half_width:g} m overlaps itself: s = {s_i:g} m "
                f"(segment {self._segment_index_at(s_i)}) and s = {s_j:g} m (segment "
                f"{self._segment_index_at(s_j)}) are {d:g} m apart, {m * delta:g} m along the "
                f"path; the projection needs more than 2 x {half_width:g} m + {delta:g} m there "
                f"(docs/design.md, Paths: exactness of the projection)")

    def _segment_index_at(self, s: float) -> int:
        # At a joint the later segment owns s, so kappa is right-continuous in s.
        return max(bisect.bisect_right(self._s0, s) - 1, 0)

    def _segment_at(self, s: float) -> Segment:
        return self.segments[self._segment_index_at(s)]

    def evaluate(self, s: float) -> tuple[float, float, float, float]:
        """(x_hat, y_hat, theta_hat, kappa) at arc length s: wrapped on a closed path,
        then clamped to [0, length].

        theta_hat is not wrapped (th0 + k u); eq. (4) wraps the difference.
        """
        s = _clamp(self.wrap_s(s), 0.0, self.length)
        seg = self._segment_at(s)
        u = _clamp(s - seg.s0, 0.0, seg.length)
        x, y, th = seg.point(u)
        return (x, y, th, seg.k)

    def candidate(self, i: int, px: float, py: float, lo: float | None = None,
                  hi: float | None = None) -> Projection:
        """The nearest point of segment ``i`` alone (one candidate of the search), its local
        arc length restricted to [lo, hi] when given."""
        seg = self.segments[i]
        u = seg.nearest_u(px, py) if lo is None else seg.nearest_u_within(px, py, lo, hi)
        xh, yh, th = seg.point(u)
        dx = px - xh
        dy = py - yh
        s = seg.s0 + u
        if self.closed and s >= self.length - CLOSE_SNAP:
            # The end of a closed path is its start: a point within CLOSE_SNAP of the end is
            # at s = 0, so a vehicle starting at s = 0 does not count a lap at its first step.
            s = 0.0
        return Projection(s, xh, yh, th, seg.k, seg.sgn, i, u, dx * dx + dy * dy)

    def project(self, x: float, y: float) -> Projection:
        """Global nearest point s_hat (eq. 5); the strictly closest segment wins, ties go
        to the earlier one."""
        px, py = float(x), float(y)
        best = None
        for i in range(len(self.segments)):
            c = self.candidate(i, px, py)
            if best is None or c.d2 < best.d2:
                best = c
        if not best.d2 == best.d2:  # only if the position is NaN
            raise ValueError(f"cannot project position ({x!r}, {y!r})")
        return best

    @staticmethod
    def errors_at(pr: Projection, x: float, y: float,
                  theta: float) -> tuple[float, float, float, float]:
        """Frenet errors of eq. (4) at the projection: (y_tilde, theta_tilde, s_hat, sgn)."""
        c = math.cos(pr.heading)
        sn = math.sin(pr.heading)
        y_tilde = pr.sgn * ((float(y) - pr.y) * c - (float(x) - pr.x) * sn)
        theta_tilde = pr.sgn * wrap_angle(float(theta) - pr.heading)
        return (y_tilde, theta_tilde, pr.s, pr.sgn)

    def frenet_errors(self, x: float, y: float, theta: float) -> tuple[float, float, float, float]:
        """Frenet errors of eq. (4) at the global s_hat: (y_tilde, theta_tilde, s_hat, sgn)."""
        return self.errors_at(self.project(x, y), x, y, theta)

    def pose_from_error(self, s: float, y_tilde0: float,
                        theta_tilde0: float) -> tuple[float, float, float]:
        """Pose (x, y, theta) whose Frenet errors at s are (y_tilde0, theta_tilde0):
        g(s) + sgn y_tilde0 n(s) with n the left normal, heading theta_hat(s) + sgn theta_tilde0
        (the paper's Sec. 4 initial conditions are placed at s = 0)."""
        x, y, th, k = self.evaluate(s)
        s_c = _clamp(self.wrap_s(s), 0.0, self.length)
        sgn = self._segment_at(s_c).sgn
        nx = -math.sin(th)
        ny = math.cos(th)
        return (x + sgn * y_tilde0 * nx, y + sgn * y_tilde0 * ny, th + sgn * theta_tilde0)

    def sample(self, n: int = 500) -> tuple[np.ndarray, np.ndarray]:
        """n points equally spaced in s (for plotting); a closed path ends at its start."""
        ss = np.linspace(0.0, self.length, int(n))
        pts = [self.evaluate(s) for s in ss[:-1]] + [self.segments[-1].end()]
        return (np.array([p[0] for p in pts]), np.array([p[1] for p in pts]))

    def __repr__(self) -> str:
        closed = ", closed" if self.closed else ""
        return f"Path({len(self.segments)} segments, length={self.length:.6g}{closed})"


class PathTracker:
    """The controller FMUs' committed projection state (docs/design.md, "Paths: projection").

    Until the first :meth:`commit` the projection is the global search of :meth:`Path.project`;
    afterwards it searches the window around the committed segment k: the parts of the
    segments within arc length W = 2 d_k + Lambda of s_k, walking forward from k, then backward
    (wrapping around on closed paths, no segment twice), the strictly closest winning and ties
    going to the candidate earliest along the path from the window's start.

    Typical use, one co-simulation step: ``pr = t.project(x, y)``; outputs from
    ``t.errors_at(pr, ...)`` and ``t.laps_for(pr)``; then ``t.commit(pr)``.
    """

    def __init__(self, path: Path):
        self.path = path
        self.index: int | None = None   # committed segment k (None: nothing committed)
        self.u: float = 0.0                # committed local arc length on segment k
        self.s: float = 0.0                # committed (wrapped) arc length
        self.laps: int = 0                 # committed lap count

    @property
    def committed(self) -> bool:
        return self.index is not None

    def _window(self, px: float, py: float) -> list | None:
        """Candidates (index, lo, hi) in order along the path from the window's start: the
        pieces of the segments inside the arc-length interval [s_k - W, s_k + W] on the path
        unrolled over its laps (closed) or cut to [0, length] (open), [lo, hi] in local arc
        length; on a closed path a segment counts twice where the window runs over the end into
        its own start.  None where the window holds a whole lap: the search is global."""
        path = self.path
        segs = path.segments
        n = len(segs)
        L = path.length
        # Arc lengths of the window are measured from the unwrapped s_k = s0_k + u_k (on the
        # last segment of a closed path the wrapped s would be 0).
        s_k = segs[self.index].s0 + self.u
        c = path.candidate(self.index, px, py)
        W = 2.0 * math.sqrt(c.d2) + path.window
        if path.closed and not 2.0 * W < L:
            return None
        a = s_k - W
        b = s_k + W
        base = 0.0  # arc length of the start of the lap the walk is on
        if not path.closed:
            a = max(a, 0.0)
            b = min(b, L)
        elif a < 0.0:
            base = -L  # the window starts on the previous lap
        j = path._segment_index_at(a - base)
        pieces = []
        for count in range(n + 1):
            seg = segs[j]
            start = base + seg.s0
            if count > 0 and start > b:
                break
            pieces.append((j, min(max(0.0, a - start), seg.length), min(seg.length, b - start)))
            j += 1
            if j == n:
                if not path.closed:
                    break
                j = 0
                base = base + L
        return pieces

    def project(self, x: float, y: float) -> Projection:
        """Nearest point: global before the first commit, else the windowed local search."""
        if self.index is None:
            return self.path.project(x, y)
        px, py = float(x), float(y)
        window = self._window(px, py)
        if window is None:
            return self.path.project(x, y)
        best = None
        for i, lo, hi in window:
            c = self.path.candidate(i, px, py, lo, hi)
            if best is None or c.d2 < best.d2:
                best = c
        if not best.d2 == best.d2:
            raise ValueError(f"cannot project position ({x!r}, {y!r})")
        return best

    def laps_for(self, pr: Projection) -> int:
        """Lap count at projection ``pr`` (0 on open paths and before the first commit)."""
        if not self.path.closed or self.index is None:
            return self.laps
        half = self.path.length / 2.0
        ds = pr.s - self.s
        if ds < -half:
            return self.laps + 1
        if ds > half:
            return self.laps - 1
        return self.laps

    errors_at = staticmethod(Path.errors_at)

    def errors(self, x: float, y: float, theta: float) -> tuple[float, float, float, float]:
        """(y_tilde, theta_tilde, s, sgn) of eq. (4) at this tracker's projection (not committed)."""
        return Path.errors_at(self.project(x, y), x, y, theta)

    def commit(self, pr: Projection) -> None:
        """Make ``pr`` the committed nearest point (as the FMU does at each doStep)."""
        self.laps = self.laps_for(pr)
        self.index = int(pr.index)
        self.u = float(pr.u)
        self.s = float(pr.s)
