"""Design conditions of Theorems 1-2 (Xue & Yong, "Robust Tracking of
Curvature-Constrained Paths for Uncertain Dubins Systems").

The controller (eq. 8-9) has two tuning parameters, p (shape of the invariant
set S, eq. 11-13) and q (slope of the sliding manifold, eq. 9 and 18), plus the
intercept (y/R)_d of S with the y_tilde/R axis (eq. 10-12).  This module checks
them against the disturbance bounds d1_bar, d2_bar of the plant (eq. 1):

* eq. (19)  admissible disturbances:  (1 - d2_bar) >= 0.5 (1 + d1_bar)
* eq. (13)  p_min <= p < 1,  p_min = 1 - (1 - d2_bar)/(1 + d1_bar)
* eq. (18)  p_min <= q <= (1 - d2_bar)/(1 + d1_bar)
* eq. (10)  min |R_hat| >= R_low = 2R/(1-p) - (y/R)_d R
* Remark 1  the largest S uses p = p_min and (y/R)_d = 1.

and the condition that Theorem 1's proof needs beyond them (docs/design.md, "Theorem 1: the
missing condition q >= p"):

* q >= p, so that eq. (18) becomes max(p, p_min) <= q <= q_max, which needs p <= q_max.

``DesignParameters.allow_q_below_p`` admits q < p, the paper's conditions alone (as the
IsmController FMU's parameter of the same name does); S is then not invariant.

This is the Python reference of fmu_src/lib/design.c (with :mod:`ism_controller.invariant_set`
for the membership in S), which the IsmController FMU checks its parameters with.

Inequality comparisons allow a slack of ``TOL`` in favour of the user, so that
a p or q typed as the rounded bound (or computed in a slightly different order,
e.g. in C) is not rejected for a last-bit difference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

TOL = 1e-12

# Condition names used in Violation.condition; other modules (and the C FMU
# logs) refer to them, so they are fixed strings.
COND_DBAR = "eq. (1) disturbance bounds d_bar"
COND_ADMISSIBLE = "eq. (19) admissible disturbances"
COND_P = "eq. (13) p range"
COND_Q = "eq. (18) q range"
COND_RADIUS = "eq. (10) minimum path radius"
COND_Y_R_D = "eq. (10) (y/R)_d range"
COND_R_V = "eq. (2) R and v"
COND_PHI = "eq. (16) boundary layer phi"
COND_Q_AT_LEAST_P = "Theorem 1, corrected"

#: where the proof of the corrected Theorem 1 is written down (cited by the FMU's refusal too)
THEOREM1_SECTION = 'docs/design.md, "Theorem 1: the missing condition q >= p"'


@dataclass(frozen=True)
class DesignParameters:
    """Controller design parameters; defaults are the paper's Sec. 4 values."""

    R: float = 0.8
    v: float = 0.8
    d1_bar: float = 0.1
    d2_bar: float = 0.1
    p: float = 0.182
    q: float = 0.59
    y_R_d: float = 1.0
    #: admit q < p (the paper's eq. 13 and 18 alone), for reproducing the paper's conditions;
    #: S is then not invariant
    allow_q_below_p: bool = False


@dataclass(frozen=True)
class Violation:
    """One failed design condition: ``condition`` names the equation,
    ``message`` states the value and the admissible range."""

    condition: str
    message: str

    def __str__(self) -> str:
        return f"{self.condition}: {self.message}"


@dataclass
class DesignReport:
    """Result of :func:`check_design`.

    ``p_min``, ``q_range`` and ``admissible`` are NaN / (NaN, NaN) / False when
    the disturbance bounds themselves are invalid (they are then meaningless).
    ``q_range`` is the paper's eq. (18); ``q_range_corrected`` the corrected range
    [max(p, p_min), q_max] (empty, low > high, when p > q_max).
    ``R_low`` is +inf when p >= 1 (eq. 10 has no finite bound there).
    """

    ok: bool
    violations: list[Violation]
    p_min: float
    q_range: tuple[float, float]
    R_low: float
    admissible: bool
    notes: list[str] = field(default_factory=list)
    q_range_corrected: tuple[float, float] = (math.nan, math.nan)

    def raise_if_invalid(self) -> None:
        """Raise ValueError listing every violated condition."""
        if self.violations:
            raise ValueError(
                "invalid iSM design:\n" + "\n".join(f"  - {v}" for v in self.violations)
            )


