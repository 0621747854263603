"""Co-simulation of the iSM controller and the Dubins plant FMUs (docs/design.md, "Master").

Layers, none of which imports one listed after it (tests/project/test_architecture.py checks it):

- :mod:`cosim.engine`      -- FMU access, the master and its native stepper, the lookup of the
  shipped FMUs, the loop's connections (:mod:`cosim.engine.wiring`), the variable-table reader
- :mod:`cosim.experiments` -- scenarios, metrics, the chattering verdict, the continuous-time
  reference, the comparison with the baselines, figures and Markdown tables
- :mod:`cosim.studies`     -- sweeps of runs (step size, co-simulation error, Monte-Carlo) on one
  resumable store and one local-pool / Dask executor
- :mod:`cosim.importers`   -- the loop in libcosim and ecos, and exported as SSP and container FMU
- :mod:`cosim.cli`         -- the ``ism-cosim`` command line: the only place that parses arguments

Only the light modules are imported here; plotting (matplotlib) and the command line are
imported on demand so that ``import cosim`` stays cheap.
"""

from .engine.fmus import Fmu, FmuError
from .engine.master import CosimResult, run_closed_loop
from .experiments.metrics import (
    evaluation_mask,
    fit_exponent,
    omega_tv_rate,
    settling_time,
    summarize,
    switching_rate,
    ultimate_bounds,
)

__all__ = [
    "Fmu",
    "FmuError",
    "CosimResult",
    "run_closed_loop",
    "evaluation_mask",
    "fit_exponent",
    "omega_tv_rate",
    "settling_time",
    "summarize",
    "switching_rate",
    "ultimate_bounds",
]
