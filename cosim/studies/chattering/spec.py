"""One run of the chattering study (:mod:`cosim.studies.chattering`): its spec, the grid over
tau_omega x delay_omega x h x ordering, the worker (prediction and measurement side by side)
and the replay of a stored row."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path


from ism_controller.design import DesignParameters

from ...experiments.scenario import ACTUATOR_PARAMETERS  # the lag and the delay [s] the study sweeps
from ..replay import Replay, replay_fmus, spec_from_row, stored_row
from ..spec import FmuInfo, SpecIdentity, plant_disturbance
from ..step_size.spec import plant_parameters_for

__all__ = ["ChatteringSpec", "QUANTITIES", "COLUMNS", "ACTUATOR_PARAMETERS", "chattering_grid",
           "execute_chattering_run", "run_and_row", "replay_chattering_run", "REPLAY_COLUMNS",
           "DEFAULT_T_END"]

#: what is compared, prediction against measurement (the fields of both cycles)
QUANTITIES = ("switching_rate", "amplitude_theta_tilde", "amplitude_y_tilde", "amplitude_sigma")

#: run length when the scenario gives none [s]: the reaching phase from a small initial error
#: takes well under a second at the paper's v/R, so the measured last half is the limit cycle
DEFAULT_T_END = 10.0


@dataclass(frozen=True)
class ChatteringSpec(SpecIdentity):
    """Every parameter of one run of the chattering study; the run id hashes them all."""

    controller: str
    controller_token: str
    plant: str
    plant_token: str
    fmi_version: int
    prediction_digest: str
    tau_omega: float
    delay_omega: float
    h: float
    ordering: str
    y_tilde0: float
    theta_tilde0_deg: float
    disturbance: str
    seed: int
    path: str
    t_end: float
    R: float
    v: float
    q: float
    p: float
    d1_bar: float
    d2_bar: float
    y_R_d: float
    #: what the plant applies (cosim.studies.spec.PLANT_DISTURBANCE)
    plant_d1_bar: float
    plant_d2_bar: float
    d1_freq: float
    d2_freq: float

    @property
    def phi(self) -> float:
        """The sign law (8): the limit cycle the study predicts is the relay's, phi = 0."""
        return 0.0

    def label(self) -> str:
        return (f"tau_omega={self.tau_omega:g} delay_omega={self.delay_omega:g} h={self.h:g} "
                f"{self.ordering}")


_SPEC_FIELDS = tuple(ChatteringSpec.__dataclass_fields__)
_PREDICTION = ("predicted_period", *(f"predicted_{q}" for q in QUANTITIES), "prediction_method",
               "prediction_exact", "prediction_valid", "prediction_reason",
               "prediction_tolerance", "predicted_period_min", "predicted_period_max",
               "prediction_effective_delay")
_MEASURED = ("measured_period", *(f"measured_{q}" for q in QUANTITIES), "measured_switches")
_ERRORS = (*(f"rel_error_{q}" for q in QUANTITIES), "worst_rel_error", "worst_quantity")
#: columns of results.csv
COLUMNS = ("run_id", *_SPEC_FIELDS, *_PREDICTION, *_MEASURED, *_ERRORS, "verdict", "steps",
           "error")

#: verdict codes of a row (the tolerance is the report's, so it is not in the row)
VERDICTS = ("predicted", "outside-validity", "error")


def _check_values(name: str, values: Sequence[float], *, positive: bool) -> None:
    if not len(values):
        raise ValueError(f"give at least one {name} value")
    for x in values:
        ok = math.isfinite(x) and (x > 0 if positive else x >= 0)
        if not ok:
            raise ValueError(f"{name} values must be finite and {'> 0' if positive else '>= 0'}, "
                             f"got {x!r}")


def prediction_digest() -> str:
    """16 hex digits of the SHA-256 of :mod:`ism_controller.chattering_prediction`'s source: in
    the run id, as the FMUs' tokens are, so that a changed prediction or measurement reruns the
    rows instead of resuming from stale ones."""
    import hashlib

    from ism_controller import chattering_prediction

    return hashlib.sha256(Path(chattering_prediction.__file__).read_bytes()).hexdigest()[:16]