def _check_dbar(name: str, d_bar: float) -> None:
    if not (0.0 <= d_bar < 1.0):
        raise ValueError(
            f"{name} = {d_bar!r} is outside [0, 1): the disturbance bounds of eq. (1) "
            "must satisfy 0 <= d_i_bar < 1"
        )


def _ratio(d1_bar: float, d2_bar: float) -> float:
    # The worst-case ratio (1 + d2)/(1 + d1) over the disturbance box, shared by
    # eq. (13), (18) and (19).
    return (1.0 - d2_bar) / (1.0 + d1_bar)


def p_min(d1_bar: float, d2_bar: float) -> float:
    """Lower bound of p in eq. (13): p_min = 1 - (1 - d2_bar)/(1 + d1_bar)."""
    _check_dbar("d1_bar", d1_bar)
    _check_dbar("d2_bar", d2_bar)
    return 1.0 - _ratio(d1_bar, d2_bar)


def q_range(d1_bar: float, d2_bar: float) -> tuple[float, float]:
    """Admissible interval of q from eq. (18): [p_min, (1 - d2_bar)/(1 + d1_bar)].

    The interval is empty (q_lo > q_hi) exactly when eq. (19) fails.
    """
    _check_dbar("d1_bar", d1_bar)
    _check_dbar("d2_bar", d2_bar)
    r = _ratio(d1_bar, d2_bar)
    return (1.0 - r, r)


def q_range_corrected(p: float, d1_bar: float, d2_bar: float) -> tuple[float, float]:
    """The q range of the corrected Theorem 1: eq. (18) with q >= p,
    [max(p, p_min), q_max]; empty (low > high) when p > q_max, where no q is admissible."""
    lo, hi = q_range(d1_bar, d2_bar)
    return (max(float(p), lo), hi)


def theorem1_corrected_message(params: DesignParameters) -> str | None:
    """Why the design violates the corrected Theorem 1 (q >= p, slack ``TOL`` in the user's
    favour), in the words of the IsmController FMU's refusal; None if q >= p.

    The FMU logs ``Inadmissible parameters (Theorem 1, corrected): <this message>``; the
    numbers are formatted as C's ``%g`` and ``%.6g`` format them, so the two are identical."""
    P = params
    if P.q >= P.p - TOL:
        return None
    q_max = _ratio(P.d1_bar, P.d2_bar)
    no_q_left = ""
    if P.p > q_max + TOL:
        no_q_left = (f", and no q is left: p is above q_max = {q_max:.6g} of eq. (18), "
                     f"choose p <= {q_max:.6g}")
    return (f"q = {P.q:g} < p = {P.p:g}{no_q_left}; the invariance proof needs sigma >= 0 on "
            "Gamma2 = 0, and sigma = (q - p)(y/R)_d < 0 at its corner with L2 = 0 "
            f"({THEOREM1_SECTION}). Set allow_q_below_p = true to run the paper's conditions "
            "alone; S is then not invariant.")


def disturbances_admissible(d1_bar: float, d2_bar: float) -> bool:
    """eq. (19): (1 - d2_bar) >= 0.5 (1 + d1_bar), i.e. the q interval of eq. (18)
    is non-empty."""
    _check_dbar("d1_bar", d1_bar)
    _check_dbar("d2_bar", d2_bar)
    return (1.0 - d2_bar) >= 0.5 * (1.0 + d1_bar) - TOL


def R_low(R: float, p: float, y_R_d: float = 1.0) -> float:
    """Minimum admissible path radius of eq. (10): R_low = 2R/(1-p) - (y/R)_d R.

    Parameters
    ----------
    R : float
        Minimum turning radius of the vehicle [m].
    p : float
        Shape of S, eq. (13).
    y_R_d : float
        (y/R)_d, the intercept of S.

    Returns
    -------
    float
        R_low [m].
    """
    if not R > 0.0:
        raise ValueError(f"R = {R!r} must be > 0 (minimum turning radius, eq. 2)")
    if not p < 1.0:
        raise ValueError(f"p = {p!r} must be < 1 (eq. 13); R_low of eq. (10) is unbounded")
    return 2.0 * R / (1.0 - p) - y_R_d * R




