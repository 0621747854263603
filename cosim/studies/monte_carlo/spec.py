"""Monte-Carlo verification of Theorems 1-2 (``ism-cosim study monte-carlo``).

Every run is drawn from its own generator ``numpy.random.default_rng([seed, index])``, so run
``index`` of a study is the same whatever ``--n`` is (a larger study extends a smaller one and
resumes it) and the same on every machine.  The draws, in this order (:class:`Ranges` holds
the documented defaults):

1. disturbance bounds: d1_bar ~ U[0, 0.3], d2_bar ~ U[0, min(0.45, (1 - d1_bar)/2)], which is
   eq. (19) (1 - d2_bar) >= 0.5 (1 + d1_bar); 2 x d2_bar stays below the plant's limit 1;
2. the path: one of ``paths``, equally likely: a built-in name, or ``random``: a document
   of :func:`ism_controller.paths.random_path_document` (form segments, waypoints or poses,
   open or closed, 3 to 8 segments, every arc radius >= R_low(p_min) x U[1, 1.5], so that
   eq. (10) can hold), drawn again until it satisfies Assumption 1-C on the tube of
   half-width (y/R)_d R (:func:`path_admissible`) and is at least 20 R long; an open path's
   run ends at its end, a closed path's after 1.5 laps;
3. R ~ U[0.3, min(1.0, R_fit)] m, where R_fit makes eq. (10) satisfiable at p = p_min on a
   built-in path (R_low(p_min) <= min |R_hat|); R ~ U[0.3, 1.0] m for a random path (drawn
   before it); (y/R)_d = 1 (Remark 1, the largest S);
4. p ~ U[p_min, min(0.95, p_path)] (eq. 13 with eq. 10: p_path is the largest p with
   R_low(p) <= min |R_hat|); q ~ U[q_lo, q_hi] of eq. (18);
5. v ~ U[0.5, 1.5] m/s; h = eta R / v with eta ~ log-U[2e-4, 4e-3] (eta = h v/R is the heading
   change of one step at full turn rate, the number that sets the sampled sign law's
   chattering: about 2.3 eta in theta_tilde for Gauss-Seidel, 5 eta for Jacobi, so the
   largest eta keeps it under the 2 deg settling tolerance); ordering: either, equally likely;
6. phi = 0 (the sign law, eq. 8) or, with probability 0.3, phi ~ log-U[2e-3, 5e-2] (eq. 15-16);
7. a disturbance profile (every one of :data:`cosim.studies.spec.PROFILES`, equally likely),
   frequencies d1_freq, d2_freq ~ log-U[0.1, 2] Hz and a seed;
8. the population: ``inside`` (60 %: initial error uniform in S, disturbance at the bounds),
   ``outside-S`` (20 %: initial error uniform in the shell 0 < exit depth <= 0.25 outside S),
   ``beyond-1.2x`` and ``beyond-2x`` (10 % each: initial error in S, the plant's disturbance
   amplitude 1.2 x / 2 x the design bounds the controller was designed for);
9. the initial error (y_tilde0, theta_tilde0) at s = 0, by rejection sampling over a box:
   [-(y/R)_d R, (y/R)_d R] x [-pi/2, pi/2] for S, widened by the shell for the shell;
10. for a boundary layer and an antiphase profile, the resonance the profile is meant to hit
    (docs/boundary-layer-bound.md): d1_freq = k omega_n/(2 pi), k = 1 or 2 equally likely,
    omega_n = (v/R) sqrt((1 - q)/phi) the layer's natural frequency.

A study can hold quantities fixed instead (:class:`Base`, from a scenario with
:func:`ranges_from_scenario`, ``--scenario`` on the command line): each fixed quantity is still
drawn (but for a random path, which a fixed path replaces), so that the other draws stay
those of the study without the base, and then takes the base's value; the population, the
initial error and the disturbance seed are always drawn.

For phi > 0 the row holds the rigorous bound of :func:`ism_controller.boundary_layer.layer_bound`
for the disturbance bounds the plant applies (``layer_bound_holds``: (A1) and (A2) on every
segment and the initial error in S, the bound's hypotheses; ``y_tilde_ult_bound``,
``theta_tilde_ult_bound``, ``sigma_ult_bound``: the largest of |liminf|, limsup; ``layer_Y0``:
the half-width Y0 of the invariant set) and the measured maxima
of |y_tilde|, |theta_tilde|, |sigma| over the three late windows of
:data:`cosim.experiments.metrics.LATE_WINDOWS` (``y_tilde_late1`` .. ``_late3`` and so on).

A run is **inside the guarantees** when the design satisfies eq. (10), (13), (18), (19) and
the corrected Theorem 1's q >= p (docs/design.md, "Theorem 1: the missing condition q >= p"),
the controller is the sign law of Theorems 1-2 (phi = 0; the boundary layer is not covered by
them), the disturbance stays within the design bounds and the initial error lies in S.  q is
drawn from the paper's eq. (18), so about a third of the designs have q < p: a run whose only
shortfall is q < p is **paper-only** (inside the paper's conditions, outside the corrected
ones; :data:`PAPER_ONLY_REASON`), runs with ``allow_q_below_p`` and is reported as a population
of its own, the counterexample's evidence.

``max_exit`` is the largest :func:`ism_controller.invariant_set.exit_depth` over the run's
samples, 0 if the error never left S: the lateral distance, in units of R, from the error to
the boundary of S at the same heading error.  ``in_S_always``: every sample in S (the
controller FMU's ``in_S``); ``in_S_after_entry``: the error entered S and never left it again
(equal to ``in_S_always`` when it starts in S; the meaningful one for the shell outside S).
``converged``: the settling time of :func:`cosim.experiments.metrics.settling_time` exists.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, fields, replace
from pathlib import Path

import numpy as np

from ism_controller.design import COND_Q_AT_LEAST_P, DesignParameters, check_design, p_min, q_range
from ism_controller.invariant_set import exit_depth, in_S

from plant_models.disturbances import ANTIPHASE_KINDS

from ...experiments.scenarios import resolve_path
from ..spec import PROFILES, FmuInfo, SpecIdentity, failed_row, worst_constant
from ..replay import spec_from_row as spec_of_row

__all__ = ["Base", "VARIABLE", "ranges_from_scenario", "Ranges",
           "MonteCarloSpec", "POPULATIONS", "COLUMNS", "SPEC_COLUMNS", "LATE_COLUMNS",
           "BOUND_COLUMNS", "sample_runs", "layer_bound_of",
           "execute_monte_carlo_run", "spec_from_row", "RANDOM_PATH", "PAPER_ONLY_REASON"]

#: population name -> (disturbance scale, initial error inside S)
POPULATIONS = {"inside": (1.0, True), "outside-S": (1.0, False), "beyond-1.2x": (1.2, True),
               "beyond-2x": (2.0, True)}
RANDOM_PATH = "random"
#: the ``outside_reasons`` of a run whose design has q < p and meets every other condition
PAPER_ONLY_REASON = "q < p: the paper's conditions alone (the corrected Theorem 1 needs q >= p)"

# Same rule as cosim.experiments.scenarios.default_t_end: a safety stop at 3x the path's travel time (an
# open path's run ends at path_done).  A closed path has no end: its run lasts 1.5 laps.
_T_END_FACTOR = 3.0
_T_END_LAPS = 1.5


@dataclass(frozen=True)
class Base:
    """The values a study holds fixed instead of drawing them (None: drawn from its range of
    :class:`Ranges`): the user's vehicle, design, path, disturbance and step, from a scenario
    (:func:`ranges_from_scenario`).  ``p`` and ``q`` are the design and are fixed or drawn
    together."""

    R: float | None = None
    v: float | None = None
    d1_bar: float | None = None
    d2_bar: float | None = None
    p: float | None = None
    q: float | None = None
    h: float | None = None
    phi: float | None = None
    #: a built-in name or a segments document (resolved once, with the scenario's design)
    path: str | None = None
    profile: str | None = None
    d1_freq: float | None = None
    d2_freq: float | None = None
    ordering: str | None = None

    def __post_init__(self):
        if (self.p is None) != (self.q is None):
            raise ValueError("a Monte-Carlo base fixes the design p and q together, or neither")
        if (self.d1_freq is None) != (self.d2_freq is None):
            raise ValueError("a Monte-Carlo base fixes both disturbance frequencies, or neither")


#: what :func:`ranges_from_scenario` can leave drawn, each the name of a range of :class:`Ranges`
VARIABLE = ("R", "v", "d1_bar", "d2_bar", "design", "eta", "phi", "profiles", "freq", "orderings",
            "paths")


@dataclass(frozen=True)
class Ranges:
    """The documented sampling ranges (module docstring); every field is a CLI option.
    ``base``: what is held fixed instead (default: nothing, every quantity is drawn)."""

    R: tuple[float, float] = (0.3, 1.0)
    v: tuple[float, float] = (0.5, 1.5)
    d1_bar: tuple[float, float] = (0.0, 0.3)
    d2_bar_max: float = 0.45
    p_max: float = 0.95
    eta: tuple[float, float] = (2e-4, 4e-3)
    layer_probability: float = 0.3
    phi: tuple[float, float] = (2e-3, 5e-2)
    freq: tuple[float, float] = (0.1, 2.0)
    shell: float = 0.25
    populations: tuple[tuple[str, float], ...] = (
        ("inside", 0.6), ("outside-S", 0.2), ("beyond-1.2x", 0.1), ("beyond-2x", 0.1))
    paths: tuple[str, ...] = ("paper", RANDOM_PATH)
    profiles: tuple[str, ...] = PROFILES
    orderings: tuple[str, ...] = ("gauss-seidel", "jacobi")
    y_R_d: float = 1.0
    base: Base = Base()

    def check(self) -> None:
        from ...engine.master import ORDERINGS

        for name in ("R", "v", "eta", "phi", "freq"):
            lo, hi = getattr(self, name)
            if not (0 < lo <= hi and math.isfinite(hi)):
                raise ValueError(f"range {name} = {lo!r}..{hi!r} must satisfy 0 < low <= high")
        lo, hi = self.d1_bar
        if not (0 <= lo <= hi < 1):
            raise ValueError(f"d1_bar range {lo!r}..{hi!r} must lie in [0, 1)")
        if not (0 <= self.d2_bar_max < 1 and 0 <= self.layer_probability <= 1 and self.shell > 0):
            raise ValueError("need 0 <= d2_bar_max < 1, 0 <= layer probability <= 1, shell > 0")
        if not (0 < self.p_max < 1):
            raise ValueError(f"p_max = {self.p_max!r} must lie in (0, 1)")
        for name, w in self.populations:
            if name not in POPULATIONS or not w >= 0:
                raise ValueError(f"unknown population {name!r} or negative weight; choose from "
                                 f"{', '.join(POPULATIONS)}")
        if not sum(w for _, w in self.populations) > 0:
            raise ValueError("the population weights sum to 0")
        for k in self.profiles:
            if k not in PROFILES:
                raise ValueError(f"unknown disturbance profile {k!r}; choose from {', '.join(PROFILES)}")
        for o in self.orderings:
            if o not in ORDERINGS:
                raise ValueError(f"unknown ordering {o!r}; choose from {', '.join(ORDERINGS)}")
        if not (self.paths and self.profiles and self.orderings):
            raise ValueError("need at least one path, disturbance profile and ordering")
        for name in self.paths:
            if name != RANDOM_PATH:
                resolve_path(name)
        b = self.base
        if b.profile is not None and b.profile not in PROFILES:
            raise ValueError(f"disturbance profile {b.profile!r} cannot be sampled by the study; "
                             f"choose from {', '.join(PROFILES)}")
        if b.ordering is not None and b.ordering not in ORDERINGS:
            raise ValueError(f"unknown ordering {b.ordering!r}; choose from {', '.join(ORDERINGS)}")
        if b.path is not None:
            resolve_path(b.path)


@dataclass(frozen=True)
class MonteCarloSpec(SpecIdentity):
    """Every parameter of one Monte-Carlo run; the run id hashes them all."""

    controller: str
    controller_token: str
    plant: str
    plant_token: str
    fmi_version: int
    study_seed: int
    index: int
    population: str
    R: float
    v: float
    d1_bar: float
    d2_bar: float
    p: float
    q: float
    y_R_d: float
    phi: float
    h: float
    ordering: str
    path: str
    path_min_radius: float
    disturbance: str
    disturbance_scale: float
    d1_freq: float
    d2_freq: float
    seed: int
    y_tilde0: float
    theta_tilde0_deg: float
    t_end: float

    @property
    def eta(self) -> float:
        """The step in units of R/v: h v / R."""
        return self.h * self.v / self.R

    @property
    def applied_design(self) -> DesignParameters:
        """The design with the disturbance bounds the plant applies (scaled beyond the design's
        in the populations outside the guarantees)."""
        return replace(self.design, d1_bar=self.disturbance_scale * self.d1_bar,
                       d2_bar=self.disturbance_scale * self.d2_bar)

    @property
    def exit0(self) -> float:
        """exit depth of the initial error (<= 0: inside S)."""
        return float(exit_depth(self.y_tilde0, math.radians(self.theta_tilde0_deg), self.R,
                                self.p, self.y_R_d))

    @property
    def run_design(self) -> DesignParameters:
        """The design the controller FMU runs: the sampled one, with ``allow_q_below_p`` where
        q < p (the study samples the paper's eq. 18, which admits it)."""
        return replace(self.design, allow_q_below_p=self.q < self.p)

    def outside_reasons(self) -> list[str]:
        """Which conditions of Theorems 1-2 (with the corrected Theorem 1) this run violates
        (empty: inside the guarantees; ``[PAPER_ONLY_REASON]``: paper-only)."""
        reasons = [PAPER_ONLY_REASON if v.condition == COND_Q_AT_LEAST_P else str(v)
                   for v in check_design(self.design, self.path_min_radius, self.phi).violations]
        if self.phi > 0:
            reasons.append("boundary layer phi > 0 (eq. 15-16), not covered by Theorems 1-2")
        if self.disturbance_scale > 1 and self.disturbance != "none":
            reasons.append(f"disturbance {self.disturbance_scale:g} x the design bounds")
        if not bool(in_S(self.y_tilde0, math.radians(self.theta_tilde0_deg), self.R, self.p,
                         self.y_R_d)):
            reasons.append("initial error outside S")
        return reasons

SPEC_COLUMNS = tuple(f.name for f in fields(MonteCarloSpec))
_LEAD = ("run_id", "inside_guarantees", "in_S_always", "max_exit", "converged", "settling_time",
         "y_tilde_bound", "theta_tilde_bound", "y_tilde0", "theta_tilde0_deg", "p", "q", "phi",
         "h", "ordering", "path", "disturbance", "d1_bar", "d2_bar", "d1_freq", "d2_freq", "seed")
#: the late windows' maxima (cosim.experiments.metrics.LATE_WINDOWS) of a boundary-layer run
LATE_COLUMNS = tuple(f"{x}_late{k}" for x in ("y_tilde", "theta_tilde", "sigma") for k in (1, 2, 3))
#: the rigorous bound of a boundary-layer run (ism_controller.boundary_layer.layer_bound)
BOUND_COLUMNS = ("layer_bound_holds", "y_tilde_ult_bound", "theta_tilde_ult_bound",
                 "sigma_ult_bound", "layer_Y0")
#: the sampled loop's guarantee at the run's own h (ism_controller.sampled_loop): its h_max for
#: the run's design, phi, path and ordering, and whether S_h = S is proved (inside the
#: guarantees and h < h_max)
SAMPLED_COLUMNS = ("h_max", "S_h_proved")
_OUTCOMES = ("in_S_after_entry", "outside_reasons", "exit0", "eta", *BOUND_COLUMNS, *LATE_COLUMNS,
             *SAMPLED_COLUMNS,
             "sigma_bound", "layer_exit_fraction",
             "switches_per_step", "switching_rate", "verdict", "t_final", "path_done",
             "stopped_by", "steps", "engine", "error")
#: columns of results.csv: the issue's list first, then the rest of the parameters, outcomes
COLUMNS = _LEAD + tuple(c for c in SPEC_COLUMNS if c not in _LEAD) + _OUTCOMES


# --- paths -------------------------------------------------------------------------------


#: forms of the random path documents, drawn with equal probability
RANDOM_FORMS = ("segments", "waypoints", "poses")


def _random_path(rng: np.random.Generator, radius: float) -> str:
    """A random admissible path document (every |R_hat| >= radius), open or closed, of a
    random form and 3 to 8 segments, from the general path generator."""
    from ism_controller.paths import random_path_document

    for _ in range(_PATH_TRIES):
        form = RANDOM_FORMS[int(rng.integers(len(RANDOM_FORMS)))]
        closed = bool(rng.integers(2))
        n_segments = int(rng.integers(3, 9))
        try:
            return random_path_document(rng, radius, form=form, closed=closed,
                                        n_segments=n_segments)
        except RuntimeError:
            # the generator gives up on some closed polygons (few corners, wide fillets):
            # draw the form again from the same stream, so the study stays reproducible
            continue
    raise RuntimeError(f"the path generator failed {_PATH_TRIES} times for radius {radius!r}")


_PATH_TRIES = 20
# a random path is long enough for the error to settle: open length (closed: 1.5 laps) >= 20 R,
# the paper path gives >= 25 R for the R it admits
_MIN_LENGTH = 20.0


def path_admissible(path, width: float, min_travel: float) -> bool:
    """Assumption 1-C on a sample of the tube of half-width ``width`` around the path: points
    at lateral offsets +-width (and +-width/2) from g(s), every width/2 of arc length, project
    back to s (the nearest path point is unique and is the one they were built from).  Plus a
    travel of at least ``min_travel`` (the run's length of path)."""
    travel = path.length * (_T_END_LAPS if path.closed else 1.0)
    if travel < min_travel:
        return False
    n = max(8, int(math.ceil(path.length / (0.5 * width))))
    for s in np.linspace(0.0, path.length, n, endpoint=not path.closed):
        for off in (-width, -0.5 * width, 0.5 * width, width):
            x, y, _ = path.pose_from_error(float(s), off, 0.0)
            ds = abs(path.project(x, y).s - s)
            if path.closed:
                ds = min(ds, path.length - ds)
            if ds > 1e-6 * max(1.0, path.length):
                return False
    return True


# --- sampling ----------------------------------------------------------------------------
def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi)))) if hi > lo else float(lo)


