"""Studies: sweeps of co-simulations, run locally or on a Dask cluster
(docs/design.md, "Studies" and "Metrics").

One role per module:

- :mod:`cosim.studies.runs`        -- one run: parameters, deterministic id, the worker function
- :mod:`cosim.studies.store`       -- the resumable results table (one row per run)
- :mod:`cosim.studies.executor`    -- local process pool or Dask cluster, progress with ETA
- :mod:`cosim.studies.analysis`    -- exponents, worst cases, user bounds, chattering onset
- :mod:`cosim.studies.report`      -- figures and the Markdown report
- :mod:`cosim.studies.step_size`   -- ``ism-cosim study step-size``
- :mod:`cosim.studies.cosim_error` -- ``ism-cosim study cosim-error`` (error vs the reference)
- :mod:`cosim.studies.monte_carlo` -- Monte-Carlo runs: sampling from a seed, the worker
- :mod:`cosim.studies.mc_report`   -- Monte-Carlo counts, Clopper-Pearson bounds, figures, report
- :mod:`cosim.studies.mc_study`    -- ``ism-cosim study monte-carlo`` and the replay of a row
- :mod:`cosim.studies.replay`      -- the replay of a stored row (its spec, its FMUs, the check)
- :mod:`cosim.studies.chattering`  -- ``ism-cosim study chattering``: actuator lag, delay and h,
  the limit cycle predicted and measured (grid, run id, worker, the study)
- :mod:`cosim.studies.chattering_report` -- its statuses, regime boundaries, figure, report
"""

from .runs import COLUMNS, RunSpec, execute_run, fmu_info, log_spaced, step_size_grid
from .store import ResultsStore, read_results

__all__ = ["COLUMNS", "RunSpec", "execute_run", "fmu_info", "log_spaced", "step_size_grid",
           "ResultsStore", "read_results"]
