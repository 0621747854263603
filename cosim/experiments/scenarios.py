"""The paper's Sec. 4 experiment as a co-simulation, and the same closed loop on any path
(docs/design.md, "The paper scenario" and "Master").

Four initial Frenet errors (y_tilde0, theta_tilde0), placed at s = 0 of the paper path
(left half-circle of radius 2, line, right half-circle; length 4*pi + 4), are tracked by the
iSM controller FMU (eq. (8)-(9), boundary layer (15)-(16) when phi > 0) on the uncertain Dubins
plant FMU (eq. (1)) with the paper's design R = v = 0.8, d1_bar = d2_bar = 0.1, p = 0.182,
q = 0.59.  Each run ends when the projection reaches the path end (``path_done``).

A path is given as a :class:`ism_controller.paths.Path`, a built-in name or a JSON document
(docs/design.md, "Paths: the string parameter `path`"); the controller FMU receives it inline
as its string parameter ``path``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import NamedTuple

import pandas as pd

from ism_controller.design import DesignParameters, R_low
from ism_controller.paths import Path as RefPath
from ism_controller.paths import load_path, path_document

from ..engine.locate import fmu_files
from ..engine.master import CosimResult, run_closed_loop
from .metrics import summarize

__all__ = [
    "PAPER_INITIAL_ERRORS",
    "MODELS",
    "initial_pose",
    "resolve_path",
    "path_parameter",
    "controller_parameters",
    "plant_parameters",
    "default_t_end",
    "run_scenario",
    "run_paper_scenario",
    "ScenarioRun",
]

# (y_tilde0 [m], theta_tilde0 [rad]) of the paper's Fig. 1 columns (a)-(d).
PAPER_INITIAL_ERRORS = (
    (-0.5, math.radians(30.0)),
    (0.5, math.radians(-30.0)),
    (0.5, math.radians(30.0)),
    (-0.5, math.radians(-30.0)),
)

MODELS = ("IsmController", "DubinsPlant")


def resolve_path(path="paper", design: DesignParameters | None = None) -> RefPath:
    """The :class:`~ism_controller.paths.Path` of a Path, built-in name or JSON document, as the
    IsmController FMU builds it: ``"radius": "R_low"`` is the design's eq. (10) R_low."""
    if isinstance(path, RefPath):  # no R_low needed (and none computed for a bad design)
        return path
    d = design or DesignParameters()
    return load_path(path, R_low=R_low(d.R, d.p, d.y_R_d))


def path_parameter(path="paper") -> str:
    """The FMUs' string parameter ``path``: a name or document as given, a Path as its
    segments document (:func:`ism_controller.paths.path_document`)."""
    if isinstance(path, RefPath):
        return path_document(path)
    if not isinstance(path, str):
        raise TypeError(f"path must be a Path, a built-in name or a JSON document, got {path!r}")
    return path


def initial_pose(y_tilde0: float, theta_tilde0: float, path="paper", s: float = 0.0,
                 design: DesignParameters | None = None) -> tuple[float, float, float]:
    """Plant pose (x0, y0, theta0) whose Frenet errors (eq. (4)) at arc length ``s`` of ``path``
    (a Path, built-in name or JSON document) are (y_tilde0, theta_tilde0): position
    g(s) + sgn*y_tilde0*n(s), heading th_h(s) + sgn*theta_tilde0
    (docs/design.md, "The paper scenario"; the paper places its initial errors at s = 0).

    Parameters
    ----------
    y_tilde0 : float
        Lateral Frenet error [m].
    theta_tilde0 : float
        Heading Frenet error [rad].
    path : str or Path
        A built-in name, a JSON path document or a :class:`ism_controller.paths.Path`.
    s : float
        Arc length of the path point the errors refer to [m].
    design : DesignParameters, optional
        The design whose R_low resolves ``"radius": "R_low"`` (default: the paper's).

    Returns
    -------
    tuple of float
        The plant's initial pose (x0, y0, theta0).
    """
    return resolve_path(path, design).pose_from_error(s, y_tilde0, theta_tilde0)


