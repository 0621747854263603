"""The recommended boundary layer measured on the FMUs (``ism-cosim design --tau-omega T
--delay-omega D --h H``; docs/chattering.md, "The boundary layer designed from the vehicle").

Two closed loops of the scenario's vehicle, lag, delay, step and ordering on a straight line,
with no disturbance (the regime of the prediction), from the same initial error: the sign law
(phi = 0) and the recommended layer.  Each gives the cycle of
:func:`cosim.experiments.chattering.measure_result` over the last half of the run and
the late maxima of the errors, which are compared with the boundary-layer bound on a line.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, replace

__all__ = ["LayerCheck", "check_layer", "run_length"]

#: runs last at least this long [s], and this many sign-law and layer periods
_MIN_T_END = 20.0
_SIGN_LAW_PERIODS = 40
_LAYER_PERIODS = 8


@dataclass(frozen=True)
class LayerCheck:
    """Measured cycles (``sign_law``, ``layer``: MeasuredCycle) and, in the layer run, the late
    window's ``y_tilde_min``, ``y_tilde_max`` [m], ``sigma_min``, ``sigma_max`` and
    ``one_minus_cos_max`` (1 - cos theta_tilde); ``within_bound``: each inside the bound of
    ``bound`` (a LayerBound on a line), None where the bound gives no value; ``t_end`` [s]."""

    phi: float
    sign_law: object
    layer: object
    y_tilde_min: float
    y_tilde_max: float
    sigma_min: float
    sigma_max: float
    one_minus_cos_max: float
    within_bound: bool | None
    t_end: float
    y_tilde0: float

    @property
    def reduction(self) -> float:
        """How many times less often omega changes sign in the layer than with the sign law."""
        return (self.sign_law.switching_rate / self.layer.switching_rate
                if self.layer.switching_rate > 0 else math.inf)

    def as_dict(self) -> dict:
        out = asdict(self)
        out["reduction"] = self.reduction
        return out

    def lines(self) -> list[str]:
        def mm(x):
            return f"{x * 1e3:.4g} mm"

        verdict = {True: "inside the bound on a line", False: "OUTSIDE the bound on a line",
                   None: "no bound on a line to compare with"}[self.within_bound]
        return [f"measured on the FMUs (straight line, no disturbance, y_tilde0 = "
                f"{mm(self.y_tilde0)}, {self.t_end:.4g} s, last half):",
                f"  sign law: switching rate {self.sign_law.switching_rate:.4g}/s, amplitudes "
                f"theta_tilde {self.sign_law.amplitude_theta_tilde:.4g} rad, y_tilde "
                f"{mm(self.sign_law.amplitude_y_tilde)}, sigma {self.sign_law.amplitude_sigma:.4g}",
                f"  phi = {self.phi:.4g}: switching rate {self.layer.switching_rate:.4g}/s "
                f"({self.reduction:.3g} times less), y_tilde in [{mm(self.y_tilde_min)}, "
                f"{mm(self.y_tilde_max)}], sigma in [{self.sigma_min:.4g}, {self.sigma_max:.4g}], "
                f"1 - cos theta_tilde <= {self.one_minus_cos_max:.3g}: {verdict}"]


def run_length(sign_law_period: float, layer_frequency: float) -> float:
    """t_end [s] of the two runs: at least _MIN_T_END, 40 sign-law periods and 8 layer periods."""
    t = _MIN_T_END
    if math.isfinite(sign_law_period):
        t = max(t, _SIGN_LAW_PERIODS * sign_law_period)
    if layer_frequency > 0 and math.isfinite(layer_frequency):
        t = max(t, _LAYER_PERIODS * 2.0 * math.pi / layer_frequency)
    return t


def _within(value: float, low: float, high: float) -> bool | None:
    if math.isnan(low) and math.isnan(high):
        return None
    return (math.isnan(low) or value >= low) and (math.isnan(high) or value <= high)


def check_layer(scenario, recommendation, fmu_dir=None, t_end: float | None = None) -> LayerCheck:
    """Run the sign law and ``recommendation.phi`` (a
    :class:`ism_controller.vehicle_layer.PhiRecommendation`) for ``scenario``'s vehicle, lag,
    delay, h, ordering and FMI version on a straight line (module docstring)."""
    import numpy as np

    from ism_controller.boundary_layer import layer_bound
    from .chattering import measure_result

    from .metrics import evaluation_mask
    from .scenario import run_loop

    rec = recommendation
    t = run_length(rec.sign_law.period, rec.layer.frequency) if t_end is None else float(t_end)
    length = 1.2 * scenario.v * t + 1.0
    line = json.dumps({"start": [0, 0, 0], "segments": [{"line": length}]})
    # start on the layer's predicted cycle, not at rest: sigma = 0 at zero error is an
    # equilibrium of the layer law that would show no switching at all
    y0 = max(rec.layer.amplitude_y_tilde, rec.sign_law.amplitude_y_tilde, 1e-3)
    base = replace(scenario, path=line, disturbance="none", t_end=t, controller="ism",
                   initial_errors=((y0, 0.0),))
    runs = {}
    for name, phi in (("sign_law", 0.0), ("layer", rec.phi)):
        runs[name] = run_loop(replace(base, phi=phi), fmu_dir)
    res = runs["layer"]
    m = evaluation_mask(res["time"])
    y = res["controller.y_tilde"][m]
    sig = res["controller.sigma"][m]
    omc = float(np.max(1.0 - np.cos(res["controller.theta_tilde"][m])))
    b = layer_bound(scenario.design, rec.phi, radii=[math.inf])
    checks = [_within(float(np.min(y)), b.y_tilde_min, math.nan),
              _within(float(np.max(y)), math.nan, b.y_tilde_max),
              _within(float(np.min(sig)), b.sigma_min, math.nan),
              _within(float(np.max(sig)), math.nan, b.sigma_max),
              _within(omc, math.nan, 1.0 - math.cos(b.theta_tilde_max))]
    known = [c for c in checks if c is not None]
    return LayerCheck(phi=rec.phi, sign_law=measure_result(runs["sign_law"]),
                      layer=measure_result(res), y_tilde_min=float(np.min(y)),
                      y_tilde_max=float(np.max(y)), sigma_min=float(np.min(sig)),
                      sigma_max=float(np.max(sig)), one_minus_cos_max=omc,
                      within_bound=all(known) if known else None, t_end=t, y_tilde0=y0)
