"""What every path-following controller FMU derives from its path at a pose (docs/design.md,
"Paths: projection"): the nearest point (the global search before the first step, the
:class:`~ism_controller.path_geometry.PathTracker`'s window after it), the Frenet errors of
eq. (4), the lap count and the path outputs s, path_length, laps, path_done, y_tilde,
theta_tilde.  The Python reference of fmu_src/lib/path_follower.c.
"""

from __future__ import annotations

from typing import NamedTuple

from .path_geometry import Path, PathTracker, Projection

__all__ = ["FrenetState", "frenet_state"]


class FrenetState(NamedTuple):
    """What every path-following controller FMU derives from the pose: the path, the nearest
    point, the Frenet errors of eq. (4) and the lap count (outputs ``laps``, ``path_length``,
    ``path_done``)."""

    path: Path
    projection: Projection
    y_tilde: float
    theta_tilde: float
    s: float
    sgn: float
    laps: int

    @property
    def path_done(self) -> bool:
        """The projection reached the end of an open path (never on a closed one)."""
        return bool(not self.path.closed and self.s >= self.path.length)


def frenet_state(target, x: float, y: float, theta: float) -> FrenetState:
    """The FMU's view of pose (x, y, theta) on ``target``: a :class:`Path` (the global search,
    as in Initialization Mode, lap count 0) or a :class:`PathTracker` (its projection and lap
    count from its committed state; the caller commits)."""
    if isinstance(target, PathTracker):
        path, pr = target.path, target.project(x, y)
        laps = target.laps_for(pr)
    else:
        path, pr, laps = target, target.project(x, y), 0
    y_t, th_t, s, sgn = Path.errors_at(pr, x, y, theta)
    return FrenetState(path, pr, y_t, th_t, s, sgn, laps)
