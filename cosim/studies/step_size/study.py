"""The step-size / boundary-layer study (``ism-cosim study step-size``).

A sweep over log-spaced communication steps h and boundary layers phi, for a controller FMU,
initial errors, disturbance profiles and both master orderings.  Files written to ``out``:

- ``results.csv``: one row per run, every parameter and every metric a column, appended as
  each run finishes (resumable, :mod:`cosim.studies.store`);
- ``worst_case.csv``: per (controller, phi, ordering, h) the worst case over the other cases;
- ``exponents.csv``: fitted exponents per case, ``exponents_worst_case.csv`` per curve;
- ``metrics_vs_h.png``: log-log plots of the metrics against h with the fitted exponents;
- ``onset.csv`` / ``onset.png`` (when phi > 0 is swept): measured onset of
  sampling-induced chattering against the prediction of :mod:`ism_controller.sampling`;
- ``laws.csv`` / ``implicit_targets.csv`` (when laws are swept): the laws side by side per h
  and actuator, and the implicit law's targets against the sign law;
- ``report.md``: the exponents, which (h, phi) meet the user's bounds, the onset.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from ism_controller.design import DesignParameters

from . import analysis, report
from ..executor import StudyRun, run_specs
from ..spec import fmu_info
from .spec import COLUMNS, step_size_grid

__all__ = ["StepSizeStudy", "run_step_size_study", "analyse"]


@dataclass
class StepSizeStudy:
    """Everything a step-size study produced (tables as DataFrames, written files)."""

    run: StudyRun
    rows: pd.DataFrame
    curves: pd.DataFrame
    exponents: pd.DataFrame
    curve_exponents: pd.DataFrame
    judged: pd.DataFrame
    admissible: pd.DataFrame
    onset: pd.DataFrame
    laws: pd.DataFrame = field(default_factory=pd.DataFrame)
    targets: pd.DataFrame = field(default_factory=pd.DataFrame)
    files: list[Path] = field(default_factory=list)


def analyse(rows: pd.DataFrame, bounds: analysis.Bounds):
    """(curves, exponents per case, exponents per curve, judged curves, admissible h, onset)."""
    curves = analysis.worst_case(rows)
    per_case = analysis.exponents(rows)
    per_curve = analysis.exponents(curves, by=analysis.CURVE_COLUMNS)
    judged = analysis.apply_bounds(curves, bounds)
    admissible = analysis.largest_admissible_h(judged) if not judged.empty else pd.DataFrame()
    onset = analysis.measured_onset(rows)
    return curves, per_case, per_curve, judged, admissible, onset


def run_step_size_study(controller_fmu: str | Path, plant_fmu: str | Path, *,
                        h_values: Sequence[float], phis: Sequence[float],
                        initial_errors: Iterable[tuple[float, float]],
                        disturbances: Sequence[str] = ("random",),
                        orderings: Sequence[str] = ("gauss-seidel", "jacobi"),
                        seeds: Sequence[int] = (0,), design: DesignParameters | None = None,
                        path: str = "paper", t_end: float | None = None,
                        laws: Sequence[str] | None = None,
                        actuators: Sequence[tuple[float, float]] | None = None,
                        out: str | Path = "results/step-size",
                        bounds: analysis.Bounds = analysis.Bounds(),
                        workers: int | None = None, scheduler: str | None = None,
                        max_runs: int | None = None, plots: bool = True,
                        progress: Callable[[str], None] | None = print,
                        progress_interval: float = 1.0, command: str = "",
                        plant_params: dict | None = None) -> StepSizeStudy:
    """Build the grid, run what is not yet in ``out/results.csv``, analyse and write the files
    (module docstring).  ``initial_errors`` are (y_tilde0 [m], theta_tilde0 [deg]) pairs;
    ``plant_params`` as :func:`cosim.studies.step_size.spec.step_size_grid`."""
    controller = fmu_info(controller_fmu)
    plant = fmu_info(plant_fmu)
    specs = step_size_grid(controller, plant, h_values, phis, initial_errors, disturbances,
                           orderings, seeds, design, path, t_end, laws, actuators, plant_params)
    out = Path(out)
    done, rows = run_specs(specs, out / "results.csv", COLUMNS, controller, plant,
                           workers=workers, scheduler=scheduler, max_runs=max_runs,
                           progress=progress, progress_interval=progress_interval)
    curves, per_case, per_curve, judged, admissible, onset = analyse(rows, bounds)
    files = [out / "results.csv"]
    by_law = analysis.law_comparison(rows) if laws else pd.DataFrame()
    targets = analysis.implicit_targets(rows) if laws else pd.DataFrame()
    for name, df in (("worst_case.csv", curves), ("exponents.csv", per_case),
                     ("exponents_worst_case.csv", per_curve), ("onset.csv", onset),
                     ("laws.csv", by_law), ("implicit_targets.csv", targets)):
        if name in ("onset.csv", "laws.csv", "implicit_targets.csv") and df.empty:
            continue
        df.to_csv(out / name, index=False)
        files.append(out / name)
    figures = []
    if plots and not curves.empty:
        figures.append(report.plot_metrics_vs_h(curves, per_curve, out / "metrics_vs_h.png"))
        if not onset.empty:
            figures.append(report.plot_onset(onset, analysis.design_of(rows), path,
                                             out / "onset.png"))
    files += figures
    text = report.markdown_report(command=command, n_runs=len(specs), n_rows=len(rows),
                                  judged=judged, admissible=admissible, curve_exponents=per_curve,
                                  onset=onset, bounds=bounds, figures=[f.name for f in figures],
                                  laws=by_law, targets=targets)
    (out / "report.md").write_text(text)
    files.append(out / "report.md")
    return StepSizeStudy(run=done, rows=rows, curves=curves, exponents=per_case,
                         curve_exponents=per_curve, judged=judged, admissible=admissible,
                         onset=onset, laws=by_law, targets=targets, files=files)