def _uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(rng.uniform(lo, hi)) if hi > lo else float(lo)


def _p_path(R: float, r_min: float, y_R_d: float) -> float:
    """Largest p with R_low(p) = 2R/(1-p) - (y/R)_d R <= r_min (eq. 10); 1 for a line."""
    return 1.0 if math.isinf(r_min) else 1.0 - 2.0 * R / (r_min + y_R_d * R)


def _initial_error(rng: np.random.Generator, R: float, p: float, y_R_d: float, inside: bool,
                   shell: float) -> tuple[float, float]:
    """(y_tilde0 [m], theta_tilde0 [rad]) uniform in S, or in the shell 0 < exit <= shell,
    by rejection sampling over a bounding box."""
    if inside:
        y_max, th_max = y_R_d * R, math.pi / 2
    else:
        # the shell reaches |y_tilde| <= ((y/R)_d + shell) R; in theta, Gamma >= -(1-p) shell
        # on L1 = 0 bounds 1 - cos theta <= (1 - p)((y/R)_d + shell)
        y_max = (y_R_d + shell) * R
        c = 1.0 - (1.0 - p) * (y_R_d + shell)
        th_max = math.pi if c <= -1 else math.acos(c)
    for _ in range(100_000):
        y = float(rng.uniform(-y_max, y_max))
        th = float(rng.uniform(-th_max, th_max))
        e = float(exit_depth(y, th, R, p, y_R_d))
        if (inside and bool(in_S(y, th, R, p, y_R_d))) or (not inside and 0 < e <= shell):
            return y, th
    raise RuntimeError("rejection sampling of the initial error did not converge")  # pragma: no cover