def radius_violations(path, r_low: float) -> list:
    """Indices of the segments of ``path`` whose |R_hat| is below ``r_low`` (eq. 10), with the
    slack 1e-12 in the user's favour (docs/design.md, "Paths: eq. (10) on the user's path")."""
    return [i for i, seg in enumerate(path.segments) if seg.radius < r_low - TOL]


def path_radius_violation(path, params: DesignParameters) -> str | None:
    """The IsmController's eq. (10) refusal message for ``path``, or None if R_hat_min >= R_low.

    It names the first segment with the smallest radius."""
    r_low = R_low(params.R, params.p, params.y_R_d)
    i = path.min_radius_segment
    if i is None or not path.min_radius < r_low - TOL:
        return None
    return (f"eq. (10) minimum path radius violated: segment {i} has |R_hat| = "
            f"{path.min_radius:g} m, below R_low = {r_low:g} m (R = {params.R:g}, "
            f"p = {params.p:g}, (y/R)_d = {params.y_R_d:g})")


def path_tube_violation(path, params: DesignParameters) -> str | None:
    """The IsmController's refusal of a path whose tube |y_tilde| < (y/R)_d R of S overlaps
    itself within one window of the projection, or None (docs/design.md, "Paths: exactness of
    the projection"; :meth:`ism_controller.path_geometry.Path.tube_overlap`)."""
    return path.tube_overlap(params.y_R_d * params.R)


def largest_invariant_set(d1_bar: float, d2_bar: float) -> tuple[float, float]:
    """Remark 1: the maximal S is obtained with p = p_min (eq. 13) and (y/R)_d = 1.

    Returns ``(p, y_R_d)``.
    """
    return (p_min(d1_bar, d2_bar), 1.0)


@dataclass(frozen=True)
class SuggestedDesign:
    """A complete admissible design for a vehicle and its disturbance bounds
    (:func:`suggest_design`): the parameters, eq. (10)'s R_low and why each value was chosen."""

    design: DesignParameters
    R_low: float
    reasons: tuple[str, ...]

    def options(self) -> str:
        """The design as ``ism-cosim`` options; every value by its exact repr, so the pasted
        design is the checked one (a rounded p_min would fall below eq. 13's bound)."""
        d = self.design
        return (f"--R {d.R!r} --v {d.v!r} --d1-bar {d.d1_bar!r} --d2-bar {d.d2_bar!r} "
                f"--p {d.p!r} --q {d.q!r} --y-R-d {d.y_R_d!r}")


def suggest_design(R: float, v: float, d1_bar: float, d2_bar: float) -> SuggestedDesign:
    """Remark 1's largest S (p = p_min, (y/R)_d = 1) and q = (1 + p)/2, inside the corrected
    q range [max(p, p_min), q_max].

    Along Boundary 4 of S (Gamma2 = 0) sigma runs linearly from (1 - q)(y/R)_d to
    (q - p)(y/R)_d (docs/design.md, "Theorem 1: the missing condition q >= p"), and Boundary 3
    mirrors it: q = (1 + p)/2 makes the smaller end, min(q - p, 1 - q)(y/R)_d, as large as it
    can be, the widest margin by which the sign law points into S on its boundary.  Raises
    ValueError when the bounds admit no design (eq. 1, 19) or R, v are not positive.

    Parameters
    ----------
    R : float
        Minimum turning radius [m].
    v : float
        Speed [m/s].
    d1_bar, d2_bar : float
        Disturbance bounds of eq. (1).

    Returns
    -------
    SuggestedDesign
        The design and its R_low.

    Raises
    ------
    ValueError
        When the bounds admit no design or R, v are not positive.
    """
    if not (R > 0.0 and v > 0.0 and math.isfinite(R) and math.isfinite(v)):
        raise ValueError(f"R = {R!r} and v = {v!r} must both be finite and > 0")
    pmin = p_min(d1_bar, d2_bar)
    if not disturbances_admissible(d1_bar, d2_bar):
        raise ValueError(f"d1_bar = {d1_bar:g}, d2_bar = {d2_bar:g} violate eq. (19), "
                         "(1 - d2_bar) >= 0.5 (1 + d1_bar): no q satisfies eq. (18)")
    lo, hi = q_range_corrected(pmin, d1_bar, d2_bar)
    middle = 0.5 * (1.0 + pmin)
    q = min(max(middle, lo), hi)
    design = DesignParameters(R=float(R), v=float(v), d1_bar=float(d1_bar),
                              d2_bar=float(d2_bar), p=pmin, q=q, y_R_d=1.0)
    chosen = (f"q = (1 + p)/2 = {q:.6g}" if q == middle else
              f"q = q_max = {q:.6g} ((1 + p)/2 = {middle:.6g} lies above eq. (18)'s upper end)")
    reasons = (
        f"p = p_min = 1 - (1 - d2_bar)/(1 + d1_bar) = {pmin:.6g} and (y/R)_d = 1: the largest S "
        "(Remark 1), which also gives the smallest R_low of eq. (10)",
        f"{chosen} in the corrected range [max(p, p_min), q_max] = "
        f"[{lo:.6g}, {hi:.6g}]: on the boundary of S sigma runs from (q - p)(y/R)_d to "
        "(1 - q)(y/R)_d, and this q makes the smaller end as large as it can be",
        f"R_low = 2R/(1 - p) - (y/R)_d R = {R_low(R, pmin, 1.0):.6g} m: every arc of the path "
        "needs |R_hat| >= R_low (eq. 10); no design with these bounds admits a tighter arc",
    )
    return SuggestedDesign(design=design, R_low=R_low(R, pmin, 1.0), reasons=reasons)


