"""Studies: sweeps of co-simulations, run locally or on a Dask cluster
(docs/design.md, "Studies" and "Metrics").

Shared by every study:

- :mod:`cosim.studies.spec`     -- the run id of a spec, what a study knows of an FMU, the
  disturbance profiles, the row of a failed run
- :mod:`cosim.studies.store`    -- the resumable results table (one row per run)
- :mod:`cosim.studies.executor` -- local process pool or Dask cluster, progress with ETA
- :mod:`cosim.studies.plotting` -- matplotlib on demand, one way to write a figure
- :mod:`cosim.studies.replay`   -- the replay of a stored row (its spec, its FMUs, the check)

One sub-package per study, each with ``spec`` (what one run is; the worker), ``study`` (the
whole study: its runs through the store and the executor, its files) and ``report`` (what the
results say: tables, figures, report.md):

- :mod:`cosim.studies.step_size`   -- ``ism-cosim study step-size`` (h and phi)
- :mod:`cosim.studies.cosim_error` -- ``ism-cosim study cosim-error`` (error vs the reference;
  its runs are step-size specs)
- :mod:`cosim.studies.monte_carlo` -- ``ism-cosim study monte-carlo`` and the replay of a row
- :mod:`cosim.studies.chattering`  -- ``ism-cosim study chattering``: actuator lag, delay and h,
  the limit cycle predicted and measured
"""

from .spec import fmu_info
from .step_size.spec import COLUMNS, RunSpec, execute_run, log_spaced, step_size_grid
from .store import ResultsStore, read_results

__all__ = ["COLUMNS", "RunSpec", "execute_run", "fmu_info", "log_spaced", "step_size_grid",
           "ResultsStore", "read_results"]
