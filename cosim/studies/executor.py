"""Run the pending runs of a study on a local process pool or a Dask cluster.

- local (default): ``concurrent.futures.ProcessPoolExecutor`` with ``workers`` processes
  (spawned, so no thread or FMU state is inherited); ``workers=1`` runs in this process;
- ``scheduler="tcp://host:8786"``: an existing ``dask.distributed`` cluster.  The two FMUs are
  sent once to every worker (``Client.scatter(..., broadcast=True)``) and written to a cache
  keyed by their SHA-256 in the worker's scratch directory, so the workers need no shared
  file system; they do need this project
  importable (``pip install`` it, or put the repository on their ``PYTHONPATH``).

A script that runs a study on the local pool must guard its entry point with
``if __name__ == "__main__":``: the spawned workers import the main module (the usual
``multiprocessing`` rule).

Either way the runs are submitted most expensive first (smallest h: better load balance) and
every row is appended to the :class:`~cosim.studies.store.ResultsStore` as soon as its run
finishes, by this process only.  Runs whose id is already in the store are skipped, so an
interrupted study (Ctrl-C, a killed job, a lost cluster) resumes where it stopped.
"""

from __future__ import annotations

import hashlib
import multiprocessing
import os
import tempfile
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from .step_size.spec import RunSpec, execute_run
from .store import ResultsStore

__all__ = ["run_study", "run_specs", "StudyProgress", "StudyRun", "StudyInterrupted",
           "default_workers"]

# Fixed cost of a run (extracting and instantiating two FMUs) in communication-step units, so
# that the ETA of a sweep over large h is not underestimated (about 30 ms at ~17 us/step).
_RUN_OVERHEAD_STEPS = 2000.0


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class StudyInterrupted(KeyboardInterrupt):
    """Ctrl-C during a study: how many of its runs are stored, and where (the message)."""

    def __init__(self, stored: int, total: int, folder: Path):
        self.stored, self.total, self.folder = stored, total, folder
        super().__init__(f"{stored} of {total} runs are stored in {folder}; the same command "
                         "resumes")


@dataclass
class StudyRun:
    """What one invocation of :func:`run_study` did."""

    total: int      # runs in the study
    skipped: int    # already in the results table
    ran: int        # finished now
    failed: int     # of those, rows with an error
    elapsed: float  # s


class StudyProgress:
    """Progress lines with an estimate of the time left.

    The estimate is the measured rate: the wall time since the start, at each finished run, is
    fitted (non-negative least squares, scipy.optimize.nnls) as ``a`` seconds per run plus ``b``
    seconds per communication step of the runs finished so far, and the time left is ``a`` times
    the runs left plus ``b`` times their steps.  So neither a sweep over log-spaced h (many
    cheap runs, a few long ones) nor the machine's own cost of starting a run is guessed: both
    come from what the study has taken so far.  Until two finished runs tell the two apart,
    the runs are weighed by their steps plus a fixed overhead.  A line is printed at most every
    ``interval`` seconds, and always for the first and the last run.
    """

    def __init__(self, pending: Sequence[RunSpec], skipped: int,
                 out: Callable[[str], None] | None = print, interval: float = 1.0):
        self.n_total = len(pending) + skipped
        self.n_done = skipped
        self.cost_left = sum(_cost(s) for s in pending)
        self.cost_done = 0.0
        self.runs_left = len(pending)
        self.steps_left = float(sum(s.cost for s in pending))
        #: (runs finished, their steps, wall time since the start) at each finished run
        self.history: list[tuple[int, float, float]] = []
        self.start = time.monotonic()
        self.last = -1.0  # monotonic time of the last line (-1: none yet)
        self.out = out
        self.interval = interval

    def eta(self) -> float:
        """Seconds left (NaN before the first run has finished)."""
        if not self.history:
            return float("nan")
        if len(self.history) >= 2:
            import numpy as np
            from scipy.optimize import nnls

            runs, steps, wall = (np.array(c, dtype=float) for c in zip(*self.history))
            scale = max(float(steps[-1]), 1.0) / max(float(runs[-1]), 1.0)  # columns of one size
            (per_run, per_step_scaled), _ = nnls(np.column_stack((runs, steps / scale)), wall)
            if per_run > 0 or per_step_scaled > 0:
                return per_run * self.runs_left + per_step_scaled * self.steps_left / scale
        elapsed = time.monotonic() - self.start
        return elapsed * self.cost_left / self.cost_done

    def update(self, spec: RunSpec, row: dict) -> None:
        self.n_done += 1
        self.cost_done += _cost(spec)
        self.cost_left = max(0.0, self.cost_left - _cost(spec))
        self.runs_left -= 1
        self.steps_left = max(0.0, self.steps_left - spec.cost)
        now = time.monotonic()
        done_runs, done_steps = (self.history[-1][:2] if self.history else (0, 0.0))
        self.history.append((done_runs + 1, done_steps + spec.cost, now - self.start))
        first_or_last = self.last < 0 or self.cost_left <= 0
        if self.out is None or (now - self.last < self.interval and not first_or_last):
            return
        self.last = now
        status = row["verdict"] if not row.get("error") else f"ERROR {row['error'][:80]}"
        self.out(f"  [{self.n_done}/{self.n_total}] {spec.label()}: {status}; "
                 f"elapsed {_hms(now - self.start)}, ETA {_hms(self.eta())}")


