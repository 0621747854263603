"""``ism-cosim study chattering``: the grid's runs through the store and the executor, and
the files they give (the module docstring of :mod:`cosim.studies.chattering`)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ism_controller.design import DesignParameters

from ..executor import StudyRun, run_specs
from ..spec import fmu_info
from . import report
from .spec import COLUMNS, DEFAULT_T_END, chattering_grid, execute_chattering_run

__all__ = ["ChatteringStudy", "run_chattering_study"]


@dataclass
class ChatteringStudy:
    """Everything a chattering study produced (tables as DataFrames, written files)."""

    run: StudyRun
    rows: pd.DataFrame
    regimes: pd.DataFrame
    worst: dict
    files: list[Path] = field(default_factory=list)


def run_chattering_study(controller_fmu: str | Path, plant_fmu: str | Path, *,
                         tau_omegas: Sequence[float], delay_omegas: Sequence[float],
                         h_values: Sequence[float],
                         orderings: Sequence[str] = ("gauss-seidel", "jacobi"),
                         design: DesignParameters | None = None, path: str = "straight",
                         disturbance: str = "none", seed: int = 0,
                         initial_error: tuple[float, float] = (0.1, 0.0),
                         t_end: float = DEFAULT_T_END, tolerance: float | None = None,
                         out: str | Path = "results/chattering", workers: int | None = None,
                         scheduler: str | None = None, max_runs: int | None = None,
                         plots: bool = True, progress: Callable[[str], None] | None = print,
                         progress_interval: float = 1.0, command: str = "",
                         plant_params: dict | None = None) -> ChatteringStudy:
    """Build the grid, run what is not yet in ``out/results.csv``, compare and write the files
    of the module docstring (``plant_params``: as
    :func:`cosim.studies.chattering.spec.chattering_grid`).  ``tolerance`` (relative) judges
    every point; None: the one the derivation claims at each point (:func:`cosim.studies.chattering.report.judge`)."""
    if tolerance is not None and not (math.isfinite(tolerance) and tolerance > 0):
        raise ValueError(f"the tolerance must be a finite number > 0, got {tolerance!r}")
    controller = fmu_info(controller_fmu)
    plant = fmu_info(plant_fmu)
    specs = chattering_grid(controller, plant, tau_omegas=tau_omegas, delay_omegas=delay_omegas,
                            h_values=h_values, orderings=orderings, design=design, path=path,
                            disturbance=disturbance, seed=seed, initial_error=initial_error,
                            t_end=t_end, plant_params=plant_params)
    out = Path(out)
    done, rows = run_specs(specs, out / "results.csv", COLUMNS, controller, plant,
                           workers=workers, scheduler=scheduler, max_runs=max_runs,
                           progress=progress, progress_interval=progress_interval,
                           worker=execute_chattering_run)
    judged = report.judge(rows, tolerance)
    regimes = report.regimes(judged)
    worst = report.worst_errors(judged)
    files = [out / "results.csv"]
    regimes.to_csv(out / "regimes.csv", index=False)
    files.append(out / "regimes.csv")
    figures = []
    if plots and not judged.empty and np.isfinite(judged["measured_switching_rate"]).any():
        figures.append(report.plot_chattering(judged, out / "chattering_vs_tau_h.png"))
    files += figures
    text = report.markdown_report(judged, regimes, worst, command=command, n_runs=len(specs),
                                  tolerance=tolerance, figures=[f.name for f in figures])
    (out / "report.md").write_text(text)
    files.append(out / "report.md")
    return ChatteringStudy(run=done, rows=rows, regimes=regimes, worst=worst, files=files)