def _population(rng: np.random.Generator, ranges: Ranges) -> str:
    names = [n for n, _ in ranges.populations]
    w = np.array([w for _, w in ranges.populations], dtype=float)
    return names[int(rng.choice(len(names), p=w / w.sum()))]


def sample_run(seed: int, index: int, controller: FmuInfo, plant: FmuInfo,
               ranges: Ranges = Ranges()) -> MonteCarloSpec:
    """Run ``index`` of the study with ``seed`` (module docstring, draws 1-10 in order; a
    quantity that ``ranges.base`` fixes is drawn all the same, so the others' draws do not
    depend on it, and then takes the base's value)."""
    rng = np.random.default_rng([int(seed), int(index)])
    r, b = ranges, ranges.base
    d1 = _fixed(b.d1_bar, _uniform(rng, *r.d1_bar))
    d2 = _fixed(b.d2_bar, _uniform(rng, 0.0, min(r.d2_bar_max, 0.5 * (1.0 - d1))))
    pmin = p_min(d1, d2)
    path_choice = r.paths[int(rng.integers(len(r.paths)))]
    y_R_d = r.y_R_d
    k_low = 2.0 / (1.0 - pmin) - y_R_d       # R_low(p_min) = k_low R
    if b.path is not None:
        path_text = b.path
        path = resolve_path(path_text)
    elif path_choice == RANDOM_PATH:
        R = _fixed(b.R, _uniform(rng, *r.R))
        for _ in range(_PATH_TRIES):
            path_text = _random_path(rng, k_low * R * _uniform(rng, 1.0, 1.5))
            path = resolve_path(path_text)
            if path_admissible(path, y_R_d * R, _MIN_LENGTH * R):
                break
        else:
            raise RuntimeError(f"no admissible random path in {_PATH_TRIES} draws (R = {R!r})")
    else:
        path_text = path_choice
        path = resolve_path(path_text)
    r_min = path.min_radius
    if b.path is not None or path_choice != RANDOM_PATH:
        R = _fixed(b.R, _uniform(rng, r.R[0], min(r.R[1], r_min / k_low)))
    p = _fixed(b.p, _uniform(rng, pmin, min(r.p_max, _p_path(R, r_min, y_R_d))))
    q_lo, q_hi = q_range(d1, d2)
    q = _fixed(b.q, _uniform(rng, q_lo, q_hi))
    v = _fixed(b.v, _uniform(rng, *r.v))
    h = _fixed(b.h, _log_uniform(rng, *r.eta) * R / v)
    ordering = _fixed(b.ordering, r.orderings[int(rng.integers(len(r.orderings)))])
    phi = _fixed(b.phi, _log_uniform(rng, *r.phi) if rng.uniform() < r.layer_probability else 0.0)
    disturbance = _fixed(b.profile, r.profiles[int(rng.integers(len(r.profiles)))])
    f1, f2 = _log_uniform(rng, *r.freq), _log_uniform(rng, *r.freq)
    dseed = int(rng.integers(0, 2**31 - 1))
    population = _population(rng, r)
    scale, inside = POPULATIONS[population]
    y0, th0 = _initial_error(rng, R, p, y_R_d, inside, r.shell)
    if b.d1_freq is not None:
        f1, f2 = b.d1_freq, b.d2_freq
    elif phi > 0 and disturbance in ANTIPHASE_KINDS:
        f1 = int(rng.integers(1, 3)) * (v / R) * math.sqrt((1.0 - q) / phi) / (2.0 * math.pi)
    return MonteCarloSpec(
        controller=controller.model_name, controller_token=controller.token,
        plant=plant.model_name, plant_token=plant.token, fmi_version=controller.fmi_version,
        study_seed=int(seed), index=int(index), population=population, R=R, v=v, d1_bar=d1,
        d2_bar=d2, p=p, q=q, y_R_d=y_R_d, phi=phi, h=h, ordering=ordering, path=path_text,
        path_min_radius=float(r_min), disturbance=disturbance, disturbance_scale=scale,
        d1_freq=f1, d2_freq=f2, seed=dseed, y_tilde0=y0, theta_tilde0_deg=math.degrees(th0),
        t_end=(_T_END_LAPS if path.closed else _T_END_FACTOR) * path.length / v)


