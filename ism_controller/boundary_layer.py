"""A candidate ultimate bound of the boundary-layer law (eq. 15-16) -- a conjecture.

The paper observes that with the boundary layer "the tracking errors become ultimately
bounded" and leaves the bound to future work (Remark after Theorem 2).  This module computes
the candidate derived in docs/boundary-layer-bound.md; read it there, with the step that is
missing for a proof.  In short, inside the layer the loop linearised about its equilibrium on
a path segment is the undamped oscillator of :mod:`ism_controller.sampling` with a quadratic
damper, so, for frozen disturbances, its energy never grows; the ultimate error is then

    |y_tilde|     <= Y_off + Delta + Y*(h)
    |theta_tilde| <= Delta * omega_n / (v (1 - d1_bar)) + Theta*(h)

- Y_off: the largest quasi-static offset |y_eq| of the layer on an arc (the turn rate the arc
  needs, ``sampling.layer_loop``), worst over the disturbance box (d1 = +d1_bar, d2 = -d2_bar)
  and the path's arcs (0 on lines);
- Delta: the largest jump of that equilibrium the loop can be handed at once: a curvature jump
  between consecutive segments (the last and the first of a closed path too; y_tilde changes
  sign with sign(R_hat), eq. 4) plus the move of the equilibrium across the disturbance box
  (a telegraph switch);
- omega_n: the layer's natural frequency (largest over the path and the box); a jump Delta
  leaves an oscillation of amplitude Delta in y_tilde and Delta omega_n / (v(1+d1)) in
  theta_tilde;
- Y*(h), Theta*(h): the sampled loop's limit cycle (``sampling.limit_cycle``), worst over a
  line and the tightest arc.

It holds only while the sampled loop stays in the layer, i.e. for h below
:func:`ism_controller.sampling.predicted_onset_step` (``layer_holds``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from .design import DesignParameters
from .sampling import layer_loop, limit_cycle, predicted_onset_step

__all__ = ["UltimateBound", "ultimate_bound"]


@dataclass(frozen=True)
class UltimateBound:
    """The candidate bound and its parts (module docstring); NaN where the layer cannot give
    the turn rate an arc needs (no equilibrium inside the layer)."""

    y_tilde: float       # predicted ultimate |y_tilde| [m]
    theta_tilde: float   # predicted ultimate |theta_tilde| [rad]
    y_offset: float      # Y_off [m]
    jump: float          # Delta [m]
    y_cycle: float       # Y*(h) [m]
    theta_cycle: float   # Theta*(h) [rad]
    omega_n: float       # [rad/s]
    onset_h: float       # predicted onset step of sampling-induced chattering [s]
    layer_holds: bool    # h < onset_h: the bound applies

    @classmethod
    def undefined(cls, onset_h: float = math.nan) -> UltimateBound:
        nan = math.nan
        return cls(nan, nan, nan, nan, nan, nan, nan, onset_h, False)


def _segments(path) -> list[tuple[float, float]]:
    """(|R_hat|, sign(R_hat)) of the path's segments in order (inf, +1 on lines)."""
    return [(seg.radius, seg.sgn) for seg in path.segments]


def ultimate_bound(design: DesignParameters, phi: float, path, h: float,
                   ordering: str = "gauss-seidel", d1_bar: float | None = None,
                   d2_bar: float | None = None) -> UltimateBound:
    """The candidate ultimate bound for the boundary layer ``phi`` > 0 on ``path`` (an
    :class:`ism_controller.paths.Path`) at step ``h``.  ``d1_bar``, ``d2_bar`` are the bounds of
    the disturbance actually applied (default: the design's)."""
    phi = float(phi)
    if not (math.isfinite(phi) and phi > 0):
        raise ValueError(f"the boundary-layer bound needs phi > 0, got {phi!r}")
    d1b = design.d1_bar if d1_bar is None else abs(float(d1_bar))
    d2b = design.d2_bar if d2_bar is None else abs(float(d2_bar))
    d = replace(design, d1_bar=d1b, d2_bar=d2b)
    segs = _segments(path)
    r_min = min(r for r, _ in segs)
    try:
        onset = predicted_onset_step(phi, d, ordering, R_hat=r_min, d1=d1b, d2=-d2b)
        # offsets at the two corners of the disturbance box: largest (+d1, -d2), smallest (-d1, +d2)
        off = []
        for r, _ in segs:
            hi = abs(layer_loop(phi, d, r, d1b, -d2b).y_eq)
            lo = abs(layer_loop(phi, d, r, -d1b, d2b).y_eq)
            off.append((lo, hi))
        w_n = max(layer_loop(phi, d, r, d1b, d2b).omega_n for r in {r_min, math.inf})
        cycles = [limit_cycle(layer_loop(phi, d, r, d1b, -d2b), h, ordering)
                  for r in {r_min, math.inf}]
    except ValueError:
        return UltimateBound.undefined()
    y_off = max(hi for _, hi in off)
    move = max(hi - lo for lo, hi in off)
    curv = 0.0
    nxt = list(zip(off, segs))[1:] + (list(zip(off, segs))[:1] if getattr(path, "closed", False) else [])
    for (a, (_, sa)), (b, (_, sb)) in zip(zip(off, segs), nxt):
        # y_eq = -|y_eq| in the frame of its segment; y_tilde is multiplied by sign(R_hat_b)
        # sign(R_hat_a) at the joint (eq. 4), so opposite turns add the offsets.
        if sa == sb:
            curv = max(curv, b[1] - a[0], a[1] - b[0])
        else:
            curv = max(curv, a[1] + b[1])
    jump = curv + move
    y_cyc = max(c.y_amplitude for c in cycles)
    th_cyc = max(c.theta_amplitude for c in cycles)
    a_min = d.v * (1.0 - d1b)
    return UltimateBound(
        y_tilde=y_off + jump + y_cyc,
        theta_tilde=jump * w_n / a_min + th_cyc,
        y_offset=y_off, jump=jump, y_cycle=y_cyc, theta_cycle=th_cyc, omega_n=w_n,
        onset_h=onset, layer_holds=bool(h < onset))
