"""The closed loop in other tools: runs in libcosim and ecos, and the loop exported as an SSP
archive and a container FMU for any importer (docs/design.md, "Importers").

- :mod:`cosim.importers.libcosim` -- the loop in libcosim (libcosimpy), from the FMUs or an SSP archive
- :mod:`cosim.importers.ecos`     -- the loop in ecos (ecospy), from the FMUs or an SSP archive
- :mod:`cosim.importers.export`   -- the loop as ``ClosedLoop.ssp`` and ``ClosedLoop.fmu``

Importers use the engine's connections (:mod:`cosim.engine.wiring`) and the experiments'
scenario parameters (:mod:`cosim.experiments.scenarios`), so every tool runs the same loop.
"""