def _fixed(base, drawn):
    return drawn if base is None else base


def ranges_from_scenario(scenario, ranges: Ranges = Ranges(), varied: Iterable[str] = ()) -> Ranges:
    """``ranges`` with the scenario (a :class:`cosim.experiments.scenario.Scenario`) as the base: its
    vehicle, design, path, disturbance profile and frequencies, step, boundary layer and
    ordering are held fixed, but for the quantities named in ``varied`` (:data:`VARIABLE`),
    which are drawn from ``ranges``.  What every run draws whatever the base: the population,
    the initial error and the disturbance seed; the plant's disturbance bounds are the
    design's, scaled by the population.  ValueError for a scenario the study cannot take."""
    from ism_controller.paths import BUILTIN_DOCUMENTS, path_document

    varied = set(varied)
    unknown = varied - set(VARIABLE)
    if unknown:
        raise ValueError(f"cannot vary {', '.join(sorted(unknown))}; choose from {', '.join(VARIABLE)}")
    if scenario.controller != "ism":
        raise ValueError(f"controller.model: the Monte-Carlo study verifies the iSM controller "
                         f"(Theorems 1-2), got {scenario.controller!r}")
    for key, value, design in (("disturbance.d1_bar", scenario.plant_d1_bar, scenario.d1_bar),
                               ("disturbance.d2_bar", scenario.plant_d2_bar, scenario.d2_bar)):
        if value is not None and value != design:
            raise ValueError(f"{key}: the study's populations set the plant's bounds from the "
                             f"design's (1x, 1.2x, 2x); leave {key} out (got {value!r})")
    s = scenario.resolved()
    path = (scenario.path if scenario.path in BUILTIN_DOCUMENTS
            else path_document(scenario.reference_path))
    keep = {"R": s.R, "v": s.v, "d1_bar": s.d1_bar, "d2_bar": s.d2_bar, "h": s.h,
            "phi": s.phi, "path": path, "profile": s.disturbance, "ordering": s.ordering}
    drawn_by = {"R": "R", "v": "v", "d1_bar": "d1_bar", "d2_bar": "d2_bar", "h": "eta",
                "phi": "phi", "path": "paths", "profile": "profiles", "ordering": "orderings"}
    fixed = {k: val for k, val in keep.items() if drawn_by[k] not in varied}
    if "design" not in varied:
        fixed.update(p=s.p, q=s.q)
    if "freq" not in varied:
        fixed.update(d1_freq=s.d1_freq, d2_freq=s.d2_freq)
    return replace(ranges, y_R_d=s.y_R_d, base=Base(**fixed))