def _cost(spec: RunSpec) -> float:
    return spec.cost + _RUN_OVERHEAD_STEPS


def _hms(seconds: float) -> str:
    if seconds != seconds:  # nan
        return "?"
    s = int(round(seconds))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


# --- Dask worker side --------------------------------------------------------------------
def _cache_root() -> Path:
    # the Dask worker's own scratch directory (removed with the worker), else the temp dir
    try:
        from distributed import get_worker

        return Path(get_worker().local_directory)
    except (ImportError, ValueError):
        return Path(tempfile.gettempdir())


def _materialise(name: str, data: bytes) -> Path:
    """Write an FMU received from the client into a per-worker cache (once per content)."""
    digest = hashlib.sha256(data).hexdigest()[:16]
    target = _cache_root() / "ism-cosim-fmus" / digest / name
    if not target.is_file():
        target.parent.mkdir(parents=True, exist_ok=True)
        tmp = target.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_bytes(data)
        os.replace(tmp, target)  # atomic: concurrent workers never see a partial file
    return target


def execute_run_from_bytes(spec: RunSpec, controller: tuple[str, bytes],
                           plant: tuple[str, bytes], worker: Callable = execute_run) -> dict:
    """``worker`` (default :func:`execute_run`) on FMUs shipped as (file name, bytes)."""
    return worker(spec, _materialise(*controller), _materialise(*plant))


# --- client side -------------------------------------------------------------------------
def run_specs(specs: Sequence[RunSpec], results_csv: str | Path, columns: Sequence[str],
              controller, plant, **options):
    """Run ``specs`` into the resumable table ``results_csv`` with its ``columns``
    (:func:`run_study` with ``options``, between the FMUs of the FmuInfo ``controller`` and
    ``plant``); returns the :class:`StudyRun` and the table's rows of these specs, in table
    order (the table may also hold the rows of other grids run into the same folder)."""
    with ResultsStore(results_csv, columns) as store:
        done = run_study(specs, store, controller.path, plant.path, **options)
        table = store.load()
    ids = {s.run_id for s in specs}
    return done, table[table["run_id"].isin(ids)].reset_index(drop=True)


