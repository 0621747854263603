"""The guarantee of the sampled loop: the controller at step h with a zero-order hold.

docs/sampled-loop.md proves what is computed here.  The importer holds the controller's
command over a communication step, so the command in force at time t was computed from the
state at an earlier time t - a, with the *command age* a <= h_a:

    h_a = h + delay_omega        (Gauss-Seidel)
    h_a = 2 h + delay_omega      (Jacobi: one more step of delay)

Along every solution sigma (eq. 9) moves at most at |sigma'| <= (v/R) |sin theta_tilde| C with

    C = (1 + d1_bar)(1 - q + R kappa_bar) + (1 + d2_bar)                  (Identity 1)

so the held command differs from the continuous-time one only where |sigma| <= (v/R) C h_a.
Three results follow (``sigma_B = (y/R)_d min(q - p, 1 - q)``, the smallest sigma on
Boundaries 3-4 of S):

- **S at step h** (Theorem S_h): S is forward invariant on the whole path, for Gauss-Seidel
  and Jacobi and every disturbance within the bounds, if
  h_a < (sigma_B - phi)/M_S - tau_omega ln(2/(1 - u_req)), M_S = (v/R) max C over S.  The
  margin by which S is inflated is zero: the step enters the condition, not the set.
- **The sign law's band** (phi = 0): ultimately |sigma| <= e*, |y_tilde| <= R e*/(1 - q),
  1 - cos theta_tilde <= 2 e*, with e* the fixed point of e -> (v/R) C h_a 2 sqrt(e)
  (order h_a^2) capped by (v/R) C h_a.
- **The boundary layer at step h** (phi > 0, (A1), (A2)): the held command is sat(sigma/phi)
  with an error of at most eps = (v/R) C h_a sin(theta*)/phi; K = {|sigma| <= phi,
  |y_tilde| <= Y0} is forward invariant on the whole path if gamma + eps_K < 1, and the
  bounds of docs/boundary-layer-bound.md hold with gamma + eps* in place of gamma.

``h_max`` is the largest step at which every invariant set the design claims at h = 0 (S,
and K with a boundary layer within (A1)-(A2)) stays proved; S is the tube the user chose
through (y/R)_d.  The actuator lag tau_omega is covered for S only; the bands and K are
proved for tau_omega = 0 (the delay is covered everywhere, as command age).

``h_max`` (with ``s_invariance_age`` and ``layer_invariance_age``) is the Python reference of
fmu_src/lib/sampled_loop.c, which the IsmController FMU's doStep compares its communication step
with (parameter ``sampling_check``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from .boundary_layer import SCOPE_NONE, SCOPE_PATH, SCOPE_SEGMENT, layer_bound
from .design import DesignParameters, check_design

__all__ = ["ORDERINGS", "command_age", "sigma_rate_factor", "u_required", "s_invariance_age",
           "layer_invariance_age", "sign_law_band", "layer_band", "h_max", "SampledGuarantee",
           "sampled_guarantee", "SCOPE_PATH", "SCOPE_SEGMENT", "SCOPE_NONE", "PROOF_SECTION"]

ORDERINGS = ("gauss-seidel", "jacobi")
#: where the proofs are written down
PROOF_SECTION = "docs/sampled-loop.md"

_FIXED_POINT_ITERATIONS = 200


def _age_factor(ordering: str) -> int:
    if ordering == "gauss-seidel":
        return 1
    if ordering == "jacobi":
        return 2
    raise ValueError(f"unknown ordering {ordering!r}; choose one of {', '.join(ORDERINGS)}")


def command_age(h: float, ordering: str = "gauss-seidel", delay_omega: float = 0.0) -> float:
    """The largest age h_a of the command in force: h (Gauss-Seidel) or 2h (Jacobi), plus the
    actuator's transport delay."""
    h = float(h)
    if not (math.isfinite(h) and h >= 0.0):
        raise ValueError(f"h must be a finite number >= 0, got {h!r}")
    if not (math.isfinite(delay_omega) and delay_omega >= 0.0):
        raise ValueError(f"delay_omega must be a finite number >= 0, got {delay_omega!r}")
    return _age_factor(ordering) * h + float(delay_omega)


def _beta(d: DesignParameters) -> float:
    return (1.0 + d.d1_bar) / (1.0 - d.d2_bar)


def _kappa_bar(radius: float, y_max: float) -> float:
    """The largest curvature term 1/(|R_hat| - y_tilde) over y_tilde <= y_max (0 on a line)."""
    if math.isinf(radius):
        return 0.0
    return 1.0 / (radius - y_max) if radius > y_max else math.inf


