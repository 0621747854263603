"""The step-size / boundary-layer study (``ism-cosim study step-size``; docs/design.md,
"Studies: step size").

- :mod:`cosim.studies.step_size.spec`     -- one run: :class:`RunSpec`, the grid, the worker
- :mod:`cosim.studies.step_size.study`    -- the whole study: grid, store, executor, files
- :mod:`cosim.studies.step_size.analysis` -- exponents, worst cases, user bounds, chattering onset
- :mod:`cosim.studies.step_size.report`   -- figures and the Markdown report
"""
