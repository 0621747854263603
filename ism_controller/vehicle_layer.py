"""The boundary layer phi designed from the vehicle's actuator lag, delay and the sampling step
(docs/chattering.md, "The boundary layer designed from the vehicle"; ``ism-cosim design
--tau-omega T --delay-omega D --h H``).

Two widths come out of the predictions of :mod:`ism_controller.chattering_prediction`:

- ``phi_edge``: the smallest layer in which the predicted sigma oscillation no longer reaches
  the layer's edge (sigma_peak < phi), so that omega stops switching between +-v/R;
- ``phi_rate``: the smallest layer in which the oscillation that remains inside the layer
  changes omega's sign ``reduction`` times less often than the sign law's limit cycle, with
  the claimed tolerances of both predictions taken against it (the sign law's rate lowered by
  its ``tolerance``, the layer's raised by ``LAYER_TOLERANCE``).

Inside the layer the loop still oscillates (its linearisation is unstable with any lag or
delay; the (1 - cos) term of eq. (9) bounds it), with a heading amplitude that does not
depend on phi and a frequency omega_n ~ (v/R) sqrt((1 - q)/phi).  At phi_edge that frequency
is about the sign law's own, so omega keeps changing sign about as often; the rate falls like
1/sqrt(phi), and a reduction by 10 needs a layer about 100 times wider than phi_edge.  The
recommendation is the larger of the two; it comes with the rigorous bound of
:func:`ism_controller.boundary_layer.layer_bound` and its conditions (A1), (A2), and says so
when the recommended layer lies outside them.  That bound is proved for the continuous-time loop
without actuator dynamics: with lag, delay or sampling the measured errors are compared with
it, they are not guaranteed by it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from scipy.optimize import brentq

from .boundary_layer import LayerBound, layer_bound, phi_within_conditions
from .chattering_prediction import (LAYER_TOLERANCE, LayerCycle, LimitCycle,
                                    predict_layer_cycle, predict_limit_cycle, replace_vehicle)
from .design import DesignParameters

__all__ = ["PhiRecommendation", "recommend_phi", "REDUCTION"]

#: the default factor by which the recommended layer lowers omega's sign changes
REDUCTION = 10.0

_PHI_RANGE = (1e-9, 1e3)


@dataclass(frozen=True)
class PhiRecommendation:
    """:func:`recommend_phi`'s answer (module docstring).  ``sign_law``: the predicted cycle
    without a layer; ``layer``: the predicted cycle inside the recommended layer (on a line);
    ``bound``: the rigorous bound for ``phi`` on the path's segments; ``phi_conditions_max``:
    the largest phi within (A1) and (A2) on every segment (NaN if none)."""

    phi: float
    phi_edge: float
    phi_rate: float
    reduction: float
    sign_law: LimitCycle
    layer: LayerCycle
    bound: LayerBound
    phi_conditions_max: float
    notes: tuple[str, ...]

    @property
    def within_conditions(self) -> bool:
        return self.bound.holds

    def as_dict(self) -> dict:
        out = asdict(self)
        out["bound"] = self.bound.as_dict()
        out["within_conditions"] = self.within_conditions
        return out

    def lines(self) -> list[str]:
        s, c = self.sign_law, self.layer
        out = ["boundary layer from the vehicle (docs/chattering.md; predicted on a line, "
               "d = 0):",
               f"  sign law (phi = 0), predicted ({s.method}): switching rate "
               f"{s.switching_rate:.4g}/s, amplitudes theta_tilde {s.amplitude_theta_tilde:.4g} "
               f"rad, y_tilde {s.amplitude_y_tilde * 1e3:.4g} mm, sigma {s.amplitude_sigma:.4g}"
               + ("" if s.valid else f" (outside the validity range: {s.reason})"),
               f"  phi_edge = {self.phi_edge:.4g}: the smallest layer whose predicted sigma "
               "oscillation stays inside it (omega stops switching between +-v/R)",
               f"  phi_rate = {self.phi_rate:.4g}: the smallest layer in which omega changes "
               f"sign {self.reduction:g} times less often than the sign law",
               f"  recommended phi = {self.phi:.4g}; predicted inside it: switching rate "
               f"{c.switching_rate:.4g}/s, theta_tilde {c.amplitude_theta_tilde:.4g} rad, "
               f"y_tilde {c.amplitude_y_tilde * 1e3:.4g} mm, sigma peak {c.sigma_peak:.4g} "
               f"= {c.sigma_peak / self.phi:.2f} phi"]
        out += [f"  note: {n}" for n in self.notes]
        return out + self.bound.lines()


def _solve_log(f, what: str) -> float:
    """The phi in _PHI_RANGE where the decreasing f(phi) crosses 0 (bisection on log phi)."""
    lo, hi = (math.log(x) for x in _PHI_RANGE)
    if f(math.exp(lo)) <= 0:
        return _PHI_RANGE[0]
    if f(math.exp(hi)) > 0:
        raise ValueError(f"no boundary layer up to phi = {_PHI_RANGE[1]:g} gives {what}")
    # xtol on log phi: phi to a relative 1e-9, far below the predictions' accuracy
    return math.exp(brentq(lambda x: f(math.exp(x)), lo, hi, xtol=1e-9))


def recommend_phi(design: DesignParameters, *, v: float, R: float, tau_omega: float,
                  delay_omega: float, h: float, ordering: str, radii=(math.inf,),
                  reduction: float = REDUCTION) -> PhiRecommendation | None:
    """The recommended boundary layer (module docstring) for the vehicle (v, R) with lag
    ``tau_omega``, delay ``delay_omega``, step ``h`` and ``ordering``, on a path of segments of
    radius ``radii`` (|R_hat| [m], inf: a line); None when the sign law does not chatter
    (tau = delay = h = 0).  The layer's edge is judged on the tightest arc with the worst
    constant disturbance d1 = +d1_bar, d2 = -d2_bar (its equilibrium offset, as
    :func:`ism_controller.sampling.predicted_onset_step`), the switching rate on a line."""
    if not (math.isfinite(reduction) and reduction >= 1.0):
        raise ValueError(f"reduction = {reduction!r} must be a finite number >= 1")
    kw = dict(v=v, R=R, tau_omega=tau_omega, delay_omega=delay_omega, h=h, ordering=ordering)
    sign_law = predict_limit_cycle(design, **kw)
    if not math.isfinite(sign_law.switching_rate):
        return None
    radii = [float(r) for r in radii] or [math.inf]
    tightest = min(radii)
    worst = dict(R_hat=tightest, d1=design.d1_bar, d2=-design.d2_bar)

    def leaves(phi: float) -> float:
        c = predict_layer_cycle(design, phi=phi, **kw, **worst)
        return c.sigma_peak / phi - 1.0 if c.valid and math.isfinite(c.sigma_peak) else 1.0

    # the rate target with both predictions' claimed tolerances against it, so that the
    # measured rates fall by at least ``reduction``
    sign_rate_low = sign_law.switching_rate * (1.0 - min(sign_law.tolerance, 0.5))

    def too_fast(phi: float) -> float:
        c = predict_layer_cycle(design, phi=phi, **kw)
        return (c.switching_rate * (1.0 + LAYER_TOLERANCE) * reduction / sign_rate_low - 1.0
                if c.valid else 1.0)

    phi_edge = _solve_log(leaves, "a sigma oscillation inside the layer")
    phi_rate = _solve_log(too_fast, f"a switching rate {reduction:g} times below the sign law's")
    phi = max(phi_edge, phi_rate)
    layer = predict_layer_cycle(design, phi=phi, **kw)
    vehicle = replace_vehicle(design, v, R)
    bound = layer_bound(vehicle, phi, radii=radii)
    cond_max = phi_within_conditions(vehicle, radii)
    notes = []
    if not sign_law.valid:
        notes.append(f"the sign law's rate is outside the prediction's validity range "
                     f"({sign_law.reason}); the recommendation rests on its approximate value")
    if not bound.holds:
        if math.isnan(cond_max):
            notes.append("no phi > 0 meets the bound's conditions (A1), (A2) for this design "
                         "and path: the bound below is not guaranteed")
        else:
            at = predict_layer_cycle(design, phi=cond_max, **kw)
            notes.append(f"the recommended phi lies outside the bound's conditions, which need "
                         f"phi <= {cond_max:.4g}; there the predicted switching rate is "
                         f"{at.switching_rate:.4g}/s, {sign_law.switching_rate / at.switching_rate:.3g}"
                         " times below the sign law's" if at.valid and at.switching_rate > 0 else
                         f"the recommended phi lies outside the bound's conditions, which need "
                         f"phi <= {cond_max:.4g}")
    notes.append("the bound is proved for the continuous-time loop without lag or delay: with "
                 "them the errors are measured against it, not guaranteed by it")
    return PhiRecommendation(phi=phi, phi_edge=phi_edge, phi_rate=phi_rate,
                             reduction=float(reduction), sign_law=sign_law, layer=layer,
                             bound=bound, phi_conditions_max=cond_max, notes=tuple(notes))