def sigma_rate_factor(d: DesignParameters, kappa_bar: float) -> float:
    """C of Identity 1: |sigma'| <= (v/R) |sin theta_tilde| C for every command |u| <= 1 and
    every disturbance within the bounds, where the curvature term is at most kappa_bar."""
    return (1.0 + d.d1_bar) * (1.0 - d.q + d.R * kappa_bar) + (1.0 + d.d2_bar)


def u_required(d: DesignParameters, radius: float) -> float:
    """The smallest turn command (in units of v/R) that keeps Gamma2' >= 0 on all of
    Boundary 4 of S on a segment of radius |R_hat| (the appendix's derivative of Gamma2):
    beta [(1 - p) + 2 R/(|R_hat| + (y/R)_d R)]/2, beta (1 - p)/2 on a line.  It is <= 1 for
    every design of Theorem 1 (equality at |R_hat| = R_low with p = p_min)."""
    curv = 0.0 if math.isinf(radius) else 2.0 * d.R / (radius + d.y_R_d * d.R)
    return _beta(d) * ((1.0 - d.p) + curv) / 2.0


def _sigma_B(d: DesignParameters) -> float:
    return d.y_R_d * min(d.q - d.p, 1.0 - d.q)


def _M_S(d: DesignParameters, radii) -> float:
    """(v/R) max C over S on the path's segments (|y_tilde| <= (y/R)_d R in S)."""
    return d.v / d.R * max(sigma_rate_factor(d, _kappa_bar(r, d.y_R_d * d.R)) for r in radii)


def s_invariance_age(d: DesignParameters, radii, phi: float = 0.0,
                     tau_omega: float = 0.0) -> float:
    """The supremum of the command ages h_a at which S stays forward invariant (Theorem S_h):
    (sigma_B - phi)/M_S - tau_omega ln(2/(1 - u_req)); 0 when no age is (a lag with
    u_req >= 1, or phi >= sigma_B).  Needs the design of the corrected Theorem 1."""
    radii = [float(r) for r in radii]
    window = (_sigma_B(d) - phi) / _M_S(d, radii)
    if tau_omega > 0.0:
        u_req = max(u_required(d, r) for r in radii)
        if not u_req < 1.0:
            return 0.0
        window -= tau_omega * math.log(2.0 / (1.0 - u_req))
    return max(window, 0.0)


def _sin_bound(g: float) -> float:
    """|sin theta| where 1 - cos theta <= g and |theta| <= pi/2."""
    g = min(max(g, 0.0), 1.0)
    return math.sqrt(g * (2.0 - g))


def layer_invariance_age(d: DesignParameters, phi: float, radii) -> float:
    """The supremum of the command ages at which K = {|sigma| <= phi, |y_tilde| <= Y0} stays
    forward invariant (Theorem K_h): min over segments of (1 - gamma)/A, with
    eps_K = A h_a = (v/R) C sin(theta_K) h_a/phi and 1 - cos theta_K = 2 phi in K; NaN when
    (A1) or (A2) fails (K is not claimed at h = 0 either)."""
    lb = layer_bound(d, phi, radii=radii)
    if not lb.holds:
        return math.nan
    s_k = _sin_bound(2.0 * phi)
    ages = []
    for seg in lb.segments:
        A = d.v / d.R * sigma_rate_factor(d, seg.kappa_bar) * s_k / phi
        ages.append((1.0 - seg.gamma) / A)
    return min(ages)


def h_max(d: DesignParameters, radii, ordering: str = "gauss-seidel", phi: float = 0.0,
          tau_omega: float = 0.0, delay_omega: float = 0.0) -> float:
    """The largest communication step at which the invariant sets the design claims stay
    proved (module docstring): the supremum; every h < h_max is covered.  0 when no step is
    (the delay alone uses up the margin), NaN when the design violates Theorem 1 itself."""
    radii = [float(r) for r in radii]
    if not check_design(d, min(radii), phi).ok:
        return math.nan
    age = s_invariance_age(d, radii, phi, tau_omega)
    if phi > 0.0 and tau_omega == 0.0:
        k_age = layer_invariance_age(d, phi, radii)
        if not math.isnan(k_age):
            age = min(age, k_age)
    return max(age - delay_omega, 0.0) / _age_factor(ordering)


@dataclass(frozen=True)
class Band:
    """An ultimate band of the sampled loop: sigma in [sigma_min, sigma_max], y_tilde in
    [y_tilde_min, y_tilde_max] and |theta_tilde| <= theta_tilde_max; NaN where not proved.
    ``eps`` is the held command's error (boundary layer) or the sigma band (sign law)."""

    sigma_min: float
    sigma_max: float
    y_tilde_min: float
    y_tilde_max: float
    theta_tilde_max: float
    eps: float
    proved: bool
    reason: str = ""


