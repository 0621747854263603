"""The chattering study (``ism-cosim study chattering``): the limit cycle that the actuator's
lag ``tau_omega``, its transport delay ``delay_omega`` and the sampling step h give the sign law
(8)-(9), measured on the FMUs next to its prediction (docs/study-chattering.md).

A grid over tau_omega x delay_omega x h x ordering, every run a closed loop of the sign law from
one small initial error of the base scenario (by default a straight path without disturbance,
the setting of the prediction: the loop near the sliding surface sigma = 0).  The prediction
and the measurement are :func:`ism_controller.chattering_prediction.predict_limit_cycle` and
:func:`cosim.experiments.chattering.measure_result` (their derivation, tolerances and validity
ranges are in docs/chattering.md), so that the study compares the one prediction the project makes with
the one measurement definition it has.  The measurement sees the last half of each run
(:func:`cosim.experiments.metrics.evaluation_mask`), after the reaching phase.

Runs go through the same store and executor as the other studies (resumable, local pool or
Dask, :mod:`cosim.studies.store`, :mod:`cosim.studies.executor`).  Files written to ``out``:

- ``results.csv``: one row per run (:data:`COLUMNS`): the parameters, the predicted and the
  measured switching rate and amplitudes, their relative errors;
- ``regimes.csv``: the regime boundaries, neighbouring grid values of h or of tau_omega
  between which the prediction starts or stops holding, and why
  (:func:`cosim.studies.chattering.report.regimes`);
- ``chattering_vs_tau_h.png``: measured and predicted switching rate and sigma amplitude
  against tau_omega and against h, the points outside the prediction's validity marked;
- ``report.md``: the worst relative error and its grid point, the regime table, the figure.

One module per role, as every study: :mod:`~cosim.studies.chattering.spec` (one run, the grid,
the worker, the replay), :mod:`~cosim.studies.chattering.study` (the whole study) and
:mod:`~cosim.studies.chattering.report` (verdicts, regime boundaries, figure, report.md).
"""
