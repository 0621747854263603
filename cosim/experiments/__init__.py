"""Experiments on the engine: the paper's scenario and any other, their metrics, the
chattering verdict, the continuous-time reference, the comparison with the baselines and the
figures (docs/design.md, "The paper scenario", "Metrics").

- :mod:`cosim.experiments.scenarios`  -- the paper's Sec. 4 experiment (four initial errors), any path
- :mod:`cosim.experiments.scenario`   -- a whole run as one TOML document, checked before it runs
- :mod:`cosim.experiments.metrics`    -- chattering and convergence metrics
- :mod:`cosim.experiments.chattering` -- the chattering verdict on one result (what sets the switching)
- :mod:`cosim.experiments.reference`  -- monolithic continuous-time reference of the loop (python-control)
- :mod:`cosim.experiments.compare`    -- iSM against the baselines (the paper's comparison)
- :mod:`cosim.experiments.plotting`   -- the paper's Fig. 1, the path figure of ``ism-cosim path show``
- :mod:`cosim.experiments.tables`     -- the one Markdown table writer of every report

Experiments import the engine (:mod:`cosim.engine`) and nothing else of :mod:`cosim`.
"""
