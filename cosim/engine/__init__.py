"""The engine: FMUs, the master that steps them, and what it needs to find and connect them
(docs/design.md, "Master").

- :mod:`cosim.engine.locate`    -- where the FMUs and the native stepper are (shipped in cosim/data/)
- :mod:`cosim.engine.fmus`      -- load and talk to one FMU through fmpy (:class:`Fmu`)
- :mod:`cosim.engine.wiring`    -- the five connections of the closed loop, defined once
- :mod:`cosim.engine.master`    -- the fixed-step master algorithm (:func:`run_closed_loop`)
- :mod:`cosim.engine.native`    -- the master's stepping loop in C, bit-identical to the Python one
- :mod:`cosim.engine.variables` -- the variable-table reader (an FMU's interface, from the table
  it carries)

The engine imports nothing of the rest of :mod:`cosim`.
"""
