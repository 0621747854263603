"""Monolithic continuous-time reference of the closed loop, and the co-simulation error.

The co-simulation samples the controller at the communication step h; the reference does not:
the boundary-layer law eq. (15)-(16) acts continuously on the disturbed plant eq. (1), built
as one python-control nonlinear system (``control.nlsys``) and integrated with scipy's DOP853
at tight tolerances (``control.input_output_response``).  The difference between a
co-simulation at step h and this reference is the co-simulation error; its order in h is the
slope of :func:`cosim.experiments.metrics.fit_exponent` (1 for a zero-order-held, Lipschitz law).

Only the boundary-layer law (phi > 0) has a classical solution; the sign law eq. (8) needs a
Filippov solution and has no reference here.  The equations are the Python references of
:mod:`ism_controller` (eq. 4, 9, 15-16) and :mod:`plant_models` (eq. 1, actuator limits),
which the FMUs are tested against.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import control
import numpy as np

from ism_controller.control_law import omega as omega_law
from ism_controller.control_law import sigma as sigma_law
from ism_controller.design import DesignParameters
from plant_models.disturbances import make_disturbance
from plant_models.dubins import rhs, saturate

from .scenarios import resolve_path

__all__ = ["REFERENCE_OUTPUTS", "closed_loop_system", "ReferenceRun", "simulate_reference",
           "cosim_error"]

REFERENCE_OUTPUTS = ("x", "y", "theta", "y_tilde", "theta_tilde", "sigma", "omega", "s")

RTOL = 1e-10
ATOL = 1e-12


def closed_loop_system(phi: float, design: DesignParameters | None = None,
                       path_name="paper", disturbance=None,
                       v_max: float | None = None) -> control.NonlinearIOSystem:
    """The closed loop as one ``control.nlsys``: states (x, y, theta) of eq. (1), no inputs,
    outputs :data:`REFERENCE_OUTPUTS`.

    The turn rate is eq. (15)-(16) evaluated continuously at the projection eq. (4)-(5).
    ``disturbance`` is a :class:`plant_models.disturbances.Disturbance`, or None; a
    piecewise-constant profile may be held through the parameter ``d`` (a (d1, d2) pair),
    which :func:`simulate_reference` sets on every piece between switch instants.
    """
    phi = float(phi)
    if not (math.isfinite(phi) and phi > 0):
        raise ValueError(
            f"the continuous-time reference needs the boundary-layer law, phi > 0 (got {phi!r}); "
            "the sign law eq. (8) has no classical solution")
    d = design or DesignParameters()
    path = resolve_path(path_name, d)
    v_lim = d.v if v_max is None else float(v_max)

    def law(x):
        y_t, th_t, s, sgn = path.frenet_errors(x[0], x[1], x[2])
        sig = sigma_law(y_t, th_t, d.R, d.q)
        return y_t, th_t, s, sig, omega_law(sig, sgn, d.v, d.R, phi)

    class _Held:
        def __init__(self, value):
            self.v = value

        def value(self, t):
            return self.v

    def updfcn(t, x, u, params):
        held = params.get("d")
        dist = disturbance if held is None else _Held(held)
        w = law(x)[4]
        w_a, v_a = saturate(w, d.v, d.R, v_lim)
        return rhs(t, x, w_a, v_a, dist)

    def outfcn(t, x, u, params):
        y_t, th_t, s, sig, w = law(x)
        return np.array([x[0], x[1], x[2], y_t, th_t, sig, w, s])

    return control.nlsys(updfcn, outfcn, inputs=0, states=["x", "y", "theta"],
                         outputs=list(REFERENCE_OUTPUTS), params={"d": None},
                         name="ism_closed_loop")


@dataclass
class ReferenceRun:
    """Outputs of :func:`simulate_reference` on the requested times (``arrays[name]``)."""

    time: np.ndarray
    arrays: dict

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]


def simulate_reference(initial_pose: Sequence[float], times: Sequence[float], phi: float, *,
                       design: DesignParameters | None = None, path_name="paper",
                       disturbance: str = "none", d1_bar: float | None = None,
                       d2_bar: float | None = None, seed: int = 0,
                       d1_freq: float = 0.5, d2_freq: float = 0.7, rtol: float = RTOL,
                       atol: float = ATOL, method: str = "DOP853") -> ReferenceRun:
    """Integrate :func:`closed_loop_system` from ``initial_pose`` (x0, y0, theta0) and return
    its outputs at ``times`` (increasing, starting at the initial time).

    ``disturbance`` is a profile name of :mod:`plant_models.disturbances` with bounds d1_bar,
    d2_bar (default the design's; signed for 'constant') and frequencies d1_freq, d2_freq
    (default the plant's), as the DubinsPlant FMU takes them.
    Telegraph profiles are integrated piece by piece between their switch instants, holding
    the value of each piece, so the integrator never steps across a jump (the FMU's rule).
    """
    d = design or DesignParameters()
    dist = make_disturbance(disturbance, d.d1_bar if d1_bar is None else d1_bar,
                            d.d2_bar if d2_bar is None else d2_bar, d1_freq=d1_freq,
                            d2_freq=d2_freq, seed=seed)
    sys_ = closed_loop_system(phi, d, path_name, dist)
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise ValueError("times must be an increasing 1-D array of at least two points")
    cuts = [c for c in dist.discontinuities(t[0], t[-1])]
    edges = [t[0], *cuts, t[-1]]
    x0 = np.asarray(initial_pose, dtype=float)
    out = np.empty((len(REFERENCE_OUTPUTS), t.size))
    filled = np.zeros(t.size, dtype=bool)
    for a, b in zip(edges[:-1], edges[1:]):
        sel = (t >= a) & (t <= b) & ~filled
        piece_t = np.unique(np.concatenate(([a], t[sel], [b])))
        params = {"d": dist.value(0.5 * (a + b))} if cuts else {"d": None}
        resp = control.input_output_response(
            sys_, piece_t, 0.0, x0, params=params, solve_ivp_method=method,
            solve_ivp_kwargs={"rtol": rtol, "atol": atol}, return_states=True)
        if not resp.success:
            raise RuntimeError(f"reference integration failed on [{a}, {b}]: {resp.message}")
        keep = np.isin(piece_t, t[sel])
        out[:, np.flatnonzero(sel)] = np.asarray(resp.outputs)[:, keep]
        filled |= sel
        x0 = np.asarray(resp.states)[:, -1]
    return ReferenceRun(time=t, arrays=dict(zip(REFERENCE_OUTPUTS, out)))


def cosim_error(result, reference: ReferenceRun, path_name="paper",
                design: DesignParameters | None = None) -> dict:
    """Largest difference between a co-simulation and the reference at the communication
    points: position [m], heading [rad], y_tilde [m] (``result`` a CosimResult on the same
    times as ``reference``).

    y_tilde is taken from the plant's pose (eq. 4 on ``path_name``), not from the controller's
    output, which under the Jacobi ordering describes the previous step.
    """
    t = result.time
    if t.shape != reference.time.shape or not np.allclose(t, reference.time, rtol=0, atol=1e-12):
        raise ValueError("the reference must be evaluated at the co-simulation's times")
    from .metrics import frenet_trajectory

    path = resolve_path(path_name, design)
    x, y, th = result["plant.x"], result["plant.y"], result["plant.theta"]
    y_tilde = frenet_trajectory(result, path)[0]
    return {
        "position_error": float(np.max(np.hypot(x - reference["x"], y - reference["y"]))),
        "heading_error": float(np.max(np.abs(th - reference["theta"]))),
        "y_tilde_error": float(np.max(np.abs(y_tilde - reference["y_tilde"]))),
    }