def check_design(
    params: DesignParameters,
    path_min_radius: float | None = None,
    phi: float = 0.0,
) -> DesignReport:
    """Check ``params`` against Theorems 1-2 (eq. 10, 13, 18, 19).

    ``path_min_radius`` is min |R_hat(s)| of the reference path (Assumption 1-B);
    when given, eq. (10) is checked.  ``phi`` is the boundary-layer width of
    eq. (15)-(16) (0 = pure sign law, eq. 8).  All failed conditions are
    collected rather than stopping at the first, so a user sees every fix needed.

    Parameters
    ----------
    params : DesignParameters
        The design.
    path_min_radius : float, optional
        min |R_hat(s)| of the path [m].
    phi : float
        Boundary-layer width; 0 is the sign law.

    Returns
    -------
    DesignReport
        The conditions of Theorems 1-2 and the violated ones (``violations``).
    """
    P = params
    violations: list[Violation] = []
    notes: list[str] = []

    if not (0.0 < P.R < math.inf and 0.0 < P.v < math.inf):
        violations.append(Violation(
            COND_R_V,
            f"R = {P.R!r} and v = {P.v!r} must both be finite and > 0 (curvature limit "
            "|omega/v| <= 1/R)"))

    dbar_ok = True
    for name, val in (("d1_bar", P.d1_bar), ("d2_bar", P.d2_bar)):
        if not (0.0 <= val < 1.0):
            dbar_ok = False
            violations.append(Violation(
                COND_DBAR, f"{name} = {val!r} must lie in [0, 1)"))

    if dbar_ok:
        pmin = p_min(P.d1_bar, P.d2_bar)
        qr = q_range(P.d1_bar, P.d2_bar)
        admissible = disturbances_admissible(P.d1_bar, P.d2_bar)
        if not admissible:
            violations.append(Violation(
                COND_ADMISSIBLE,
                f"(1 - d2_bar) = {1.0 - P.d2_bar:.6g} < 0.5 (1 + d1_bar) = "
                f"{0.5 * (1.0 + P.d1_bar):.6g}: no q satisfies eq. (18)"))
        if not (P.p >= pmin - TOL and P.p < 1.0):
            violations.append(Violation(
                COND_P, f"p = {P.p!r} must lie in [p_min, 1) = [{pmin:.6g}, 1)"))
        if not (qr[0] - TOL <= P.q <= qr[1] + TOL):
            violations.append(Violation(
                COND_Q, f"q = {P.q!r} must lie in [{qr[0]:.6g}, {qr[1]:.6g}]"))
    else:
        pmin = math.nan
        qr = (math.nan, math.nan)
        admissible = False

    if not (0.0 < P.y_R_d <= 1.0 + TOL):
        violations.append(Violation(
            COND_Y_R_D, f"(y/R)_d = {P.y_R_d!r} must lie in (0, 1]"))

    rlow = R_low(P.R, P.p, P.y_R_d) if P.p < 1.0 and P.R > 0.0 else math.inf
    if path_min_radius is not None:
        if not (path_min_radius >= rlow - TOL):
            violations.append(Violation(
                COND_RADIUS,
                f"path min |R_hat| = {path_min_radius:.6g} must be >= R_low = "
                f"2R/(1-p) - (y/R)_d R = {rlow:.6g}"))
    else:
        notes.append("eq. (10) not checked: no path radius given")

    q_at_least_p = theorem1_corrected_message(P) if dbar_ok else None
    if q_at_least_p is not None:
        if P.allow_q_below_p:
            notes.append(f"allow_q_below_p: q = {P.q:g} < p = {P.p:g} is admitted by the paper's "
                         "conditions alone; S is not invariant there (the error can leave S at "
                         f"the corner Gamma2 = L2 = 0, {THEOREM1_SECTION})")
        else:
            violations.append(Violation(COND_Q_AT_LEAST_P, q_at_least_p))

    if not (phi >= 0.0):
        violations.append(Violation(COND_PHI, f"phi = {phi!r} must be >= 0"))
    elif phi > 0.0:
        notes.append(
            "phi > 0 (eq. 15-16): convergence to zero is no longer guaranteed, "
            "errors become ultimately bounded")

    return DesignReport(
        ok=not violations,
        violations=violations,
        p_min=pmin,
        q_range=qr,
        R_low=rlow,
        admissible=admissible,
        notes=notes,
        q_range_corrected=q_range_corrected(P.p, P.d1_bar, P.d2_bar) if dbar_ok else (math.nan, math.nan),
    )