def sample_runs(n: int, seed: int, controller: FmuInfo, plant: FmuInfo,
                ranges: Ranges = Ranges()) -> list[MonteCarloSpec]:
    """Runs 0 .. n-1 of the study with ``seed``; ValueError for bad ranges or FMUs."""
    if int(n) < 1:
        raise ValueError(f"need at least one run, got n={n!r}")
    if int(seed) != seed or seed < 0:
        raise ValueError(f"the seed must be an integer >= 0, got {seed!r}")
    if controller.fmi_version != plant.fmi_version:
        raise ValueError(f"controller is FMI {controller.fmi_version}, plant FMI "
                         f"{plant.fmi_version}: use FMUs of one FMI version")
    ranges.check()
    if ranges.layer_probability > 0 and "phi" not in controller.parameters:
        raise ValueError(f"controller {controller.model_name} has no parameter 'phi'; "
                         "use --layer-probability 0")
    return [sample_run(seed, i, controller, plant, ranges) for i in range(int(n))]


def spec_from_row(row: dict) -> MonteCarloSpec:
    """The spec of a results.csv row (:func:`cosim.studies.replay.spec_from_row`)."""
    return spec_of_row(MonteCarloSpec, row, "Monte-Carlo")


# --- worker side -------------------------------------------------------------------------
def _failed_row(spec: MonteCarloSpec, reasons: list[str], message: str) -> dict:
    row = failed_row(spec, _OUTCOMES, message, inside_guarantees=not reasons,
                     outside_reasons="; ".join(reasons), exit0=spec.exit0, eta=spec.eta,
                     in_S_after_entry=False, max_exit=math.nan, converged=False,
                     settling_time=math.nan, y_tilde_bound=math.nan, theta_tilde_bound=math.nan,
                     layer_bound_holds=False, engine="", **_sampled_columns(spec, reasons))
    return {c: row[c] for c in COLUMNS}