def _nan_band(reason: str, eps: float = math.nan) -> Band:
    nan = math.nan
    return Band(nan, nan, nan, nan, nan, eps, False, reason)


def sign_law_band(d: DesignParameters, radii, h_a: float) -> Band:
    """The sign law's ultimate band at command age h_a (Theorem B_h): the fixed point e* of
    e -> (v/R) C(e) h_a 2 sqrt(e), started at e_0 = (v/R) C_S h_a, with C(e) at the curvature
    bound of |y_tilde| <= R e/(1 - q); every level needs gamma(e) = beta (1 - q + R kappa_bar)
    < 1 on every segment and q > p_min."""
    radii = [float(r) for r in radii]
    beta = _beta(d)
    one_q = 1.0 - d.q
    if not beta * one_q < 1.0:
        return _nan_band(f"q = {d.q:g} <= p_min: no sigma band is proved")
    if h_a == 0.0:
        return Band(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, True)
    e = _M_S(d, radii) * h_a   # |sin| <= 1 in S

    def level_ok(e: float) -> tuple[bool, float, float]:
        y = d.R * e / one_q
        kb = [_kappa_bar(r, y) for r in radii]
        gam = max(beta * (one_q + d.R * k) for k in kb)
        C = max(sigma_rate_factor(d, k) for k in kb)
        return gam < 1.0, C, gam

    ok, C, gam = level_ok(e)
    if not ok:
        return _nan_band(f"gamma = {gam:.6g} >= 1 at the band's first level (sigma band "
                         f"{e:.3g}): the path's tightest arc is too tight for h_a = {h_a:g} s", e)
    for _ in range(_FIXED_POINT_ITERATIONS):
        nxt = min(e, d.v / d.R * C * h_a * _sin_bound(2.0 * e))
        if nxt >= e * (1.0 - 1e-12):
            break
        e = nxt
        ok, C, gam = level_ok(e)
    y = d.R * e / one_q
    return Band(-e, e, -y, y, math.acos(1.0 - min(2.0 * e, 1.0)), e, True)


def layer_band(d: DesignParameters, phi: float, radii, h_a: float) -> Band:
    """The boundary layer's ultimate bound at command age h_a (Theorem L_h): the bounds of
    docs/boundary-layer-bound.md with gamma + eps* for gamma, eps* the fixed point of
    eps -> (v/R) C h_a sin(theta(eps))/phi, 1 - cos theta(eps) = (gamma + 2 eps) phi, started
    at K's eps_K; needs (A1), (A2) and gamma + eps_K < 1 on every segment."""
    lb = layer_bound(d, phi, radii=radii)
    if not lb.holds:
        return _nan_band("(A1) or (A2) fails: " + "; ".join(lb.reasons or ["a segment breaks (A2)"]))
    beta, one_q = lb.beta, 1.0 - d.q
    segs = lb.segments
    A = max(d.v / d.R * sigma_rate_factor(d, s.kappa_bar) / phi for s in segs) * h_a
    eps = A * _sin_bound(2.0 * phi)
    if not lb.gamma + eps < 1.0:
        return _nan_band(f"gamma + eps_K = {lb.gamma:.6g} + {eps:.3g} >= 1: the held command "
                         f"can leave the layer's K at h_a = {h_a:g} s", eps)
    for _ in range(_FIXED_POINT_ITERATIONS):
        nxt = min(eps, A * _sin_bound((lb.gamma + 2.0 * eps) * phi))
        if nxt >= eps * (1.0 - 1e-12):
            break
        eps = nxt
    g = lb.gamma + eps
    return Band(sigma_min=-(beta * one_q + eps) * phi, sigma_max=g * phi,
                y_tilde_min=-d.R * g * phi / one_q,
                y_tilde_max=d.R * beta * phi + d.R * eps * phi / one_q,
                theta_tilde_max=math.acos(1.0 - min((lb.gamma + 2.0 * eps) * phi, 1.0)),
                eps=eps, proved=True)


