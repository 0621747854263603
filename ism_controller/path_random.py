"""Random admissible path documents for the tests and the Monte-Carlo study.

Every arc of the generated path has a radius >= ``radius`` (so a design with R_low <= radius
tracks it, eq. 10), closed documents really close (docs/design.md, "Paths: closed paths"), and
the generator retries a few times, cheaply, to keep the path from coming back within
2 * radius of itself (not guaranteed: a random path may still pass near an earlier part).
"""

from __future__ import annotations

import json
import math

import numpy as np

from .path_format import DEG, PathError, parse_path, path_document

__all__ = ["random_path_document"]

_TRIES = 20


def _far_from(points: np.ndarray, older: np.ndarray, gap: float) -> bool:
    if len(older) == 0 or len(points) == 0:
        return True
    d2 = ((points[:, None, :] - older[None, :, :]) ** 2).sum(axis=2)
    return bool(d2.min() >= gap * gap)


def _arc_points(x, y, th, kappa, length, step):
    n = max(2, int(math.ceil(length / step)) + 1)
    u = np.linspace(0.0, length, n)
    if kappa == 0.0:
        return np.column_stack((x + u * math.cos(th), y + u * math.sin(th))), (
            x + length * math.cos(th), y + length * math.sin(th), th)
    cx, cy = x - math.sin(th) / kappa, y + math.cos(th) / kappa
    r = 1.0 / abs(kappa)
    phi = math.atan2(y - cy, x - cx) + kappa * u
    end_phi = phi[-1]
    return (np.column_stack((cx + r * np.cos(phi), cy + r * np.sin(phi))),
            (cx + r * math.cos(end_phi), cy + r * math.sin(end_phi), th + kappa * length))


class _Grid:
    """Sampled points of the path so far in square cells of side ``gap``, so checking a new
    segment against the older path looks at nine cells, not at every point."""

    def __init__(self, gap: float):
        self.gap = gap
        self.cells: dict = {}

    def _key(self, p):
        return (int(math.floor(p[0] / self.gap)), int(math.floor(p[1] / self.gap)))

    def add(self, points: np.ndarray, index: int) -> None:
        for p in points:
            self.cells.setdefault(self._key(p), []).append((p[0], p[1], index))

    def clear_of(self, points: np.ndarray, before: int) -> bool:
        """No point of segments with index < ``before`` within ``gap`` of ``points``."""
        near = set()
        for p in points:
            i, j = self._key(p)
            near.update((i + a, j + b) for a in (-1, 0, 1) for b in (-1, 0, 1))
        old = [q[:2] for c in near for q in self.cells.get(c, ()) if q[2] < before]
        return _far_from(points, np.array(old).reshape(-1, 2), self.gap)


def _segments_open(rng, radius, n):
    x, y = (float(v) for v in rng.uniform(-5.0, 5.0, 2))
    th = float(rng.uniform(-180.0, 180.0))
    start = [x, y, th]
    th = th * DEG
    step = radius / 4.0
    grid = _Grid(2.0 * radius)
    grid.add(np.array([[x, y]]), 0)
    segs = []
    for i in range(n):
        for attempt in range(_TRIES):
            if rng.random() < 0.4:
                el = {"line": float(radius * rng.uniform(0.5, 3.0))}
                kappa, length = 0.0, el["line"]
            else:
                r = float(radius * rng.uniform(1.0, 3.0))
                ang = float(rng.uniform(20.0, 150.0) * rng.choice([-1.0, 1.0]))
                el = {"arc": [r, ang]}
                kappa, length = (1.0 if ang > 0 else -1.0) / r, r * abs(ang * DEG)
            pts, end = _arc_points(x, y, th, kappa, length, step)
            # Only parts of the path farther back than two segments can come back near it.
            if grid.clear_of(pts, i - 1) or attempt == _TRIES - 1:
                break
        segs.append(el)
        grid.add(pts, i + 1)
        x, y, th = end
    return json.dumps({"start": start, "segments": segs})


def _polygon(rng, radius, m, fillet):
    """A star-shaped polygon of m corners around the origin whose legs are long enough for
    fillets of radius ``fillet`` (scaled up until they are)."""
    ang = float(rng.uniform(0.0, 2.0 * math.pi)) + 2.0 * math.pi * (
        np.arange(m) + rng.uniform(-0.3, 0.3, m)) / m
    rho = rng.uniform(0.8, 1.2, m)
    scale = 2.0 * fillet * m / math.pi
    return [(float(scale * rho[i] * math.cos(ang[i])), float(scale * rho[i] * math.sin(ang[i])))
            for i in range(m)]