def _sampled_columns(spec: MonteCarloSpec, reasons: list[str]) -> dict:
    """The run classified against S_h at its own h (docs/sampled-loop.md)."""
    from ism_controller.sampled_loop import h_max

    try:
        radii = [seg.radius for seg in resolve_path(spec.path, spec.design).segments]
        hm = h_max(spec.applied_design, radii, spec.ordering, spec.phi)
    except ValueError:
        hm = math.nan
    return {"h_max": hm, "S_h_proved": bool(not reasons and spec.h < hm)}


def run_spec(spec: MonteCarloSpec, controller_fmu, plant_fmu, engine: str = "auto"):
    """The co-simulation of one spec; returns the :class:`cosim.engine.master.CosimResult`."""
    from ...engine.master import run_closed_loop
    from ...experiments.scenarios import controller_parameters, initial_pose, plant_parameters

    pose = initial_pose(spec.y_tilde0, math.radians(spec.theta_tilde0_deg), spec.path,
                        design=spec.design)
    plant_params = plant_parameters(pose, spec.applied_design, spec.disturbance, spec.seed)
    plant_params.update(d1_freq=spec.d1_freq, d2_freq=spec.d2_freq)
    return run_closed_loop(
        controller_fmu, plant_fmu, h=spec.h, t_end=spec.t_end, ordering=spec.ordering,
        controller_params=controller_parameters(spec.run_design, spec.phi, spec.path),
        plant_params=worst_constant(plant_params), stop_on_path_done=True, engine=engine)


