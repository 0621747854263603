"""Co-simulation error against the monolithic continuous-time reference, and its order in h
(``ism-cosim study cosim-error``).

For each h and ordering, the FMU co-simulation of the boundary-layer loop (eq. 15-16) runs to a
fixed time (no stop at the path end, so every h covers the same interval) and is compared at
its communication points with :func:`cosim.experiments.reference.simulate_reference` (python-control
``nlsys``, DOP853, rtol 1e-10).  The order is the fitted exponent of the largest position
error against h; a zero-order-held Lipschitz law gives order 1 for both orderings.  Files
written to ``out``:

- ``cosim_error.csv``: one row per (ordering, h), the largest errors over [0, t_end];
- ``cosim_error_orders.csv``: the fitted order of each error per ordering;
- ``cosim_error.png``: the errors against h.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from ism_controller.design import DesignParameters

from ...engine.master import run_closed_loop
from ...experiments.reference import cosim_error, simulate_reference
from ..spec import fmu_info, plant_disturbance
from ..step_size.spec import RunSpec, controller_parameters_for, plant_parameters_for
from . import report

__all__ = ["CosimErrorStudy", "run_cosim_error_study", "cosim_errors"]


@dataclass
class CosimErrorStudy:
    """Everything a co-simulation error study produced (tables as DataFrames, written files)."""

    errors: pd.DataFrame
    orders: pd.DataFrame
    files: list[Path] = field(default_factory=list)


def run_cosim_error_study(controller_fmu: str | Path, plant_fmu: str | Path, *,
                          out: str | Path = "results/cosim-error", plots: bool = True,
                          **options) -> CosimErrorStudy:
    """Run the loops of :func:`cosim_errors` (``options``), fit the orders and write the files
    of the module docstring."""
    errors = cosim_errors(controller_fmu, plant_fmu, **options)
    fitted = report.orders(errors)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "cosim_error.csv", out / "cosim_error_orders.csv"]
    errors.to_csv(files[0], index=False)
    fitted.to_csv(files[1], index=False)
    if plots:
        files.append(report.plot_cosim_error(errors, fitted, out / "cosim_error.png"))
    return CosimErrorStudy(errors=errors, orders=fitted, files=files)


def cosim_errors(controller_fmu: str | Path, plant_fmu: str | Path, *,
                 h_values: Sequence[float], phi: float,
                 orderings: Sequence[str] = ("gauss-seidel", "jacobi"),
                 y_tilde0: float = -0.5, theta_tilde0_deg: float = 30.0,
                 disturbance: str = "random", seed: int = 0,
                 design: DesignParameters | None = None, path: str = "paper",
                 t_end: float = 15.0,
                 progress: Callable[[str], None] | None = print,
                 plant_params: dict | None = None) -> pd.DataFrame:
    """One row per (ordering, h): the largest position, heading and y_tilde differences to the
    reference over [0, t_end]; ``plant_params``: the plant's disturbance bounds and
    frequencies where not the defaults (:func:`cosim.studies.spec.plant_disturbance`), applied
    by the FMU and the reference alike."""
    d = design or DesignParameters()
    plant_fields = plant_disturbance(d, plant_params)
    c_info, p_info = fmu_info(controller_fmu), fmu_info(plant_fmu)
    rows = []
    for ordering in orderings:
        for h in sorted(h_values):
            spec = RunSpec(controller=c_info.model_name, controller_token=c_info.token,
                           plant=p_info.model_name, plant_token=p_info.token,
                           fmi_version=c_info.fmi_version, h=float(h), phi=float(phi),
                           ordering=ordering, y_tilde0=y_tilde0, theta_tilde0_deg=theta_tilde0_deg,
                           disturbance=disturbance, seed=seed, path=path, t_end=t_end, R=d.R,
                           v=d.v, q=d.q, p=d.p, d1_bar=d.d1_bar, d2_bar=d.d2_bar, y_R_d=d.y_R_d,
                           **plant_fields)
            pparams = plant_parameters_for(spec)
            result = run_closed_loop(controller_fmu, plant_fmu, h=h, t_end=t_end,
                                     ordering=ordering,
                                     controller_params=controller_parameters_for(spec, c_info.parameters),
                                     plant_params=pparams, stop_on_path_done=False)
            ref = simulate_reference((pparams["x0"], pparams["y0"], pparams["theta0"]),
                                     result.time, phi, design=d, path_name=path,
                                     disturbance=disturbance, d1_bar=pparams["d1_bar"],
                                     d2_bar=pparams["d2_bar"], seed=seed,
                                     d1_freq=pparams["d1_freq"], d2_freq=pparams["d2_freq"])
            row = {"ordering": ordering, "h": float(h), "phi": float(phi),
                   "disturbance": disturbance, "t_end": t_end,
                   **cosim_error(result, ref, path, design=d)}
            rows.append(row)
            if progress is not None:
                progress(f"  {ordering} h={h:g}: position error {row['position_error']:.3g} m, "
                         f"heading error {row['heading_error']:.3g} rad")
    return pd.DataFrame(rows)
