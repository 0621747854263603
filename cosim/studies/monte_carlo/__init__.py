"""The Monte-Carlo verification of Theorems 1-2 and the boundary-layer bound (``ism-cosim study
monte-carlo``; docs/design.md, "Studies").

- :mod:`cosim.studies.monte_carlo.spec`   -- one run: sampling from a seed, the worker
- :mod:`cosim.studies.monte_carlo.study`  -- the whole study: sample, store, executor, files;
  the replay of a row
- :mod:`cosim.studies.monte_carlo.report` -- counts, Clopper-Pearson bounds, figures, report
"""