def run_study(specs: Sequence[RunSpec], store: ResultsStore, controller_fmu: str | Path,
              plant_fmu: str | Path, *, workers: int | None = None, scheduler: str | None = None,
              max_runs: int | None = None, progress: Callable[[str], None] | None = print,
              progress_interval: float = 1.0, worker: Callable | None = None) -> StudyRun:
    """Run every spec whose id is not yet in ``store`` (which must be open) and append its
    row as it finishes.  ``max_runs`` stops after that many new runs (the rest is left for a
    later call).  On an interruption the rows finished so far are already on disk.

    ``worker(spec, controller_fmu, plant_fmu) -> row`` runs one spec (a module-level function,
    so that the pool and Dask can pickle it): :func:`execute_run` for a :class:`RunSpec`,
    another study's own for its specs (which need ``run_id``, ``cost`` and ``label()``, as
    :class:`~cosim.studies.spec.SpecIdentity` gives them; rows a ``verdict``).  Ctrl-C raises
    :class:`StudyInterrupted`, which says how many runs are stored."""
    worker = worker or execute_run
    t0 = time.monotonic()
    unique = {s.run_id: s for s in specs}
    pending = [s for rid, s in unique.items() if rid not in store.done_ids]
    skipped = len(unique) - len(pending)
    pending.sort(key=_cost, reverse=True)
    if max_runs is not None:
        pending = pending[:max(0, int(max_runs))]
    meter = StudyProgress(pending, skipped, progress, progress_interval)
    failed = 0
    if progress is not None:
        where = (f"Dask scheduler {scheduler}" if scheduler else
                 f"{workers or default_workers()} local worker process(es)")
        progress(f"{len(unique)} runs, {skipped} already in {store.path}, "
                 f"{len(pending)} to run on {where}")

    def finish(spec: RunSpec, row: dict) -> None:
        nonlocal failed
        store.append(row)
        failed += bool(row.get("error"))
        meter.update(spec, row)

    try:
        if pending and scheduler:
            _run_dask(pending, controller_fmu, plant_fmu, scheduler, finish, worker)
        elif pending and (workers or default_workers()) == 1:
            for spec in pending:
                finish(spec, worker(spec, controller_fmu, plant_fmu))
        elif pending:
            _run_pool(pending, controller_fmu, plant_fmu, workers or default_workers(), finish,
                      worker)
    except KeyboardInterrupt:
        stored = len(store.done_ids & unique.keys())
        raise StudyInterrupted(stored, len(unique), store.path.parent) from None
    return StudyRun(total=len(unique), skipped=skipped, ran=len(pending), failed=failed,
                    elapsed=time.monotonic() - t0)


def _run_pool(pending, controller_fmu, plant_fmu, workers, finish, worker) -> None:
    pool = ProcessPoolExecutor(max_workers=min(workers, len(pending)),
                               mp_context=multiprocessing.get_context("spawn"))
    try:
        futures = {pool.submit(worker, s, str(controller_fmu), str(plant_fmu)): s
                   for s in pending}
        for fut in as_completed(futures):
            finish(futures[fut], fut.result())
    except BaseException:
        # interrupted: drop the queued runs, do not wait for the running ones
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _run_dask(pending, controller_fmu, plant_fmu, scheduler, finish, worker) -> None:
    try:
        from distributed import Client
        from distributed import as_completed as dask_as_completed
    except ImportError as e:  # pragma: no cover - the 'dask' extra is not installed
        raise RuntimeError("--scheduler needs dask.distributed: pip install 'ism-dubins-fmi[dask]'") from e

    with Client(scheduler, timeout="30s") as client:
        shipped = [client.scatter((Path(p).name, Path(p).read_bytes()), broadcast=True)
                   for p in (controller_fmu, plant_fmu)]
        futures = {}
        try:
            for s in pending:
                fut = client.submit(execute_run_from_bytes, s, *shipped, worker,
                                    key=f"ism-cosim-run-{s.run_id}", pure=False)
                futures[fut.key] = (fut, s)
            for fut in dask_as_completed([f for f, _ in futures.values()]):
                finish(futures[fut.key][1], fut.result())
        finally:
            client.cancel([f for f, _ in futures.values()])