def execute_monte_carlo_run(spec: MonteCarloSpec, controller_fmu: str | Path,
                            plant_fmu: str | Path) -> dict:
    """Run one spec and return its results.csv row (:data:`COLUMNS`); an FMU or parameter
    error becomes a row with the message in ``error`` (never raises for those)."""
    return run_and_row(spec, controller_fmu, plant_fmu)[1]


def layer_bound_of(spec: MonteCarloSpec):
    """The rigorous boundary-layer bound of a run with phi > 0, for the disturbance bounds the
    plant applies (:func:`ism_controller.boundary_layer.layer_bound`)."""
    from ism_controller.boundary_layer import layer_bound

    return layer_bound(spec.applied_design, spec.phi, resolve_path(spec.path, spec.design))


def _bound_columns(b) -> dict:
    def worst(*xs: float) -> float:
        return max(abs(x) for x in xs) if all(math.isfinite(x) for x in xs) else math.nan

    return {"layer_bound_holds": b.holds, "y_tilde_ult_bound": worst(b.y_tilde_max, b.y_tilde_min),
            "theta_tilde_ult_bound": worst(b.theta_tilde_max),
            "sigma_ult_bound": worst(b.sigma_max, b.sigma_min), "layer_Y0": b.Y0}


def run_and_row(spec: MonteCarloSpec, controller_fmu, plant_fmu):
    """(the :class:`cosim.engine.master.CosimResult` or None on error, the results.csv row)."""
    from ...experiments.chattering import chattering_metrics, verdict
    from ...engine.fmus import FmuError
    from ...experiments.metrics import late_window_maxima, summarize

    reasons = spec.outside_reasons()
    try:
        result = run_spec(spec, controller_fmu, plant_fmu)
        metrics = summarize(result)
        metrics.update(chattering_metrics(result, phi=spec.phi))
        depth = exit_depth(result["controller.y_tilde"], result["controller.theta_tilde"],
                           spec.R, spec.p, spec.y_R_d)
        layer = {c: math.nan for c in BOUND_COLUMNS + LATE_COLUMNS}
        layer["layer_bound_holds"] = False
        if spec.phi > 0:
            layer.update(_bound_columns(layer_bound_of(spec)))
            layer["layer_bound_holds"] = layer["layer_bound_holds"] and spec.exit0 <= 0
            t = result["time"]
            for x in ("y_tilde", "theta_tilde", "sigma"):
                for k, m in enumerate(late_window_maxima(t, result[f"controller.{x}"]), start=1):
                    layer[f"{x}_late{k}"] = m
    except (FmuError, ValueError, FileNotFoundError) as e:
        return None, _failed_row(spec, reasons, f"{type(e).__name__}: {e}")
    inside = np.asarray(result["controller.in_S"], dtype=bool)
    entry = int(np.argmax(inside)) if inside.any() else len(inside)
    row = {**spec.row(), **metrics}
    row.update(
        in_S_after_entry=bool(inside.any() and inside[entry:].all()),
        inside_guarantees=not reasons, outside_reasons="; ".join(reasons),
        max_exit=max(0.0, float(np.max(depth))),
        converged=bool(math.isfinite(metrics["settling_time"])),
        exit0=spec.exit0, eta=spec.eta, **layer, **_sampled_columns(spec, reasons),
        verdict=verdict(metrics, spec.h, spec.phi).code, stopped_by=result.meta["stopped_by"],
        steps=int(result.meta["steps"]), engine=result.meta["engine"], error="")
    return result, {c: row[c] for c in COLUMNS}
