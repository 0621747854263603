"""The closed loop for other tools (``ism-cosim export``): an SSP archive and a container FMU.

- :mod:`cosim.importers.export.system`: the closed loop as components, connectors, connections and
  parameter sets, from the variable tables, the master's connections and the scenarios;
- :mod:`cosim.importers.export.ssp`: ``ClosedLoop.ssp`` (SSP 1.0), validated against the SSP schema;
- :mod:`cosim.importers.export.container`: ``ClosedLoop.fmu``, one co-simulation FMU built with
  fmu-manipulation-toolbox (Gauss-Seidel);
- next to them, a copy of ``DubinsPlant.fmu``: the plant alone, for Model Exchange (an
  importer's own solver) as well as co-simulation.
"""
from __future__ import annotations

import shutil
from pathlib import Path

__all__ = ["export", "SSP_FILE", "CONTAINER_FILE", "PLANT_FILE"]

SSP_FILE = "ClosedLoop.ssp"
CONTAINER_FILE = "ClosedLoop.fmu"
PLANT_FILE = "DubinsPlant.fmu"


def export(out_dir: str | Path, fmu_dir: str | Path | None = None, fmi_version: int = 2, *,
           container: bool = True, **scenario) -> dict[str, Path]:
    """Write ``out_dir/ClosedLoop.ssp``, (if ``container``) ``out_dir/ClosedLoop.fmu`` and
    ``out_dir/DubinsPlant.fmu`` from the FMUs in ``fmu_dir`` (default: those shipped in the
    package, cosim.engine.locate).  ``scenario`` takes the keyword
    arguments of :func:`cosim.importers.export.system.closed_loop_system` (h, y_tilde0, theta_tilde0, phi,
    disturbance, seed, path_name, t_end).  Returns the written paths by kind ("ssp",
    "container", "plant")."""
    from .ssp import write_ssp
    from .system import closed_loop_system

    if container:
        from .container import INSTALL_ADVICE, ContainerBuildError

        try:
            import fmu_manipulation_toolbox  # noqa: F401  (fail before writing anything)
        except ImportError as e:
            raise ContainerBuildError(INSTALL_ADVICE) from e
    system = closed_loop_system(fmu_dir, fmi_version, **scenario)
    out = Path(out_dir)
    written = {"ssp": write_ssp(system, out / SSP_FILE)}
    if container:
        from .container import build_container

        written["container"] = build_container(system, out / CONTAINER_FILE)
    plant = system.component("Plant").fmu
    written["plant"] = out / PLANT_FILE
    shutil.copyfile(plant, written["plant"])
    return written
