"""The Monte-Carlo study (``ism-cosim study monte-carlo``): sample, run, report.

Files written to ``out``:

- ``results.csv``: one row per run (:data:`cosim.studies.monte_carlo.spec.COLUMNS`), appended as
  each run finishes, resumable (:mod:`cosim.studies.store`, the same store and the same local
  pool / Dask execution as ``study step-size``);
- ``counts.csv``: the report's counts with their Clopper-Pearson bounds;
- ``phase_portrait.png``: S and the sampled initial errors coloured by outcome;
- ``max_exit_vs_h.png``: depth of the exits from S inside the guarantees against h;
- ``report.md``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from collections.abc import Callable

import pandas as pd

from . import report
from ..executor import StudyRun, default_workers, run_specs
from ..replay import Replay, replay_fmus, stored_row
from ..spec import fmu_info
from .spec import COLUMNS, Ranges, execute_monte_carlo_run, sample_runs

__all__ = ["MonteCarloStudy", "run_monte_carlo_study", "replay_run", "REPLAY_COLUMNS"]


@dataclass
class MonteCarloStudy:
    run: StudyRun
    rows: pd.DataFrame
    counts: pd.DataFrame
    files: list[Path] = field(default_factory=list)


def run_monte_carlo_study(controller_fmu: str | Path, plant_fmu: str | Path, *, n: int,
                          seed: int = 0, ranges: Ranges = Ranges(),
                          out: str | Path = "results/monte-carlo", workers: int | None = None,
                          scheduler: str | None = None, max_runs: int | None = None,
                          plots: bool = True, progress: Callable[[str], None] | None = print,
                          progress_interval: float = 1.0, command: str = "",
                          fmu_dir: str | None = None) -> MonteCarloStudy:
    """Sample ``n`` runs from ``seed``, run those not yet in ``out/results.csv``, write the
    files of the module docstring.  ``fmu_dir`` goes into the replay commands."""
    controller = fmu_info(controller_fmu)
    plant = fmu_info(plant_fmu)
    t0 = time.monotonic()
    specs = sample_runs(n, seed, controller, plant, ranges)
    if progress is not None:
        progress(f"sampled {len(specs)} runs in {time.monotonic() - t0:.1f} s")
    out = Path(out)
    results = out / "results.csv"
    done, rows = run_specs(specs, results, COLUMNS, controller, plant, workers=workers,
                           scheduler=scheduler, max_runs=max_runs, progress=progress,
                           progress_interval=progress_interval, worker=execute_monte_carlo_run)
    counts = report.count_table(rows)
    files = [results]
    counts.to_csv(out / "counts.csv", index=False)
    files.append(out / "counts.csv")
    figures = []
    if plots and not rows.empty:
        figures.append(report.plot_phase_portrait(rows, out / "phase_portrait.png"))
        figures.append(report.plot_exit_vs_h(rows, out / "max_exit_vs_h.png"))
    files += figures
    where = f"Dask scheduler {scheduler}" if scheduler else \
        f"{workers or default_workers()} local worker process(es)"
    text = report.markdown_report(
        rows, command=command, n_runs=len(specs), results_csv=results, fmu_dir=fmu_dir,
        speed={"ran": done.ran, "elapsed": done.elapsed, "where": where},
        figures=[f.name for f in figures])
    (out / "report.md").write_text(text)
    files.append(out / "report.md")
    return MonteCarloStudy(run=done, rows=rows, counts=counts, files=files)


#: outcomes a replay compares with the stored row
REPLAY_COLUMNS = ("inside_guarantees", "in_S_always", "max_exit", "converged", "settling_time",
                  "y_tilde_bound", "theta_tilde_bound", "steps")


def replay_run(results_csv: str | Path, run_id: str, fmu_dir: str | Path | None = None) -> Replay:
    """Rerun one row of a Monte-Carlo results.csv with the FMUs in ``fmu_dir``
    (:func:`cosim.studies.replay.replay_fmus`); ValueError if the row is missing or the FMUs were
    built from other sources than the row's."""
    from .spec import run_and_row, spec_from_row

    stored = stored_row(results_csv, run_id)
    spec = spec_from_row(stored)
    result, row = run_and_row(spec, *replay_fmus(spec, run_id, fmu_dir))
    return Replay(spec=spec, stored=stored, replayed=row, result=result, columns=REPLAY_COLUMNS)
