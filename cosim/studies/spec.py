"""What the run specifications of every study share: the run id, what a study knows of an
FMU, the disturbance profiles, and the row of a run that failed.

A study's run specification is a frozen dataclass of every parameter that changes the run's
result (with the instantiation tokens of the two FMUs, so a changed model gets new ids) and
derives from :class:`SpecIdentity`; its worker (a module-level function of the spec and two
FMU paths) returns one row of the results table and never raises for a failed co-simulation:
the error becomes a :func:`failed_row` (the same error would recur on a rerun).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from pathlib import Path

from ism_controller.design import DesignParameters
from plant_models.disturbances import KINDS

__all__ = ["SpecIdentity", "PROFILES", "FmuInfo", "fmu_info", "worst_constant", "failed_row",
           "PLANT_DISTURBANCE", "plant_disturbance"]

#: disturbance profiles of a study.  'constant' is the worst constant case of Theorem 1,
#: d1 = +d1_bar, d2 = -d2_bar (docs/design.md, "Disturbances"); the others use the design's bounds.
# 'input' needs a master that drives the plant's d1_in, d2_in; the studies do not, so there it
# would be 'none' under another name.
PROFILES = tuple(k for k in KINDS if k != "input")


class SpecIdentity:
    """What every study's run specification (a frozen dataclass with the design fields R, v, q,
    p, d1_bar, d2_bar, y_R_d and h, t_end) derives from its fields: the run id that keys the
    results store, the design, and the work for load balancing."""

    def row(self) -> dict:
        """The run id and every field: the parameter columns of the results table."""
        return {"run_id": self.run_id, **asdict(self)}

    @property
    def run_id(self) -> str:
        """16 hex digits of the SHA-256 of the parameters (floats by their exact repr)."""
        text = json.dumps(asdict(self), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def design(self) -> DesignParameters:
        return DesignParameters(R=self.R, v=self.v, d1_bar=self.d1_bar, d2_bar=self.d2_bar,
                                p=self.p, q=self.q, y_R_d=self.y_R_d)

    @property
    def cost(self) -> float:
        """Expected work in communication steps (for load balancing and the ETA)."""
        return self.t_end / self.h

    def label(self) -> str:
        """What a progress line says about the run: the parameters its study sweeps (a
        study whose specs have other fields says its own)."""
        return (f"h={self.h:g} phi={self.phi:g} {self.ordering} {self.disturbance} "
                f"({self.y_tilde0:g} m, {self.theta_tilde0_deg:g} deg)")


@dataclass(frozen=True)
class FmuInfo:
    """What a study needs to know about an FMU before running it."""

    path: Path
    model_name: str
    token: str
    fmi_version: int
    parameters: tuple[str, ...]
    outputs: tuple[str, ...]


def fmu_info(path: str | Path) -> FmuInfo:
    """Model name, instantiation token (FMI 3) / guid (FMI 2), version, parameter and output
    names of an FMU, from its model description."""
    from fmpy import read_model_description

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"FMU not found: {path}")
    md = read_model_description(str(path))
    token = getattr(md, "instantiationToken", None) or md.guid or ""
    return FmuInfo(path=path.resolve(), model_name=md.modelName, token=str(token),
                   fmi_version=int(md.fmiVersion.split(".")[0]),
                   parameters=tuple(v.name for v in md.modelVariables if v.causality == "parameter"),
                   outputs=tuple(v.name for v in md.modelVariables if v.causality == "output"))


#: spec field -> DubinsPlant parameter: what the plant applies of the disturbance, carried by
#: the run specifications of the step-size, co-simulation error and chattering studies
PLANT_DISTURBANCE = {"plant_d1_bar": "d1_bar", "plant_d2_bar": "d2_bar", "d1_freq": "d1_freq",
                     "d2_freq": "d2_freq"}


def plant_disturbance(design: DesignParameters, given: dict | None = None) -> dict:
    """The spec fields of :data:`PLANT_DISTURBANCE`: the plant's bounds and frequencies in
    ``given`` (by DubinsPlant name; None or left out: the default), else the design's bounds
    and the plant's own frequencies (its variable table)."""
    from ..experiments.scenario import fmu_tables

    given = {k: v for k, v in (given or {}).items() if v is not None}
    table = fmu_tables()["DubinsPlant"]
    defaults = {"d1_bar": design.d1_bar, "d2_bar": design.d2_bar,
                "d1_freq": table.by_name("d1_freq").start,
                "d2_freq": table.by_name("d2_freq").start}
    return {field: float(given.get(name, defaults[name]))
            for field, name in PLANT_DISTURBANCE.items()}


def worst_constant(plant_params: dict) -> dict:
    """For the 'constant' profile, the worst constant case of Theorem 1 (PROFILES):
    d1 = +|d1_bar|, d2 = -|d2_bar| (the plant takes the signed values); other profiles are
    returned unchanged."""
    if plant_params.get("disturbance") == "constant":
        plant_params["d1_bar"] = abs(plant_params["d1_bar"])
        plant_params["d2_bar"] = -abs(plant_params["d2_bar"])
    return plant_params


def failed_row(spec: SpecIdentity, outcome_columns: Iterable[str], message: str,
               **outcomes) -> dict:
    """The row of a run whose co-simulation raised: the spec's columns, NaN for every outcome
    column, the failure's own values (no path end, not always in S, verdict and stop
    ``error``, no steps), the study's ``outcomes`` and the message on one line in ``error``."""
    row = {**spec.row(), **dict.fromkeys(outcome_columns, math.nan)}
    row.update(path_done=False, in_S_always=False, verdict="error", stopped_by="error", steps=0,
               error=message.replace("\n", " ").strip() or "error", **outcomes)
    return row
