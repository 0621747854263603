"""The benchmark (``ism-cosim benchmark``, docs/rivals.md): tune every controller with the same
budget on the training set, run the tuned controllers on the held-out set, report.

Files written to ``out``:

- ``tuning.log``: Optuna's journal of every controller's trials (resumable);
- ``training.csv``: the training runs of every trial, ``results.csv``: the held-out runs, one
  row per run, appended as each finishes (:mod:`cosim.studies.store`, executed on the local
  pool or a Dask cluster by :mod:`cosim.studies.executor`), so an interrupted benchmark resumes;
- ``tuned.json``: the tuned parameters; ``summary.csv``: the table; ``winners.csv``: who wins
  where; ``winners.png``: the figure; ``report.md``.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from . import report
from ..executor import run_specs
from ..spec import fmu_info
from .spec import (COLUMNS, CONTROLLERS, PLANTS, T_MAX, execute_benchmark_run, held_out_set,
                   training_set)
from .tuning import tune

__all__ = ["Benchmark", "run_benchmark", "OUTPUTS"]

OUTPUTS = ("tuning.log", "training.csv", "results.csv", "tuned.json", "summary.csv",
           "winners.csv", "winners.png", "report.md")


@dataclass
class Benchmark:
    rows: pd.DataFrame
    tuned: dict
    summary: pd.DataFrame
    files: list[Path] = field(default_factory=list)


def run_benchmark(fmus: Callable[[str], Path], *, controllers: Sequence[str] = tuple(CONTROLLERS),
                  plants: Sequence[str] = ("dubins",), trials: int = 30, training_paths: int = 3,
                  held_out_random: int = 2, study_seed: int = 0, out: str | Path = "results/benchmark",
                  grid: dict | None = None, workers: int | None = None, scheduler: str | None = None,
                  cpu_time: str | Path | None = None, t_max: float = T_MAX, plots: bool = True,
                  command: str = "",
                  progress: Callable[[str], None] | None = print) -> Benchmark:
    """``fmus(model_name)`` gives the FMU of a model.  The controllers are tuned on the first
    plant of ``plants`` and evaluated on every one; ``grid`` narrows the held-out set
    (``disturbances``, ``hs``, ``lags`` of :func:`spec.held_out_conditions`); ``t_max`` is the
    longest run [s], training and held-out."""
    unknown = [c for c in controllers if c not in CONTROLLERS] + [p for p in plants if p not in PLANTS]
    if unknown:
        raise ValueError(f"unknown controller or plant {', '.join(unknown)}; controllers: "
                         f"{', '.join(CONTROLLERS)}; plants: {', '.join(PLANTS)}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    execution = {"workers": workers, "scheduler": scheduler, "worker": execute_benchmark_run}
    plant_infos = {p: fmu_info(fmus(PLANTS[p].model)) for p in plants}
    tuned = {}
    n_training = 0
    for key in controllers:
        info = fmu_info(fmus(CONTROLLERS[key]))
        plant = plants[0]

        def evaluate(params, key=key, info=info, plant=plant):
            specs = training_set(study_seed, training_paths, key, plant, params, info,
                                 plant_infos[plant], t_max)
            # a trial's few runs do not amortise a local pool's start: they run in this
            # process, or on the Dask cluster where one is given
            _, rows = run_specs(specs, out / "training.csv", COLUMNS, info, plant_infos[plant],
                                progress=None, **{**execution, "workers": 1 if not scheduler else None})
            return rows.to_dict("records")

        n_training = len(training_set(study_seed, training_paths, key, plant, {}, info,
                                      plant_infos[plant], t_max))
        tuned[key] = tune(key, evaluate, trials, out / "tuning.log", study_seed,
                          f"{key}-on-{plant}-seed{study_seed}-paths{training_paths}-t{t_max:g}",
                          progress=progress)
    (out / "tuned.json").write_text(json.dumps(tuned, indent=2, sort_keys=True) + "\n")
    frames = []
    for plant in plants:
        for key in controllers:
            info = fmu_info(fmus(CONTROLLERS[key]))
            specs = held_out_set(study_seed, held_out_random, key, plant, tuned[key]["params"],
                                 info, plant_infos[plant], t_max=t_max, **(grid or {}))
            if progress is not None:
                progress(f"held-out set: {key} on {plant}")
            _, rows = run_specs(specs, out / "results.csv", COLUMNS, info, plant_infos[plant],
                                progress=progress, **execution)
            frames.append(rows)
    rows = pd.concat(frames, ignore_index=True)
    cpu = pd.read_csv(cpu_time) if cpu_time else None
    summary = report.summary_table(rows, cpu)
    files = [out / "tuning.log", out / "training.csv", out / "results.csv", out / "tuned.json"]
    summary.to_csv(out / "summary.csv", index=False)
    report.winners(rows).to_csv(out / "winners.csv", index=False)
    files += [out / "summary.csv", out / "winners.csv"]
    figures = []
    if plots and not rows.empty:
        figures.append(report.plot_winners(rows, out / "winners.png"))
    files += figures
    budget = {"trials": trials, "training_runs": n_training}
    (out / "report.md").write_text(report.markdown_report(
        rows, tuned, command=command, budget=budget, figures=[f.name for f in figures], cpu=cpu))
    files.append(out / "report.md")
    return Benchmark(rows=rows, tuned=tuned, summary=summary, files=files)