def controller_parameters(design: DesignParameters | None = None, phi: float = 0.0,
                          path_name="paper", law: str = "sign", h: float | None = None) -> dict:
    """IsmController FMU parameters for a design (default: the paper's Sec. 4 values) and a
    path (name, document or Path; passed inline as the string parameter ``path``).

    ``allow_q_below_p`` is set only where the design asks for it, so that every other loop
    sets the parameters it always did and the FMU keeps its default (false).

    Parameters
    ----------
    design : DesignParameters, optional
        R, v, p, q, (y/R)_d and the disturbance bounds (default: the paper's Sec. 4 values).
    phi : float
        Boundary-layer width of eq. (15)-(16); 0 is the sign law (8).
    path_name : str or Path
        A built-in name, a JSON path document or a :class:`ism_controller.paths.Path`.
    law : str
        The IsmController's ``law``: ``sign`` (eq. 8, or eq. 15-16 where phi > 0; the FMU's
        default, so not set), ``layer`` or ``implicit`` (docs/implicit-law.md).
    h : float, optional
        The communication step [s]: the implicit law's ``h_law`` (required for it).

    Returns
    -------
    dict
        Parameter values by IsmController variable name.
    """
    d = design or DesignParameters()
    params = {"R": d.R, "v": d.v, "q": d.q, "phi": float(phi), "p": d.p, "d1_bar": d.d1_bar,
              "d2_bar": d.d2_bar, "y_R_d": d.y_R_d, "path": path_parameter(path_name)}
    if d.allow_q_below_p:
        params["allow_q_below_p"] = True
    if law != "sign":
        params["law"] = law
    if law == "implicit":
        if h is None:
            raise ValueError("the implicit law needs the communication step h (its h_law)")
        params["h_law"] = float(h)
    return params


def plant_parameters(pose: Sequence[float], design: DesignParameters | None = None,
                     disturbance: str = "random", seed: int = 0, v_max: float | None = None,
                     d1_freq: float | None = None, d2_freq: float | None = None) -> dict:
    """DubinsPlant FMU parameters: initial pose, the design's R and disturbance bounds, v_max = v;
    the frequencies only where given (else the plant's defaults).

    Parameters
    ----------
    pose : sequence of float
        Initial pose (x0, y0, theta0), for example from :func:`initial_pose`.
    design : DesignParameters, optional
        R and the disturbance bounds (default: the paper's Sec. 4 values).
    disturbance : str
        The disturbance profile (``plant_models.disturbances.KINDS``).
    seed : int
        Seed of the disturbance.
    v_max : float, optional
        Speed limit [m/s] (default: the design's v).
    d1_freq, d2_freq : float, optional
        Disturbance frequencies [Hz] (default: the plant's).

    Returns
    -------
    dict
        Parameter values by DubinsPlant variable name.
    """
    d = design or DesignParameters()
    x0, y0, th0 = pose
    params = {"x0": float(x0), "y0": float(y0), "theta0": float(th0), "R": d.R,
              "v_max": float(d.v if v_max is None else v_max), "d1_bar": d.d1_bar,
              "d2_bar": d.d2_bar, "disturbance": disturbance, "seed": int(seed)}
    for name, f in (("d1_freq", d1_freq), ("d2_freq", d2_freq)):
        if f is not None:
            params[name] = float(f)
    return params


def default_t_end(path_name="paper", design: DesignParameters | None = None) -> float:
    """3 L / v: on an open path a safety stop at three times the travel time at the nominal
    speed v (the run normally ends earlier, at path_done); on a closed path, where path_done
    never comes, the end of the run after three laps at v."""
    d = design or DesignParameters()
    return 3.0 * resolve_path(path_name, d).length / d.v