def chattering_grid(controller: FmuInfo, plant: FmuInfo, *, tau_omegas: Sequence[float],
                    delay_omegas: Sequence[float], h_values: Sequence[float],
                    orderings: Sequence[str], design: DesignParameters | None = None,
                    path: str = "straight", disturbance: str = "none", seed: int = 0,
                    initial_error: tuple[float, float] = (0.1, 0.0),
                    t_end: float = DEFAULT_T_END,
                    plant_params: dict | None = None) -> list[ChatteringSpec]:
    """The full factorial grid (one spec per tau_omega, delay_omega, h, ordering).
    ``initial_error`` is (y_tilde0 [m], theta_tilde0 [deg]); ``plant_params`` the plant's
    disturbance bounds and frequencies where not the defaults
    (:func:`cosim.studies.spec.plant_disturbance`).  Raises ValueError, with the
    admissible values, for a bad value or a plant without the actuator parameters, before any
    run starts."""
    from cosim.engine.master import ORDERINGS
    from cosim.experiments.scenarios import resolve_path

    from ..spec import PROFILES

    d = design or DesignParameters()
    resolve_path(path, d)
    if controller.fmi_version != plant.fmi_version:
        raise ValueError(f"controller is FMI {controller.fmi_version}, plant FMI "
                         f"{plant.fmi_version}: use FMUs of one FMI version")
    for name, values in (("tau_omega", tau_omegas), ("delay_omega", delay_omegas)):
        _check_values(name, values, positive=False)
        if any(x != 0 for x in values) and name not in plant.parameters:
            raise ValueError(f"plant {plant.model_name} has no parameter {name!r}: build the "
                             f"DubinsPlant with actuator dynamics (python build_fmu.py), or "
                             f"give --{name.replace('_', '-')} 0")
    _check_values("h", h_values, positive=True)
    if not orderings:
        raise ValueError(f"give at least one ordering from {', '.join(ORDERINGS)}")
    for o in orderings:
        if o not in ORDERINGS:
            raise ValueError(f"unknown ordering {o!r}; choose from {', '.join(ORDERINGS)}")
    if disturbance not in PROFILES:
        raise ValueError(f"unknown disturbance profile {disturbance!r}; choose from "
                         f"{', '.join(PROFILES)}")
    if not (math.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end must be finite and > 0, got {t_end!r}")
    y0, th0_deg = (float(x) for x in initial_error)
    digest = prediction_digest()
    plant_fields = plant_disturbance(d, plant_params)
    specs: dict[str, ChatteringSpec] = {}
    for o in orderings:
        for delay in delay_omegas:
            for tau in tau_omegas:
                for h in h_values:
                    spec = ChatteringSpec(
                        controller=controller.model_name, controller_token=controller.token,
                        plant=plant.model_name, plant_token=plant.token,
                        fmi_version=controller.fmi_version, prediction_digest=digest,
                        tau_omega=float(tau),
                        delay_omega=float(delay), h=float(h), ordering=o, y_tilde0=y0,
                        theta_tilde0_deg=th0_deg, disturbance=disturbance, seed=int(seed),
                        path=path, t_end=float(t_end), R=d.R, v=d.v, q=d.q, p=d.p,
                        d1_bar=d.d1_bar, d2_bar=d.d2_bar, y_R_d=d.y_R_d, **plant_fields)
                    specs.setdefault(spec.run_id, spec)
    return list(specs.values())


# --- worker side --------------------------------------------------------------------------
def _failed_row(spec: ChatteringSpec, message: str, prediction: dict | None = None) -> dict:
    row = {**spec.row(), **dict.fromkeys(COLUMNS[len(_SPEC_FIELDS) + 1:], math.nan)}
    row.update(prediction_method="", prediction_exact=False, prediction_valid=False,
               prediction_reason="", measured_switches=0, worst_quantity="", verdict="error",
               steps=0)
    row.update(prediction or {})
    row["error"] = message.replace("\n", " ").strip() or "error"
    return {c: row[c] for c in COLUMNS}


def _prediction_columns(cycle) -> dict:
    low, high = cycle.period_range
    out = {"predicted_period": float(cycle.period),
           "prediction_method": str(cycle.method), "prediction_exact": bool(cycle.exact),
           "prediction_valid": bool(cycle.valid), "prediction_reason": str(cycle.reason or ""),
           "prediction_tolerance": float(cycle.tolerance), "predicted_period_min": float(low),
           "predicted_period_max": float(high),
           "prediction_effective_delay": float(cycle.effective_delay)}
    out.update({f"predicted_{q}": float(getattr(cycle, q)) for q in QUANTITIES})
    return out


def relative_error(predicted: float, measured: float) -> float:
    """|predicted - measured| / |measured|; NaN where either is not a finite number or the
    measurement is 0 (no cycle to compare with)."""
    if not (math.isfinite(predicted) and math.isfinite(measured)) or measured == 0:
        return math.nan
    return abs(predicted - measured) / abs(measured)


def _error_columns(row: dict) -> dict:
    errors = {q: relative_error(row[f"predicted_{q}"], row[f"measured_{q}"]) for q in QUANTITIES}
    out = {f"rel_error_{q}": e for q, e in errors.items()}
    finite = {q: e for q, e in errors.items() if math.isfinite(e)}
    worst = max(finite, key=finite.get) if finite else ""
    out.update(worst_rel_error=finite[worst] if worst else math.nan, worst_quantity=worst)
    return out


def execute_chattering_run(spec: ChatteringSpec, controller_fmu: str | Path,
                           plant_fmu: str | Path) -> dict:
    """Predict the limit cycle of one grid point, run its co-simulation, measure the cycle on
    the last half of the run and return the row (:data:`COLUMNS`).  An FMU or parameter error
    becomes a row with the message in ``error`` (never raises for those)."""
    return run_and_row(spec, controller_fmu, plant_fmu)[1]


def run_and_row(spec: ChatteringSpec, controller_fmu, plant_fmu):
    """(the :class:`cosim.engine.master.CosimResult` or None on error, the results.csv row) of
    :func:`execute_chattering_run`."""
    from ism_controller.chattering_prediction import predict_limit_cycle
    from ...experiments.chattering import measure_result, outside_line_reason

    from ...engine.fmus import FmuError
    from ...engine.master import run_closed_loop
    from ...experiments.scenarios import controller_parameters, resolve_path

    try:
        cycle = predict_limit_cycle(spec.design, v=spec.v, R=spec.R, tau_omega=spec.tau_omega,
                                    delay_omega=spec.delay_omega, h=spec.h,
                                    ordering=spec.ordering)
    except ValueError as e:
        return None, _failed_row(spec, f"prediction: {e}")
    prediction = _prediction_columns(cycle)
    try:
        result = run_closed_loop(
            controller_fmu, plant_fmu, h=spec.h, t_end=spec.t_end, ordering=spec.ordering,
            controller_params=controller_parameters(spec.design, 0.0, spec.path),
            plant_params=plant_parameters_for(spec), stop_on_path_done=True)
        measured = measure_result(result)  # its default window: the last half of the run
    except (FmuError, ValueError, FileNotFoundError) as e:
        return None, _failed_row(spec, f"{type(e).__name__}: {e}", prediction)
    # the prediction is a line's: a cycle measured on an arc is outside its validity range
    on_arc = outside_line_reason(result, resolve_path(spec.path, spec.design))
    if on_arc:
        prediction.update(prediction_valid=False, prediction_reason="; ".join(
            r for r in (prediction["prediction_reason"], on_arc) if r))
    row = {**spec.row(), **prediction,
           "measured_period": float(measured.period), "measured_switches": int(measured.switches),
           **{f"measured_{q}": float(getattr(measured, q)) for q in QUANTITIES}}
    row.update(_error_columns(row))
    row.update(verdict="predicted" if prediction["prediction_valid"] else "outside-validity",
               steps=int(result.meta["steps"]), error="")
    return result, {c: row[c] for c in COLUMNS}


#: outcomes a replay compares with the stored row
REPLAY_COLUMNS = (*_PREDICTION, *_MEASURED, "verdict", "steps")


def replay_chattering_run(results_csv: str | Path, run_id: str,
                          fmu_dir: str | Path | None = None) -> Replay:
    """Rerun one row of a chattering results.csv with the FMUs in ``fmu_dir``
    (:func:`cosim.studies.replay.replay_fmus`); ValueError if the row is missing or the FMUs
    were built from other sources than the row's."""
    stored = stored_row(results_csv, run_id)
    spec = spec_from_row(ChatteringSpec, stored, "chattering")
    result, row = run_and_row(spec, *replay_fmus(spec, run_id, fmu_dir))
    return Replay(spec=spec, stored=stored, replayed=row, result=result, columns=REPLAY_COLUMNS)
