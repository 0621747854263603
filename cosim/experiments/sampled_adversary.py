"""The sampled loop against adversarial disturbances, many runs at once: the check of
:mod:`ism_controller.sampled_loop` (docs/sampled-loop.md, "How it is checked").

The plant is eq. (1) written in the path's Frenet frame (eq. 4-6) along an arc-length
parametrised path of piecewise-constant signed curvature k(s) (0 on lines), with the lateral
offset y positive to the left and the heading error theta relative to the path:

    s'     = b1 v cos(theta)/(1 - k y),   y' = b1 v sin(theta),   theta' = b2 omega - k s',

b_i = 1 + d_i.  The controller sees y_tilde = sgn y, theta_tilde = sgn theta with sgn = sign(k)
(+1 on lines, docs/design.md, "Frenet errors: sign convention") and commands
omega = sgn sat(sigma/phi) v/R (sign(sigma) for phi = 0), held over the step: Gauss-Seidel
computes the command at t_k from the state at t_k, Jacobi from the state at t_(k-1).  At a
joint the frame's sign changes with the nearest point, as in the FMUs.

The runs are vectorised with numpy (one array lane per run) and integrated by classical RK4
with ``substeps`` equal steps per communication step; the disturbance of a sub-step is set at
its start (state feedback) and held over it, so every disturbance stays within its bounds.
A hand-written integrator because no library integrates a batch of held-input systems with a
per-lane state-feedback input: scipy's solvers would need one call per run and per step.

Adversaries (``adversary``):

- ``corner:+1,-1`` etc.: the constant corners d1 = +-d1_bar, d2 = +-d2_bar;
- ``sigma``: greedy, d1 and d2 at the bounds with the signs that make sign(sigma) sigma' largest
  (pushes sigma out of its band);
- ``exit``: greedy, makes the derivative of the Gamma of S's boundary on the current side of
  theta_tilde = 0 smallest (pushes the error out of S);
- ``y``: greedy, d1 makes |y_tilde|' largest and d2 turns the vehicle away from the path;
- ``antiphase:F``: d1 = d1_bar sin(2 pi F t), d2 = -d2_bar sin(2 pi F t).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ism_controller.design import DesignParameters
from ism_controller.invariant_set import exit_depth

__all__ = ["PeriodicPath", "line", "arc", "alternating_arcs", "AdversaryRun", "run_adversary",
           "ADVERSARIES", "greedy_disturbance", "run_fmu_adversary"]

ADVERSARIES = ("corner:+1,+1", "corner:+1,-1", "corner:-1,+1", "corner:-1,-1", "sigma", "exit",
               "y", "antiphase")


@dataclass(frozen=True)
class PeriodicPath:
    """A path of segments (length [m], signed curvature [1/m]) repeated for ever."""

    lengths: tuple[float, ...]
    curvatures: tuple[float, ...]
    name: str

    @property
    def radii(self) -> list[float]:
        return [math.inf if k == 0 else 1.0 / abs(k) for k in self.curvatures]

    def curvature(self, s: np.ndarray) -> np.ndarray:
        if len(self.lengths) == 1:
            return np.full(np.shape(s), self.curvatures[0])
        ends = np.cumsum(self.lengths)
        i = np.searchsorted(ends, np.mod(s, ends[-1]), side="right")
        return np.asarray(self.curvatures)[np.minimum(i, len(ends) - 1)]


def line() -> PeriodicPath:
    return PeriodicPath((1e9,), (0.0,), "line")


def arc(radius: float) -> PeriodicPath:
    return PeriodicPath((1e9,), (1.0 / radius,), f"arc {radius:g} m")


def alternating_arcs(radius: float, angle: float = math.pi / 2, gap: float = 0.0) -> PeriodicPath:
    """Arcs of ``radius`` turning ``angle`` alternately left and right, with lines of length
    ``gap`` between them."""
    L = radius * angle
    if gap > 0:
        return PeriodicPath((L, gap, L, gap), (1 / radius, 0.0, -1 / radius, 0.0),
                            f"alternating arcs {radius:g} m, lines {gap:g} m")
    return PeriodicPath((L, L), (1 / radius, -1 / radius), f"alternating arcs {radius:g} m")


@dataclass
class AdversaryRun:
    """Per run (array lane): the largest exit depth from S over the whole run (> 0: left S,
    in units of R), and over the late window [late * t_end, t_end] the extremes of sigma,
    y_tilde and the largest |theta_tilde|."""

    max_exit: np.ndarray
    sigma_min: np.ndarray
    sigma_max: np.ndarray
    y_tilde_min: np.ndarray
    y_tilde_max: np.ndarray
    theta_tilde_max: np.ndarray
    K_exit: np.ndarray   # largest max(|sigma|/phi, |y_tilde|/Y0) - 1 over the run (phi > 0)


def _sat(sigma, phi):
    return np.sign(sigma) if phi == 0 else np.clip(sigma / phi, -1.0, 1.0)


def greedy_disturbance(d: DesignParameters, adversary: str, y_tilde, theta_tilde, sigma, u,
                       kappa):
    """(d1, d2) at the bounds chosen by the greedy state feedback ``adversary`` ("sigma",
    "exit" or "y", module docstring) from the errors, the held command u (in units of v/R, in
    the errors' frame) and the curvature term kappa = 1/(|R_hat| - y_tilde) (0 on a line)."""
    R, q = d.R, d.q
    sn, cs = np.sin(theta_tilde), np.cos(theta_tilde)
    if adversary == "sigma":
        # sigma' = b1 v [-(1-q) sin/R + |sin| cos kappa] - b2 |sin| u v/R
        g1 = np.sign(sigma) * (-(1 - q) * sn / R + np.abs(sn) * cs * kappa)
        g2 = -np.sign(sigma) * np.abs(sn) * u
    elif adversary == "exit":
        # Gamma2' (theta <= 0) and Gamma1' (theta > 0) = +-(1-p) y'/R - 2 sin theta theta'
        side = np.where(theta_tilde > 0, -1.0, 1.0)
        g1 = -(side * (1 - d.p) * sn / R + 2 * sn * cs * kappa)
        g2 = 2 * sn * u / R
    elif adversary == "y":
        g1 = np.sign(y_tilde) * sn
        g2 = np.sign(y_tilde) * u
    else:
        raise ValueError(f"{adversary!r} is not a greedy adversary (sigma, exit, y)")
    return d.d1_bar * np.where(g1 >= 0, 1.0, -1.0), d.d2_bar * np.where(g2 >= 0, 1.0, -1.0)


def _lane_codes(adversary, shape):
    names = [adversary] if isinstance(adversary, str) else list(adversary)
    for a in names:
        if not (a in ("sigma", "exit", "y", "antiphase") or a.startswith("corner:")):
            raise ValueError(f"unknown adversary {a!r}; choose from {', '.join(ADVERSARIES)}")
    return np.broadcast_to(np.asarray(names, dtype=object), shape)


def run_adversary(design: DesignParameters, path: PeriodicPath, h: float, ordering: str,
                  y0, theta0, adversary, phi: float = 0.0, t_end: float = 10.0,
                  substeps: int = 4, late: float = 0.5, freq: float = 1.0) -> AdversaryRun:
    """Run the sampled loop from the initial errors (y_tilde0, theta_tilde0) (arrays, one run
    each; placed at s = 0) for ``t_end`` seconds against ``adversary`` (module docstring; a
    name, or one name per run; ``freq`` [Hz] for ``antiphase``).  The curvature is read once
    per sub-step, at its start: a joint inside a sub-step moves by less than v dt."""
    if ordering not in ("gauss-seidel", "jacobi"):
        raise ValueError(f"unknown ordering {ordering!r}")
    d = design
    R, v, q = d.R, d.v, d.q
    y0 = np.atleast_1d(np.asarray(y0, dtype=float))
    th0 = np.atleast_1d(np.asarray(theta0, dtype=float))
    names = _lane_codes(adversary, np.broadcast_shapes(y0.shape, th0.shape))
    y0, th0 = np.broadcast_arrays(y0, th0)
    corner = np.array([[float(c) for c in a.split(":")[1].split(",")] if a.startswith("corner:")
                       else [0.0, 0.0] for a in names.ravel()]).reshape(y0.shape + (2,))
    lane = {a: (names == a) for a in ("sigma", "exit", "y", "antiphase")}
    k0 = path.curvature(np.zeros_like(y0))
    sg0 = np.where(k0 < 0, -1.0, 1.0)
    s, y, th = np.zeros_like(y0), sg0 * y0, sg0 * th0
    n = int(round(t_end / h))
    dt = h / substeps
    late_k = int(late * n)
    Y0 = R * phi / (1 - q) if phi > 0 else math.nan
    out = {key: np.full(y0.shape, val) for key, val in
           (("max_exit", -np.inf), ("sigma_min", np.inf), ("sigma_max", -np.inf),
            ("y_tilde_min", np.inf), ("y_tilde_max", -np.inf), ("theta_tilde_max", 0.0),
            ("K_exit", -np.inf))}

    def errors(k, y, th):
        sg = np.where(k < 0, -1.0, 1.0)
        yt, tt = sg * y, sg * th
        sig = -yt * (1 - q) / R - np.sign(tt) * (1 - np.cos(tt))
        return sg, yt, tt, sig

    def command(s, y, th):
        sg, _, _, sig = errors(path.curvature(s), y, th)
        return sg * _sat(sig, phi) * v / R

    def disturbance(t, k, y, th, w):
        sg, yt, tt, sig = errors(k, y, th)
        kap = np.abs(k) / (1 - np.abs(k) * yt)     # 1/(|R_hat| - y_tilde), 0 on lines
        out = {a: greedy_disturbance(d, a, yt, tt, sig, sg * w * R / v, kap)
               for a in ("sigma", "exit", "y")}
        a = math.sin(2 * math.pi * freq * t)
        d1 = np.where(lane["antiphase"], a * d.d1_bar, corner[..., 0] * d.d1_bar)
        d2 = np.where(lane["antiphase"], -a * d.d2_bar, corner[..., 1] * d.d2_bar)
        for name, (g1, g2) in out.items():
            d1 = np.where(lane[name], g1, d1)
            d2 = np.where(lane[name], g2, d2)
        return d1, d2

    def rhs(k, y, th, w, b1v, b2):
        ds = b1v * np.cos(th) / (1 - k * y)
        return ds, b1v * np.sin(th), b2 * w - k * ds

    def record(i, s, y, th):
        sg, yt, tt, sig = errors(path.curvature(s), y, th)
        out["max_exit"] = np.maximum(out["max_exit"], exit_depth(yt, tt, R, d.p, d.y_R_d))
        if phi > 0:
            out["K_exit"] = np.maximum(out["K_exit"],
                                       np.maximum(np.abs(sig) / phi, np.abs(yt) / Y0) - 1)
        if i >= late_k:
            out["sigma_min"] = np.minimum(out["sigma_min"], sig)
            out["sigma_max"] = np.maximum(out["sigma_max"], sig)
            out["y_tilde_min"] = np.minimum(out["y_tilde_min"], yt)
            out["y_tilde_max"] = np.maximum(out["y_tilde_max"], yt)
            out["theta_tilde_max"] = np.maximum(out["theta_tilde_max"], np.abs(tt))

    w_prev = command(s, y, th)
    record(0, s, y, th)
    for i in range(n):
        w_now = command(s, y, th)
        w = w_now if ordering == "gauss-seidel" else w_prev
        w_prev = w_now
        for j in range(substeps):
            k = path.curvature(s)
            d1, d2 = disturbance(i * h + j * dt, k, y, th, w)
            b1v, b2 = (1 + d1) * v, 1 + d2
            k1 = rhs(k, y, th, w, b1v, b2)
            k2 = rhs(k, y + dt / 2 * k1[1], th + dt / 2 * k1[2], w, b1v, b2)
            k3 = rhs(k, y + dt / 2 * k2[1], th + dt / 2 * k2[2], w, b1v, b2)
            k4 = rhs(k, y + dt * k3[1], th + dt * k3[2], w, b1v, b2)
            s = s + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            y = y + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
            th = th + dt / 6 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
        record(i + 1, s, y, th)
    return AdversaryRun(**out)


def run_fmu_adversary(controller_fmu, plant_fmu, design: DesignParameters, path: str,
                      h: float, ordering: str, y_tilde0: float, theta_tilde0: float,
                      adversary: str, phi: float = 0.0, t_end: float = 5.0,
                      curvature: float = 0.0) -> dict:
    """One run through the IsmController and DubinsPlant FMUs, the master stepping them here
    so that a greedy ``adversary`` (or ``corner:c1,c2``) sets the plant's ``input`` disturbance
    profile from the controller's outputs at each communication point.  ``curvature``: the
    adversary's |1/R_hat| (one radius for the whole ``path``, a JSON document or name).
    Returns the largest exit depth from S (units of R) and the extremes of y_tilde, sigma."""
    from .scenarios import controller_parameters, initial_pose, plant_parameters
    from ..engine.fmus import Fmu

    d = design
    c, p = Fmu(controller_fmu), Fmu(plant_fmu)
    worst = {"max_exit": -math.inf, "y_tilde_min": math.inf, "y_tilde_max": -math.inf,
             "sigma_min": math.inf, "sigma_max": -math.inf}
    try:
        c.setup()
        p.setup()
        c.set(**controller_parameters(d, phi, path))
        p.set(**plant_parameters(initial_pose(y_tilde0, theta_tilde0, path, design=d), d,
                                 "input", 0))
        c.exit_init()
        p.exit_init()
        names = ["omega", "v_cmd", "y_tilde", "theta_tilde", "sigma"]
        c.set(**p.get(["x", "y", "theta"]))
        held = c.get(names)
        for k in range(int(round(t_end / h))):
            c.set(**p.get(["x", "y", "theta"]))
            o = c.get(names)
            cmd = o if ordering == "gauss-seidel" else held
            held = o
            yt, tt, sig = o["y_tilde"], o["theta_tilde"], o["sigma"]
            worst["max_exit"] = max(worst["max_exit"],
                                    float(exit_depth(yt, tt, d.R, d.p, d.y_R_d)))
            for key, val in (("y_tilde", yt), ("sigma", sig)):
                worst[key + "_min"] = min(worst[key + "_min"], val)
                worst[key + "_max"] = max(worst[key + "_max"], val)
            if adversary.startswith("corner:"):
                c1, c2 = (float(x) for x in adversary.split(":")[1].split(","))
                d1, d2 = c1 * d.d1_bar, c2 * d.d2_bar
            else:
                kap = curvature / (1 - curvature * yt)
                sgn = 1.0  # the errors' frame on lines and left arcs
                d1, d2 = greedy_disturbance(d, adversary, yt, tt, sig,
                                            sgn * cmd["omega"] * d.R / d.v, kap)
            p.set(omega=cmd["omega"], v=cmd["v_cmd"], d1_in=float(d1), d2_in=float(d2))
            p.do_step(k * h, h)
            c.do_step(k * h, h)
    finally:
        c.close()
        p.close()
    return worst