def _waypoints_open(rng, radius, n_legs, r):
    h = float(rng.uniform(-math.pi, math.pi))
    turns = [float(rng.uniform(-120.0, 120.0) * DEG) for _ in range(n_legs + 1)]
    turns[0] = 0.0
    turns[-1] = 0.0
    tan_len = [r * math.tan(abs(d) / 2.0) for d in turns]
    p = np.array(rng.uniform(-5.0, 5.0, 2))
    pts = [p.copy()]
    for i in range(n_legs):
        if i > 0:
            h = h + turns[i]
        for attempt in range(_TRIES):
            ell = tan_len[i] + tan_len[i + 1] + float(radius * rng.uniform(0.5, 3.0))
            q = p + ell * np.array([math.cos(h), math.sin(h)])
            seg = np.linspace(p, q, 8)
            older = np.array(pts[:-2]) if len(pts) > 2 else np.empty((0, 2))
            if _far_from(seg, older, 3.0 * radius + max(tan_len)) or attempt == _TRIES - 1:
                break
            # Turn the other way at this corner and try again.
            if i > 0:
                h = h - 2.0 * turns[i]
                turns[i] = -turns[i]
        pts.append(q)
        p = q
    return [[float(a), float(b)] for a, b in pts]


def random_path_document(rng: np.random.Generator, radius: float, *, form: str = "segments",
                         closed: bool = False, n_segments: int = 8) -> str:
    """A random admissible path document (about ``n_segments`` segments, every arc radius >=
    ``radius``) of the given form: ``"segments"``, ``"waypoints"`` or ``"poses"``."""
    if form not in ("segments", "waypoints", "poses"):
        raise ValueError(f"form must be 'segments', 'waypoints' or 'poses', got {form!r}")
    radius = float(radius)
    if not (math.isfinite(radius) and radius > 0.0):
        raise ValueError(f"radius must be a finite number > 0, got {radius!r}")
    n_segments = max(1, int(n_segments))
    r = radius * float(rng.uniform(1.0, 1.5))
    if form == "segments" and not closed:
        return _segments_open(rng, radius, n_segments)
    if form == "segments":
        # A closed chain of lines and arcs: the filleted polygon, written as segments.
        doc = random_path_document(rng, radius, form="waypoints", closed=True,
                                   n_segments=n_segments)
        return path_document(parse_path(doc))
    if form == "waypoints" and not closed:
        return json.dumps({"waypoints": _waypoints_open(rng, radius, max(1, n_segments // 2), r),
                           "radius": r})
    if form == "waypoints":
        m = max(3, n_segments // 2)
        for _ in range(_TRIES):
            pts = _polygon(rng, radius, m, r)
            doc = json.dumps({"waypoints": [list(p) for p in pts], "radius": r, "closed": True})
            try:
                parse_path(doc)
                return doc
            except PathError:
                r = radius  # the tightest fillets need the shortest legs
                continue
        raise RuntimeError("no closed waypoint polygon found")  # pragma: no cover
    # Poses: each Dubins leg has up to three segments.
    n_poses = max(2, n_segments // 3 + 1)
    if closed:
        pts = _polygon(rng, radius, max(3, n_poses), 1.5 * r)
        m = len(pts)
        poses = []
        for i in range(m):
            a, b = pts[i - 1], pts[(i + 1) % m]
            tangent = math.atan2(b[1] - a[1], b[0] - a[0]) / DEG
            poses.append([pts[i][0], pts[i][1], float(tangent + rng.uniform(-30.0, 30.0))])
        return json.dumps({"poses": poses, "radius": r, "closed": True})
    pts = _waypoints_open(rng, radius, n_poses - 1, 2.0 * r)
    poses = []
    for i, (px, py) in enumerate(pts):
        a, b = pts[max(i - 1, 0)], pts[min(i + 1, len(pts) - 1)]
        tangent = math.atan2(b[1] - a[1], b[0] - a[0]) / DEG
        poses.append([px, py, float(tangent + rng.uniform(-40.0, 40.0))])
    return json.dumps({"poses": poses, "radius": r})
