"""Co-simulation of the iSM controller and the Dubins plant FMUs (DESIGN.md section 5).

One role per module:

- :mod:`cosim.fmus`      -- load and talk to one FMU through fmpy (:class:`Fmu`)
- :mod:`cosim.master`    -- the fixed-step master algorithm (:func:`run_closed_loop`)
- :mod:`cosim.metrics`   -- chattering and convergence metrics (DESIGN.md section 6)
- :mod:`cosim.chattering` -- the chattering verdict on one result (what sets the switching)
- :mod:`cosim.reference` -- monolithic continuous-time reference of the loop (python-control)
- :mod:`cosim.studies`   -- step-size / boundary-layer studies, local pool or Dask
- :mod:`cosim.scenarios` -- the paper's Sec. 4 experiment (four initial errors), any path
- :mod:`cosim.plotting`  -- the paper's Fig. 1, the path figure of ``ism-cosim path show``
- :mod:`cosim.cli`       -- the ``ism-cosim`` command line
- :mod:`cosim.path_cli`  -- ``ism-cosim path plan|show`` and the ``--path`` option

Only the light modules are imported here; plotting (matplotlib) and the command line are
imported on demand so that ``import cosim`` stays cheap.
"""

from .fmus import Fmu, FmuError
from .master import CosimResult, run_closed_loop
from .metrics import (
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
