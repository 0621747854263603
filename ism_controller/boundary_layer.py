"""The ultimate bound of the boundary-layer law eq. (15)-(16), proved in continuous time.

The paper observes that with the boundary layer "the tracking errors become ultimately
bounded" and leaves the bound to future work.  docs/boundary-layer-bound.md proves the bound
computed here and says what it does not cover (the sampled loop, the open regime of tight
arcs).  With b1 = 1 + d1, b2 = 1 + d2 of eq. (1), |d_i| <= d_i_bar, and

    beta  = (1 + d1_bar)/(1 - d2_bar),   p_min = 1 - 1/beta              (eq. 13)
    Y0    = R phi/(1 - q)
    kappa_bar = 1/(|R_hat| - Y0) on an arc, 0 on a line
    gamma = beta (1 - q + R kappa_bar),

the conditions beyond eq. (10), (13), (18), (19) are

- (A1) q >= p and phi <= (y/R)_d min(q - p, 1 - q): the law saturates on Boundaries 3 and 4,
  so the corrected Theorem 1 keeps S invariant (docs/design.md, "Theorem 1: the missing
  condition q >= p"); a boundary layer phi > 0 then needs q > p;
- (A2) q > p_min and gamma < 1 on the segment, i.e. |R_hat| > R_gamma = Y0 + R/(1/beta - (1 - q)).

On a segment followed long enough, from any initial error in S:

    limsup sigma   <= gamma phi            liminf sigma   >= -beta (1 - q) phi
    limsup y_tilde <= R beta phi           liminf y_tilde >= -R gamma phi/(1 - q)
    limsup (1 - cos theta_tilde) <= gamma phi

and on a path whose segments all satisfy (A2) the set K = {|sigma| <= phi, |y_tilde| <= Y0}
is forward invariant (``scope``: the limsups "per segment, ultimately", K "on the whole
path").  Without (A2) (a tight arc, R_low <= |R_hat| <= R_gamma) only the two
bounds that do not use it hold: liminf sigma >= -beta (1 - q) phi and
limsup y_tilde <= R beta phi.  The bound is continuous-time: it says nothing about a sampled
loop (h > 0), and it does not shrink with the disturbance bounds (at d = 0 it is the same
order, beta = 1).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from .design import TOL, DesignParameters, check_design

__all__ = ["SegmentBound", "LayerBound", "layer_bound", "R_gamma", "phi_within_conditions", "design_report",
           "plain_data"]

#: where the proof is written down
PROOF_SECTION = "docs/boundary-layer-bound.md"

#: the scope of a number of the design report (docs/sampled-loop.md, "The whole path in
#: continuous time"): a limsup holds on a segment followed long enough, an invariant set on
#: every segment and across the joints
SCOPE_PATH = "on the whole path"
SCOPE_SEGMENT = "per segment, ultimately"
SCOPE_NONE = "not guaranteed"


def _beta(design: DesignParameters) -> float:
    return (1.0 + design.d1_bar) / (1.0 - design.d2_bar)


def _slack(design: DesignParameters) -> float:
    """1/beta - (1 - q) of (A2): > 0 exactly when q > p_min."""
    return 1.0 / _beta(design) - (1.0 - design.q)


def R_gamma(design: DesignParameters, phi: float) -> float:
    """The smallest arc radius of (A2): |R_hat| > R_gamma = Y0 + R/(1/beta - (1 - q));
    +inf when q <= p_min (no arc qualifies, and neither does a line)."""
    slack = _slack(design)
    if not slack > 0.0:
        return math.inf
    return design.R * phi / (1.0 - design.q) + design.R / slack


def phi_within_conditions(design: DesignParameters, radii) -> float:
    """The largest phi that meets (A1), phi <= (y/R)_d min(q - p, 1 - q), and (A2),
    |R_hat| > :func:`R_gamma` (phi) on every segment of radius in ``radii`` (inf: a line);
    NaN when no phi > 0 does (q <= p, q <= p_min or an arc at or below R/(1/beta - (1 - q)))."""
    d = design
    slack = _slack(d)
    if not (d.q > d.p and slack > 0):
        return math.nan
    limit = d.y_R_d * min(d.q - d.p, 1.0 - d.q)
    for r in radii:
        if math.isfinite(r):
            # (A2) is strict: stay a relative 1e-9 inside it
            limit = min(limit, (r - d.R / slack) * (1.0 - d.q) / d.R * (1.0 - 1e-9))
    return limit if limit > 0 else math.nan


@dataclass(frozen=True)
class SegmentBound:
    """(A2) on one path segment: ``radius`` |R_hat| (inf on a line), ``kappa_bar`` the largest
    curvature term 1/(|R_hat| - y_tilde) over y_tilde <= Y0, ``gamma`` = beta (1 - q + R kappa_bar)."""

    index: int
    radius: float
    kappa_bar: float
    gamma: float
    a2: bool


@dataclass
class LayerBound:
    """The boundary-layer bound for a design, phi and path (module docstring).

    The bounds are NaN where the conditions they need fail: ``sigma_max``, ``y_tilde_min`` and
    ``theta_tilde_max`` need (A1) and (A2) on every segment, ``sigma_min`` and ``y_tilde_max``
    need (A1) and q > p_min only (they hold on tight arcs too).  ``gamma`` is the largest over
    the segments; ``breaking`` lists the segments that violate (A2)."""

    phi: float
    beta: float
    p_min: float
    Y0: float
    R_gamma: float
    a1: bool
    a2: bool
    gamma: float
    sigma_max: float
    sigma_min: float
    y_tilde_max: float
    y_tilde_min: float
    theta_tilde_max: float
    segments: list[SegmentBound]
    reasons: list[str] = field(default_factory=list)

    @property
    def breaking(self) -> list[SegmentBound]:
        return [s for s in self.segments if not s.a2]

    @property
    def holds(self) -> bool:
        """(A1) and (A2) on every segment: every bound applies."""
        return self.a1 and self.a2

    @property
    def K_holds(self) -> bool:
        """K = {|sigma| <= phi, |y_tilde| <= Y0} is forward invariant on the whole path."""
        return self.holds

    def scope(self) -> dict:
        """The scope of each number: the limsups (and liminfs) per segment, ultimately; the
        invariant set K (``K_sigma`` = phi, ``K_y_tilde`` = Y0) on the whole path, once
        entered; :data:`SCOPE_NONE` for a NaN."""
        def of(x: float, where: str) -> str:
            return SCOPE_NONE if math.isnan(x) else where

        out = {k: of(getattr(self, k), SCOPE_SEGMENT) for k in
               ("sigma_max", "sigma_min", "y_tilde_max", "y_tilde_min", "theta_tilde_max")}
        out["K"] = SCOPE_PATH if self.K_holds else SCOPE_NONE
        return out

    def as_dict(self) -> dict:
        out = asdict(self)
        out["holds"] = self.holds
        out["breaking"] = [s.index for s in self.breaking]
        out["K"] = {"sigma": self.phi, "y_tilde": self.Y0, "one_minus_cos_theta_tilde": 2 * self.phi}
        out["scope"] = self.scope()
        return out

    def lines(self) -> list[str]:
        """The report ``ism-cosim design --phi`` prints."""
        out = [f"boundary-layer bound ({PROOF_SECTION}; continuous time, phi = {self.phi:g}):",
               f"  beta = {self.beta:.6g}, Y0 = R phi/(1-q) = {self.Y0:.6g} m, "
               f"R_gamma = {self.R_gamma:.6g} m",
               f"  (A1) q >= p, phi <= (y/R)_d min(q - p, 1 - q): {'ok' if self.a1 else 'VIOLATED'}",
               f"  (A2) gamma < 1 on every segment (largest gamma = {self.gamma:.6g}): "
               + ("ok" if self.a2 else "VIOLATED on segment(s) "
                  + ", ".join(f"{s.index} (|R_hat| = {s.radius:g} m <= R_gamma)" for s in self.breaking))]
        for r in self.reasons:
            out.append(f"    - {r}")

        def show(x: float, scale: float = 1.0, unit: str = "") -> str:
            return "not guaranteed" if math.isnan(x) else f"{x * scale:.6g}{unit}"

        out += [f"  {SCOPE_PATH}, once inside K: "
                + (f"|sigma| <= phi, |y_tilde| <= Y0 = {self.Y0 * 1e3:.6g} mm, "
                   f"1 - cos theta_tilde <= 2 phi" if self.K_holds else SCOPE_NONE),
                f"  {SCOPE_SEGMENT} (a segment followed long enough; on paths of shorter "
                "segments only K holds):",
                f"    limsup sigma <= {show(self.sigma_max)}, liminf sigma >= {show(self.sigma_min)}",
                f"    limsup y_tilde <= {show(self.y_tilde_max, 1e3, ' mm')}, "
                f"liminf y_tilde >= {show(self.y_tilde_min, 1e3, ' mm')}",
                f"    limsup |theta_tilde| <= {show(self.theta_tilde_max, 1e3, ' mrad')}",
                "  continuous time (the sampled loop: docs/sampled-loop.md, ism-cosim design --h); "
                "none of these shrinks with d1_bar, d2_bar"]
        return out


def _segments(path) -> list[float]:
    """|R_hat| of each segment (inf on a line), in path order."""
    return [seg.radius for seg in path.segments]


def layer_bound(design: DesignParameters, phi: float, path=None,
                radii=None) -> LayerBound:
    """The bound of the module docstring for ``design`` and the boundary layer ``phi`` > 0 on
    ``path`` (an :class:`ism_controller.paths.Path`) or on segments of the given ``radii``
    (|R_hat| in m, inf for a line; default: one line).  The bounds are those of the design's
    d1_bar, d2_bar: run the loop with disturbances within them."""
    phi = float(phi)
    if not (math.isfinite(phi) and phi > 0.0):
        raise ValueError(f"the boundary-layer bound needs phi > 0 (eq. 16), got {phi!r}")
    d = design
    if path is not None:
        radii = _segments(path)
    radii = [math.inf] if radii is None else [float(r) for r in radii]
    beta = _beta(d)
    pmin = 1.0 - 1.0 / beta
    one_q = 1.0 - d.q
    y0 = d.R * phi / one_q
    reasons: list[str] = []
    rep = check_design(d, min(radii), phi)
    if not rep.ok:
        reasons += [f"Theorems 1-2: {v}" for v in rep.violations]
    a1_limit = d.y_R_d * min(d.q - d.p, one_q)
    a1 = rep.ok and d.q > d.p and phi <= a1_limit + TOL
    if not a1 and rep.ok:
        reasons.append(f"(A1): phi = {phi:g} must be <= (y/R)_d min(q - p, 1 - q) = {a1_limit:.6g}"
                       + (" (q > p strictly)" if not d.q > d.p else ""))
    if not d.q > pmin:
        reasons.append(f"(A2): q = {d.q:g} must be > p_min = {pmin:.6g}")
    segs = []
    for i, r in enumerate(radii):
        kb = 0.0 if math.isinf(r) else (1.0 / (r - y0) if r > y0 else math.inf)
        g = beta * (one_q + d.R * kb)
        segs.append(SegmentBound(i, r, kb, g, bool(d.q > pmin and g < 1.0)))
    a2 = all(s.a2 for s in segs)
    gamma = max(s.gamma for s in segs)
    nan = math.nan
    basic = a1 and d.q > pmin
    full = a1 and a2
    return LayerBound(
        phi=phi, beta=beta, p_min=pmin, Y0=y0, R_gamma=R_gamma(d, phi), a1=a1, a2=a2,
        gamma=gamma,
        sigma_max=gamma * phi if full else nan,
        sigma_min=-beta * one_q * phi if basic else nan,
        y_tilde_max=d.R * beta * phi if basic else nan,
        y_tilde_min=-d.R * gamma * phi / one_q if full else nan,
        theta_tilde_max=math.acos(1.0 - gamma * phi) if full and gamma * phi <= 1.0 else nan,
        segments=segs, reasons=reasons)


def plain_data(x):
    """JSON without NaN or Infinity (strict parsers refuse them): NaN as null, +-inf as the
    strings "inf", "-inf" (a line's radius)."""
    if isinstance(x, float):
        if math.isnan(x):
            return None
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return x
    if isinstance(x, dict):
        return {k: plain_data(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [plain_data(v) for v in x]
    return x


def design_report(design: DesignParameters, radii, phi: float = 0.0) -> dict:
    """The whole design report as plain data (``ism-cosim design --json``): the design,
    Theorems 1-2 with the corrected q range (:func:`ism_controller.design.check_design`),
    eq. (10) on the path's segments ``radii`` (|R_hat| in m, inf for a line; None: not checked)
    and, for phi > 0, the boundary-layer bound and its conditions (:func:`layer_bound`)."""
    rmin = None if radii is None else min(float(r) for r in radii)
    rep = check_design(design, rmin, phi)
    out = {
        "design": asdict(design),
        "phi": float(phi),
        "theorems_1_2": {
            "ok": rep.ok,
            "violations": [{"condition": v.condition, "message": v.message} for v in rep.violations],
            "p_min": rep.p_min, "q_range_eq18": list(rep.q_range),
            "q_range_corrected": list(rep.q_range_corrected), "admissible_eq19": rep.admissible,
            "notes": list(rep.notes)},
        "eq10": {"R_low": rep.R_low, "path_min_radius": rmin,
                 "checked": rmin is not None,
                 "ok": rmin is not None and not any(v.condition.startswith("eq. (10)")
                                                    for v in rep.violations)},
        "boundary_layer": None,
    }
    if phi > 0:
        out["boundary_layer"] = layer_bound(design, phi, radii=[math.inf] if radii is None
                                            else radii).as_dict()
    return plain_data(out)