def run_scenario(controller_fmu, plant_fmu, y_tilde0: float, theta_tilde0: float, *,
                 h: float = 1e-3, phi: float = 0.0, disturbance: str = "random", seed: int = 0,
                 ordering: str = "gauss-seidel", design: DesignParameters | None = None,
                 path_name="paper", t_end: float | None = None,
                 record_every: int = 1, stop_on_path_done: bool = True,
                 d1_freq: float | None = None, d2_freq: float | None = None) -> CosimResult:
    """One closed loop from the initial error (y_tilde0, theta_tilde0) at s = 0 of
    ``path_name`` (a built-in name, a JSON document or a Path); ``d1_freq``, ``d2_freq`` set the
    plant's disturbance frequencies where given.

    Parameters
    ----------
    controller_fmu, plant_fmu : str or Path
        The controller and the DubinsPlant FMU.
    y_tilde0 : float
        Initial lateral error [m].
    theta_tilde0 : float
        Initial heading error [rad].
    h, phi, disturbance, seed, ordering, design, path_name
        As in :func:`cosim.engine.master.run_closed_loop`, :func:`controller_parameters` and
        :func:`plant_parameters`.
    t_end : float, optional
        Stop time [s] (default: :func:`default_t_end` of the path and design).
    record_every, stop_on_path_done
        As in :func:`cosim.engine.master.run_closed_loop`.
    d1_freq, d2_freq : float, optional
        Disturbance frequencies [Hz].

    Returns
    -------
    CosimResult
        The recorded run.
    """
    path = resolve_path(path_name, design)  # parsed once; the FMU gets the string as given
    pose = initial_pose(y_tilde0, theta_tilde0, path, design=design)
    result = run_closed_loop(
        controller_fmu, plant_fmu, h=h,
        t_end=default_t_end(path, design) if t_end is None else t_end,
        ordering=ordering,
        controller_params=controller_parameters(design, phi, path_name),
        plant_params=plant_parameters(pose, design, disturbance, seed, d1_freq=d1_freq,
                                      d2_freq=d2_freq),
        stop_on_path_done=stop_on_path_done, record_every=record_every,
    )
    result.meta.update(y_tilde0=float(y_tilde0), theta_tilde0=float(theta_tilde0),
                       path_name=path_parameter(path_name), phi=float(phi), disturbance=disturbance,
                       seed=int(seed))
    return result


class ScenarioRun(NamedTuple):
    """Results of the four runs (in PAPER_INITIAL_ERRORS order) and their metrics table."""

    results: list
    summary: pd.DataFrame


def run_paper_scenario(fmu_dir: str | Path | None = None, fmi_version: int = 2, h: float = 1e-3,
                       disturbance: str = "random", seed: int = 0,
                       ordering: str = "gauss-seidel", phi: float = 0.0,
                       design: DesignParameters | None = None,
                       initial_errors: Iterable[tuple[float, float]] = PAPER_INITIAL_ERRORS,
                       t_end: float | None = None,
                       progress: Callable[[int, int, CosimResult], None] | None = None,
                       path="paper") -> ScenarioRun:
    """Run the paper's Sec. 4 experiment: one closed loop per initial error (on ``path``, a
    built-in name, JSON document or Path; the paper's path by default).

    The FMUs are ``<fmu_dir>/fmi<version>/`` (default: those shipped in the package,
    :mod:`cosim.engine.locate`).  Returns ``(results, summary)``; ``summary`` has one row per initial
    error with the metrics of docs/design.md, "Metrics" (:func:`cosim.experiments.metrics.summarize`).
    ``progress(i, n, result)`` is called after run i (1-based) of n.
    """
    controller_fmu, plant_fmu = fmu_files(MODELS, fmi_version, fmu_dir)
    errors = list(initial_errors)
    results, rows = [], []
    for i, (y0, th0) in enumerate(errors, start=1):
        res = run_scenario(controller_fmu, plant_fmu, y0, th0, h=h, phi=phi,
                           disturbance=disturbance, seed=seed, ordering=ordering, design=design,
                           t_end=t_end, path_name=path)
        results.append(res)
        rows.append({"y_tilde0": y0, "theta_tilde0_deg": round(math.degrees(th0), 9),  # 30, not 29.999...
                     **summarize(res),
                     "stopped_by": res.meta["stopped_by"]})
        if progress is not None:
            progress(i, len(errors), res)
    summary = pd.DataFrame(rows)
    summary.attrs.update(fmi_version=int(fmi_version), h=h, disturbance=disturbance, seed=seed,
                         ordering=ordering, phi=phi, path=path_parameter(path))
    return ScenarioRun(results, summary)