@dataclass
class SampledGuarantee:
    """What the sampled loop guarantees at step h (module docstring), each number with its
    scope (:data:`SCOPE_PATH`, :data:`SCOPE_SEGMENT`, :data:`SCOPE_NONE`)."""

    h: float
    ordering: str
    phi: float
    tau_omega: float
    delay_omega: float
    h_age: float
    h_max: float
    S_h: dict
    K_h: dict | None
    band: Band
    band_scope: str
    reasons: list[str] = field(default_factory=list)

    def as_dict(self) -> dict:
        out = asdict(self)
        out["band"]["scope"] = self.band_scope
        del out["band_scope"]
        return out

    def lines(self) -> list[str]:
        """The report ``ism-cosim design --h`` prints."""
        law = "sign law" if self.phi == 0 else f"boundary layer phi = {self.phi:g}"
        out = [f"sampled loop ({PROOF_SECTION}; {law}, h = {self.h:g} s, {self.ordering}, "
               f"tau_omega = {self.tau_omega:g} s, delay_omega = {self.delay_omega:g} s):",
               f"  command age h_a = {self.h_age:g} s; h_max = {self.h_max:.6g} s "
               f"(the largest step at which the invariant sets below stay proved)"]
        s = self.S_h
        out.append(f"  S_h = S (margin 0) {s['scope']}: "
                   + ("proved" if s["proved"] else "NOT proved")
                   + f" (h_a < {s['age_limit']:.6g} s)")
        if self.K_h is not None:
            k = self.K_h
            out.append(f"  K_h = {{|sigma| <= phi, |y_tilde| <= {k['Y0'] * 1e3:.6g} mm}} "
                       f"{k['scope']} once entered: " + ("proved" if k["proved"] else "NOT proved")
                       + ("" if math.isnan(k["age_limit"]) else f" (h_a < {k['age_limit']:.6g} s)"))
        b = self.band
        if b.proved:
            out += [f"  band ({self.band_scope}): sigma in [{b.sigma_min:.4g}, {b.sigma_max:.4g}], "
                    f"y_tilde in [{b.y_tilde_min * 1e3:.4g}, {b.y_tilde_max * 1e3:.4g}] mm, "
                    f"|theta_tilde| <= {b.theta_tilde_max * 1e3:.4g} mrad"
                    + (f" (held-command error eps = {b.eps:.3g})" if self.phi > 0 else "")]
        else:
            out.append(f"  band: {SCOPE_NONE} ({b.reason})")
        out += [f"    - {r}" for r in self.reasons]
        return out


def sampled_guarantee(d: DesignParameters, radii, h: float, ordering: str = "gauss-seidel",
                      phi: float = 0.0, tau_omega: float = 0.0,
                      delay_omega: float = 0.0) -> SampledGuarantee:
    """Theorems S_h, K_h and the bands (module docstring) for ``d`` on segments of the given
    ``radii`` (|R_hat| in m, inf for a line) at step ``h``."""
    radii = [math.inf] if radii is None else [float(r) for r in radii]
    h_a = command_age(h, ordering, delay_omega)
    reasons: list[str] = []
    theorem1 = check_design(d, min(radii), phi).ok
    s_age = s_invariance_age(d, radii, phi, tau_omega) if theorem1 else 0.0
    if not theorem1:
        reasons.append("the design violates Theorems 1-2 (corrected): S is not invariant even "
                       "in continuous time")
    s_ok = theorem1 and h_a < s_age
    S_h = {"margin": 0.0, "proved": s_ok, "age_limit": s_age,
           "scope": SCOPE_PATH if s_ok else SCOPE_NONE}
    if tau_omega > 0:
        reasons.append("tau_omega > 0: the lag is covered for S_h (from a state that does not "
                       "reach the boundary of S before the first commands are in force), not for "
                       "K_h or the bands")
    if delay_omega > 0:
        reasons.append("delay_omega > 0: covered as command age, from the time the first "
                       "command is in force")
    K_h = None
    if phi > 0:
        lb = layer_bound(d, phi, radii=radii)
        k_age = layer_invariance_age(d, phi, radii) if theorem1 else math.nan
        k_ok = (tau_omega == 0 and not math.isnan(k_age) and h_a < k_age)
        K_h = {"Y0": lb.Y0, "phi": phi, "proved": k_ok, "age_limit": k_age,
               "scope": SCOPE_PATH if k_ok else SCOPE_NONE}
        band = layer_band(d, phi, radii, h_a) if theorem1 and tau_omega == 0 else _nan_band(
            "lag not covered" if tau_omega > 0 else "Theorem 1 fails")
    else:
        band = sign_law_band(d, radii, h_a) if theorem1 and tau_omega == 0 else _nan_band(
            "lag not covered" if tau_omega > 0 else "Theorem 1 fails")
    band_scope = SCOPE_SEGMENT if band.proved and s_ok else SCOPE_NONE
    if band.proved and not s_ok:
        band = _nan_band("S_h is not proved at this step", band.eps)
    return SampledGuarantee(h=float(h), ordering=ordering, phi=float(phi),
                            tau_omega=float(tau_omega), delay_omega=float(delay_omega),
                            h_age=h_a, h_max=h_max(d, radii, ordering, phi, tau_omega, delay_omega),
                            S_h=S_h, K_h=K_h, band=band, band_scope=band_scope, reasons=reasons)
