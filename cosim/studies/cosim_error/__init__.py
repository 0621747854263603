"""The co-simulation error study (``ism-cosim study cosim-error``; docs/design.md, "Studies:
co-simulation error"): the loop against the monolithic continuous-time reference.

- :mod:`cosim.studies.cosim_error.study`  -- the runs, one per (ordering, h), and their errors
  (a run is a :class:`cosim.studies.step_size.spec.RunSpec` without the stop at the path end)
- :mod:`cosim.studies.cosim_error.report` -- the fitted orders in h and the figure
"""
