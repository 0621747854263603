"""Gains of the LQDG baseline: a zero-sum linear-quadratic differential game on the
linearised transverse model (a SUBSTITUTE for Jha et al. 2019, whose design was not
available here; docs/design.md, "Baselines: LQDG substitute").

Model (path-following errors, unsigned: e_y positive to the left of the path, e_psi the
heading error, both at the nearest path point):

    e_y'   = v e_psi                       (linearised sin e_psi)
    e_psi' = u + w_dist,                   with  omega = v kappa(s_hat) + u

so x = (e_y, e_psi), A = [[0, v], [0, 0]], B = D = [0, 1]^T.  The control u minimises and the
disturbance w_dist maximises

    J = int x' Q x + r_u u^2 - gamma^2 w_dist^2 dt,     Q = diag(q_y, q_psi).

The saddle point is u = -K x, K = B' P / r_u, with P > 0 the stabilising solution of the game
Riccati equation

    A' P + P A - P (B B' / r_u - D D' / gamma^2) P + Q = 0,

solved here with ``control.care`` as the standard equation with the stacked input
[B D] and the indefinite weight diag(r_u, -gamma^2) (python-control hands it to SciPy's
Hamiltonian solver, which needs no definiteness).  Because D = B the game has a saddle point
only for gamma > gamma* = sqrt(r_u).

Default weights (Bryson's rule: each weight is one over the square of what is acceptable):

- q_y = 1/0.02^2 and q_psi = 1/(2 deg)^2: the settling tolerances of docs/design.md, "Metrics";
- r_u = 1/0.6^2: 0.6 rad/s is the turn-rate margin that the curvature limit |omega| <= v/R
  = 1 rad/s leaves above the feed-forward v/Rhat = 0.4 rad/s on the paper path's arcs;
- gamma = 2 gamma*: a disturbance twice as expensive as the least the game tolerates.  Closer
  to gamma* the gains grow without bound; as gamma -> infinity the design becomes LQR.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

__all__ = ["LqdgSolution", "solve_lqdg", "design_lqdg", "DEFAULT_WEIGHTS"]

#: (q_y [1/m^2], q_psi [1/rad^2], r_u [s^2/rad^2]) of the default design, see the module docstring.
DEFAULT_WEIGHTS = {
    "q_y": 1.0 / 0.02**2,
    "q_psi": 1.0 / math.radians(2.0) ** 2,
    "r_u": 1.0 / 0.6**2,
}


@dataclass(frozen=True)
class LqdgSolution:
    """Saddle point of the game: Riccati solution P, control gain K (u = -K x, K = [k_y, k_psi]),
    worst-case disturbance gain K_w (w_dist = K_w x), the closed-loop eigenvalues with the
    controller alone (``poles``) and against the worst-case disturbance (``poles_game``)."""

    P: np.ndarray
    K: np.ndarray
    K_w: np.ndarray
    poles: np.ndarray
    poles_game: np.ndarray
    gamma_min: float

    @property
    def k_y(self) -> float:
        return float(self.K[0])

    @property
    def k_psi(self) -> float:
        return float(self.K[1])


def _check_positive(**values: float) -> None:
    for name, value in values.items():
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


def solve_lqdg(v: float = 0.8, q_y: float = DEFAULT_WEIGHTS["q_y"],
               q_psi: float = DEFAULT_WEIGHTS["q_psi"], r_u: float = DEFAULT_WEIGHTS["r_u"],
               gamma: float | None = None) -> LqdgSolution:
    """Solve the game Riccati equation for speed ``v`` and the given weights (``gamma=None``
    gives 2 sqrt(r_u)).  Raises ValueError if gamma <= sqrt(r_u) (no saddle point), if P is not
    positive definite or if a closed loop is not stable."""
    if gamma is None:
        gamma = 2.0 * math.sqrt(r_u)
    _check_positive(v=v, q_y=q_y, q_psi=q_psi, r_u=r_u, gamma=gamma)
    gamma_min = math.sqrt(r_u)
    if gamma <= gamma_min:
        raise ValueError(
            f"gamma = {gamma:g} admits no saddle point: the disturbance enters like the control, "
            f"so gamma must exceed sqrt(r_u) = {gamma_min:g}")
    A = np.array([[0.0, v], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    D = B
    Q = np.diag([q_y, q_psi])
    P, _, G = control.care(A, np.hstack([B, D]), Q, np.diag([r_u, -gamma**2]))
    P = 0.5 * (P + P.T)
    if np.min(np.linalg.eigvalsh(P)) <= 0:
        raise ValueError(f"the game Riccati solution is not positive definite: P = {P.tolist()}")
    K = G[0]                   # u = -(1/r_u) B'P x
    K_w = -G[1]                # w_dist = (1/gamma^2) D'P x
    poles = np.linalg.eigvals(A - B @ K[None, :])
    poles_game = np.linalg.eigvals(A - B @ K[None, :] + D @ K_w[None, :])
    for name, p in (("controller", poles), ("game (worst-case disturbance)", poles_game)):
        if not np.all(p.real < 0):
            raise ValueError(f"the {name} closed loop is not stable: eigenvalues {p}")
    return LqdgSolution(P=P, K=np.asarray(K, dtype=float), K_w=np.asarray(K_w, dtype=float),
                        poles=poles, poles_game=poles_game, gamma_min=gamma_min)


def design_lqdg(v: float = 0.8, q_y: float = DEFAULT_WEIGHTS["q_y"],
                q_psi: float = DEFAULT_WEIGHTS["q_psi"], r_u: float = DEFAULT_WEIGHTS["r_u"],
                gamma: float | None = None) -> dict:
    """LqdgController FMU parameters for these weights: ``{"v", "k_y", "k_psi"}``.

    Pass the dict to the FMU (e.g. ``run_closed_loop(..., controller_params=design_lqdg(...))``);
    the defaults give the FMU's default gains.
    """
    sol = solve_lqdg(v, q_y, q_psi, r_u, gamma)
    return {"v": float(v), "k_y": sol.k_y, "k_psi": sol.k_psi}
