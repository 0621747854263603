"""The sampled law chosen from a trade-off on the user's own scenario (``ism-cosim design
--tradeoff``; docs/implicit-law.md, "Choosing the law").

The scenario's path, vehicle (lag, delay), disturbance, step h, ordering and initial error are
run with the sign law of eq. (8), the implicit law and the boundary layer of eq. (15)-(16) at a
range of phi.  Each run gives, over the last half of the run (docs/design.md, "Metrics"), the
late max |y_tilde|, its max over the samples on the path's arcs, the total variation of omega
per second, the switching rate, the convergence time (the first time after which |y_tilde|
stays within :data:`CONVERGED` of its initial value) and whether the run stayed in S.  A budget
picks the law:

- ``max_y_tilde`` [m]: the smallest total variation of omega among the laws whose late
  |y_tilde| (and its max over the arcs) stays within the budget;
- ``max_omega_tv`` [rad/s per s]: the smallest late |y_tilde| among the laws whose total
  variation of omega stays within it.

What it checks is this scenario's run and disturbance realisation, not a bound for others.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

import numpy as np

#: the convergence level: the fraction of the initial |y_tilde| the error stays within
CONVERGED = 0.05

__all__ = ["CONVERGED", "LawPoint", "Tradeoff", "measure_tradeoff", "recommend", "default_phis"]


@dataclass(frozen=True)
class LawPoint:
    """One law measured on the scenario (module docstring)."""

    law: str
    phi: float
    y_tilde_late: float        # m, max |y_tilde| over the last half
    y_tilde_late_arcs: float   # m, the same over the samples on arcs (NaN: no arc sample)
    theta_tilde_late: float    # rad
    omega_tv_rate: float       # rad/s per s
    switching_rate: float      # 1/s
    convergence_time: float    # s, NaN if not converged
    in_S_always: bool
    error: str = ""

    @property
    def label(self) -> str:
        return f"layer phi={self.phi:.3g}" if self.law == "layer" else self.law

    def worst_y(self) -> float:
        """The larger of the late |y_tilde| and its max over the arcs."""
        return float(np.nanmax([self.y_tilde_late, self.y_tilde_late_arcs]))


@dataclass(frozen=True)
class Tradeoff:
    """The measured laws, the recommendation and what it assumes."""

    points: tuple[LawPoint, ...]
    recommended: LawPoint | None
    budget: str
    met: bool
    assumptions: tuple[str, ...]

    @property
    def sign(self) -> LawPoint:
        return next(p for p in self.points if p.law == "sign")

    def lines(self) -> list[str]:
        out = ["law trade-off on the scenario (last half of the run):",
               f"  {'law':<18} {'late |y~| mm':>12} {'on arcs mm':>10} {'TV omega /s':>12} "
               f"{'switch /s':>10} {'conv. s':>9} in S"]
        for p in self.points:
            if p.error:
                out.append(f"  {p.label:<18} failed: {p.error}")
                continue
            out.append(f"  {p.label:<18} {p.y_tilde_late * 1e3:12.4g} "
                       f"{p.y_tilde_late_arcs * 1e3:10.4g} {p.omega_tv_rate:12.4g} "
                       f"{p.switching_rate:10.4g} {p.convergence_time:9.4g} "
                       f"{'yes' if p.in_S_always else 'NO'}")
        r = self.recommended
        if r is None:
            out.append(f"no law meets the budget {self.budget}")
        else:
            verdict = "meets" if self.met else "does NOT meet (the closest)"
            out.append(f"recommended for {self.budget}: {r.label} ({verdict}; late |y_tilde| "
                       f"{r.y_tilde_late * 1e3:.4g} mm, on arcs {r.y_tilde_late_arcs * 1e3:.4g} mm, "
                       f"TV of omega {r.omega_tv_rate:.4g} rad/s per s, against the sign law's "
                       f"{self.sign.y_tilde_late * 1e3:.4g} mm and {self.sign.omega_tv_rate:.4g})")
        out += ["assumptions:"] + [f"  - {a}" for a in self.assumptions]
        return out

    def as_dict(self) -> dict:
        return {"points": [asdict(p) for p in self.points], "budget": self.budget,
                "met": self.met, "assumptions": list(self.assumptions),
                "recommended": None if self.recommended is None else asdict(self.recommended)}


def default_phis(n: int = 8) -> list[float]:
    """n log-spaced layers from 1e-3 to 0.5 (the layer's useful range for |sigma| <= 1 - q)."""
    return [float(f"{x:.3g}") for x in np.geomspace(1e-3, 0.5, n)]


def _arc_mask(path, s) -> np.ndarray:
    return np.array([path.evaluate(float(si))[3] != 0.0 for si in s], dtype=bool)


def _measure(scenario, law: str, phi: float, fmu_dir) -> LawPoint:
    from ..engine.fmus import FmuError
    from ..engine.locate import fmu_files
    from ..engine.master import run_closed_loop
    from .metrics import evaluation_mask, omega_tv_rate, settling_time, switching_rate
    from .scenarios import controller_parameters

    s = scenario
    controller, plant = fmu_files(["IsmController", "DubinsPlant"], s.fmi_version, fmu_dir)
    y0, th0 = s.errors()[0]
    params = controller_parameters(s.design, phi, s.path, law, s.h)
    try:
        res = run_closed_loop(controller, plant, h=s.h, t_end=s.stop_time(), ordering=s.ordering,
                              controller_params=params, plant_params=s.plant_parameters(y0, th0),
                              stop_on_path_done=True)
    except (FmuError, ValueError) as e:
        nan = math.nan
        return LawPoint(law, phi, nan, nan, nan, nan, nan, nan, False, f"{type(e).__name__}: {e}")
    t, y, th = res["time"], res["controller.y_tilde"], res["controller.theta_tilde"]
    m = evaluation_mask(t)
    arcs = _arc_mask(s.reference_path, res["controller.s"][m])
    late_y = np.abs(y[m])
    return LawPoint(
        law=law, phi=float(phi), y_tilde_late=float(late_y.max()),
        y_tilde_late_arcs=float(late_y[arcs].max()) if arcs.any() else math.nan,
        theta_tilde_late=float(np.max(np.abs(th[m]))),
        omega_tv_rate=omega_tv_rate(t, res["controller.omega"]),
        switching_rate=switching_rate(t, res["controller.omega"]),
        convergence_time=settling_time(t, y, th, y_tol=CONVERGED * abs(y[0]),
                                       theta_tol=math.inf),
        in_S_always=bool(np.all(res["controller.in_S"])))


def recommend(points, max_y_tilde: float | None = None,
              max_omega_tv: float | None = None) -> tuple[LawPoint | None, bool, str]:
    """(the recommended law, whether it meets the budget, the budget in words); exactly one
    budget.  Where no law meets it, the closest (smallest late |y_tilde|, or smallest total
    variation) with False."""
    if (max_y_tilde is None) == (max_omega_tv is None):
        raise ValueError("give exactly one budget: --max-y-tilde or --max-omega-tv")
    ok = [p for p in points if not p.error]
    if not ok:
        return None, False, ""
    if max_y_tilde is not None:
        if not (max_y_tilde > 0 and math.isfinite(max_y_tilde)):
            raise ValueError(f"--max-y-tilde must be > 0 [m], got {max_y_tilde!r}")
        budget = f"late |y_tilde| <= {max_y_tilde * 1e3:.4g} mm (also on the arcs)"
        inside = [p for p in ok if p.worst_y() <= max_y_tilde]
        if inside:
            return min(inside, key=lambda p: (p.omega_tv_rate, p.worst_y())), True, budget
        return min(ok, key=LawPoint.worst_y), False, budget
    if not (max_omega_tv > 0 and math.isfinite(max_omega_tv)):
        raise ValueError(f"--max-omega-tv must be > 0 [rad/s per s], got {max_omega_tv!r}")
    budget = f"total variation of omega <= {max_omega_tv:.4g} rad/s per s"
    inside = [p for p in ok if p.omega_tv_rate <= max_omega_tv]
    if inside:
        return min(inside, key=lambda p: (p.worst_y(), p.omega_tv_rate)), True, budget
    return min(ok, key=lambda p: p.omega_tv_rate), False, budget


def measure_tradeoff(scenario, phis=None, *, max_y_tilde: float | None = None,
                     max_omega_tv: float | None = None, fmu_dir=None,
                     progress=None) -> Tradeoff:
    """Run the sign law, the implicit law and the layer at every phi of ``phis`` (default
    :func:`default_phis`) on ``scenario`` (a :class:`cosim.experiments.scenario.Scenario`,
    its first initial error) and recommend by the budget (module docstring)."""
    phis = default_phis() if phis is None else [float(p) for p in phis]
    for phi in phis:
        if not (phi > 0 and math.isfinite(phi)):
            raise ValueError(f"the layers of the trade-off need phi > 0, got {phi!r}")
    recommend([], max_y_tilde, max_omega_tv)  # the budget's errors before any run
    s = replace(scenario, controller="ism")
    laws = [("sign", 0.0), ("implicit", 0.0)] + [("layer", phi) for phi in sorted(set(phis))]
    points = []
    for i, (law, phi) in enumerate(laws, 1):
        if progress:
            progress(f"  [{i}/{len(laws)}] {law}" + (f" phi={phi:g}" if law == "layer" else ""))
        points.append(_measure(s, law, phi, fmu_dir))
    rec, met, budget = recommend(points, max_y_tilde, max_omega_tv)
    y0, th0 = s.errors()[0]
    path = s.path if len(s.path) <= 60 else s.path[:57] + "..."
    assumptions = (
        f"the scenario's own run: path {path}, initial error ({y0:g} m, {th0:g} deg), "
        f"{s.disturbance} disturbance (seed {s.seed}); another path, start or disturbance "
        "realisation needs its own check",
        f"vehicle R = {s.R:g} m, v = {s.v:g} m/s, tau_omega = {s.tau_omega:g} s, delay_omega = "
        f"{s.delay_omega:g} s; h = {s.h:g} s, {s.ordering}, FMI {s.fmi_version}",
        "the implicit law predicts over h with the nominal model (no disturbance, lag or delay): "
        "its h_law is this h",
        "errors are maxima over the last half of the run (docs/design.md, \"Metrics\"); the "
        f"convergence time is the first after which |y_tilde| <= {CONVERGED:.0%} of |y_tilde0| "
        "to the end of the run",
    )
    return Tradeoff(points=tuple(points), recommended=rec, budget=budget, met=met,
                    assumptions=assumptions)