def format_design(params: DesignParameters, path_min_radius: float | None = None) -> str:
    """Human-readable Theorems 1-2 report (used by ``ism-cosim design``)."""
    P = params
    rep = check_design(P, path_min_radius)
    bad = {v.condition for v in rep.violations}

    def mark(cond: str) -> str:
        return "VIOLATED" if cond in bad else "ok"

    lines = [
        "iSM design check (Theorems 1-2)",
        f"  R = {P.R:g} m, v = {P.v:g} m/s, d1_bar = {P.d1_bar:g}, d2_bar = {P.d2_bar:g}",
        f"  p = {P.p:g}, q = {P.q:g}, (y/R)_d = {P.y_R_d:g}",
    ]
    if COND_DBAR in bad or COND_R_V in bad:
        lines.append(f"  {COND_DBAR} / {COND_R_V}: VIOLATED")
    else:
        lines += [
            f"  {COND_ADMISSIBLE}: (1-d2_bar) = {1 - P.d2_bar:.4f} >= 0.5(1+d1_bar) = "
            f"{0.5 * (1 + P.d1_bar):.4f}  [{mark(COND_ADMISSIBLE)}]",
            f"  {COND_P}: p_min = {rep.p_min:.4f} <= p = {P.p:g} < 1  [{mark(COND_P)}]",
            f"  {COND_Q}: {rep.q_range[0]:.4f} <= q = {P.q:g} <= {rep.q_range[1]:.4f}"
            f"  [{mark(COND_Q)}]",
            f"  {COND_Q_AT_LEAST_P} (q >= p): max(p, p_min) = {rep.q_range_corrected[0]:.4f} <= "
            f"q = {P.q:g} <= {rep.q_range_corrected[1]:.4f}  [" + (
                "admitted by allow_q_below_p" if P.allow_q_below_p and P.q < P.p - TOL
                else mark(COND_Q_AT_LEAST_P)) + "]",
        ]
    rad = "not checked" if path_min_radius is None else (
        f"path min |R_hat| = {path_min_radius:g} m  [{mark(COND_RADIUS)}]")
    lines.append(f"  {COND_RADIUS}: R_low = 2R/(1-p) - (y/R)_d R = {rep.R_low:.4f} m; {rad}")
    if COND_DBAR not in bad:
        lines.append(
            f"  Remark 1: largest S with p = p_min = {rep.p_min:.4f}, (y/R)_d = 1")
    lines.append("  result: " + ("OK" if rep.ok else "INVALID"))
    for v in rep.violations:
        lines.append(f"    - {v}")
    for n in rep.notes:
        lines.append(f"  note: {n}")
    return "\n".join(lines)
