"""Reference paths and Frenet geometry (paper Sec. 2, eq. 4-5): the one import for paths.

The roles live in sibling modules, re-exported here:

- :mod:`ism_controller.path_geometry`: :class:`Segment`, :class:`Path` (nearest point of
  eq. 5, Frenet errors of eq. 4) and :class:`PathTracker` (the FMUs' windowed projection);
- :mod:`ism_controller.path_follower`: :func:`frenet_state`, what a controller FMU derives from
  its path at a pose (nearest point, Frenet errors, laps, path outputs);
- :mod:`ism_controller.path_format`: :func:`parse_path` for the ``path`` parameter string
  (built-in names and the segments, waypoints and poses JSON forms) and :func:`path_document`;
- :mod:`ism_controller.dubins`: the shortest Dubins path between two poses;
- :mod:`ism_controller.path_random`: random admissible path documents for tests and studies.

Everything follows docs/design.md, "Paths", to the operation: the controller FMUs implement
the same formulas in C and the two must agree to ~1e-12.
"""

from __future__ import annotations

from .dubins import DubinsWord, dubins_segments, dubins_words, plan_dubins
from .path_format import (BUILTIN_DOCUMENTS, DEG, DubinsLeg, PathError, format_number,
                          parse_path, path_document, plan_poses)
from .path_follower import FrenetState, frenet_state
from .path_geometry import TWO_PI, Path, PathTracker, Projection, Segment, wrap_angle
from .path_random import random_path_document

__all__ = [
    "TWO_PI", "DEG", "wrap_angle", "Segment", "Projection", "Path", "PathTracker",
    "FrenetState", "frenet_state",
    "PathError", "BUILTIN_DOCUMENTS", "PATHS", "parse_path", "path_document", "named_path",
    "paper_path", "load_path", "format_number",
    "DubinsWord", "DubinsLeg", "dubins_words", "plan_dubins", "dubins_segments", "plan_poses",
    "random_path_document",
]


def paper_path() -> Path:
    """The Sec. 4 path: left half circle of radius 2 from (0,4) to (0,0), a line
    to (4,0), a right half circle of radius 2 to (4,-4); length 4 pi + 4."""
    return parse_path(BUILTIN_DOCUMENTS["paper"])


def _builtin(name: str):
    return lambda: parse_path(BUILTIN_DOCUMENTS[name])


# name -> factory of the built-in path (its document in BUILTIN_DOCUMENTS).
PATHS = {name: _builtin(name) for name in BUILTIN_DOCUMENTS}


def named_path(name: str) -> Path:
    """Built-in path by name; :class:`PathError` (a ValueError) lists the known names.

    Any ``path`` parameter string (a name or a JSON document) works too: this is
    :func:`parse_path` without an R_low."""
    return parse_path(name)


def load_path(path, R_low=None) -> Path:
    """A :class:`Path` from a Path (returned as is), a built-in name or a JSON document
    (``R_low`` as in :func:`parse_path`)."""
    if isinstance(path, Path):
        return path
    return parse_path(path, R_low=R_low)
