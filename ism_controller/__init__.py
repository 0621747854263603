"""Reference Python implementation of the invariant sliding-mode (iSM) path
tracker of Xue & Yong, "Robust Tracking of Curvature-Constrained Paths for
Uncertain Dubins Systems": design conditions (Theorems 1-2), the invariant set
S (eq. 11-12), reference paths with Frenet geometry (eq. 4-5) and the control
law (eq. 8-9, 15-16).
"""

from .control_law import ism_outputs, omega, sigma
from .design import (DesignParameters, DesignReport, R_low, SuggestedDesign, Violation,
                     check_design, disturbances_admissible, format_design, largest_invariant_set,
                     p_min, q_range, q_range_corrected, suggest_design)
from .invariant_set import L1, L2, boundary, gamma1, gamma2, in_S, sliding_manifold
from .paths import (PATHS, Path, PathError, PathTracker, Projection, Segment, named_path,
                    paper_path, parse_path, plan_dubins, wrap_angle)

__all__ = [
    "DesignParameters", "DesignReport", "Violation", "R_low", "check_design",
    "disturbances_admissible", "format_design", "largest_invariant_set", "p_min", "q_range",
    "q_range_corrected", "suggest_design", "SuggestedDesign",
    "L1", "L2", "boundary", "gamma1", "gamma2", "in_S", "sliding_manifold",
    "PATHS", "Path", "PathError", "PathTracker", "Projection", "Segment", "named_path",
    "paper_path", "parse_path", "plan_dubins", "wrap_angle",
    "ism_outputs", "omega", "sigma",
]
